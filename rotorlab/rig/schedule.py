"""Speed schedules of the virtual rig (TOML, see docs/rig.md) and the profile they define.

A schedule is a list of steps run in order from ``start_rpm``:

* ``dwell``: go to ``speed_rpm`` (an unlogged ramp at the run's ``ramp_rate_rpm_per_s``
  if the speed differs), wait ``settle_s`` (logger stopped), then record at least
  ``revolutions`` revolutions and at least ``record_s`` seconds;
* ``stepped``: dwells at ``from_rpm`` .. ``to_rpm`` every ``step_rpm`` plus the
  ``extra_rpm`` list (finer points near resonances), in run order;
* ``ramp``: constant-rate ramp to ``to_rpm`` at ``rate_rpm_per_s``, logged or not;
* ``hold``: ``duration_s`` at the current speed, not a recording window (logged only by a
  continuous logger);
* ``pause``: ``duration_s`` at the current speed with the logger stopped;
* ``coast``: drive off, ``W' = -W / time_constant_s - rate`` down to ``to_rpm``, logged or not.

Every error is a :class:`ScheduleError` naming the file and key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import RotorlabError
from rotorlab.rig.profile import SpeedProfile, Window
from rotorlab.rig.sensors import KeyphasorModel, RunoutOrder, SensorModel
from rotorlab.rig.stopper import Stopper
from rotorlab.tomltable import TomlTable
from rotorlab.units import RPM_TO_RAD_S

STEP_KINDS = ("dwell", "stepped", "ramp", "hold", "pause", "coast")
UNITS_OUT = {"m": 1.0, "mm": 1e-3, "um": 1e-6}

#: unit suffix -> factor to the rig's units (SI, angles in degrees, speeds in rpm)
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
    "speed": {"rpm": 1.0},
    "rate": {"rpm_per_s": 1.0},
    "frequency": {"hz": 1.0},
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6},
    "stiffness": {"N_per_m": 1.0, "kN_per_m": 1e3, "MN_per_m": 1e6},
    "angle": {"deg": 1.0},
}


class ScheduleError(RotorlabError):
    """A speed schedule / rig description file is malformed or inconsistent."""


def _table(
    data: Any,
    key: str,
    path: Path | str,
    *,
    quantities: dict[str, str] | None = None,
    plain: dict[str, Any] | None = None,
) -> TomlTable:
    """A rig-file table: rig units, lists of numbers allowed, every valid key in hints."""
    return TomlTable(
        data,
        key,
        path,
        error=ScheduleError,
        units=UNITS,
        quantities=quantities,
        plain=plain,
        lists=True,
        hint="keys",
    )


@dataclass(frozen=True)
class Step:
    """One schedule step (see the module docstring); speeds rpm, times s."""

    kind: str
    speed_rpm: float = 0.0
    settle_s: float = 0.0
    revolutions: float = 0.0
    record_s: float = 0.0
    rate_rpm_per_s: float = 0.0
    duration_s: float = 0.0
    time_constant_s: float = math.inf
    logged: bool = False


@dataclass(frozen=True)
class Schedule:
    """A parsed rig run: steps, logger, imperfections, stopper and integration options.

    Attributes
    ----------
    steps
        Steps in run order (``stepped`` already expanded into dwells).
    sample_rate_hz
        Logger sample rate [Hz].
    unit
        File unit of the probe samples (``"m"``, ``"mm"``, ``"um"``).
    logger
        ``"windows"`` (the logger records only dwell records and logged ramps/coast-downs:
        one segment each) or ``"continuous"`` (from the first record to the last, stopped
        only by pauses).
    start_rpm
        Speed at t = 0 [rpm].
    ramp_rate_rpm_per_s
        Rate of the automatic ramps between dwells [rpm/s].
    sensors, keyphasor, stopper
        Imperfections (:mod:`rotorlab.rig.sensors`) and stopper (``None``: none).
    substeps
        Integration steps per logger sample (``None``: chosen by :func:`rotorlab.rig.simulate`).
    scheme
        Integration scheme (``"auto"``, ``"magnus4"``, ``"cf4"``).
    rig, notes
        Metadata text.
    source
        The file it was read from (if any).
    """

    steps: tuple[Step, ...]
    sample_rate_hz: float = 1000.0
    unit: str = "mm"
    logger: str = "windows"
    start_rpm: float = 0.0
    ramp_rate_rpm_per_s: float = 100.0
    sensors: SensorModel = field(default_factory=SensorModel)
    keyphasor: KeyphasorModel = field(default_factory=KeyphasorModel)
    stopper: Stopper | None = None
    substeps: int | None = None
    scheme: str = "auto"
    rig: str = "rotorlab virtual rig"
    notes: str = ""
    source: str | None = None

    @property
    def dwell_setpoints_rpm(self) -> list[float]:
        """Set-points of the dwells in run order [rpm]."""
        return [s.speed_rpm for s in self.steps if s.kind == "dwell"]

    def profile(self) -> SpeedProfile:
        """The speed profile and logger windows of this schedule."""
        prof = SpeedProfile()
        w0 = self.start_rpm * RPM_TO_RAD_S
        cur = w0
        rate = self.ramp_rate_rpm_per_s * RPM_TO_RAD_S
        for s in self.steps:
            if s.kind == "dwell":
                w = s.speed_rpm * RPM_TO_RAD_S
                if abs(w - cur) > 0:
                    prof.ramp(w, rate, start_rad_s=w0)
                a, b = prof.hold(s.settle_s, start_rad_s=w0)
                rec = max(s.record_s, s.revolutions * 2 * math.pi / w if w > 0 else 0.0)
                a, b = prof.hold(rec, start_rad_s=w0)
                prof.windows.append(Window(a, b, "dwell", s.speed_rpm))
                cur = w
            elif s.kind == "ramp":
                a, b = prof.ramp(
                    s.speed_rpm * RPM_TO_RAD_S, s.rate_rpm_per_s * RPM_TO_RAD_S, start_rad_s=w0
                )
                if s.logged and b > a:
                    prof.windows.append(Window(a, b, "ramp"))
                cur = s.speed_rpm * RPM_TO_RAD_S
            elif s.kind == "pause":
                prof.pauses.append(prof.hold(s.duration_s, start_rad_s=w0))
            elif s.kind == "hold":
                prof.hold(s.duration_s, start_rad_s=w0)
            elif s.kind == "coast":
                a, b = prof.coast(
                    s.speed_rpm * RPM_TO_RAD_S,
                    tau_s=s.time_constant_s,
                    decel_rad_s2=s.rate_rpm_per_s * RPM_TO_RAD_S,
                    start_rad_s=w0,
                )
                if s.logged and b > a:
                    prof.windows.append(Window(a, b, "coast"))
                cur = s.speed_rpm * RPM_TO_RAD_S
        if not prof.pieces:
            prof.hold(0.0, start_rad_s=w0)
        return prof

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (written to the recording metadata)."""
        return {
            "sample_rate_hz": self.sample_rate_hz,
            "unit": self.unit,
            "logger": self.logger,
            "start_rpm": self.start_rpm,
            "ramp_rate_rpm_per_s": self.ramp_rate_rpm_per_s,
            "steps": [
                {
                    k: (None if isinstance(v, float) and math.isinf(v) else v)
                    for k, v in asdict(s).items()
                }
                for s in self.steps
            ],
            "sensors": self.sensors.to_dict(),
            "keyphasor": self.keyphasor.to_dict(),
            "stopper": None if self.stopper is None else self.stopper.to_dict(),
            "substeps": self.substeps,
            "scheme": self.scheme,
            "source": self.source,
        }


# ------------------------------------------------------------------------- parsing


def load_schedule(path: str | Path) -> Schedule:
    """Read and validate a schedule file (TOML, docs/rig.md).

    Raises
    ------
    ScheduleError
        Naming the file and key, for any malformed or inconsistent entry.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScheduleError("no such schedule file", path=p) from None
    except UnicodeDecodeError as exc:
        raise ScheduleError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", path=p) from None
    except tomllib.TOMLDecodeError as exc:
        raise ScheduleError(f"invalid TOML: {exc}", path=p) from None
    return schedule_from_dict(data, path=p)


def schedule_from_dict(data: dict[str, Any], *, path: str | Path = "<schedule>") -> Schedule:
    """Validate a schedule given as the dict of a TOML file (``path`` for messages)."""
    top = _table(
        data,
        "",
        path,
        plain={
            "logger": dict,
            "run": dict,
            "steps": list,
            "sensors": dict,
            "keyphasor": dict,
            "runout": list,
            "stopper": dict,
            "integration": dict,
            "metadata": dict,
        },
    )
    lg = _table(
        top.p("logger", default={}),
        "logger",
        path,
        quantities={"sample_rate": "frequency", "start": "speed"},
        plain={"unit": str, "mode": str},
    )
    fs = lg.q("sample_rate", default=1000.0, positive=True)
    unit = lg.choice("unit", UNITS_OUT, default="mm")
    mode = lg.choice("mode", ("windows", "continuous"), default="windows")
    start = lg.q("start", default=0.0, nonneg=True)
    run = _table(
        top.p("run", default={}),
        "run",
        path,
        quantities={"settle": "time", "record": "time", "ramp_rate": "rate"},
        plain={"revolutions": (int, float)},
    )
    defaults = {
        "settle": run.q("settle", default=3.0, nonneg=True),
        "record": run.q("record", default=0.0, nonneg=True),
        "revolutions": _revs(run, run.p("revolutions", default=10)),
    }
    ramp_rate = run.q("ramp_rate", default=100.0, positive=True)
    raw_steps = top.p("steps", required=True)
    if not raw_steps:
        raise ScheduleError("needs at least one step", path=path, key="steps")
    steps: list[Step] = []
    for i, raw in enumerate(raw_steps):
        steps.extend(_step(raw, f"steps[{i}]", path, defaults))
    if not any(s.kind == "dwell" or s.logged for s in steps):
        raise ScheduleError(
            "nothing is recorded: expected a dwell, a stepped block or a logged ramp/coast",
            path=path,
            key="steps",
        )
    return Schedule(
        steps=tuple(steps),
        sample_rate_hz=fs,
        unit=unit,
        logger=mode,
        start_rpm=start,
        ramp_rate_rpm_per_s=ramp_rate,
        sensors=_sensors(top, path, fs),
        keyphasor=_keyphasor(top, path),
        stopper=_stopper(top, path),
        substeps=_integration(top, path)[0],
        scheme=_integration(top, path)[1],
        rig=_meta(top, path).get("rig", "rotorlab virtual rig"),
        notes=_meta(top, path).get("notes", ""),
        source=str(path),
    )


def _revs(t: TomlTable, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not v >= 0:
        raise t.err(f"revolutions must be a number >= 0, got {v!r}", "revolutions")
    return float(v)


def _step(raw: Any, key: str, path: Any, defaults: dict[str, float]) -> list[Step]:
    if not isinstance(raw, dict):
        raise ScheduleError(f"expected a table, got {type(raw).__name__}", path=path, key=key)
    kind = raw.get("kind")
    if kind not in STEP_KINDS:
        raise ScheduleError(
            f"kind must be one of {list(STEP_KINDS)}, got {kind!r}", path=path, key=f"{key}.kind"
        )
    quant = {
        "dwell": {"speed": "speed", "settle": "time", "record": "time"},
        "stepped": {
            "from": "speed",
            "to": "speed",
            "step": "speed",
            "extra": "speed",
            "settle": "time",
            "record": "time",
        },
        "ramp": {"to": "speed", "rate": "rate"},
        "pause": {"duration": "time"},
        "hold": {"duration": "time"},
        "coast": {"to": "speed", "time_constant": "time", "rate": "rate"},
    }[kind]
    plain: dict[str, Any] = {"kind": str}
    if kind in ("dwell", "stepped"):
        plain["revolutions"] = (int, float)
    if kind in ("ramp", "coast"):
        plain["logged"] = bool
    t = _table(raw, key, path, quantities=quant, plain=plain)
    if kind in ("dwell", "stepped"):
        settle = t.q("settle", default=defaults["settle"], nonneg=True)
        record = t.q("record", default=defaults["record"], nonneg=True)
        revs = _revs(t, t.p("revolutions", default=defaults["revolutions"]))
        if revs == 0 and record == 0:
            raise t.err("a dwell must record something: give revolutions > 0 or record_s > 0")
        if kind == "dwell":
            sp = t.q("speed", required=True, positive=True)
            return [Step("dwell", speed_rpm=sp, settle_s=settle, revolutions=revs, record_s=record)]
        lo = t.q("from", required=True, positive=True)
        hi = t.q("to", required=True, positive=True)
        step = t.q("step", required=True, positive=True)
        extra = t.qlist("extra") or []
        for j, v in enumerate(extra):
            if not v > 0:
                raise ScheduleError(
                    f"speeds must be > 0 rpm, got {v!r}", path=path, key=f"{key}.extra_rpm[{j}]"
                )
        n = int(math.floor(abs(hi - lo) / step + 1e-9))
        grid = lo + math.copysign(step, hi - lo) * np.arange(n + 1)
        pts = np.unique(np.round(np.concatenate([grid, extra]), 9))
        if hi < lo:
            pts = pts[::-1]
        return [
            Step("dwell", speed_rpm=float(v), settle_s=settle, revolutions=revs, record_s=record)
            for v in pts
        ]
    if kind == "ramp":
        return [
            Step(
                "ramp",
                speed_rpm=t.q("to", required=True, nonneg=True),
                rate_rpm_per_s=t.q("rate", required=True, positive=True),
                logged=t.p("logged", default=False),
            )
        ]
    if kind in ("pause", "hold"):
        return [Step(kind, duration_s=t.q("duration", required=True, positive=True))]
    tau = t.q("time_constant", default=math.inf, positive=True)
    rate = t.q("rate", default=0.0, nonneg=True)
    if math.isinf(tau) and rate == 0:
        raise t.err("a coast-down needs time_constant_s and/or rate_rpm_per_s > 0")
    return [
        Step(
            "coast",
            speed_rpm=t.q("to", default=0.0, nonneg=True),
            time_constant_s=tau,
            rate_rpm_per_s=rate,
            logged=t.p("logged", default=True),
        )
    ]


def _sensors(top: TomlTable, path: Any, fs: float) -> SensorModel:
    t = _table(
        top.p("sensors", default={}),
        "sensors",
        path,
        quantities={
            "noise_rms": "length",
            "lsb": "length",
            "range": "length",
            "bandwidth": "frequency",
        },
        plain={"bandwidth_order": int},
    )
    rng = t.qlist("range", length=2)
    if rng is not None and not rng[0] < rng[1]:
        raise t.err(f"range must be [low, high] with low < high, got {rng}", "range")
    bw = t.q("bandwidth", default=None, positive=True)
    order = t.p("bandwidth_order", default=2)
    if order < 1:
        raise ScheduleError("must be >= 1", path=path, key="sensors.bandwidth_order")
    runout = []
    for i, raw in enumerate(top.p("runout", default=[])):
        r = _table(
            raw,
            f"runout[{i}]",
            path,
            quantities={"amplitude": "length", "angle": "angle"},
            plain={"order": int},
        )
        n = r.p("order", required=True)
        if n < 1:
            raise ScheduleError(f"must be >= 1, got {n}", path=path, key=f"runout[{i}].order")
        runout.append(
            RunoutOrder(n, r.q("amplitude", required=True, nonneg=True), r.q("angle", default=0.0))
        )
    return SensorModel(
        noise_rms_m=t.q("noise_rms", default=0.0, nonneg=True),
        lsb_m=t.q("lsb", default=0.0, nonneg=True),
        range_m=None if rng is None else (rng[0], rng[1]),
        bandwidth_hz=bw,
        bandwidth_order=order,
        runout=tuple(runout),
    )


def _keyphasor(top: TomlTable, path: Any) -> KeyphasorModel:
    t = _table(
        top.p("keyphasor", default={}),
        "keyphasor",
        path,
        quantities={"jitter": "time"},
        plain={"dropout_probability": (int, float)},
    )
    p = t.p("dropout_probability", default=0.0)
    if not 0.0 <= p < 1.0:
        raise ScheduleError(
            f"must be in [0, 1), got {p!r}", path=path, key="keyphasor.dropout_probability"
        )
    return KeyphasorModel(
        jitter_s=t.q("jitter", default=0.0, nonneg=True), dropout_probability=float(p)
    )


def _stopper(top: TomlTable, path: Any) -> Stopper | None:
    if not top.has("stopper"):
        return None
    t = _table(
        top.p("stopper"),
        "stopper",
        path,
        quantities={
            "clearance": "length",
            "stiffness": "stiffness",
            "centre": "length",
            "position": "length",
            "shaft_radius": "length",
        },
        plain={"friction": (int, float)},
    )
    c = t.qlist("centre", length=2)
    mu = t.p("friction", default=0.0)
    if not mu >= 0:
        raise ScheduleError(f"must be >= 0, got {mu!r}", path=path, key="stopper.friction")
    return Stopper(
        clearance_m=t.q("clearance", required=True, positive=True),
        stiffness_N_per_m=t.q("stiffness", required=True, positive=True),
        centre_m=None if c is None else (c[0], c[1]),
        position_m=t.q("position", default=None),
        friction=float(mu),
        shaft_radius_m=t.q("shaft_radius", default=0.0, nonneg=True),
    )


def _integration(top: TomlTable, path: Any) -> tuple[int | None, str]:
    t = _table(
        top.p("integration", default={}),
        "integration",
        path,
        plain={"substeps": int, "scheme": str},
    )
    sub = t.p("substeps", default=None)
    if sub is not None and sub < 1:
        raise ScheduleError(f"must be >= 1, got {sub}", path=path, key="integration.substeps")
    return sub, t.choice("scheme", ("auto", "magnus4", "cf4"), default="auto")


def _meta(top: TomlTable, path: Any) -> dict[str, str]:
    t = _table(top.p("metadata", default={}), "metadata", path, plain={"rig": str, "notes": str})
    return {k: t.p(k) for k in ("rig", "notes") if t.p(k) is not None}
