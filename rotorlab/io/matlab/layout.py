"""Which .mat variable is which probe: rotorlab's own export layout, or an explicit mapping.

rotorlab's export layout ("rotorlab-mat 1", specified in docs/matlab-files.md) is the only
layout recognised without a mapping. Any other file needs a :class:`MatMapping` (from a TOML
file or a dict); nothing is guessed. Both resolve to a :class:`MatLayout`, which the backends
read from.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotorlab.errors import MappingError, RecordingError
from rotorlab.io.backend import NS_PER_S
from rotorlab.io.mapping import check_channel, probe_tables, read_mapping, require
from rotorlab.io.matlab.stores import MatStore, describe_variables
from rotorlab.units import LENGTH_UNITS, SPEED_UNITS

#: Value of the ``rotorlab_layout`` marker variable written by rotorlab.
LAYOUT_MARKER = "rotorlab-mat 1"
#: Top-level names with a fixed meaning in the export layout (never probe names).
RESERVED = frozenset(
    {
        "rotorlab_layout",
        "fs",
        "t0",
        "t0_ns",
        "units",
        "probes",
        "tacho_times",
        "tacho_times_ns",
        "rpm",
        "rpm_fs",
        "rpm_t0_ns",
        "meta",
    }
)
_MATLAB_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,62}$")
_TIME_UNITS = {"s": 1e9, "ms": 1e6, "us": 1e3, "ns": 1.0}
_META_TEXT = ("rig", "rotor_model", "rotation_sense", "notes")


@dataclass(frozen=True)
class ProbeSpec:
    """Where one probe lives in a .mat file and how to interpret it."""

    name: str
    variable: str
    unit: str
    unit_key: str
    direction_deg: float
    axial_position_m: float
    sample_rate_hz: float
    t0_ns: int
    sensor: str | None = None
    #: Segment start indices and their t0 (ns); empty means one segment from ``t0_ns``.
    segment_starts: tuple[int, ...] = ()
    segment_t0_ns: tuple[int, ...] = ()


@dataclass(frozen=True)
class TachoSpec:
    """Keyphasor pulse times: variable and time unit (``s``, ``ms``, ``us``, ``ns``)."""

    variable: str
    unit: str
    #: Added to every pulse time (ns) - used when a mapping gives pulse times relative to t0.
    offset_ns: int = 0


@dataclass(frozen=True)
class SpeedSpec:
    """Speed channel: variable, unit (``rpm``, ``rad/s``, ``Hz``), sample rate and start."""

    variable: str
    unit: str
    sample_rate_hz: float
    t0_ns: int


@dataclass
class MatLayout:
    """A resolved description of one .mat file's recording."""

    probes: dict[str, ProbeSpec]
    tacho: TachoSpec | None = None
    speed: SpeedSpec | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    source: str = "rotorlab"


def is_valid_matlab_name(name: str) -> bool:
    """True if ``name`` is a legal MATLAB variable / field name."""
    return bool(_MATLAB_NAME.match(name))


def seconds_to_ns(value: float) -> int:
    """Seconds (float) to integer ns, rounded."""
    return int(round(float(value) * NS_PER_S))


# --------------------------------------------------------------------------- rotorlab layout


def looks_like_rotorlab_layout(store: MatStore) -> bool:
    """True if the file carries the marker or the minimum of the layout (fs, units, a probe)."""
    if store.exists("rotorlab_layout"):
        return True
    if not (store.exists("fs") and store.exists("units")):
        return False
    return store.exists("probes") or store.exists("y") or store.exists("z")


def _opt_text(store: MatStore, name: str) -> str | None:
    return store.read_string(name) if store.exists(name) else None


def _opt_float(store: MatStore, name: str) -> float | None:
    return store.read_scalar(name) if store.exists(name) else None


def _unit_of(store: MatStore, probe: str, kind: str) -> tuple[str, str]:
    key = f"units.{probe}"
    if not store.exists("units"):
        raise RecordingError(
            "no 'units' struct; expected units.<probe> = 'm' | 'mm' | 'um' for every probe",
            path=store.path,
            key="units",
        )
    if not store.exists(key):
        raise RecordingError(
            f"missing unit for {kind} {probe!r}; expected a char field {key} "
            f"(one of {sorted(LENGTH_UNITS) if kind == 'probe' else sorted(SPEED_UNITS)}); "
            f"units has fields {store.fields('units')}",
            path=store.path,
            key=key,
        )
    unit = store.read_string(key).strip()
    allowed = LENGTH_UNITS if kind == "probe" else SPEED_UNITS
    if unit not in allowed:
        raise RecordingError(
            f"unknown unit {unit!r} for {kind} {probe!r}; expected one of {sorted(allowed)}",
            path=store.path,
            key=key,
        )
    return unit, key


def _t0_ns(store: MatStore, prefix: str = "") -> int:
    if store.exists(prefix + "t0_ns"):
        return store.read_int_scalar(prefix + "t0_ns")
    if store.exists(prefix + "t0"):
        return seconds_to_ns(store.read_scalar(prefix + "t0"))
    return 0


def resolve_rotorlab_layout(store: MatStore) -> MatLayout:
    """Read the probe list and their attributes from a file in rotorlab's export layout.

    Raises
    ------
    RecordingError
        The file is not in the layout (the message lists the variables found), a unit is
        missing or unknown, or a probe attribute has the wrong type.
    """
    if not looks_like_rotorlab_layout(store):
        raise MappingError(
            "no mapping given and the file is not in rotorlab's .mat export layout; expected "
            "'fs', a 'units' struct and probe arrays 'y'/'z' (or a 'probes' struct), or pass "
            "a mapping (--map FILE) naming the probe variables. Variables in the file: "
            + describe_variables(store.variables()),
            path=store.path,
        )
    fs_default = _opt_float(store, "fs")
    t0_default = _t0_ns(store)
    if store.exists("probes"):
        names = store.fields("probes")
    else:
        names = [n for n in ("y", "z") if store.exists(n)]
    if not names:
        raise RecordingError(
            "no probes: the 'probes' struct is empty; expected one field per probe array. "
            "Variables in the file: " + describe_variables(store.variables()),
            path=store.path,
            key="probes",
        )
    probes: dict[str, ProbeSpec] = {}
    for name in names:
        store.require(name, expected=f"the sample array of probe {name!r} (N x 1 double)")
        store.vector_length(name)
        unit, unit_key = _unit_of(store, name, "probe")
        pre = f"probes.{name}."
        has_meta = store.exists("probes")
        direction = _opt_float(store, pre + "direction_deg") if has_meta else None
        if direction is None:
            direction = {"y": 0.0, "z": 90.0}.get(name)
        if direction is None:
            raise RecordingError(
                f"probe {name!r} has no direction; expected {pre}direction_deg "
                "(degrees in the y-z plane, 0 = +y, 90 = +z)",
                path=store.path,
                key=pre + "direction_deg",
            )
        axial = _opt_float(store, pre + "axial_position_m") if has_meta else None
        fs = _opt_float(store, pre + "fs") if has_meta else None
        fs = fs if fs is not None else fs_default
        if fs is None or not (math.isfinite(fs) and fs > 0):
            raise RecordingError(
                f"sample rate of probe {name!r} is {fs!r}; expected a positive scalar 'fs' "
                f"(Hz) or {pre}fs",
                path=store.path,
                key="fs" if fs is None or fs_default is not None else pre + "fs",
            )
        t0 = t0_default
        if has_meta and (store.exists(pre + "t0_ns") or store.exists(pre + "t0")):
            t0 = _t0_ns(store, pre)
        starts: tuple[int, ...] = ()
        seg_t0: tuple[int, ...] = ()
        if has_meta and store.exists(pre + "segment_start"):
            starts = tuple(int(v) for v in store.read_vector(pre + "segment_start"))
            seg_t0 = tuple(int(v) for v in store.read_vector(pre + "segment_t0_ns"))
            if len(starts) != len(seg_t0) or (starts and starts[0] != 0):
                raise RecordingError(
                    f"segment tables of probe {name!r} disagree ({len(starts)} starts, "
                    f"{len(seg_t0)} t0 values, first start {starts[:1]}); expected equal "
                    "lengths and a first segment starting at sample 0",
                    path=store.path,
                    key=pre + "segment_start",
                )
        probes[name] = ProbeSpec(
            name=name,
            variable=name,
            unit=unit,
            unit_key=unit_key,
            direction_deg=float(direction),
            axial_position_m=float("nan") if axial is None else float(axial),
            sample_rate_hz=float(fs),
            t0_ns=t0,
            sensor=_opt_text(store, pre + "sensor") if has_meta else None,
            segment_starts=starts,
            segment_t0_ns=seg_t0,
        )
    tacho = None
    if store.exists("tacho_times_ns"):
        tacho = TachoSpec("tacho_times_ns", "ns")
    elif store.exists("tacho_times"):
        unit = "s"
        if store.exists("units.tacho_times"):
            unit = store.read_string("units.tacho_times").strip()
            if unit not in _TIME_UNITS:
                raise RecordingError(
                    f"unknown time unit {unit!r} for the keyphasor times; expected one of "
                    f"{sorted(_TIME_UNITS)}",
                    path=store.path,
                    key="units.tacho_times",
                )
        tacho = TachoSpec("tacho_times", unit)
    speed = None
    if store.exists("rpm"):
        unit, _ = _unit_of(store, "rpm", "speed") if store.exists("units.rpm") else ("rpm", "")
        rfs = _opt_float(store, "rpm_fs") or fs_default
        if rfs is None:
            raise RecordingError(
                "speed channel 'rpm' has no sample rate; expected 'rpm_fs' or 'fs' (Hz)",
                path=store.path,
                key="rpm_fs",
            )
        r_t0 = store.read_int_scalar("rpm_t0_ns") if store.exists("rpm_t0_ns") else t0_default
        speed = SpeedSpec("rpm", unit, float(rfs), r_t0)
    return MatLayout(probes, tacho, speed, read_meta_struct(store, "meta"), "rotorlab")


def read_meta_struct(store: MatStore, name: str) -> dict[str, Any]:
    """The ``meta`` struct as a RecordingMetadata dict (missing fields -> None)."""
    out: dict[str, Any] = {}
    if not store.exists(name):
        return out
    fields = set(store.fields(name))
    for key in _META_TEXT:
        if key in fields:
            out[key] = store.read_string(f"{name}.{key}")
    if "gravity_direction_deg" in fields:
        out["gravity_direction_deg"] = store.read_scalar(f"{name}.gravity_direction_deg")
    if "dwell_setpoints_rpm" in fields:
        values = store.read_array(f"{name}.dwell_setpoints_rpm").reshape(-1)
        out["dwell_setpoints_rpm"] = tuple(float(v) for v in values)
    if "extra_json" in fields:
        text = store.read_string(f"{name}.extra_json")
        try:
            out["extra"] = json.loads(text) if text else {}
        except json.JSONDecodeError as exc:
            raise RecordingError(
                f"{name}.extra_json is not valid JSON ({exc.msg} at character {exc.pos}); "
                "expected a JSON object",
                path=store.path,
                key=f"{name}.extra_json",
                offset=exc.pos,
                offset_unit="character",
            ) from exc
    return out


# --------------------------------------------------------------------------- explicit mapping


@dataclass(frozen=True)
class MatProbeMap:
    """Mapping of one probe: variable (dotted path), unit, direction, rate, start."""

    variable: str
    unit: str
    direction_deg: float
    axial_position_m: float = float("nan")
    sample_rate_hz: float | None = None
    sample_rate_variable: str | None = None
    t0_s: float | None = None
    t0_variable: str | None = None
    sensor: str | None = None
    unit_variable: str | None = None


@dataclass(frozen=True)
class MatMapping:
    """An explicit description of a foreign .mat layout (see docs/matlab-files.md).

    Parsed from the ``[mat]`` part of a mapping TOML (or a dict of the same shape)::

        [probes.disk_y]
        variable = "data.ch1"       # dotted path into structs
        unit = "mm"
        direction_deg = 0
        sample_rate_variable = "data.Fs"   # or sample_rate_hz = 20000
        [tacho]
        variable = "data.kp"   # pulse times on the probes' clock
        unit = "s"             # required: s, ms, us or ns
        [speed]
        variable = "data.rpm"
        unit = "rpm"
        sample_rate_hz = 100
    """

    probes: dict[str, MatProbeMap]
    tacho_variable: str | None = None
    tacho_unit: str = "s"
    speed_variable: str | None = None
    speed_unit: str = "rpm"
    speed_sample_rate_hz: float | None = None
    speed_sample_rate_variable: str | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str | None = None) -> MatMapping:
        """Build from a parsed TOML table; errors name the mapping key that is wrong.

        The checks common to the MCAP and .mat readers are :func:`rotorlab.io.mapping.
        check_channel`'s; the .mat ones (``variable``, a sample rate or its variable)
        are made here.
        """
        probes_raw = probe_tables(data, where=where, needs="'variable', 'unit' and 'direction_deg'")
        probes: dict[str, MatProbeMap] = {}
        fields = set(MatProbeMap.__dataclass_fields__)
        for name, raw in probes_raw.items():
            key = f"probes.{name}"
            spec = check_channel(raw, key=key, where=where, kind="probe", reader="mat")
            require(spec, "variable", "the .mat variable with the samples", key=key, where=where)
            if "sample_rate_hz" not in spec and "sample_rate_variable" not in spec:
                raise MappingError(
                    "missing sample rate; expected sample_rate_hz (Hz) or sample_rate_variable",
                    path=where,
                    key=f"{key}.sample_rate_hz",
                )
            kwargs = {k: spec[k] for k in spec if k in fields}
            kwargs.setdefault("unit", "")
            probes[str(name)] = MatProbeMap(**kwargs, unit_variable=spec.get("unit_key"))
        tacho: dict[str, Any] = {}
        speed: dict[str, Any] = {}
        if data.get("tacho"):
            tacho = check_channel(
                data["tacho"], key="tacho", where=where, kind="tacho", reader="mat"
            )
            require(
                tacho,
                "variable",
                "the .mat variable with the pulse times",
                key="tacho",
                where=where,
            )
        if data.get("speed"):
            speed = check_channel(
                data["speed"], key="speed", where=where, kind="speed", reader="mat"
            )
            require(
                speed,
                "variable",
                "the .mat variable with the speed samples",
                key="speed",
                where=where,
            )
            if "sample_rate_hz" not in speed and "sample_rate_variable" not in speed:
                raise MappingError(
                    "a speed channel needs 'sample_rate_hz' or 'sample_rate_variable'",
                    path=where,
                    key="speed",
                )
        return cls(
            probes=probes,
            tacho_variable=tacho.get("variable"),
            tacho_unit=tacho.get("unit", "s"),
            speed_variable=speed.get("variable"),
            speed_unit=speed.get("unit", "rpm"),
            speed_sample_rate_hz=speed.get("sample_rate_hz"),
            speed_sample_rate_variable=speed.get("sample_rate_variable"),
            metadata=dict(data.get("metadata") or {}),
        )

    @classmethod
    def load(cls, obj: Any, *, where: str | None = None) -> MatMapping | None:
        """From ``None``, a :class:`MatMapping`, a dict or a TOML path (its ``[mat]`` part
        if it has one), read by :func:`rotorlab.io.mapping.read_mapping`."""
        if obj is None or isinstance(obj, MatMapping):
            return obj
        src = read_mapping(obj, where=where)
        return cls.from_dict(src.section("mat"), where=src.where)


def _missing_mapped(store: MatStore, mapping: MatMapping) -> list[str]:
    wanted = [p.variable for p in mapping.probes.values()]
    wanted += [v for v in (mapping.tacho_variable, mapping.speed_variable) if v]
    return [v for v in wanted if not store.exists(v)]


def resolve_mapped_layout(store: MatStore, mapping: MatMapping) -> MatLayout:
    """Apply an explicit mapping to a file.

    Raises
    ------
    MappingError
        A mapped variable does not exist; the message lists every variable the file has
        (name, shape, class) so the mapping can be fixed.
    """
    missing = _missing_mapped(store, mapping)
    if missing:
        raise MappingError(
            f"mapped variable(s) {missing} not in the file; expected the variables named in "
            "the mapping. Variables in the file: " + describe_variables(store.variables()),
            path=store.path,
            key=missing[0],
        )
    probes: dict[str, ProbeSpec] = {}
    for name, pm in mapping.probes.items():
        store.vector_length(pm.variable)
        fs = pm.sample_rate_hz
        if pm.sample_rate_variable is not None:
            fs = store.read_scalar(pm.sample_rate_variable)
        if fs is None or not (math.isfinite(fs) and fs > 0):
            raise MappingError(
                f"sample rate {fs!r} of probe {name!r}; expected a positive number (Hz)",
                path=store.path,
                key=pm.sample_rate_variable or f"probes.{name}.sample_rate_hz",
            )
        t0 = 0
        if pm.t0_variable is not None:
            t0 = seconds_to_ns(store.read_scalar(pm.t0_variable))
        elif pm.t0_s is not None:
            t0 = seconds_to_ns(pm.t0_s)
        unit, unit_key = pm.unit, f"mapping probes.{name}.unit"
        if pm.unit_variable is not None:
            unit_key = pm.unit_variable
            store.require(unit_key, expected=f"the unit of probe {name!r} (char)")
            unit = store.read_string(unit_key).strip()
            if unit not in LENGTH_UNITS:
                raise RecordingError(
                    f"unknown unit {unit!r} for probe {name!r}; expected one of "
                    f"{sorted(LENGTH_UNITS)}",
                    path=store.path,
                    key=unit_key,
                )
        probes[name] = ProbeSpec(
            name=name,
            variable=pm.variable,
            unit=unit,
            unit_key=unit_key,
            direction_deg=float(pm.direction_deg),
            axial_position_m=float(pm.axial_position_m),
            sample_rate_hz=float(fs),
            t0_ns=t0,
            sensor=pm.sensor,
        )
    tacho = None
    if mapping.tacho_variable:
        tacho = TachoSpec(mapping.tacho_variable, mapping.tacho_unit)
    speed = None
    if mapping.speed_variable:
        sfs = mapping.speed_sample_rate_hz
        if mapping.speed_sample_rate_variable:
            sfs = store.read_scalar(mapping.speed_sample_rate_variable)
        speed = SpeedSpec(
            mapping.speed_variable,
            mapping.speed_unit,
            float(sfs),
            next(iter(probes.values())).t0_ns,
        )
    return MatLayout(probes, tacho, speed, dict(mapping.metadata), "mapping")


def resolve_layout(store: MatStore, mapping: MatMapping | None) -> MatLayout:
    """The mapping if given, else rotorlab's export layout (or an error listing variables)."""
    if mapping is not None:
        return resolve_mapped_layout(store, mapping)
    return resolve_rotorlab_layout(store)


def tacho_to_ns(values: np.ndarray, unit: str) -> np.ndarray:
    """Pulse times in ``unit`` -> int64 ns (exact for int64 ns input)."""
    values = np.asarray(values).reshape(-1)
    if unit == "ns" and values.dtype.kind in "iu":
        return values.astype(np.int64)
    return np.round(values.astype(np.float64) * _TIME_UNITS[unit]).astype(np.int64)
