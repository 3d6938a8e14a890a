"""Stability over speed: unstable ranges with root-refined edges, per-mode ranges,
undamped critical speeds. Built on the per-speed eigen methods through the speed
grid of :mod:`rotorlab.solve.grid`.

* Range edges by :func:`scipy.optimize.brentq` on the growth rate.
* Narrow ranges hidden between grid points: at local maxima of the growth rate
  with :func:`scipy.optimize.minimize_scalar`; Hill parametric tongues of undamped
  systems optionally via :func:`rotorlab.solve.tongues.narrow_unstable_ranges`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.optimize

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.critical import critical_speeds
from rotorlab.solve.grid import (
    choose_method,
    eigen_at,
    eigen_grid,
    executor_map,
    method_options,
    ranges_from_mask,
    resolve_system,
    speed_grid,
    warm_starts,
)
from rotorlab.solve.mode_ranges import folded_eigenvalues, mode_ranges
from rotorlab.solve.reduced_sweep import reduced_pays
from rotorlab.solve.results import StabilityResult
from rotorlab.solve.speed_results import SpeedEigen
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S


class _Evaluator:
    """Memoised per-speed eigen method for the refinement (root finding between grid points).

    Grid results are reused (brentq starts at grid points); Hill with auto U starts
    its truncation ladder at the largest U of the two grid neighbours.
    """

    def __init__(
        self, method: str, system: PeriodicSystem, opts: dict[str, Any], w: np.ndarray, eigs
    ) -> None:
        self.method, self.system, self.opts = method, system, opts
        self.w = np.asarray(w, dtype=float)
        self.eigs = list(eigs)
        self.cache: dict[float, SpeedEigen] = {float(x): e for x, e in zip(w, eigs, strict=True)}
        self.evaluations = 0

    def _start(self, om: float) -> int | None:
        i = int(np.clip(np.searchsorted(self.w, om), 1, max(1, self.w.size - 1)))
        near = [e for e in self.eigs[max(0, i - 1) : i + 1] if e.info.get("converged", False)]
        us = [int(e.info["harmonics"]) for e in near if "harmonics" in e.info]
        return max(us) if us else None

    def __call__(self, om: float) -> SpeedEigen:
        om = float(om)
        hit = self.cache.get(om)
        if hit is not None:
            return hit
        self.evaluations += 1
        opts = self.opts
        if warm_starts(self.method, opts):
            opts = {**opts, "start_harmonics": self._start(om)}
        e = eigen_at(self.method, self.system, opts, om)
        self.cache[om] = e
        return e


def _edge_root(
    method: str,
    system: PeriodicSystem,
    opts: dict[str, Any],
    thr: float,
    xtol: float,
    item: tuple[float, float, float, float, int | None],
) -> float:
    """Root of ``max_growth - thr`` in ``[a, b]`` (known end values; picklable for executors)."""
    a, b, ga, gb, start = item
    o = {**opts, "start_harmonics": start} if warm_starts(method, opts) else opts

    def f(om: float) -> float:
        if om == a:
            return ga
        if om == b:
            return gb
        return float(eigen_at(method, system, o, om).max_growth) - thr

    return float(scipy.optimize.brentq(f, a, b, xtol=xtol))


def _growth_maxima_intervals(w: np.ndarray, g: np.ndarray, thr: float) -> list[tuple[float, float]]:
    """Speed intervals between stable grid points that may hold a local maximum of ``g``.

    ``g`` is smooth where no eigenvalues collide, so a local maximum between grid
    points shows as (a) a strict grid maximum ``g[i] > g[i -+ 1]`` (searched on
    ``[w[i-1], w[i+1]]``), (b) a bracket: ``g`` rises into ``[w[i], w[i+1]]`` and falls
    out of it, or (c) the curvature: the parabola through three neighbours is concave
    with its vertex in the interval and a positive value there. Differences below ``thr``
    (round-off of undamped systems) do not count.
    """
    out: list[tuple[float, float]] = []
    n = w.size
    stable = g <= thr
    for i in range(1, n - 1):  # (a)
        if stable[i] and g[i] > g[i - 1] + thr and g[i] > g[i + 1] + thr:
            out.append((float(w[i - 1]), float(w[i + 1])))
    for i in range(n - 1):
        if not (stable[i] and stable[i + 1]):
            continue
        a, b = float(w[i]), float(w[i + 1])
        if any(lo <= a and b <= hi for lo, hi in out):
            continue
        rising = i >= 1 and g[i] > g[i - 1] + thr
        falling = i + 2 < n and g[i + 1] > g[i + 2] + thr
        hit = rising and falling  # (b)
        for k in (i - 1, i):  # (c): parabolas through k, k+1, k+2
            if hit or k < 0 or k + 2 >= n:
                continue
            x0, x1, x2 = w[k : k + 3]
            y0, y1, y2 = g[k : k + 3]
            d1, d2 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
            c = (d2 - d1) / (x2 - x0)  # half the second derivative
            if c * (x2 - x0) ** 2 >= -thr:  # not clearly concave
                continue
            xv = 0.5 * (x0 + x1) - d1 / (2.0 * c)
            yv = y1 + d1 * (xv - x1) + c * (xv - x0) * (xv - x1)
            hit = a < xv < b and yv > thr
        if hit:
            out.append((a, b))
    return out


def stability(
    system_or_model: Any,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    rpm_tol: float = 0.05,
    method: str = "auto",
    harmonics: Any = "auto",
    executor: Any = None,
    frame: str = "auto",
    stiffness: str | None = None,
    growth_tol: float | None = None,
    by_mode_ranges: bool = True,
    tongues: bool = False,
    tongue_budget: float | None = None,
    progress: Callable[[int], None] | None = None,
    full: bool = False,
    **opts: Any,
) -> StabilityResult:
    """Unstable speed ranges, with edges refined by root finding.

    Parameters
    ----------
    system_or_model, speeds_rad_s, method, harmonics, executor, frame, stiffness, **opts
        As for :func:`rotorlab.solve.campbell_diagram.campbell`.
    rpm_tol
        Tolerance of the range edges [rpm].
    growth_tol
        Growth rate [1/s] above which a speed counts as unstable. Default
        ``1e-9 * max |Lambda|`` over the grid (eigenvalue round-off of undamped
        systems stays far below it).
    tongues
        Methods ``"hill"`` and ``"floquet"``: also search narrow parametric-resonance
        tongues between grid points with :func:`rotorlab.solve.tongues.narrow_unstable_ranges`
        (Floquet-multiplier collisions; it refines the grid so that no multiplier turns
        by more than pi/4 between speeds: about as many extra eigen solves again as the
        grid for a reduced model, more for FE models with high natural frequencies; use
        ``method="floquet", reduce_modes=...`` there). Off by default. With it the
        result's ``min_width_rpm`` is ~2e-4 rpm instead of the grid step.
    tongue_budget
        Cost limit of the tongue search as a multiple of the grid sweep (``budget`` of
        :func:`~rotorlab.solve.tongues.narrow_unstable_ranges`; it searches from the top
        speed down and warns below which speed it stopped); None (default): unlimited
        but for the refinement cap (the CLI's ``--tongue-budget`` defaults to 3).
    by_mode_ranges
        Also give the unstable ranges of each tracked branch (ranges of
        different modes may overlap; the union is ``unstable_ranges_rad_s``).
    progress
        Called with the number of grid speeds done as they finish (e.g. ``tqdm.update``).
    full
        Periodic FE systems (fixed frame, at least
        :data:`~rotorlab.solve.reduced_sweep.MIN_DOF` DOFs, Hill with automatic U, no
        ``tongues``) are solved by default by the reduced sweep
        (:func:`rotorlab.solve.reduced_stability.stability_reduced`: grid on the reduced
        model, every range edge a root of a full-order function; ``info["reduction"]``
        states the reduction's error); True: dense full-order Hill at every speed.

    Returns
    -------
    StabilityResult

    Notes
    -----
    ``g(Omega) = max Re(Lambda)`` is evaluated on the grid; every change of
    ``g > growth_tol`` between neighbours is refined by :func:`scipy.optimize.brentq`
    to ``rpm_tol``. At each strict interior local maximum of ``g`` that stays
    below ``growth_tol`` (a range too narrow for the grid, typical of damped
    systems), ``g`` is maximised between the neighbouring grid points with
    bounded :func:`scipy.optimize.minimize_scalar`; if the maximum exceeds the
    tolerance, both edges are refined with ``brentq``. The same is done in every grid
    interval into which ``g`` rises and out of which it falls, and where the parabola
    through three neighbouring grid values is concave with a positive vertex inside the
    interval (see ``_growth_maxima_intervals``). Narrow ranges of *undamped* systems
    (where ``g`` is identically zero around them) are not detectable this way: use a
    finer grid, or ``tongues=True``. ``min_width_rpm`` / ``min_width_basis`` of the
    result say which width the search guarantees to find.
    """
    w = speed_grid(speeds_rad_s)
    system = resolve_system(system_or_model, frame=frame, stiffness=stiffness)
    if (
        not full
        and not tongues
        and reduced_pays(system, w.size, method=method, harmonics=harmonics, opts=opts)
    ):
        from rotorlab.solve.reduced_stability import stability_reduced

        return stability_reduced(
            system,
            w,
            rpm_tol=rpm_tol,
            growth_tol=growth_tol,
            by_mode_ranges=by_mode_ranges,
            progress=progress,
            **opts,
        )
    name = choose_method(system, method)
    mopts = method_options(harmonics, opts)
    eigs: list[SpeedEigen] = eigen_grid(name, system, mopts, w, executor, progress)
    fn = _Evaluator(name, system, mopts, w, eigs)
    g = np.array([e.max_growth for e in eigs])
    if growth_tol is None:
        scale = max(float(np.max(np.abs(e.eigenvalues))) for e in eigs)
        growth_tol = 1e-9 * max(scale, 1.0)
    thr = float(growth_tol)
    xtol = float(rpm_tol) * RPM_TO_RAD_S

    def growth(om: float) -> float:
        return float(fn(om).max_growth) - thr

    unstable = g > thr
    # the edges are independent root searches: run them on the executor too
    changes = [i for i in range(w.size - 1) if unstable[i] != unstable[i + 1]]
    items = [
        (
            float(w[i]),
            float(w[i + 1]),
            g[i] - thr,
            g[i + 1] - thr,
            fn._start(0.5 * (w[i] + w[i + 1])),
        )
        for i in changes
    ]
    if executor is None or len(items) < 2:
        roots = [float(scipy.optimize.brentq(growth, a, b, xtol=xtol)) for a, b, *_ in items]
    else:
        roots = executor_map(
            executor, functools.partial(_edge_root, name, system, mopts, thr, xtol), items
        )
    edge_at = dict(zip(changes, roots, strict=True))
    ranges, open_ends = ranges_from_mask(w, unstable, edge_at.__getitem__)
    # narrow ranges between grid points: where the growth curve has (or, by its curvature,
    # may have) a local maximum between two stable grid points, maximise it there
    narrow = 0
    for a, b in _growth_maxima_intervals(w, g, thr):
        if any(r0 <= a and b <= r1 for r0, r1 in ranges):
            continue
        res = scipy.optimize.minimize_scalar(
            lambda om: -growth(om), bounds=(a, b), method="bounded", options={"xatol": xtol}
        )
        x = float(res.x)
        if -res.fun > 0 and not any(r0 <= x <= r1 for r0, r1 in ranges):
            lo = scipy.optimize.brentq(growth, a, x, xtol=xtol) if growth(a) < 0 else a
            hi = scipy.optimize.brentq(growth, x, b, xtol=xtol) if growth(b) < 0 else b
            ranges.append((float(lo), float(hi)))
            open_ends.append((False, False))
            narrow += 1
    n_tongues = 0
    tongue_report: dict[str, Any] = {}
    xtol_t = min(xtol, 1e-5)  # tongues can be far narrower than rpm_tol
    if tongues:
        if name not in ("hill", "floquet"):
            raise SolverError(
                f"tongues=True needs method 'hill' or 'floquet', not {name!r}", key="tongues"
            )
        from rotorlab.solve.tongues import narrow_unstable_ranges

        pos = w > 0
        extra = narrow_unstable_ranges(
            system,
            w[pos],
            [e for e, p in zip(eigs, pos, strict=True) if p],
            growth_tol=thr,
            xtol=xtol_t,
            budget=tongue_budget,
            # Hill: warm-started eigen_hill inside the search; Floquet: the memoised evaluator
            eigen=fn if name == "floquet" else None,
            report=tongue_report,
            **(mopts if name == "hill" else {}),
        )
        for lo, hi in extra:
            if not any(r0 <= 0.5 * (lo + hi) <= r1 for r0, r1 in ranges):
                ranges.append((float(lo), float(hi)))
                open_ends.append((False, False))
                n_tongues += 1
    step_rpm = float(np.max(np.diff(w))) * RAD_S_TO_RPM if w.size > 1 else float("inf")
    if tongues and not tongue_report.get("capped", False):
        min_width = 2.0 * xtol_t * RAD_S_TO_RPM
        width_basis = (
            f"multiplier-collision search on {tongue_report.get('refined_points', w.size)} "
            "speeds (no multiplier turns by more than pi/4 between them, so every collision "
            "is a bracketed minimum of the multiplier gap); a range at least "
            f"{min_width:.2g} rpm wide next to a collision is found"
        )
    else:
        min_width = step_rpm
        width_basis = (
            f"grid step: every range at least {step_rpm:.4g} rpm wide contains a grid speed; "
            "narrower ones are found where the growth rate brackets a local maximum between "
            "grid speeds (damped systems). Undamped tongues (growth flat at zero around them) "
            "need tongues=True (--tongues)"
            + ("; the collision search was capped" if tongue_report.get("capped") else "")
        )
    order = np.argsort([r[0] for r in ranges])
    ranges = [ranges[k] for k in order]
    open_ends = [open_ends[k] for k in order]
    crit, basis = critical_speeds(system, w)

    def kth_growth(om: float, k: int) -> float:
        re = np.sort(folded_eigenvalues(np.asarray(fn(om).eigenvalues)).real)[::-1]
        return (float(re[k]) if k < re.size else -1e300) - thr

    by_mode = mode_ranges(w, eigs, kth_growth, thr, xtol, edge_at) if by_mode_ranges else []
    return StabilityResult(
        speeds_rad_s=w,
        max_growth=g,
        unstable_ranges_rad_s=ranges,
        rpm_tol=float(rpm_tol),
        growth_tol=thr,
        method=name,
        frame=system.frame,
        model=system.name,
        critical_speeds_rad_s=crit,
        critical_speed_basis=basis,
        open_ends=open_ends,
        mode_ranges=by_mode,
        min_width_rpm=min_width,
        min_width_basis=width_basis,
        info={
            "refine_evaluations": fn.evaluations,
            "narrow_ranges_found": narrow,
            "tongues_found": n_tongues,
            "harmonics": harmonics,
        },
    )
