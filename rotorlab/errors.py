"""Exception hierarchy. Every error names where the problem is.

Bad input gets a clear error: the file, the key/channel, the offset (sample or
byte) and what was expected. Construct errors with the keyword fields so the
message is uniform across readers and model files.
"""

from __future__ import annotations

from pathlib import Path


class RotorlabError(Exception):
    """Base class of all rotorlab errors.

    Parameters
    ----------
    message
        What is wrong and what was expected.
    path
        File (or folder) the problem is in, if any.
    key
        Key, variable, channel or topic the problem is in, if any.
    offset
        Sample index or byte offset, if meaningful; give ``offset_unit``.
    offset_unit
        ``"byte"`` or ``"sample"`` (or another unit word), used in the message.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        key: str | None = None,
        offset: int | None = None,
        offset_unit: str = "byte",
    ) -> None:
        self.reason = message
        self.path = None if path is None else str(path)
        self.key = key
        self.offset = offset
        self.offset_unit = offset_unit
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.path is not None:
            where.append(f"{self.path}")
        if self.key is not None:
            where.append(f"[{self.key}]")
        if self.offset is not None:
            where.append(f"at {self.offset_unit} {self.offset}")
        prefix = " ".join(where)
        return f"{prefix}: {self.reason}" if prefix else self.reason


class ModelFileError(RotorlabError):
    """A rotor model description (TOML) is malformed or inconsistent."""


class RecordingError(RotorlabError):
    """A recording file is malformed, truncated or inconsistent."""


class MappingError(RecordingError):
    """A user mapping of a foreign layout does not fit the file."""


class SolverError(RotorlabError):
    """A solver failed or two independent solvers disagree beyond tolerance."""


class ConvergenceWarning(UserWarning):
    """A convergence criterion (e.g. Hill truncation) was not reached.

    Parameters
    ----------
    message
        The full text.
    what
        What did not converge, without numbers (``"Hill truncation not converged"``),
        so that repeated warnings can be summarised; default: the message.
    speed_rad_s
        The rotor speed [rad/s] it happened at, if any.
    """

    def __init__(
        self, message: str, *, what: str | None = None, speed_rad_s: float | None = None
    ) -> None:
        super().__init__(message)
        self.what = message if what is None else what
        self.speed_rad_s = None if speed_rad_s is None else float(speed_rad_s)
