"""Explicit mapping of a foreign MCAP layout onto probes, keyphasor and speed.

Nothing is guessed: a file that is not in the rotorlab profile is read only through
a mapping the user writes (a small TOML file, ``rotorlab ingest --map FILE``). The
TOML is shared with the .mat readers (``variable``, ``sample_rate_variable``,
``unit_key``, ``t0_s`` and ``t0_variable`` are theirs, ``topic`` keys are MCAP's; each
reader ignores the other's keys, and a truly unknown key is an error with a suggestion)::

    [probes.disk_y]
    topic = "/laser/horizontal"   # MCAP topic
    field = "value"               # field with the sample(s): scalar or array (dotted path)
    time_field = "stamp_ns"       # optional: time of the (first) sample; default: log_time
    time_unit = "ns"              # unit of time_field: ns, us, ms, s
    sample_rate_hz = 5000         # or sample_rate_field = "fs"; omit for timestamped scalars
    unit = "mm"                   # m, mm, um
    direction_deg = 0             # 0 = +y, 90 = +z
    axial_position_m = 0.2
    sensor = "laser triangulation"

    [tacho]                       # once-per-revolution pulses
    topic = "/keyphasor"
    field = "stamp"               # optional: pulse time(s); default: each message's log_time
    unit = "ns"                   # time unit of field

    [speed]
    topic = "/rig/rpm"
    field = "rpm"
    unit = "rpm"
    sample_rate_hz = 10           # required for speed (or sample_rate_field)

    [metadata]                    # optional overrides of the recording metadata
    rig = "Laval rig"
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rotorlab.errors import MappingError
from rotorlab.units import LENGTH_UNITS, SPEED_UNITS

TIME_UNITS_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}

_PROBE_KEYS = {
    "topic",
    "field",
    "time_field",
    "time_unit",
    "sample_rate_hz",
    "sample_rate_field",
    "unit",
    "direction_deg",
    "axial_position_m",
    "sensor",
}
#: Keys of the shared mapping TOML that only the .mat readers use (accepted and ignored
#: here; rotorlab.io.matlab.layout.MatProbeMap fields and ``unit_key``).
_MAT_KEYS = {"variable", "sample_rate_variable", "unit_key", "unit_variable", "t0_s", "t0_variable"}


@dataclass(frozen=True)
class ChannelMap:
    """Where one channel lives in a foreign MCAP file."""

    name: str
    topic: str
    field: str | None = None
    time_field: str | None = None
    time_unit: str = "ns"
    sample_rate_hz: float | None = None
    sample_rate_field: str | None = None
    unit: str | None = None
    direction_deg: float = math.nan
    axial_position_m: float = math.nan
    sensor: str | None = None


@dataclass
class McapMapping:
    """A parsed mapping (see module docstring)."""

    probes: dict[str, ChannelMap]
    tacho: ChannelMap | None = None
    speed: ChannelMap | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    source: str | None = None

    def topics(self) -> set[str]:
        """All topics the mapping refers to."""
        t = {p.topic for p in self.probes.values()}
        for c in (self.tacho, self.speed):
            if c is not None:
                t.add(c.topic)
        return t


def load_mapping(obj: Any) -> McapMapping | None:
    """Parse a mapping from a TOML path, a dict, or pass a :class:`McapMapping` through.

    Raises
    ------
    MappingError
        Naming the mapping file and key when the mapping is malformed.
    """
    if obj is None or isinstance(obj, McapMapping):
        return obj
    where = None
    if isinstance(obj, str | Path):
        where = str(obj)
        try:
            with open(obj, "rb") as f:
                obj = tomllib.load(f)
        except OSError as exc:
            raise MappingError(f"cannot read mapping file ({exc.strerror})", path=where) from None
        except tomllib.TOMLDecodeError as exc:
            raise MappingError(f"mapping is not valid TOML: {exc}", path=where) from None
    if not isinstance(obj, Mapping):
        raise TypeError(f"mapping must be a TOML path, dict or McapMapping, not {type(obj)}")
    data = dict(obj.get("mcap", obj))
    probes_raw = data.get("probes")
    if not isinstance(probes_raw, Mapping) or not probes_raw:
        raise MappingError(
            "mapping has no [probes.<name>] tables; expected at least one probe with "
            "'topic', 'field', 'unit' and 'direction_deg'",
            path=where,
            key="probes",
        )
    probes = {
        name: _channel(name, spec, f"probes.{name}", where, kind="probe")
        for name, spec in probes_raw.items()
    }
    tacho = (
        _channel("tacho", data["tacho"], "tacho", where, kind="tacho") if "tacho" in data else None
    )
    speed = (
        _channel("speed", data["speed"], "speed", where, kind="speed") if "speed" in data else None
    )
    meta = dict(data.get("metadata") or {})
    return McapMapping(probes, tacho, speed, meta, where)


def _channel(name: str, spec: Any, key: str, where: str | None, *, kind: str) -> ChannelMap:
    if not isinstance(spec, Mapping):
        raise MappingError("expected a table", path=where, key=key)
    unknown = set(spec) - _PROBE_KEYS - _MAT_KEYS
    if unknown:
        import difflib

        hints = []
        for k in sorted(unknown):
            close = difflib.get_close_matches(k, sorted(_PROBE_KEYS | _MAT_KEYS), n=1)
            if close:
                hints.append(f"{k!r} -> did you mean {close[0]!r}?")
        raise MappingError(
            f"unknown keys {sorted(unknown)}; expected some of {sorted(_PROBE_KEYS)} "
            f"(or the .mat keys {sorted(_MAT_KEYS)}, ignored for MCAP)"
            + (f"; {'; '.join(hints)}" if hints else ""),
            path=where,
            key=f"{key}.{sorted(unknown)[0]}",
        )
    if "topic" not in spec:
        raise MappingError(
            "missing 'topic' (the MCAP topic of this channel)", path=where, key=f"{key}.topic"
        )
    unit = spec.get("unit")
    if kind == "probe":
        if unit not in LENGTH_UNITS:
            raise MappingError(
                f"unit {unit!r} missing or unknown; expected one of {sorted(LENGTH_UNITS)}",
                path=where,
                key=f"{key}.unit",
            )
        if "direction_deg" not in spec:
            raise MappingError(
                "missing 'direction_deg' (0 = +y, 90 = +z)", path=where, key=f"{key}.direction_deg"
            )
        if "field" not in spec:
            raise MappingError(
                "missing 'field' (the message field holding the samples)",
                path=where,
                key=f"{key}.field",
            )
    elif kind == "speed":
        unit = unit or "rpm"
        if unit not in SPEED_UNITS:
            raise MappingError(
                f"speed unit {unit!r} unknown; expected one of {sorted(SPEED_UNITS)}",
                path=where,
                key=f"{key}.unit",
            )
        if "field" not in spec:
            raise MappingError("missing 'field'", path=where, key=f"{key}.field")
        if "sample_rate_hz" not in spec and "sample_rate_field" not in spec:
            raise MappingError(
                "a speed channel needs 'sample_rate_hz' or 'sample_rate_field'",
                path=where,
                key=key,
            )
    else:  # tacho: unit is the time unit of `field`
        unit = unit or "ns"
        if unit not in TIME_UNITS_NS:
            raise MappingError(
                f"tacho time unit {unit!r} unknown; expected one of {sorted(TIME_UNITS_NS)}",
                path=where,
                key=f"{key}.unit",
            )
    time_unit = spec.get("time_unit", "ns")
    if time_unit not in TIME_UNITS_NS:
        raise MappingError(
            f"time_unit {time_unit!r} unknown; expected one of {sorted(TIME_UNITS_NS)}",
            path=where,
            key=f"{key}.time_unit",
        )
    rate = spec.get("sample_rate_hz")
    if rate is not None and (not isinstance(rate, int | float) or rate <= 0):
        raise MappingError(
            f"sample_rate_hz must be a positive number, got {rate!r}",
            path=where,
            key=f"{key}.sample_rate_hz",
        )
    return ChannelMap(
        name=name,
        topic=str(spec["topic"]),
        field=spec.get("field"),
        time_field=spec.get("time_field"),
        time_unit=time_unit,
        sample_rate_hz=None if rate is None else float(rate),
        sample_rate_field=spec.get("sample_rate_field"),
        unit=unit,
        direction_deg=float(spec.get("direction_deg", math.nan)),
        axial_position_m=float(spec.get("axial_position_m", math.nan)),
        sensor=spec.get("sensor"),
    )
