"""The MCAP part of the mapping TOML: foreign MCAP layouts onto probes, keyphasor and speed.

Nothing is guessed: a file that is not in the rotorlab profile is read only through
a mapping the user writes (a small TOML file, ``rotorlab ingest --map FILE``). The
TOML is shared with the .mat readers; :mod:`rotorlab.io.mapping` reads it and makes the
checks common to both (keys, units, rates), this module the MCAP ones (``topic``,
``field``, a speed channel's rate) and builds :class:`McapMapping`::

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
from dataclasses import dataclass, field
from typing import Any

from rotorlab.errors import MappingError
from rotorlab.io.mapping import TIME_UNITS_NS, check_channel, probe_tables, read_mapping, require

__all__ = ["TIME_UNITS_NS", "ChannelMap", "McapMapping", "load_mapping"]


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
    src = read_mapping(obj)
    where = src.where
    data = src.section("mcap")
    probes_raw = probe_tables(
        data, where=where, needs="'topic', 'field', 'unit' and 'direction_deg'"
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


def _channel(name: str, raw: Any, key: str, where: str | None, *, kind: str) -> ChannelMap:
    spec = check_channel(
        raw, key=key, where=where, kind=kind, reader="mcap", time_unit_default="ns"
    )
    require(spec, "topic", "the MCAP topic of this channel", key=key, where=where)
    if kind in ("probe", "speed"):
        require(spec, "field", "the message field holding the samples", key=key, where=where)
    if kind == "speed" and "sample_rate_hz" not in spec and "sample_rate_field" not in spec:
        raise MappingError(
            "a speed channel needs 'sample_rate_hz' or 'sample_rate_field'", path=where, key=key
        )
    default_unit = {"probe": None, "speed": "rpm", "tacho": "ns"}[kind]
    rate = spec.get("sample_rate_hz")
    return ChannelMap(
        name=name,
        topic=str(spec["topic"]),
        field=spec.get("field"),
        time_field=spec.get("time_field"),
        time_unit=spec.get("time_unit", "ns"),
        sample_rate_hz=None if rate is None else float(rate),
        sample_rate_field=spec.get("sample_rate_field"),
        unit=spec.get("unit", default_unit),
        direction_deg=float(spec.get("direction_deg", math.nan)),
        axial_position_m=float(spec.get("axial_position_m", math.nan)),
        sensor=spec.get("sensor"),
    )
