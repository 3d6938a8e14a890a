"""The mapping TOML of foreign recordings, shared by the MCAP and the .mat readers.

One file describes where probes, keyphasor and speed live, for either reader (``rotorlab
ingest --map FILE``; see docs/recordings.md and docs/matlab-files.md)::

    [probes.disk_y]
    topic = "/laser/horizontal"   # MCAP: topic and field
    field = "value"
    variable = "data.ch1"         # .mat: variable (dotted path into structs)
    unit = "mm"                   # m, mm, um
    direction_deg = 0             # 0 = +y, 90 = +z
    sample_rate_hz = 5000

    [tacho]                       # once-per-revolution pulse times
    topic = "/keyphasor"
    variable = "data.kp"
    unit = "s"

    [speed]
    topic = "/rig/rpm"
    field = "rpm"
    unit = "rpm"
    sample_rate_hz = 10

    [metadata]                    # optional overrides of the recording metadata
    rig = "Laval rig"

A reader may also find its own part under ``[mcap]`` or ``[mat]``. This module reads the
file (:func:`read_mapping`) and makes the checks common to both readers
(:func:`check_channel`: tables, unknown keys with a suggestion, length/speed/time units,
direction, sample rate); :mod:`rotorlab.io.mcap.mapping` and
:class:`rotorlab.io.matlab.layout.MatMapping` add what only their reader needs (the topic
and field, or the variable) and build their own records. Each reader ignores the other's
keys; a key neither knows is an error.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rotorlab.errors import MappingError
from rotorlab.units import LENGTH_UNITS, SPEED_UNITS

__all__ = [
    "CHANNEL_KEYS",
    "COMMON_KEYS",
    "MAT_KEYS",
    "MCAP_KEYS",
    "TIME_UNITS_NS",
    "MappingSource",
    "check_channel",
    "probe_tables",
    "read_mapping",
    "require",
]

#: Time units of pulse times and time fields, in nanoseconds.
TIME_UNITS_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}

#: Channel keys both readers use.
COMMON_KEYS = frozenset({"unit", "direction_deg", "axial_position_m", "sensor", "sample_rate_hz"})
#: Channel keys only the MCAP reader uses.
MCAP_KEYS = frozenset({"topic", "field", "time_field", "time_unit", "sample_rate_field"})
#: Channel keys only the .mat readers use (``unit_key`` names a char variable with the unit).
MAT_KEYS = frozenset(
    {"variable", "sample_rate_variable", "unit_key", "unit_variable", "t0_s", "t0_variable"}
)
#: Every key a channel table may hold.
CHANNEL_KEYS = COMMON_KEYS | MCAP_KEYS | MAT_KEYS

_READER_KEYS = {"mcap": MCAP_KEYS, "mat": MAT_KEYS}
_READER_NAME = {"mcap": "MCAP", "mat": ".mat"}


@dataclass(frozen=True)
class MappingSource:
    """A mapping as read, before a reader interprets it.

    Attributes
    ----------
    data
        The whole parsed table (all sections).
    where
        The mapping file (for error messages), or ``None`` for an in-memory dict.
    """

    data: dict[str, Any]
    where: str | None = None

    def section(self, reader: str) -> dict[str, Any]:
        """The part for ``reader`` (``"mcap"`` or ``"mat"``): its own table if present."""
        inner = self.data.get(reader)
        return dict(inner) if isinstance(inner, Mapping) else dict(self.data)


def read_mapping(obj: Any, *, where: str | None = None) -> MappingSource | None:
    """Read a mapping from a TOML path, a dict, or an object with ``to_dict()``.

    Parameters
    ----------
    obj
        ``None``, a path to a TOML file, a mapping, or an object with ``to_dict()``.
    where
        Name used in error messages for an in-memory mapping.

    Returns
    -------
    MappingSource or None
        ``None`` if ``obj`` is ``None``.

    Raises
    ------
    MappingError
        If the file cannot be read or is not valid TOML (naming the file).
    TypeError
        If ``obj`` is none of the above.
    """
    if obj is None:
        return None
    if isinstance(obj, MappingSource):
        return obj
    if isinstance(obj, str | Path):
        path = str(obj)
        try:
            with open(obj, "rb") as f:
                return MappingSource(tomllib.load(f), path)
        except OSError as exc:
            raise MappingError(f"cannot read mapping file ({exc.strerror})", path=path) from None
        except tomllib.TOMLDecodeError as exc:
            raise MappingError(f"mapping is not valid TOML: {exc}", path=path) from None
    if isinstance(obj, Mapping):
        return MappingSource(dict(obj), where)
    to_dict = getattr(obj, "to_dict", None)
    if callable(to_dict):
        return MappingSource(dict(to_dict()), where)
    raise TypeError(f"mapping must be a TOML path or a dict, not {type(obj).__name__}")


def probe_tables(data: Mapping[str, Any], *, where: str | None, needs: str) -> Mapping[str, Any]:
    """The ``[probes.<name>]`` tables; an error saying what a probe ``needs`` if none."""
    probes = data.get("probes")
    if not isinstance(probes, Mapping) or not probes:
        raise MappingError(
            f"mapping has no [probes.<name>] tables; expected at least one probe with {needs}",
            path=where,
            key="probes",
        )
    return probes


def require(spec: Mapping[str, Any], name: str, why: str, *, key: str, where: str | None) -> None:
    """Raise a :class:`MappingError` naming ``key.name`` unless ``spec`` has ``name``."""
    if name not in spec:
        raise MappingError(f"missing {name!r} ({why})", path=where, key=f"{key}.{name}")


def check_channel(
    spec: Any,
    *,
    key: str,
    where: str | None,
    kind: str,
    reader: str,
    time_unit_default: str | None = None,
) -> dict[str, Any]:
    """The checks every reader makes on one channel table; returns it as a dict.

    Parameters
    ----------
    spec
        The table (``[probes.<name>]``, ``[tacho]`` or ``[speed]``).
    key
        Its dotted key, for error messages.
    where
        The mapping file, for error messages.
    kind
        ``"probe"``, ``"tacho"`` or ``"speed"``.
    reader
        ``"mcap"`` or ``"mat"``: whose keys are expected (the other's are accepted).
    time_unit_default
        Tacho only: the pulse-time unit when ``unit`` is not given (``None``: required).

    Raises
    ------
    MappingError
        Naming the mapping file and key: not a table; an unknown key (with the closest
        valid one suggested); for probes a missing or unknown length unit (a .mat probe may
        give ``unit_key`` instead) or a missing ``direction_deg``; an unknown speed unit; a
        missing or unknown tacho time unit; an unknown ``time_unit``; a sample rate that is
        not a positive number.
    """
    if not isinstance(spec, Mapping):
        raise MappingError("expected a table", path=where, key=key)
    own = COMMON_KEYS | _READER_KEYS[reader]
    unknown = sorted(set(spec) - CHANNEL_KEYS)
    if unknown:
        hints = []
        for k in unknown:
            close = difflib.get_close_matches(k, sorted(CHANNEL_KEYS), n=1)
            if close:
                hints.append(f"{k!r} -> did you mean {close[0]!r}?")
        other = CHANNEL_KEYS - own
        other_reader = _READER_NAME["mat" if reader == "mcap" else "mcap"]
        raise MappingError(
            f"unknown keys {unknown}; expected some of {sorted(own)} (or the {other_reader} "
            f"keys {sorted(other)}, ignored for {_READER_NAME[reader]})"
            + (f"; {'; '.join(hints)}" if hints else ""),
            path=where,
            key=f"{key}.{unknown[0]}",
        )
    unit = spec.get("unit")
    if kind == "probe":
        if unit is None and reader == "mat" and "unit_key" in spec:
            pass  # the unit is read from the file
        elif unit not in LENGTH_UNITS:
            raise MappingError(
                f"unit {unit!r} missing or unknown; expected one of {sorted(LENGTH_UNITS)}"
                + (
                    ", or 'unit_key' naming a char variable that holds it"
                    if reader == "mat"
                    else ""
                ),
                path=where,
                key=f"{key}.unit",
            )
        require(spec, "direction_deg", "0 = +y, 90 = +z", key=key, where=where)
    elif kind == "speed":
        if spec.get("unit", "rpm") not in SPEED_UNITS:
            raise MappingError(
                f"speed unit {unit!r} unknown; expected one of {sorted(SPEED_UNITS)}",
                path=where,
                key=f"{key}.unit",
            )
    elif kind == "tacho":
        tu = unit if unit is not None else time_unit_default
        if tu not in TIME_UNITS_NS:
            raise MappingError(
                f"tacho time unit {unit!r} missing or unknown; expected one of "
                f"{sorted(TIME_UNITS_NS)} (pulse times on the probes' clock)",
                path=where,
                key=f"{key}.unit",
            )
    else:
        raise ValueError(f"unknown channel kind {kind!r}")
    if spec.get("time_unit", "ns") not in TIME_UNITS_NS:
        raise MappingError(
            f"time_unit {spec['time_unit']!r} unknown; expected one of {sorted(TIME_UNITS_NS)}",
            path=where,
            key=f"{key}.time_unit",
        )
    rate = spec.get("sample_rate_hz")
    if rate is not None and (
        isinstance(rate, bool) or not isinstance(rate, int | float) or not rate > 0
    ):
        raise MappingError(
            f"sample_rate_hz must be a positive number, got {rate!r}",
            path=where,
            key=f"{key}.sample_rate_hz",
        )
    return dict(spec)
