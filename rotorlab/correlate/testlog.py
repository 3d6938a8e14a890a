"""Test logs: observed resonances and unstable ranges as a small TOML file.

For tests where only an observer's notes exist (no recording), a test log lists what
was seen: resonance speeds or bands per probe (or direction) and order, unstable speed
ranges, optional amplitudes and phases, each with the observer's uncertainty. Format:
``docs/test-log-format.md``. Every problem raises :class:`TestLogError` naming the file
and the key (unknown keys get a did-you-mean hint; ranges that run backwards or overlap
are errors).
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rotorlab.errors import RotorlabError
from rotorlab.features import Resonance, UnstableRange, json_number

#: direction labels -> direction in the y-z plane [deg] (NaN: any direction)
DIRECTIONS: dict[str, float] = {"y": 0.0, "z": 90.0, "any": math.nan}


class TestLogError(RotorlabError):
    """A test log (TOML) is malformed or inconsistent."""

    __test__ = False  # not a pytest test class


@dataclass
class TestLog:
    """Observed features of one test.

    Attributes
    ----------
    name, description, source
        Labels; ``source`` says where the observations come from (e.g. a thesis section).
    resonances
        Observed resonances (``source="testlog"``; ``probe`` is the probe name or the
        direction label ``"y"``, ``"z"``, ``"any"``; ``band_rpm`` the observed band).
    unstable_ranges
        Observed unstable ranges (``source="testlog"``), ascending, not overlapping.
    speed_range_rpm, speed_step_rpm
        The speeds the test covered and its step (the prediction grid), or ``None``.
    uncertainty_rpm
        The observer's default +- on speeds and edges [rpm].
    path, sha256
        The file and its SHA-256 (empty for logs built in code).
    """

    __test__ = False

    name: str
    resonances: list[Resonance]
    unstable_ranges: list[UnstableRange]
    speed_range_rpm: tuple[float, float] | None = None
    speed_step_rpm: float | None = None
    uncertainty_rpm: float = math.nan
    description: str = ""
    source: str = ""
    notes: list[str] = field(default_factory=list)
    path: str = ""
    sha256: str = ""

    def orders(self) -> list[int]:
        """Orders with at least one observed resonance."""
        return sorted({r.order for r in self.resonances})

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "path": self.path,
            "sha256": self.sha256,
            "speed_range_rpm": None
            if self.speed_range_rpm is None
            else [float(v) for v in self.speed_range_rpm],
            "speed_step_rpm": json_number(self.speed_step_rpm),
            "uncertainty_rpm": json_number(self.uncertainty_rpm),
            "resonances": [r.to_dict() for r in self.resonances],
            "unstable_ranges": [r.to_dict() for r in self.unstable_ranges],
            "notes": list(self.notes),
        }


_TOP = {"name", "description", "source", "observer", "speed_range", "resonances", "unstable_ranges"}
_OBSERVER = {"speed_uncertainty_rpm", "name", "note"}
_SPEED_RANGE = {"lo_rpm", "hi_rpm", "step_rpm"}
_RES = {
    "order",
    "speed_rpm",
    "band_rpm",
    "probe",
    "direction",
    "direction_deg",
    "uncertainty_rpm",
    "amplitude_m",
    "amplitude_um_pp",
    "phase_deg",
    "note",
}
_RANGE = {
    "range_rpm",
    "lo_rpm",
    "hi_rpm",
    "uncertainty_rpm",
    "lo_uncertainty_rpm",
    "hi_uncertainty_rpm",
    "note",
}


class _Checker:
    def __init__(self, path: Path) -> None:
        self.path = path

    def err(self, msg: str, key: str | None) -> TestLogError:
        return TestLogError(msg, path=self.path, key=key)

    def keys(self, table: Any, valid: set[str], where: str) -> dict:
        if not isinstance(table, dict):
            raise self.err(f"expected a table, got {type(table).__name__}", where or None)
        for k in table:
            if k not in valid:
                close = difflib.get_close_matches(k, sorted(valid), n=1, cutoff=0.5)
                hint = (
                    f"; did you mean {close[0]!r}?" if close else f"; valid keys: {sorted(valid)}"
                )
                raise self.err(f"unknown key {k!r}{hint}", f"{where}.{k}" if where else k)
        return table

    def num(
        self, table: dict, k: str, where: str, *, default: float | None = None, positive=False
    ) -> float | None:
        if k not in table:
            return default
        v = table[k]
        key = f"{where}.{k}" if where else k
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.err(f"expected a finite number, got {v!r}", key)
        if positive and not v > 0:
            raise self.err(f"must be > 0, got {v!r}", key)
        if not positive and k.endswith("uncertainty_rpm") and v < 0:
            raise self.err(f"must be >= 0, got {v!r}", key)
        return float(v)

    def pair(self, table: dict, k: str, where: str) -> tuple[float, float] | None:
        if k not in table:
            return None
        v = table[k]
        key = f"{where}.{k}"
        if (
            not isinstance(v, list)
            or len(v) != 2
            or any(isinstance(x, bool) or not isinstance(x, int | float) for x in v)
            or not all(math.isfinite(x) for x in v)
        ):
            raise self.err(f"expected [low, high] (two numbers in rpm), got {v!r}", key)
        lo, hi = float(v[0]), float(v[1])
        if not hi > lo:
            raise self.err(f"range runs backwards or is empty: [{v[0]}, {v[1]}] rpm", key)
        return lo, hi

    def text(self, table: dict, k: str, where: str, default: str = "") -> str:
        v = table.get(k, default)
        if not isinstance(v, str):
            raise self.err(f"expected a string, got {v!r}", f"{where}.{k}" if where else k)
        return v


def _resonance(c: _Checker, t: Any, where: str, unc0: float) -> tuple[Resonance, float | None]:
    t = c.keys(t, _RES, where)
    if "order" not in t:
        raise c.err(
            "missing required key 'order' (1 = 1X unbalance, 2 = 2X gravity)", f"{where}.order"
        )
    order = t["order"]
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise c.err(f"expected an integer order >= 1, got {order!r}", f"{where}.order")
    band = c.pair(t, "band_rpm", where)
    speed = c.num(t, "speed_rpm", where, positive=True)
    if band is None and speed is None:
        raise c.err("give speed_rpm or band_rpm = [low, high]", where)
    if band is not None and speed is not None and not band[0] <= speed <= band[1]:
        raise c.err(f"speed_rpm {speed:g} lies outside band_rpm {list(band)}", f"{where}.speed_rpm")
    if speed is None:
        speed = 0.5 * (band[0] + band[1])
    unc = c.num(t, "uncertainty_rpm", where)
    if unc is None:
        unc = 0.5 * (band[1] - band[0]) if band is not None else unc0
    given = [k for k in ("probe", "direction", "direction_deg") if k in t]
    if len(given) > 1:
        raise c.err(f"give one of probe, direction, direction_deg (got {given})", where)
    probe, direction = "any", math.nan
    if "probe" in t:
        probe = c.text(t, "probe", where)
        if not probe:
            raise c.err("probe name is empty", f"{where}.probe")
    elif "direction" in t:
        d = c.text(t, "direction", where)
        if d not in DIRECTIONS:
            close = difflib.get_close_matches(d, list(DIRECTIONS), n=1, cutoff=0.3)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise c.err(
                f"unknown direction {d!r}{hint}; expected one of {sorted(DIRECTIONS)} "
                "or direction_deg = <angle from +y towards +z>",
                f"{where}.direction",
            )
        probe, direction = d, DIRECTIONS[d]
    elif "direction_deg" in t:
        direction = c.num(t, "direction_deg", where)
        probe = f"{direction:g}deg"
    if "amplitude_m" in t and "amplitude_um_pp" in t:
        raise c.err("give amplitude_m or amplitude_um_pp, not both", f"{where}.amplitude_m")
    amp = c.num(t, "amplitude_m", where, positive=True)
    if amp is None and "amplitude_um_pp" in t:
        amp = c.num(t, "amplitude_um_pp", where, positive=True) * 0.5e-6
    phase = c.num(t, "phase_deg", where)
    return Resonance(
        source="testlog",
        probe=probe,
        direction_deg=direction,
        order=int(order),
        speed_rpm=float(speed),
        amplitude_m=math.nan if amp is None else amp,
        phase_change_deg=math.nan,
        band_rpm=band,
        uncertainty_rpm=float(unc),
    ), phase


def _range(c: _Checker, t: Any, where: str, unc0: float) -> UnstableRange:
    t = c.keys(t, _RANGE, where)
    rng = c.pair(t, "range_rpm", where)
    if rng is None:
        lo, hi = c.num(t, "lo_rpm", where), c.num(t, "hi_rpm", where)
        if lo is None or hi is None:
            raise c.err("give range_rpm = [low, high] (or lo_rpm and hi_rpm)", where)
        if not hi > lo:
            raise c.err(f"range runs backwards or is empty: lo_rpm {lo:g} >= hi_rpm {hi:g}", where)
        rng = (lo, hi)
    elif "lo_rpm" in t or "hi_rpm" in t:
        raise c.err("give range_rpm or lo_rpm/hi_rpm, not both", where)
    if rng[0] < 0:
        raise c.err(f"negative speed {rng[0]:g} rpm", where)
    u = c.num(t, "uncertainty_rpm", where, default=unc0)
    return UnstableRange(
        source="testlog",
        lo_rpm=rng[0],
        hi_rpm=rng[1],
        lo_uncertainty_rpm=c.num(t, "lo_uncertainty_rpm", where, default=u),
        hi_uncertainty_rpm=c.num(t, "hi_uncertainty_rpm", where, default=u),
    )


def parse_test_log(data: dict, path: str | Path = "<test log>") -> TestLog:
    """Validate a parsed test-log table (see :func:`load_test_log`)."""
    path = Path(path)
    c = _Checker(path)
    c.keys(data, _TOP, "")
    obs = c.keys(data.get("observer", {}), _OBSERVER, "observer")
    unc0 = c.num(obs, "speed_uncertainty_rpm", "observer", default=math.nan)
    if unc0 is not None and unc0 < 0:
        raise c.err("must be >= 0", "observer.speed_uncertainty_rpm")
    sr = data.get("speed_range")
    speed_range = step = None
    if sr is not None:
        sr = c.keys(sr, _SPEED_RANGE, "speed_range")
        lo, hi = c.num(sr, "lo_rpm", "speed_range"), c.num(sr, "hi_rpm", "speed_range")
        if lo is None or hi is None:
            raise c.err("give lo_rpm and hi_rpm", "speed_range")
        if not hi > lo or lo < 0:
            raise c.err(
                f"speed range runs backwards or is negative: {lo:g} to {hi:g} rpm", "speed_range"
            )
        speed_range = (lo, hi)
        step = c.num(sr, "step_rpm", "speed_range", positive=True)
    res_t = data.get("resonances", [])
    rng_t = data.get("unstable_ranges", [])
    for k, v in (("resonances", res_t), ("unstable_ranges", rng_t)):
        if not isinstance(v, list):
            raise c.err(f"expected an array of tables [[{k}]], got {type(v).__name__}", k)
    resonances, phases = [], []
    for i, t in enumerate(res_t):
        r, ph = _resonance(c, t, f"resonances[{i}]", unc0)
        resonances.append(r)
        phases.append(ph)
    ranges = [_range(c, t, f"unstable_ranges[{i}]", unc0) for i, t in enumerate(rng_t)]
    if not resonances and not ranges:
        raise c.err(
            "the test log observes nothing: add [[resonances]] or [[unstable_ranges]]", None
        )
    order = sorted(range(len(ranges)), key=lambda i: ranges[i].lo_rpm)
    for a, b in zip(order, order[1:], strict=False):
        if ranges[b].lo_rpm < ranges[a].hi_rpm:
            raise c.err(
                f"unstable ranges overlap: [{ranges[a].lo_rpm:g}, {ranges[a].hi_rpm:g}] "
                f"(unstable_ranges[{a}]) and [{ranges[b].lo_rpm:g}, {ranges[b].hi_rpm:g}] rpm; "
                "merge them into one range",
                f"unstable_ranges[{b}]",
            )
    if speed_range is not None:
        lo, hi = speed_range
        for i, r in enumerate(ranges):
            if r.lo_rpm < lo or r.hi_rpm > hi:
                raise c.err(
                    f"range [{r.lo_rpm:g}, {r.hi_rpm:g}] rpm lies outside speed_range "
                    f"[{lo:g}, {hi:g}] rpm",
                    f"unstable_ranges[{i}]",
                )
        for i, r in enumerate(resonances):
            if not lo <= r.speed_rpm <= hi:
                raise c.err(
                    f"resonance at {r.speed_rpm:g} rpm lies outside speed_range [{lo:g}, {hi:g}] rpm",
                    f"resonances[{i}]",
                )
    notes = []
    if any(p is not None for p in phases):
        notes.append("observed phases are kept in the test log but not compared (no phase curve)")
    return TestLog(
        name=c.text(data, "name", "", default=path.stem),
        description=c.text(data, "description", ""),
        source=c.text(data, "source", ""),
        resonances=sorted(resonances, key=lambda r: (r.speed_rpm, r.order)),
        unstable_ranges=[ranges[i] for i in order],
        speed_range_rpm=speed_range,
        speed_step_rpm=step,
        uncertainty_rpm=math.nan if unc0 is None else unc0,
        notes=notes,
        path=str(path),
    )


def load_test_log(path: str | Path) -> TestLog:
    """Read and validate a test log (TOML, ``docs/test-log-format.md``).

    Parameters
    ----------
    path
        The file.

    Returns
    -------
    TestLog

    Raises
    ------
    TestLogError
        Missing file, invalid TOML, unknown key (with a did-you-mean hint), a value of the
        wrong type, a range that runs backwards, overlapping unstable ranges, observations
        outside the declared speed range; the message names the file and the key.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise TestLogError("file not found", path=path) from None
    except OSError as exc:
        raise TestLogError(f"cannot read: {exc.strerror}", path=path) from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise TestLogError(
            "not UTF-8 text", path=path, offset=exc.start, offset_unit="byte"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise TestLogError(
            f"not valid TOML: {exc}",
            path=path,
            offset=int(m.group(1)) if m else None,
            offset_unit="line",
        ) from None
    log = parse_test_log(data, path)
    log.sha256 = hashlib.sha256(raw).hexdigest()
    return log
