"""Forced response versus speed: order amplitudes at every probe, resonance peaks
refined with :func:`scipy.optimize.minimize_scalar`, speeds flagged where free
vibrations grow.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.optimize

from rotorlab.errors import SolverError
from rotorlab.features import Resonance, curve_peaks, half_power_band
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.constant import is_undamped
from rotorlab.solve.grid import (
    choose_method,
    eigen_grid,
    executor_map,
    method_options,
    resolve_system,
    response_at,
    speed_grid,
)
from rotorlab.solve.reduced_sweep import reduced_pays
from rotorlab.solve.results import ResponseResult, StabilityResult
from rotorlab.solve.speed_results import SpeedResponse
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S


def _amplitude_at(
    method: str,
    system: PeriodicSystem,
    load: str,
    opts: dict[str, Any],
    probe: str,
    order: int,
    omega: float,
) -> float:
    try:
        r = response_at(method, system, load, opts, omega)
    except SolverError:
        return 1e300  # exactly singular: an undamped resonance
    x = r.probe_orders.get(probe, {}).get(order, 0.0)
    return float(abs(x))


def response_sweep(
    system_or_model: Any,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    load: str = "unbalance",
    method: str = "auto",
    harmonics: Any = "auto",
    executor: Any = None,
    frame: str = "auto",
    stiffness: str | None = None,
    refine_peaks: bool = True,
    flag_unstable: bool = True,
    stability_result: StabilityResult | None = None,
    rpm_tol: float = 0.01,
    peak_rel_min: float = 1e-3,
    progress: Callable[[int], None] | None = None,
    full: bool = False,
    **opts: Any,
) -> ResponseResult:
    """Steady-state response versus speed at every probe and order.

    Parameters
    ----------
    system_or_model, speeds_rad_s, method, harmonics, executor, frame, stiffness, **opts
        As for :func:`rotorlab.solve.campbell_diagram.campbell`; ``method`` names a response method
        (``"constant"``, ``"hill"``, ``"timeint"``).
    load
        ``"unbalance"``, ``"gravity"`` or ``"both"``.
    refine_peaks
        Refine each grid-local maximum of ``|X_m|`` with bounded
        :func:`scipy.optimize.minimize_scalar` to ``rpm_tol`` [rpm].
    peak_rel_min
        Peaks smaller than this fraction of the largest amplitude seen at the
        same probe (any order, on the grid) are dropped (the weak higher orders
        of periodic systems peak at every resonance).
    flag_unstable
        Flag speeds whose free vibrations grow. Constant-coefficient systems are
        proved stable without an eigen solve where mass and stiffness are symmetric
        positive definite and the damping is positive semi-definite (energy argument:
        :func:`rotorlab.solve.constant.energy_stable`); the other speeds, and every
        speed of a periodic system, run the eigen method (same ``method`` name when it
        has one, else ``"auto"``). ``info["eigen_speeds"]`` counts the eigen solves.
    stability_result
        A :func:`rotorlab.solve.stability_ranges.stability` result on the same speeds:
        its grid growth rates and threshold flag the speeds (no eigen solve here).
    progress
        Called with the number of speed evaluations done as they finish: ``len(speeds)``
        responses, then (``flag_unstable``) ``len(speeds)`` stability checks.
    full
        The flags of periodic FE systems (fixed frame, Hill with automatic U; see
        :func:`rotorlab.solve.reduced_sweep.reduced_pays`) come by default from the
        reduced sweep's growth rates (``info["reduction"]``); True: the eigen method
        at every speed. The responses themselves are full order either way.

    Returns
    -------
    ResponseResult
    """
    w = speed_grid(speeds_rad_s)
    system = resolve_system(system_or_model, frame=frame, stiffness=stiffness)
    name = choose_method(system, method)
    mopts = method_options(harmonics, opts)
    responses: list[SpeedResponse] = executor_map(
        executor, functools.partial(response_at, name, system, load, mopts), w, progress
    )
    probe_orders: dict[str, dict[int, np.ndarray]] = {}
    for p in system.probes:
        orders = sorted({m for r in responses for m in r.probe_orders.get(p.name, {})})
        probe_orders[p.name] = {
            m: np.array([complex(r.probe_orders.get(p.name, {}).get(m, 0.0)) for r in responses])
            for m in orders
        }
    unstable = np.zeros(w.size, dtype=bool)
    growth_tol = None
    eigen_speeds = 0
    reduction = None
    if flag_unstable and stability_result is not None:
        unstable, growth_tol = _flags_from(stability_result, w)
        if progress is not None:
            progress(int(w.size))
    elif flag_unstable and (
        not full
        and name == "hill"
        and reduced_pays(system, w.size, method=method, harmonics=harmonics, opts=opts)
    ):
        from rotorlab.solve.reduced_stability import unstable_flags_reduced

        unstable, growth_tol, reduction = unstable_flags_reduced(
            system, w, progress=progress, **opts
        )
    elif flag_unstable:
        unstable, growth_tol, eigen_speeds = _unstable_flags(
            system, name, harmonics, opts, w, executor, progress
        )
    peaks = _response_peaks(
        name, system, load, mopts, w, probe_orders, unstable, refine_peaks, rpm_tol, peak_rel_min
    )
    return ResponseResult(
        speeds_rad_s=w,
        load=load,
        probe_orders=probe_orders,
        unstable=unstable,
        peaks=peaks,
        method=name,
        frame=system.frame,
        model=system.name,
        info={
            "growth_tol": growth_tol,
            "harmonics": harmonics,
            "eigen_speeds": eigen_speeds,
            **({"reduction": reduction} if reduction else {}),
        },
    )


def _flags_from(result: StabilityResult, w: np.ndarray) -> tuple[np.ndarray, float]:
    """Unstable grid speeds and threshold of a stability result computed on the speeds ``w``."""
    grid = np.asarray(result.speeds_rad_s, dtype=float)
    if grid.shape != w.shape or not np.allclose(grid, w, rtol=1e-12, atol=0.0):
        raise SolverError(
            f"stability_result was computed on {grid.size} other speeds "
            f"({grid[0] * RAD_S_TO_RPM:.6g}-{grid[-1] * RAD_S_TO_RPM:.6g} rpm), not on the "
            f"{w.size} speeds of this sweep",
            key="stability_result",
        )
    tol = float(result.growth_tol)
    return np.asarray(result.max_growth, dtype=float) > tol, tol


def _unstable_flags(
    system: PeriodicSystem,
    name: str,
    harmonics: Any,
    opts: dict[str, Any],
    w: np.ndarray,
    executor: Any,
    progress: Callable[[int], None] | None,
) -> tuple[np.ndarray, float | None, int]:
    """Speeds whose free vibrations grow, the growth threshold and the number of eigen solves.

    A constant-coefficient system is proved stable at a speed without an eigen solve
    where :func:`rotorlab.solve.constant.energy_stable` holds (symmetric positive
    definite mass and stiffness, positive semi-definite damping: every growth rate
    ``<= 0``, below any positive threshold). The other speeds, and every speed of a
    periodic system, get the eigen method (same ``method`` name when it has one, else
    ``"auto"``); the threshold is ``1e-9 * max |Lambda|`` over those speeds (None
    when no speed needed one).
    """
    from rotorlab.solve.constant import energy_stable_speeds
    from rotorlab.solve.methods import EIGEN_METHODS

    need = ~energy_stable_speeds(system, w)
    if progress is not None and not need.all():
        progress(int(np.count_nonzero(~need)))
    unstable = np.zeros(w.size, dtype=bool)
    if not need.any():
        return unstable, None, 0
    ename = name if name in EIGEN_METHODS else choose_method(system, "auto")
    eigs = eigen_grid(ename, system, method_options(harmonics, opts), w[need], executor, progress)
    scale = max(float(np.max(np.abs(e.eigenvalues))) for e in eigs)
    growth_tol = 1e-9 * max(scale, 1.0)
    unstable[need] = [e.max_growth > growth_tol for e in eigs]
    return unstable, growth_tol, len(eigs)


def _response_peaks(
    name: str,
    system: PeriodicSystem,
    load: str,
    mopts: dict[str, Any],
    w: np.ndarray,
    probe_orders: dict[str, dict[int, np.ndarray]],
    unstable: np.ndarray,
    refine: bool,
    rpm_tol: float,
    peak_rel_min: float,
) -> list[Resonance]:
    """Resonances of every probe order by the rule of :mod:`rotorlab.features`, refined with bounded Brent; unbounded (amplitude inf) when undamped."""
    undamped = is_undamped(system)
    dirs = {p.name: float(p.direction_deg) for p in system.probes}
    rpm = w * RAD_S_TO_RPM
    keep = np.ones(w.size, dtype=bool)  # every grid point (the Hill steady state exists
    # also where free vibrations grow; callers drop peaks inside unstable ranges)
    xtol = float(rpm_tol) * RPM_TO_RAD_S
    out: list[Resonance] = []
    for p, orders in probe_orders.items():
        top = max(
            (float(np.max(np.abs(x[keep]))) for x in orders.values() if keep.any()), default=0.0
        )
        for m, x in orders.items():
            amp = np.abs(x)[keep]
            ws, rs = w[keep], rpm[keep]
            if not np.any(amp > 0) or np.max(amp) < peak_rel_min * top:
                continue
            for i in curve_peaks(rs, amp):
                speed, a_pk = float(ws[i]), float(amp[i])
                if refine:
                    f = functools.partial(_amplitude_at, name, system, load, mopts, p, m)
                    res = scipy.optimize.minimize_scalar(
                        lambda om, f=f: -f(om),
                        bounds=(float(ws[i - 1]), float(ws[i + 1])),
                        method="bounded",
                        options={"xatol": xtol},
                    )
                    speed, a_pk = float(res.x), float(-res.fun)
                if a_pk < peak_rel_min * top:  # refined: an undamped peak grows without bound
                    continue
                band = None if undamped else half_power_band(rs, amp, int(i), peak_m=a_pk)
                s_rpm = speed * RAD_S_TO_RPM
                out.append(
                    Resonance(
                        source="model",
                        probe=p,
                        direction_deg=dirs.get(p, float("nan")),
                        order=int(m),
                        speed_rpm=s_rpm,
                        amplitude_m=float("inf") if undamped else a_pk,
                        band_rpm=band,
                        uncertainty_rpm=float(rpm_tol)
                        if refine
                        else 0.25 * float(rs[i + 1] - rs[i - 1]),
                        amplification_factor=float("inf")
                        if undamped
                        else (float("nan") if band is None else s_rpm / (band[1] - band[0])),
                        unbounded=undamped,
                    )
                )
    out.sort(key=lambda pk: (pk.speed_rpm, pk.probe, pk.order))
    return out
