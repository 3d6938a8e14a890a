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
from rotorlab.tomltable import ANY, TomlTable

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


def _table(data: Any, valid: set[str], where: str, path: Path) -> TomlTable:
    """A test-log table: plain keys only (each key names its unit), types checked on read."""
    return TomlTable(data, where, path, error=TestLogError, plain=dict.fromkeys(sorted(valid), ANY))


def _resonance(data: Any, where: str, path: Path, unc0: float) -> tuple[Resonance, float | None]:
    t = _table(data, _RES, where, path)
    if "order" not in t.data:
        raise t.err("missing required key 'order' (1 = 1X unbalance, 2 = 2X gravity)", "order")
    order = t.data["order"]
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise t.err(f"expected an integer order >= 1, got {order!r}", "order")
    band = t.interval("band_rpm", unit="rpm")
    speed = t.number("speed_rpm", positive=True)
    if band is None and speed is None:
        raise t.err("give speed_rpm or band_rpm = [low, high]")
    if band is not None and speed is not None and not band[0] <= speed <= band[1]:
        raise t.err(f"speed_rpm {speed:g} lies outside band_rpm {list(band)}", "speed_rpm")
    if speed is None:
        speed = 0.5 * (band[0] + band[1])
    unc = t.number("uncertainty_rpm", nonneg=True)
    if unc is None:
        unc = 0.5 * (band[1] - band[0]) if band is not None else unc0
    given = [k for k in ("probe", "direction", "direction_deg") if k in t.data]
    if len(given) > 1:
        raise t.err(f"give one of probe, direction, direction_deg (got {given})")
    probe, direction = "any", math.nan
    if "probe" in t.data:
        probe = t.text("probe")
        if not probe:
            raise t.err("probe name is empty", "probe")
    elif "direction" in t.data:
        d = t.text("direction")
        if d not in DIRECTIONS:
            close = difflib.get_close_matches(d, list(DIRECTIONS), n=1, cutoff=0.3)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise t.err(
                f"unknown direction {d!r}{hint}; expected one of {sorted(DIRECTIONS)} "
                "or direction_deg = <angle from +y towards +z>",
                "direction",
            )
        probe, direction = d, DIRECTIONS[d]
    elif "direction_deg" in t.data:
        direction = t.number("direction_deg")
        probe = f"{direction:g}deg"
    if "amplitude_m" in t.data and "amplitude_um_pp" in t.data:
        raise t.err("give amplitude_m or amplitude_um_pp, not both", "amplitude_m")
    amp = t.number("amplitude_m", positive=True)
    if amp is None and "amplitude_um_pp" in t.data:
        amp = t.number("amplitude_um_pp", positive=True) * 0.5e-6
    phase = t.number("phase_deg")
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


def _range(data: Any, where: str, path: Path, unc0: float) -> UnstableRange:
    t = _table(data, _RANGE, where, path)
    rng = t.interval("range_rpm", unit="rpm")
    if rng is None:
        lo, hi = t.number("lo_rpm"), t.number("hi_rpm")
        if lo is None or hi is None:
            raise t.err("give range_rpm = [low, high] (or lo_rpm and hi_rpm)")
        if not hi > lo:
            raise t.err(f"range runs backwards or is empty: lo_rpm {lo:g} >= hi_rpm {hi:g}")
        rng = (lo, hi)
    elif "lo_rpm" in t.data or "hi_rpm" in t.data:
        raise t.err("give range_rpm or lo_rpm/hi_rpm, not both")
    if rng[0] < 0:
        raise t.err(f"negative speed {rng[0]:g} rpm")
    u = t.number("uncertainty_rpm", default=unc0, nonneg=True)
    return UnstableRange(
        source="testlog",
        lo_rpm=rng[0],
        hi_rpm=rng[1],
        lo_uncertainty_rpm=t.number("lo_uncertainty_rpm", default=u, nonneg=True),
        hi_uncertainty_rpm=t.number("hi_uncertainty_rpm", default=u, nonneg=True),
    )


def parse_test_log(data: dict, path: str | Path = "<test log>") -> TestLog:
    """Validate a parsed test-log table (see :func:`load_test_log`)."""
    path = Path(path)
    top = _table(data, _TOP, "", path)
    obs = _table(data.get("observer", {}), _OBSERVER, "observer", path)
    unc0 = obs.number("speed_uncertainty_rpm", default=math.nan, nonneg=True)
    sr = data.get("speed_range")
    speed_range = step = None
    if sr is not None:
        srt = _table(sr, _SPEED_RANGE, "speed_range", path)
        lo, hi = srt.number("lo_rpm"), srt.number("hi_rpm")
        if lo is None or hi is None:
            raise srt.err("give lo_rpm and hi_rpm")
        if not hi > lo or lo < 0:
            raise srt.err(f"speed range runs backwards or is negative: {lo:g} to {hi:g} rpm")
        speed_range = (lo, hi)
        step = srt.number("step_rpm", positive=True)
    res_t = data.get("resonances", [])
    rng_t = data.get("unstable_ranges", [])
    for k, v in (("resonances", res_t), ("unstable_ranges", rng_t)):
        if not isinstance(v, list):
            raise top.err(f"expected an array of tables [[{k}]], got {type(v).__name__}", k)
    resonances, phases = [], []
    for i, t in enumerate(res_t):
        r, ph = _resonance(t, f"resonances[{i}]", path, unc0)
        resonances.append(r)
        phases.append(ph)
    ranges = [_range(t, f"unstable_ranges[{i}]", path, unc0) for i, t in enumerate(rng_t)]
    if not resonances and not ranges:
        raise top.err("the test log observes nothing: add [[resonances]] or [[unstable_ranges]]")
    order = sorted(range(len(ranges)), key=lambda i: ranges[i].lo_rpm)
    for a, b in zip(order, order[1:], strict=False):
        if ranges[b].lo_rpm < ranges[a].hi_rpm:
            raise top.err(
                f"unstable ranges overlap: [{ranges[a].lo_rpm:g}, {ranges[a].hi_rpm:g}] "
                f"(unstable_ranges[{a}]) and [{ranges[b].lo_rpm:g}, {ranges[b].hi_rpm:g}] rpm; "
                "merge them into one range",
                f"unstable_ranges[{b}]",
            )
    if speed_range is not None:
        lo, hi = speed_range
        for i, r in enumerate(ranges):
            if r.lo_rpm < lo or r.hi_rpm > hi:
                raise top.err(
                    f"range [{r.lo_rpm:g}, {r.hi_rpm:g}] rpm lies outside speed_range "
                    f"[{lo:g}, {hi:g}] rpm",
                    f"unstable_ranges[{i}]",
                )
        for i, r in enumerate(resonances):
            if not lo <= r.speed_rpm <= hi:
                raise top.err(
                    f"resonance at {r.speed_rpm:g} rpm lies outside speed_range [{lo:g}, {hi:g}] rpm",
                    f"resonances[{i}]",
                )
    notes = []
    if any(p is not None for p in phases):
        notes.append("observed phases are kept in the test log but not compared (no phase curve)")
    return TestLog(
        name=top.text("name", default=path.stem),
        description=top.text("description"),
        source=top.text("source"),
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
