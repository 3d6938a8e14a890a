"""The solves of a prediction: per-basis-load responses cached by speed
(:class:`BasisSolver`), the model order track composed from them, and peak refinement.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from rotorlab._warnings import recorded_warnings
from rotorlab.correlate.predict_inputs import UnbalancePlane, assemble_system, with_unbalance
from rotorlab.features import Resonance, UnstableRange, half_power_band
from rotorlab.ordertrack import OrderTrack
from rotorlab.units import RPM_TO_RAD_S


def _sweep(
    system: Any, rpm: Sequence[float], load: str, method: str, harmonics: Any
) -> tuple[dict[tuple[str, int], np.ndarray], str, list[str]]:
    from rotorlab.solve import response_sweep

    with recorded_warnings() as caught:
        r = response_sweep(
            system,
            np.asarray(rpm, dtype=float) * RPM_TO_RAD_S,
            load=load,
            method=method,
            harmonics=harmonics,
            refine_peaks=False,
            flag_unstable=False,
        )
    out = {(p, int(m)): x for p, orders in r.probe_orders.items() for m, x in orders.items()}
    return out, r.method, [str(w.message) for w in caught]


class BasisSolver:
    """Per-load responses of the basis systems at arbitrary speeds (cached)."""

    def __init__(
        self,
        model: Any,
        stiffness: str | None,
        planes: Sequence[UnbalancePlane],
        method: str,
        harmonics: Any,
        has_gravity: bool,
    ) -> None:
        self.method, self.harmonics = method, harmonics
        self.systems: dict[Any, Any] = {}
        base = assemble_system(model, stiffness)
        self.base = base
        if has_gravity:
            self.systems["gravity"] = base
        for pl in planes:
            for ang in (0.0, 90.0):
                m = with_unbalance(model, {pl.index: (1.0, ang)})
                self.systems[(pl.name, ang)] = assemble_system(m, stiffness)
        self.cache: dict[tuple[Any, float], dict] = {}
        self.messages: list[str] = []
        self.n_solves = 0
        self.used_method = ""

    def responses(self, key: Any, rpm: np.ndarray) -> dict[tuple[str, int], np.ndarray]:
        """``{(probe, order): (S,) complex}`` of basis load ``key`` (``"gravity"`` or
        ``(plane, angle_deg)``) at ``rpm``; solves only the speeds not cached yet."""
        rpm = np.asarray(rpm, dtype=float)
        todo = [float(s) for s in rpm if (key, float(s)) not in self.cache]
        if todo:
            load = "gravity" if key == "gravity" else "unbalance"
            res, name, msgs = _sweep(self.systems[key], todo, load, self.method, self.harmonics)
            self.used_method = name
            self.messages += msgs
            self.n_solves += len(todo)
            for i, s in enumerate(todo):
                self.cache[(key, s)] = {k: complex(v[i]) for k, v in res.items()}
        keys = (
            set().union(*(self.cache[(key, float(s))].keys() for s in rpm)) if rpm.size else set()
        )
        return {
            k: np.array([self.cache[(key, float(s))].get(k, 0.0) for s in rpm], dtype=complex)
            for k in keys
        }


def refine_grid(grid: np.ndarray, peaks_rpm: Sequence[float]) -> np.ndarray:
    """Points added around each peak: the peak and +-1/4, +-1/2 of the local spacing."""
    extra = []
    for s in peaks_rpm:
        i = int(np.clip(np.searchsorted(grid, s), 1, grid.size - 1))
        h = float(grid[i] - grid[i - 1])
        extra += [s + f * h for f in (-0.5, -0.25, 0.0, 0.25, 0.5)]
    extra = np.array([e for e in extra if grid[0] < e < grid[-1]])
    return np.unique(np.round(np.concatenate([grid, extra]), 6))


def compose_track(
    solver: BasisSolver,
    keys: Sequence[Any],
    speeds: np.ndarray,
    grid: np.ndarray,
    u: dict[str, complex],
    probe_map: dict[str, str],
    orders: Sequence[int],
    ranges: Sequence[UnstableRange],
) -> OrderTrack:
    """Order track of the model (unbalance ``u`` + gravity) at ``speeds``."""
    resp = {k: solver.responses(k, speeds) for k in keys}
    total: dict[tuple[str, int], np.ndarray] = {}
    for k, r in resp.items():
        if k == "gravity":
            w = 1.0 + 0.0j
        else:
            up = complex(u.get(k[0], 0.0))
            w = up.real if k[1] == 0.0 else up.imag
        for pk, x in r.items():
            total[pk] = total.get(pk, 0.0) + w * x
    unstable = np.array([any(u.lo_rpm <= s <= u.hi_rpm for u in ranges) for s in speeds])
    on_grid = np.isin(np.round(speeds, 6), np.round(grid, 6))
    sp, pr, od, amp, fl, gr = [], [], [], [], [], []
    for meas, mp in probe_map.items():
        for m in orders:
            x = total.get((mp, m))
            if x is None:
                x = np.zeros(speeds.size, dtype=complex)
            sp.append(speeds)
            pr.append(np.full(speeds.size, meas, dtype=object))
            od.append(np.full(speeds.size, m, dtype=int))
            amp.append(x)
            fl.append(np.where(unstable, "unstable", ""))
            gr.append(np.where(on_grid, "measured", "refine"))
    return OrderTrack.from_complex(
        source="model",
        label=solver.base.name,
        speed_rpm=np.concatenate(sp),
        probe=np.concatenate(pr),
        order=np.concatenate(od),
        amplitude=np.concatenate(amp),
        flags=np.concatenate(fl).astype(object),
        extra={"grid": np.concatenate(gr).astype(object)},
    )


def refine_resonance(
    solver: BasisSolver,
    r: Resonance,
    u: dict[str, complex],
    probe_map: dict[str, str],
    grid: np.ndarray,
    rpm_tol: float,
    undamped: bool,
) -> Resonance:
    """Refine one predicted peak with bounded Brent on the solver's amplitude."""
    import scipy.optimize

    mp = probe_map[r.probe]
    if r.order % 2 == 0 and "gravity" in solver.systems:
        keys = ["gravity"]
    else:
        keys = [(p, a) for p in u for a in (0.0, 90.0)]

    def amp(s: float) -> float:
        x = 0.0 + 0.0j
        for k in keys:
            v = solver.responses(k, np.array([s])).get((mp, r.order))
            if v is None:
                continue
            if k == "gravity":
                x += v[0]
            else:
                up = complex(u[k[0]])
                x += (up.real if k[1] == 0.0 else up.imag) * v[0]
        return abs(x)

    j = int(np.argmin(np.abs(grid - r.speed_rpm)))  # the grid point of the peak
    lo, hi = float(grid[max(j - 1, 0)]), float(grid[min(j + 1, grid.size - 1)])
    if not hi > lo:
        return r
    out = scipy.optimize.minimize_scalar(
        lambda s: -amp(s), bounds=(lo, hi), method="bounded", options={"xatol": rpm_tol}
    )
    s_pk, a_pk = float(out.x), float(-out.fun)
    if undamped:
        return dataclasses.replace(
            r,
            speed_rpm=s_pk,
            amplitude_m=math.inf,
            band_rpm=None,
            uncertainty_rpm=rpm_tol,
            amplification_factor=math.inf,
            unbounded=True,
        )
    band = r.band_rpm
    if band is None:
        band = half_power_band(np.array([lo, s_pk, hi]), np.array([amp(lo), a_pk, amp(hi)]), 1)
    af = s_pk / (band[1] - band[0]) if band is not None else math.nan
    return dataclasses.replace(
        r,
        speed_rpm=s_pk,
        amplitude_m=a_pk,
        band_rpm=band,
        uncertainty_rpm=rpm_tol,
        amplification_factor=af,
    )
