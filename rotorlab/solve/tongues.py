"""Narrow parametric-resonance tongues of periodic systems: the Floquet-multiplier
collision search.

Around the tongues of an undamped periodic system the growth rate is identically
zero, so a scan of the growth rate cannot see a tongue narrower than the speed
grid; two Floquet multipliers ``exp(lambda pi / Omega)`` collide at each of its
edges, however narrow. :func:`narrow_unstable_ranges` refines the grid until no
multiplier turns too far between speeds and searches every minimum of
:func:`multiplier_gap`. Used by :func:`rotorlab.solve.stability_ranges.stability` with
``tongues=True``.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.optimize

from rotorlab.errors import ConvergenceWarning
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.hill import eigen_hill
from rotorlab.solve.speed_results import SpeedEigen
from rotorlab.units import RAD_S_TO_RPM


def multiplier_gap(eig: SpeedEigen) -> float:
    """Smallest distance between two Floquet multipliers ``exp(lambda pi / Omega)``.

    Parametric instability sets in where two multipliers of the basic eigenvalues
    collide (``lambda_i = lambda_j`` modulo ``j 2 Omega``, including a conjugate pair at
    ``rho = +-1``), so the gap goes to zero at every unstable tongue, however narrow,
    while the growth rate stays identically zero around the tongues of an undamped
    system. The multipliers do not depend on which Hill copy was chosen as basic.
    """
    if eig.omega <= 0:
        return float("inf")
    rho = np.exp(np.asarray(eig.eigenvalues) * (np.pi / eig.omega))
    d = np.abs(rho[:, None] - rho[None, :])
    d[np.diag_indices_from(d)] = np.inf
    return float(d.min())


def _inside_tongue(grow, x: float, a: float, b: float, xtol: float) -> float | None:
    """A speed near ``x`` with ``grow > 0``, or None.

    The multiplier gap vanishes at the *edges* of a tongue (inside, the multipliers
    leave the unit circle as a pair ``rho, 1/conj(rho)``), so its minimiser may sit on
    an edge: step away on both sides by ``xtol * 2^k`` until the growth turns positive.
    """
    if grow(x) > 0:
        return x
    step = xtol
    while step < (b - a):
        for y in (x + step, x - step):
            if a < y < b and grow(y) > 0:
                return y
        step *= 2.0
    return None


def _rotation_rate(system: PeriodicSystem, e: SpeedEigen, eigen_options: dict, eigen=None) -> float:
    """Largest ``|d arg(rho) / d Omega|`` [rad per rad/s] of the Floquet multipliers at ``e.omega``.

    Finite difference with the same truncation U; the copies are matched modulo
    ``j 2 Omega`` so that the result does not depend on which copy is basic.
    """
    w = e.omega
    h = 1e-6 * max(w, 1e-3)
    opts = dict(eigen_options)
    opts["harmonics"] = e.info.get("harmonics", opts.get("harmonics", "auto"))
    e2 = eigen_hill(system, w + h, **opts) if eigen is None else eigen(w + h)
    th1 = np.pi * e.eigenvalues.imag / w
    lam2 = e2.eigenvalues
    rate = 0.0
    for lam, t1 in zip(e.eigenvalues, th1, strict=True):
        cands = [lam2 - 2j * (w + h) * m for m in (-1, 0, 1)]
        best = min((np.min(np.abs(c - lam)), c[np.argmin(np.abs(c - lam))]) for c in cands)[1]
        rate = max(rate, abs(np.pi * best.imag / (w + h) - t1) / h)
    return rate


def narrow_unstable_ranges(
    system: PeriodicSystem,
    speeds_rad_s: np.ndarray,
    eigs: list[SpeedEigen] | None = None,
    *,
    growth_tol: float = 1e-9,
    xtol: float = 1e-4,
    max_rotation: float = np.pi / 4,
    max_points: int = 4000,
    budget: float | None = None,
    eigen=None,
    report: dict | None = None,
    collision_gap: float = 0.05,
    **eigen_options,
) -> list[tuple[float, float]]:
    """Unstable ranges narrower than the speed grid, found at minima of :func:`multiplier_gap`.

    The grid is first refined so that no multiplier turns by more than
    ``max_rotation`` between neighbours (the angle of ``exp(lambda pi / Omega)``
    changes at the rate ``~ pi |Im lambda| / Omega^2``, fast at low speed), so every
    collision of two multipliers shows up as a local minimum of the gap. At every
    such minimum the gap is minimised between the neighbouring points (bounded
    Brent, to ``xtol`` rad/s); if the growth rate there exceeds ``growth_tol``, the
    range edges are found with :func:`scipy.optimize.brentq` on ``growth - growth_tol``.

    Parameters
    ----------
    system
        Equations of motion.
    speeds_rad_s
        Increasing speed grid [rad/s] (> 0).
    eigs
        :func:`eigen_hill` results on the grid (computed when omitted).
    growth_tol
        Growth rate [1/s] above which a speed counts as unstable.
    xtol
        Speed tolerance of the refinement [rad/s].
    max_rotation
        Largest multiplier rotation [rad] allowed between neighbouring grid points.
    max_points
        Cap on the refined grid size (the tongues accumulate towards Omega -> 0);
        a :class:`ConvergenceWarning` says when it was reached.
    budget
        Largest cost of the search as a multiple of the cost of the grid's own
        eigen-analyses ``eigs`` (each counted as ``(2U + 1)**3``, the size of its Hill
        matrix cubed); None: unlimited. The search runs from the top speed down, so
        when the budget is spent the lowest speeds are left out, and a
        :class:`ConvergenceWarning` names the speed below which it did not search.
    eigen
        ``eigen(omega) -> SpeedEigen`` to use instead of :func:`eigen_hill` (any method
        whose eigenvalues are characteristic exponents of the ``pi / Omega``-periodic
        system, e.g. :func:`rotorlab.solve.floquet.eigen_floquet`; ``eigen_options`` are
        then ignored).
    collision_gap
        A bracketed minimum of the gap whose minimised value stays above this (and where
        the growth rate is not positive) is two multipliers passing each other, not a
        collision, and is not searched further.
    report
        If given, filled with ``refined_points`` (size of the refined grid) and
        ``capped`` (``max_points`` was reached: the guarantee below does not hold).
    **eigen_options
        Passed to :func:`eigen_hill`.

    Returns
    -------
    list of (lo, hi)
        Ranges [rad/s] between grid points that the grid scan misses (ranges that
        contain a point of the given grid are skipped: the ordinary scan finds them).
    """
    w = np.asarray(speeds_rad_s, dtype=float)
    if np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise ValueError("speeds must be positive and increasing")
    rate_eigen = eigen  # None: the rate's finite difference keeps each point's Hill U
    auto = eigen is None and eigen_options.get("harmonics", "auto") in ("auto", None)
    if eigs is None:
        eigs = [
            eigen_hill(system, float(x), **eigen_options) if eigen is None else eigen(float(x))
            for x in w
        ]
    limit = np.inf if budget is None else float(budget) * sum(_eigen_cost(e) for e in eigs)
    spent = [0.0]

    def at(x: float, *near: SpeedEigen) -> SpeedEigen:
        """The eigen-analysis at x (Hill: auto U starts at the largest U converged nearby)."""
        if eigen is not None:
            e = eigen(float(x))
        else:
            opts = dict(eigen_options)
            if auto:
                us = [int(e.info["harmonics"]) for e in near if e.info.get("converged", False)]
                opts["start_harmonics"] = max(us) if us else None
            e = eigen_hill(system, float(x), **opts)
        spent[0] += _eigen_cost(e)
        return e

    # Work from the top speed down (the tongues accumulate towards Omega -> 0, ever
    # narrower and costlier to resolve): refine each grid interval where the multipliers
    # turn too fast, examine the collisions found so far, and stop when the budget is spent.
    fine_w: list[float] = [float(w[-1])]  # descending speeds
    fine_e: list[SpeedEigen] = [eigs[-1]]
    capped = False
    stopped_at: float | None = None
    rates: dict[int, float] = {}
    out: list[tuple[float, float]] = []

    def rate(i: int) -> float:
        if i not in rates:
            rates[i] = _rotation_rate(system, eigs[i], eigen_options, rate_eigen)
            spent[0] += _eigen_cost(eigs[i])
        return rates[i]

    def examine(k: int) -> None:
        """The collision at fine point k (neighbours k - 1 above, k + 1 below), if any."""
        w3 = np.array([fine_w[k + 1], fine_w[k], fine_w[k - 1]])
        e3 = (fine_e[k + 1], fine_e[k], fine_e[k - 1])
        if any(e.max_growth > growth_tol for e in e3):
            return  # unstable refined points: their range is taken below
        gap3 = np.array([multiplier_gap(e) for e in e3])
        if not (gap3[1] <= gap3[0] and gap3[1] <= gap3[2]):
            return
        if eigen is None and not _may_collide(w3, gap3):
            return  # Hill: a smooth minimum far above the V of a collision (cheap filter)
        a, b = float(w3[0]), float(w3[2])
        near = (e3[0], e3[2])

        def grow(x: float) -> float:
            return at(x, *near).max_growth - growth_tol

        def gap_at(x: float) -> float:
            return multiplier_gap(at(x, *near))

        res = scipy.optimize.minimize_scalar(
            gap_at, bounds=(a, b), method="bounded", options={"xatol": xtol}
        )
        # No collision: the multipliers pass each other at a distance (near a collision the
        # gap is a V of the local slope, ~0.01 at 1e-5 rad/s from it).
        if (
            float(res.fun) > max(collision_gap, 10.0 * _v_slope(w3, gap3) * xtol)
            and grow(float(res.x)) <= 0
        ):
            return
        x = _inside_tongue(grow, float(res.x), a, b, xtol)
        if x is None:
            return
        lo = float(scipy.optimize.brentq(grow, a, x, xtol=xtol))
        hi = float(scipy.optimize.brentq(grow, x, b, xtol=xtol))
        out.append((lo, hi))

    examined = 0  # fine points 1..examined have been examined
    for i in range(w.size - 2, -1, -1):
        if spent[0] > limit:
            stopped_at = float(w[i + 1])
            break
        a, b = float(w[i]), float(w[i + 1])
        n_sub = int(np.ceil((b - a) * max(rate(i), rate(i + 1)) / max_rotation))
        if len(fine_w) + n_sub > max_points:
            n_sub, capped = 1, True
        for x in np.linspace(b, a, n_sub + 1)[1:-1]:
            fine_w.append(float(x))
            fine_e.append(at(x, fine_e[-1], eigs[i]))
        fine_w.append(a)
        fine_e.append(eigs[i])
        while examined + 1 < len(fine_w) - 1:
            if spent[0] > limit:
                stopped_at = fine_w[examined]
                break
            examined += 1
            examine(examined)
        if stopped_at is not None:
            break
    if report is not None:
        report.update(refined_points=len(fine_w), capped=capped)
    # ranges that hold refined speeds but none of the given grid speeds
    fw = np.array(fine_w[::-1])
    fe = fine_e[::-1]
    unst = np.array([e.max_growth > growth_tol for e in fe])

    def grow_fine(x: float) -> float:
        return at(x).max_growth - growth_tol

    i = 0
    while i < fw.size:
        if not unst[i]:
            i += 1
            continue
        j = i
        while j + 1 < fw.size and unst[j + 1]:
            j += 1
        if not np.any((w >= fw[i]) & (w <= fw[j])) and 0 < i and j < fw.size - 1:
            lo = float(scipy.optimize.brentq(grow_fine, float(fw[i - 1]), float(fw[i]), xtol=xtol))
            hi = float(scipy.optimize.brentq(grow_fine, float(fw[j]), float(fw[j + 1]), xtol=xtol))
            out.append((lo, hi))
        i = j + 1
    if capped:
        warnings.warn(
            f"narrow_unstable_ranges: grid refinement capped at {max_points} points; "
            "tongues at the lowest speeds may be missed",
            ConvergenceWarning,
            stacklevel=2,
        )
    if stopped_at is not None:
        rpm = stopped_at * RAD_S_TO_RPM
        warnings.warn(
            ConvergenceWarning(
                f"tongue search stopped at its cost limit ({budget:g} x the sweep): "
                f"narrow tongues below {rpm:.1f} rpm were not searched",
                what=f"tongue search stopped at its cost limit ({budget:g} x the sweep)",
                speed_rad_s=stopped_at,
            ),
            stacklevel=2,
        )
    out.sort()
    merged: list[tuple[float, float]] = []
    for lo, hi in out:
        if not merged or lo > merged[-1][1]:
            merged.append((lo, hi))
        else:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
    return merged


def _eigen_cost(e: SpeedEigen) -> float:
    """Relative cost of a Hill eigen-analysis: the cube of its Hill matrix size."""
    return float(2 * int(e.info.get("harmonics", 1)) + 1) ** 3


def _may_collide(w3: np.ndarray, gap3: np.ndarray, *, margin: float = 2.0) -> bool:
    """Whether a local minimum of the multiplier gap can be a collision (a zero) between w3[0] and w3[2].

    Near a collision two multipliers pass each other, so the gap is a V
    ``s |Omega - Omega_0|`` of slope ``s``; the outer segment that does not contain
    ``Omega_0`` has exactly that slope, so ``gap3[1] <= s * max(spacing)``. A smooth
    minimum (or an avoided crossing) has a gap far above that. ``margin`` allows for
    the curvature of the V's arms.
    """
    return bool(gap3[1] <= margin * _v_slope(w3, gap3) * float(np.max(np.diff(w3))))


def _v_slope(w3: np.ndarray, gap3: np.ndarray) -> float:
    """Slope of the V of the multiplier gap around a local minimum (the steeper outer segment)."""
    return float(np.max(np.abs(np.diff(gap3)) / np.diff(w3)))
