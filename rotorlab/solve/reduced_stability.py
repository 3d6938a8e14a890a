"""Stability of periodic FE rotors by the reduced sweep, range edges on the full model.

The grid's growth rates come from :class:`rotorlab.solve.reduced_sweep.ReducedSweep`
(reduced Hill, refined on the full model at the truncation-check speeds); every change
of stability between grid speeds is refined by :func:`scipy.optimize.brentq` on a
full-order function: for undamped systems (a parametric tongue opens where two
eigenvalue copies collide) the signed square ``q = g^2`` inside and ``-(gap / 2)^2``
outside (``g`` the growth rate, ``gap`` the frequency distance of the colliding pair),
which is linear in speed near the edge, so a few evaluations suffice; damped systems use
the growth rate itself.

Conservative systems take two shortcuts with the same results: grid speeds where no
eigenvalue of the reduced Hill matrix grows are solved for eigenvalues only
(:class:`rotorlab.solve.reduced_growth.GrowthOnlyHill`), and ``q`` is evaluated on the
colliding pair alone (:class:`rotorlab.solve.hill_pair.PairDiscriminant`: the
discriminant of the two full-order eigenvalues nearest the locking frequency, a banded LU
and a few solves per evaluation instead of a reduced solve and a refinement of every
watched eigenvalue). Where a shortcut does not apply (several growing modes at an edge,
no convergence, no sign change near the grid's bracket) the general function is used.
Where the edge function has one sign over the grid's bracket, the bracket moves to a
neighbouring grid interval (:func:`edge_root`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.grid import ranges_from_mask, speed_grid
from rotorlab.solve.hill_pair import PairDiscriminant, PairFailed
from rotorlab.solve.mode_ranges import folded_eigenvalues, mode_ranges
from rotorlab.solve.reduced_growth import GrowthOnlyHill
from rotorlab.solve.reduced_sweep import ReducedSweep
from rotorlab.solve.results import StabilityResult
from rotorlab.solve.speed_results import SpeedEigen
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S


class _EdgeFunctions:
    """Full-order functions whose roots are range edges (refined evaluations, memoised)."""

    def __init__(self, sw: ReducedSweep, w: np.ndarray, eigs: list[SpeedEigen], thr: float):
        self.sw, self.w, self.eigs, self.thr = sw, w, eigs, thr
        self.cache: dict[float, SpeedEigen] = {}
        self.evaluations = 0

    def at(self, om: float) -> SpeedEigen:
        """Refined result at ``om``, one U above the larger of the two neighbouring grid
        speeds' (an edge is more sensitive to the truncation than the eigenvalues)."""
        om = float(om)
        hit = self.cache.get(om)
        if hit is None:
            i = int(np.clip(np.searchsorted(self.w, om), 1, max(1, self.w.size - 1)))
            near = self.eigs[max(0, i - 1) : i + 1]
            U = max(int(e.info["harmonics"]) for e in near) + 1
            self.evaluations += 1
            hit = self.sw.solver.eigen(om, min(max(1, U), self.sw.u_max), refine=True)
            self.cache[om] = hit
        return hit

    def growth(self, om: float) -> float:
        return float(self.at(om).max_growth) - self.thr

    def kth_growth(self, om: float, k: int) -> float:
        re = np.sort(folded_eigenvalues(np.asarray(self.at(om).eigenvalues)).real)[::-1]
        return (float(re[k]) if k < re.size else -1e300) - self.thr

    def collision(self, om: float, lock: float) -> float:
        """``g^2`` when unstable, else ``-(gap / 2)^2`` of the two eigenvalue copies nearest
        the locking frequency ``lock`` [rad/s] (an undamped tongue's edge is where they
        collide: the signed square is linear in speed there)."""
        e = self.at(om)
        g = float(e.max_growth)
        if g > self.thr:
            return g * g
        lam = np.asarray(e.eigenvalues)
        if lam.size == 0:
            return -1.0
        U = int(e.info.get("harmonics", 1)) + 2
        k = np.arange(-U, U + 1) * 2.0 * om
        f = np.concatenate([(lam.imag[:, None] + k).ravel(), (-lam.imag[:, None] + k).ravel()])
        near = np.sort(np.abs(f - lock))
        two = f[np.argsort(np.abs(f - lock))[:2]]
        if near.size < 2:
            return -1.0
        return -0.25 * float(two[0] - two[1]) ** 2


#: grid intervals an edge search may move into (the reduced model's edges differ from the
#: full model's by ~0.1 rpm on F.1: on a fine grid a grid speed may lie in between)
EDGE_STEPS = 2


def edge_root(
    f: Callable[[float], float],
    w: np.ndarray,
    i: int,
    unstable: np.ndarray,
    xtol: float,
    *,
    steps: int = EDGE_STEPS,
) -> float | None:
    """Root of a full-order edge function ``f`` (> 0 unstable, <= 0 stable) for the change
    of stability the grid flags ``unstable`` show between ``w[i]`` and ``w[i + 1]``, by
    :func:`scipy.optimize.brentq` to ``xtol``.

    Where ``f`` has the same sign at both grid speeds (the reduced model's edge and the
    full one lie on either side of a grid speed), the bracket moves by up to ``steps``
    grid intervals: inwards (over grid speeds flagged unstable) when both ends are stable
    at full order, outwards (over speeds flagged stable) when both are unstable. None
    when no bracket is found.
    """
    up = bool(unstable[i + 1])  # the range lies above the edge
    j_in, j_out = (i + 1, i) if up else (i, i + 1)
    d = 1 if up else -1  # from the outside end towards the inside
    vals: dict[int, float] = {}

    def val(j: int) -> float:
        if j not in vals:
            vals[j] = float(f(float(w[j])))
        return vals[j]

    for _ in range(steps + 1):
        fi, fo = val(j_in), val(j_out)
        if fi > 0.0 >= fo:
            lo, hi = min(j_in, j_out), max(j_in, j_out)
            # (f memoises: the ends are not evaluated again)
            return float(scipy.optimize.brentq(f, float(w[lo]), float(w[hi]), xtol=xtol))
        if fi <= 0.0 and fo <= 0.0:  # the full-order edge lies further inside
            nxt = j_in + d
            if not (0 <= nxt < w.size and unstable[nxt]):
                return None
            j_in, j_out = nxt, j_in
        elif fi > 0.0 and fo > 0.0:  # ... further outside
            nxt = j_out - d
            if not (0 <= nxt < w.size and not unstable[nxt]):
                return None
            j_in, j_out = j_out, nxt
        else:
            return None
    return None


def _lock_frequency(e: SpeedEigen, thr: float) -> float:
    lam = np.asarray(e.eigenvalues)
    grow = lam[lam.real > thr]
    return float(np.abs(grow[np.argmax(grow.real)].imag)) if grow.size else 0.0


def _top_frequency(system: PeriodicSystem) -> float:
    """The full model's highest averaged natural frequency [rad/s]."""
    m0 = np.real(system.M.terms[(0, 0)])
    k0 = np.real(system.K.terms[(0, 0)])
    return float(np.sqrt(max(scipy.linalg.eigvalsh(0.5 * (k0 + k0.T), 0.5 * (m0 + m0.T))[-1], 0.0)))


def default_growth_tol(system: PeriodicSystem, eigs: list[SpeedEigen]) -> float:
    """``1e-9 * max |Lambda|`` as the full path's default, with the full model's highest
    averaged natural frequency in the maximum (the reduced sweep computes only the
    eigenvalues below its cutoff)."""
    scale = max(
        [_top_frequency(system)] + [float(np.max(np.abs(e.eigenvalues), initial=0.0)) for e in eigs]
    )
    return 1e-9 * max(scale, 1.0)


def _sweep(
    system: PeriodicSystem,
    w: np.ndarray,
    growth_tol: float | None,
    progress: Callable[[int], None] | None,
    opts: dict[str, Any],
    shortcuts: bool = True,
) -> tuple[ReducedSweep, list[SpeedEigen], GrowthOnlyHill | None]:
    """The reduced grid; a conservative system's unchecked speeds are solved for
    eigenvalues only where none grows (:class:`GrowthOnlyHill`, with a threshold not above
    the one the results are judged with: the default's lower bound, or ``growth_tol``)."""
    sw = ReducedSweep(system, **opts)
    fast = None
    if shortcuts and sw.solver.hamiltonian:
        low = 1e-9 * max(_top_frequency(system), 1.0) if growth_tol is None else float(growth_tol)
        fast = GrowthOnlyHill(sw.solver, low)
        sw.solver = fast
    eigs = sw.grid(w, progress)
    if fast is not None:
        sw.solver = fast.solver
    return sw, eigs, fast


def unstable_flags_reduced(
    system: PeriodicSystem,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    progress: Callable[[int], None] | None = None,
    **opts: Any,
) -> tuple[np.ndarray, float, dict[str, Any]]:
    """Grid speeds whose free vibrations grow, by the reduced sweep (for response sweeps).

    Returns the flags, the growth threshold (:func:`default_growth_tol`) and the
    reduction summary (``info["reduction"]`` of the other results).
    """
    w = speed_grid(speeds_rad_s)
    sw, eigs, _ = _sweep(system, w, None, progress, opts)
    thr = default_growth_tol(system, eigs)
    return np.array([e.max_growth > thr for e in eigs]), thr, sw.summary(eigs)


def stability_reduced(
    system: PeriodicSystem,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    rpm_tol: float = 0.05,
    growth_tol: float | None = None,
    by_mode_ranges: bool = True,
    progress: Callable[[int], None] | None = None,
    conservative_shortcuts: bool = True,
    **opts: Any,
) -> StabilityResult:
    """Unstable speed ranges of a periodic FE system by the reduced sweep, edges on the full model.

    The grid's growth rates come from the reduced sweep (refined on the full model at
    every ``check_every``-th speed); every change of stability between grid speeds is
    refined by :func:`scipy.optimize.brentq` on a full-order function (module docstring)
    to a tenth of ``rpm_tol`` (so that the edges agree with the dense full-order path's
    to its own tolerance). Damped systems are also searched for narrow ranges at the
    grid's local maxima of the growth rate below the threshold.

    Parameters
    ----------
    system
        Periodic fixed-frame system.
    speeds_rad_s
        Strictly increasing speeds [rad/s].
    rpm_tol, growth_tol, by_mode_ranges, progress
        As for :func:`rotorlab.solve.stability`.
    conservative_shortcuts
        For a conservative system: grid speeds where no eigenvalue grows are solved for
        eigenvalues only (:class:`~rotorlab.solve.reduced_growth.GrowthOnlyHill`) and tongue
        edges are roots of the pair discriminant
        (:class:`~rotorlab.solve.hill_pair.PairDiscriminant`).
        False: every speed with eigenvectors and every edge on the general functions
        (a cross-check).
    **opts
        Options of :class:`ReducedSweep`.

    Returns
    -------
    StabilityResult
        ``info["reduction"]``: the reduction and its measured errors;
        ``info["refine_evaluations"]``: full-order evaluations of the edge search.
    """
    from rotorlab.solve.constant import is_undamped
    from rotorlab.solve.critical import critical_speeds

    w = speed_grid(speeds_rad_s)
    sw, eigs, fast = _sweep(system, w, growth_tol, progress, opts, conservative_shortcuts)
    g = np.array([e.max_growth for e in eigs])
    thr = default_growth_tol(system, eigs) if growth_tol is None else float(growth_tol)
    xtol = 0.1 * float(rpm_tol) * RPM_TO_RAD_S
    fn = _EdgeFunctions(sw, w, eigs, thr)
    undamped = is_undamped(system)
    unstable = g > thr
    edge_at: dict[int, float] = {}
    pair_evals = pair_fallbacks = 0
    for i in range(w.size - 1):
        if unstable[i] == unstable[i + 1]:
            continue
        inside = eigs[i + 1] if unstable[i + 1] else eigs[i]
        x = None
        if conservative_shortcuts and sw.solver.hamiltonian:
            # one U above the larger of the two grid speeds' (as the general function)
            U = min(max(int(e.info["harmonics"]) for e in eigs[i : i + 2]) + 1, sw.u_max)
            pair = None
            try:
                pair = PairDiscriminant(system, inside, U, thr)
                x = edge_root(pair, w, i, unstable, xtol)
            except PairFailed:
                x = None
            pair_evals += 0 if pair is None else pair.evaluations
            pair_fallbacks += x is None
        if x is None:
            if undamped:
                lock = _lock_frequency(fn.at(inside.omega), thr)
                f = lambda om, lock=lock: fn.collision(om, lock)  # noqa: E731
            else:
                f = fn.growth
            x = edge_root(f, w, i, unstable, xtol)
        # no sign change near the grid's bracket: keep the grid's bracket
        edge_at[i] = 0.5 * float(w[i] + w[i + 1]) if x is None else x
    ranges, open_ends = ranges_from_mask(w, unstable, edge_at.__getitem__)
    narrow = 0
    if not undamped:
        for i in range(1, w.size - 1):
            if unstable[i] or not (g[i] > g[i - 1] and g[i] > g[i + 1]):
                continue
            lo_, hi_ = float(w[i - 1]), float(w[i + 1])
            res = scipy.optimize.minimize_scalar(
                lambda om: -fn.growth(om),
                bounds=(lo_, hi_),
                method="bounded",
                options={"xatol": xtol},
            )
            if -res.fun > 0:
                x = float(res.x)
                lo = (
                    scipy.optimize.brentq(fn.growth, lo_, x, xtol=xtol)
                    if fn.growth(lo_) < 0
                    else lo_
                )
                hi = (
                    scipy.optimize.brentq(fn.growth, x, hi_, xtol=xtol)
                    if fn.growth(hi_) < 0
                    else hi_
                )
                ranges.append((float(lo), float(hi)))
                open_ends.append((False, False))
                narrow += 1
    order = np.argsort([r[0] for r in ranges])
    ranges = [ranges[k] for k in order]
    open_ends = [open_ends[k] for k in order]
    by_mode = mode_ranges(w, eigs, fn.kth_growth, thr, xtol, edge_at) if by_mode_ranges else []
    crit, basis = critical_speeds(system, w)
    step_rpm = float(np.max(np.diff(w))) * RAD_S_TO_RPM if w.size > 1 else float("inf")
    summary = sw.summary(eigs)
    return StabilityResult(
        speeds_rad_s=w,
        max_growth=g,
        unstable_ranges_rad_s=ranges,
        rpm_tol=float(rpm_tol),
        growth_tol=thr,
        method="hill",
        frame=system.frame,
        model=system.name,
        critical_speeds_rad_s=crit,
        critical_speed_basis=basis,
        open_ends=open_ends,
        mode_ranges=by_mode,
        min_width_rpm=step_rpm,
        min_width_basis=(
            f"grid step: every range at least {step_rpm:.4g} rpm wide contains a grid speed"
            + ("" if undamped else "; narrower ones are found at the grid's local growth maxima")
            + "; undamped tongues between grid speeds need the full path (--full --tongues)"
        ),
        info={
            "refine_evaluations": fn.evaluations + pair_evals,
            "pair_edge_evaluations": pair_evals,
            "pair_edge_fallbacks": pair_fallbacks,
            "growth_only_speeds": 0 if fast is None else fast.growth_only,
            "narrow_ranges_found": narrow,
            "tongues_found": 0,
            "harmonics": "auto",
            "reduction": summary,
        },
    )
