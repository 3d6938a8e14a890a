"""What a long CLI command tells the user while it runs: a progress bar and warning lines.

:class:`Feedback` wraps one computation. It shows a tqdm bar on stderr (only when
stderr is a terminal and ``--quiet`` is not given) and records the warnings the
library raises (:class:`~rotorlab.errors.ConvergenceWarning` and others) with
:func:`warnings.catch_warnings`; at the end each kind of warning is printed once,
as one line in the command's words with the speeds in rpm. The library keeps
raising its warnings: only the CLI turns them into lines.
"""

from __future__ import annotations

import sys
import warnings
from typing import Any, TextIO

from rotorlab.units import rad_s_to_rpm

#: Speeds listed one by one in a warning line; more are given as a range and a count.
MAX_LISTED_SPEEDS = 6

_HIDDEN = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


def progress_enabled(quiet: bool, stream: TextIO | None = None) -> bool:
    """A bar only for a person watching: stderr is a terminal and not ``--quiet``."""
    stream = sys.stderr if stream is None else stream
    try:
        return not quiet and stream.isatty()
    except (AttributeError, ValueError):
        return False


class Feedback:
    """Progress bar and warning summary of one CLI computation (a context manager).

    Parameters
    ----------
    command
        Subcommand name, used as the prefix of every line (``rotorlab campbell: ...``).
    total
        Units of work the bar counts (speed evaluations), or None (no bar).
    quiet
        ``--quiet``: no bar (warning lines are still printed).
    unit
        Unit word of the bar.
    stream
        Where bar and lines go (default ``sys.stderr``).
    """

    def __init__(
        self,
        command: str,
        *,
        total: int | None = None,
        quiet: bool = False,
        unit: str = "speed",
        stream: TextIO | None = None,
    ) -> None:
        self.command = command
        self.total = total
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.show_bar = total is not None and progress_enabled(quiet, self.stream)
        self._bar: Any = None
        self._catcher: Any = None
        self._caught: list[warnings.WarningMessage] = []

    def __enter__(self) -> Feedback:
        self._catcher = warnings.catch_warnings(record=True)
        self._caught = self._catcher.__enter__()
        warnings.simplefilter("always")
        if self.show_bar:
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.total, unit=self.unit, desc=self.command, leave=False, file=self.stream
            )
        return self

    def update(self, n: int = 1) -> None:
        """Advance the bar by ``n`` units (a no-op without a bar)."""
        if self._bar is not None:
            self._bar.update(n)

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self._catcher.__exit__(exc_type, *exc)
        if exc_type is KeyboardInterrupt:
            return
        for line in summarize_warnings(self._caught):
            print(f"rotorlab {self.command}: warning: {line}", file=self.stream)


def _fmt_rpm(v: float) -> str:
    return f"{v:.1f}"


def summarize_warnings(caught: list[warnings.WarningMessage]) -> list[str]:
    """One line per kind of warning (its ``what``), with the speeds [rpm] it happened at.

    A warning raised once is given as it is.

    A :class:`~rotorlab.errors.ConvergenceWarning` carries ``what`` (the message
    without numbers) and ``speed_rad_s``; other warnings are grouped by category and
    message.
    """
    groups: dict[tuple[str, str], list[float]] = {}
    counts: dict[tuple[str, str], int] = {}
    first: dict[tuple[str, str], str] = {}
    for w in caught:
        if issubclass(w.category, _HIDDEN):
            continue  # hidden by Python's default filters too: not for the user
        msg = w.message
        what = getattr(msg, "what", None) or str(msg)
        key = (w.category.__name__, what)
        counts[key] = counts.get(key, 0) + 1
        first.setdefault(key, str(msg))
        speed = getattr(msg, "speed_rad_s", None)
        if speed is not None:
            groups.setdefault(key, []).append(float(rad_s_to_rpm(speed)))
    lines = []
    for key, n in counts.items():
        _, what = key
        speeds = sorted(set(groups.get(key, [])))
        if n == 1:
            lines.append(first[key])
            continue
        if not speeds:
            lines.append(f"{what} ({n} times)")
            continue
        if len(speeds) <= MAX_LISTED_SPEEDS:
            where = ", ".join(_fmt_rpm(v) for v in speeds)
        else:
            head = ", ".join(_fmt_rpm(v) for v in speeds[:3])
            where = f"{head}, ... between {_fmt_rpm(speeds[0])} and {_fmt_rpm(speeds[-1])}"
        s = "" if len(speeds) == 1 else "s"
        lines.append(f"{what} at {len(speeds)} speed{s}: {where} rpm")
    return lines
