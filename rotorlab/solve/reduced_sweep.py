"""Fast Campbell and stability sweeps of periodic FE rotors (reduced model, full-order values).

Per speed (:class:`rotorlab.solve.reduced_hill.ReducedHill`): the reduced Hill problem
finds the basic eigenvalues below the watched cutoff, each is refined on the full
model's Hill operator at the same truncation U (residual inverse iteration: a banded
LU per eigenvalue instead of the dense full-order eigenproblem), and U is controlled by
a full-order check (the refined eigenpairs refined again at U + 1) every
``check_every`` speeds. The values are those of the full-order Hill method at that U;
the reduction's own error (the refinement's correction) and what is left after the
refinement are reported in ``info["reduction"]``.

Stability edges are roots of a full-order function too: for undamped systems (parametric
tongues open by an eigenvalue collision) the signed square ``q = g^2`` inside and
``-(gap / 2)^2`` outside (``g`` the growth rate, ``gap`` the frequency distance of the
colliding pair), which is linear in the speed near an edge, so
:func:`scipy.optimize.brentq` needs a few evaluations; damped systems use the growth
rate itself.

:func:`reduced_pays` says when this path is the default of
:func:`rotorlab.solve.campbell` / :func:`rotorlab.solve.stability`.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.reduced_hill import DEFAULT_MODES, ReducedHill
from rotorlab.solve.results import CampbellResult, StabilityResult
from rotorlab.solve.types import SpeedEigen
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S

#: smallest model (DOFs) for which the reduced path is the default
MIN_DOF = 20
#: smallest grid (speeds) for which the reduced path is the default
MIN_SPEEDS = 10
#: default relative tolerance of the truncation check (as the full path's Hill)
DEFAULT_TOL = 1e-6
#: default largest U
DEFAULT_U_MAX = 10
#: full-order truncation check every this many speeds (and wherever U changed)
CHECK_EVERY = 8
#: options of the full path the reduced path understands (others: full path)
_KNOWN = {"tol", "u_max", "n_modes", "cutoff_rad_s", "check_every", "start_harmonics"}


def reduced_pays(
    system: PeriodicSystem,
    n_speeds: int,
    *,
    method: str = "auto",
    harmonics: Any = "auto",
    opts: dict[str, Any] | None = None,
) -> bool:
    """Whether the reduced path is the default for this sweep.

    True for periodic fixed-frame systems of at least ``MIN_DOF`` DOFs (FE rotors; small
    Laval systems are solved faster in full) on at least ``MIN_SPEEDS`` speeds, with the
    Hill method and automatic truncation, and no option the reduced path does not know.
    """
    extra = set(opts or {}) - _KNOWN
    return (
        system.is_periodic
        and system.frame == "fixed"
        and system.ndof >= MIN_DOF
        and n_speeds >= MIN_SPEEDS
        and method in ("auto", "hill")
        and harmonics in ("auto", None)
        and not extra
    )


def _speeds(speeds_rad_s: Sequence[float] | np.ndarray) -> np.ndarray:
    w = np.asarray(speeds_rad_s, dtype=float).ravel()
    if w.size == 0:
        raise SolverError("no speeds given", key="speeds")
    if np.any(w < 0) or np.any(np.diff(w) <= 0):
        raise SolverError("speeds must be >= 0 and strictly increasing", key="speeds")
    return w


def _standstill(solver: ReducedHill, start: int) -> SpeedEigen:
    """Omega = 0: the frozen rotor (constant coefficients), full order, watched range only."""
    from rotorlab.solve.hill import eigen_hill

    e = eigen_hill(solver.system, 0.0)
    lam = np.asarray(e.eigenvalues)
    keep = (np.abs(lam) <= solver.cutoff_rad_s) & (lam.imag >= -1e-9 * np.abs(lam))
    en = np.asarray(e.info["harmonic_energy"])[:, keep]
    U = (en.shape[0] - 1) // 2
    info = {
        "harmonics": U,
        "harmonic_energy": en,
        "dominant_modes": np.asarray(e.info["dominant_modes"])[:, keep],
        "reduction_error": 0.0,
        "refine_residual": 0.0,
        "refined": True,
        "converged": True,
        "convergence_error": 0.0,
        "n_coordinates": solver.system.ndof,
        "cutoff_rad_s": solver.cutoff_rad_s,
    }
    return SpeedEigen(
        omega=0.0,
        eigenvalues=lam[keep],
        max_growth=float(np.max(lam[keep].real)) if np.any(keep) else -np.inf,
        modes=e.modes[:, keep],
        method="hill-reduced",
        info=info,
    )


class ReducedSweep:
    """Memoised per-speed evaluator of a reduced sweep (grid and refinement points)."""

    def __init__(
        self,
        system: PeriodicSystem,
        *,
        n_modes: int = DEFAULT_MODES,
        cutoff_rad_s: float | None = None,
        tol: float = DEFAULT_TOL,
        u_max: int = DEFAULT_U_MAX,
        check_every: int = CHECK_EVERY,
        start_harmonics: int | None = None,
    ) -> None:
        if system.frame != "fixed" or not system.is_periodic:
            raise SolverError(
                "the reduced sweep needs a periodic fixed-frame system "
                f"(got {'periodic' if system.is_periodic else 'constant'} {system.frame} frame)",
                key=system.name or None,
            )
        self.solver = ReducedHill.build(system, n_modes=n_modes, cutoff_rad_s=cutoff_rad_s)
        self.tol, self.u_max = float(tol), int(u_max)
        self.check_every = max(1, int(check_every))
        self.start = 2 if start_harmonics is None else int(start_harmonics)
        self.cache: dict[float, SpeedEigen] = {}
        self.evaluations = 0
        self.unconverged: list[float] = []

    @property
    def system(self) -> PeriodicSystem:
        return self.solver.system

    def grid(
        self,
        w: np.ndarray,
        progress: Callable[[int], None] | None = None,
        *,
        refine_all: bool = False,
    ) -> list[SpeedEigen]:
        """Results on the grid in order; U continued from speed to speed.

        The truncation check (with full-order refinement) runs every ``check_every``
        speeds and where U changed; ``refine_all``: the other speeds are refined on the
        full model too (else they keep the reduced model's values).
        """
        out: list[SpeedEigen] = []
        U, last_check = self.start, -self.check_every
        for i, om in enumerate(w):
            if om == 0.0:
                e = _standstill(self.solver, U)
            else:
                check = i - last_check >= self.check_every or U != (
                    out[-1].info["harmonics"] if out else None
                )
                e, U = self.solver.eigen_converged(
                    float(om), U, tol=self.tol, u_max=self.u_max, check=check
                )
                if check:
                    last_check = i
                    if not e.info["converged"]:
                        self.unconverged.append(float(om))
                elif refine_all:
                    e = self.refined(e)
            self.cache[float(om)] = e
            out.append(e)
            if progress is not None:
                progress(1)
        self._warn()
        return out

    def _warn(self) -> None:
        if self.unconverged:
            n = len(self.unconverged)
            shown = ", ".join(f"{x * RAD_S_TO_RPM:.1f}" for x in self.unconverged[:5])
            warnings.warn(
                ConvergenceWarning(
                    f"Hill truncation not converged at U={self.u_max} (relative change > "
                    f"{self.tol:.1e}) at {n} checked speeds: {shown}{' ...' if n > 5 else ''} rpm",
                    what=f"Hill truncation not converged (relative change > {self.tol:.1e} at U={self.u_max})",
                    speed_rad_s=self.unconverged[0],
                ),
                stacklevel=3,
            )

    def __call__(self, om: float) -> SpeedEigen:
        """Result at any speed (between grid speeds: U of the nearest grid speed, checked)."""
        om = float(om)
        hit = self.cache.get(om)
        if hit is not None:
            return hit
        self.evaluations += 1
        near = min(self.cache, key=lambda x: abs(x - om)) if self.cache else None
        start = int(self.cache[near].info["harmonics"]) if near is not None else self.start
        e, _ = self.solver.eigen_converged(
            om, max(1, start), tol=self.tol, u_max=self.u_max, check=True
        )
        self.cache[om] = e
        return e

    def refined(self, e: SpeedEigen) -> SpeedEigen:
        """The full-order refinement of an unrefined grid result (same U)."""
        if e.info.get("refined") or e.omega == 0.0:
            return e
        r = self.solver.eigen(e.omega, int(e.info["harmonics"]), refine=True)
        r.info["converged"], r.info["convergence_error"] = None, None
        self.cache[float(e.omega)] = r
        return r

    def summary(self, eigs: list[SpeedEigen]) -> dict[str, Any]:
        """The reduction and its measured errors (``info["reduction"]`` of the results)."""
        red = self.solver.reduction
        ce = [e.info.get("convergence_error") for e in eigs]
        ce = [c for c in ce if c is not None]
        return {
            "n_modes": int(min(red.system.ndof, len(red.frequencies_rad_s))),
            "coordinates": int(red.system.ndof),
            "full_dof": int(self.system.ndof),
            "cutoff_rad_s": float(self.solver.cutoff_rad_s),
            "max_reduction_error": float(max(e.info["reduction_error"] for e in eigs)),
            "max_refine_residual": float(max(e.info["refine_residual"] for e in eigs)),
            "refined_speeds": int(sum(1 for e in eigs if e.info.get("refined"))),
            "max_truncation_change": float(max(ce)) if ce else None,
            "truncation_checks": len(ce),
            "refine_evaluations": self.evaluations,
            "basis": (
                "values are full-order Hill eigenvalues at the U of each speed: the reduced "
                "model's eigenpairs refined on the full model; max_reduction_error is the "
                "reduced model's own relative error (removed by the refinement), "
                "max_refine_residual the last relative refinement step (what is left); "
                f"only eigenvalues with |lambda| <= {self.solver.cutoff_rad_s:.4g} rad/s are computed"
            ),
        }


def _clean(info: dict[str, Any]) -> dict[str, Any]:
    drop = ("harmonic_energy", "dominant_modes", "blocks", "reduced_eigenvalues")
    return {k: v for k, v in info.items() if k not in drop}


def campbell_reduced(
    system: PeriodicSystem,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    sidebands: bool = True,
    progress: Callable[[int], None] | None = None,
    **opts: Any,
) -> CampbellResult:
    """Campbell diagram of a periodic FE system by the reduced sweep (see module docstring).

    Every speed's watched eigenvalues are refined on the full model (the values are the
    full-order Hill eigenvalues at that speed's U); ``info["reduction"]`` holds the
    reduction and its measured errors.

    Parameters
    ----------
    system
        Periodic fixed-frame system.
    speeds_rad_s
        Strictly increasing speeds [rad/s].
    sidebands
        As for :func:`rotorlab.solve.campbell`.
    progress
        Called with the number of speeds done.
    **opts
        ``n_modes``, ``cutoff_rad_s``, ``tol``, ``u_max``, ``check_every``, ``start_harmonics``
        (see :class:`ReducedSweep`).

    Returns
    -------
    CampbellResult
        Lines of the eigenvalues below the cutoff.
    """
    from rotorlab.solve.lines import campbell_lines
    from rotorlab.solve.modal import whirl_labels

    w = _speeds(speeds_rad_s)
    sw = ReducedSweep(system, **opts)
    eigs = sw.grid(w, progress, refine_all=True)
    whirls = [whirl_labels(system, e.omega, e.eigenvalues, e.modes) for e in eigs]
    lines = campbell_lines(w, eigs, whirls, sidebands=sidebands)
    lam = lines["eigenvalues"]
    summary = sw.summary(eigs)
    return CampbellResult(
        speeds_rad_s=w,
        mode_numbers=_numbers(lam),
        method="hill",
        frame=system.frame,
        model=system.name,
        info={
            "per_speed": [_clean(e.info) for e in eigs],
            "harmonics": "auto",
            "line_rule": lines.pop("rule"),
            "reduction": summary,
        },
        **lines,
    )


def _numbers(lam: np.ndarray) -> np.ndarray:
    """1, 2, ... by ascending mean frequency (every line has Im >= 0)."""
    mean = np.nanmean(np.where(np.isfinite(lam), lam.imag, np.nan), axis=0)
    order = np.argsort(np.where(np.isfinite(mean), mean, np.inf), kind="stable")
    out = np.zeros(lam.shape[1], dtype=int)
    out[order] = np.arange(1, lam.shape[1] + 1)
    return out


# --------------------------------------------------------------------------- stability


def _folded(lam: np.ndarray) -> np.ndarray:
    """Eigenvalues as ``Re + j|Im|``, duplicates removed."""
    f = lam.real + 1j * np.abs(lam.imag)
    f = f[np.lexsort((f.imag, f.real))]
    keep = [0] if f.size else []
    for i in range(1, f.size):
        if abs(f[i] - f[keep[-1]]) > 1e-9 * max(1.0, abs(f[i])):
            keep.append(i)
    return f[keep]


class _EdgeFunctions:
    """Full-order functions whose roots are range edges (refined evaluations, memoised)."""

    def __init__(self, sw: ReducedSweep, w: np.ndarray, eigs: list[SpeedEigen], thr: float):
        self.sw, self.w, self.eigs, self.thr = sw, w, eigs, thr
        self.cache: dict[float, SpeedEigen] = {}
        self.evaluations = 0

    def at(self, om: float) -> SpeedEigen:
        """Refined result at ``om`` with the U of the nearest grid speed."""
        om = float(om)
        hit = self.cache.get(om)
        if hit is None:
            i = int(np.argmin(np.abs(self.w - om)))
            e = self.eigs[i]
            if e.omega == om and e.info.get("refined"):
                hit = e
            else:
                self.evaluations += 1
                hit = self.sw.solver.eigen(om, max(1, int(e.info["harmonics"])), refine=True)
            self.cache[om] = hit
        return hit

    def growth(self, om: float) -> float:
        return float(self.at(om).max_growth) - self.thr

    def kth_growth(self, om: float, k: int) -> float:
        re = np.sort(_folded(np.asarray(self.at(om).eigenvalues)).real)[::-1]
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


def _lock_frequency(e: SpeedEigen, thr: float) -> float:
    lam = np.asarray(e.eigenvalues)
    grow = lam[lam.real > thr]
    return float(np.abs(grow[np.argmax(grow.real)].imag)) if grow.size else 0.0


def stability_reduced(
    system: PeriodicSystem,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    rpm_tol: float = 0.05,
    growth_tol: float | None = None,
    by_mode_ranges: bool = True,
    progress: Callable[[int], None] | None = None,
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
    **opts
        Options of :class:`ReducedSweep`.

    Returns
    -------
    StabilityResult
        ``info["reduction"]``: the reduction and its measured errors;
        ``info["refine_evaluations"]``: full-order evaluations of the edge search.
    """
    from rotorlab.solve.ranges import critical_speeds
    from rotorlab.solve.sweep import is_undamped

    w = _speeds(speeds_rad_s)
    sw = ReducedSweep(system, **opts)
    eigs = sw.grid(w, progress)
    g = np.array([e.max_growth for e in eigs])
    if growth_tol is None:
        m0 = np.real(system.M.terms[(0, 0)])
        k0 = np.real(system.K.terms[(0, 0)])
        top = float(
            np.sqrt(max(scipy.linalg.eigvalsh(0.5 * (k0 + k0.T), 0.5 * (m0 + m0.T))[-1], 0.0))
        )
        scale = max([top] + [float(np.max(np.abs(e.eigenvalues), initial=0.0)) for e in eigs])
        growth_tol = 1e-9 * max(scale, 1.0)
    thr = float(growth_tol)
    xtol = 0.1 * float(rpm_tol) * RPM_TO_RAD_S
    fn = _EdgeFunctions(sw, w, eigs, thr)
    undamped = is_undamped(system)
    unstable = g > thr
    edge_at: dict[int, float] = {}
    for i in range(w.size - 1):
        if unstable[i] == unstable[i + 1]:
            continue
        a, b = float(w[i]), float(w[i + 1])
        if undamped:
            inside = eigs[i + 1] if unstable[i + 1] else eigs[i]
            lock = _lock_frequency(fn.at(inside.omega), thr)
            f = lambda om, lock=lock: fn.collision(om, lock)  # noqa: E731
        else:
            f = fn.growth
        fa, fb = f(a), f(b)
        if fa * fb > 0:  # the refined values disagree with the grid's: keep the grid's bracket
            edge_at[i] = 0.5 * (a + b)
            continue
        edge_at[i] = float(scipy.optimize.brentq(f, a, b, xtol=xtol))
    ranges, open_ends = _ranges_from_mask(w, unstable, edge_at)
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
    by_mode = _mode_ranges(w, eigs, fn, thr, xtol, edge_at) if by_mode_ranges else []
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
            "refine_evaluations": fn.evaluations,
            "narrow_ranges_found": narrow,
            "tongues_found": 0,
            "harmonics": "auto",
            "reduction": summary,
        },
    )


def _ranges_from_mask(
    w: np.ndarray, mask: np.ndarray, edge_at: dict[int, float]
) -> tuple[list[tuple[float, float]], list[tuple[bool, bool]]]:
    ranges: list[tuple[float, float]] = []
    ends: list[tuple[bool, bool]] = []
    start = float(w[0]) if mask[0] else None
    open_lo = bool(mask[0])
    for i in range(w.size - 1):
        if mask[i] == mask[i + 1]:
            continue
        if mask[i + 1]:
            start, open_lo = edge_at[i], False
        else:
            ranges.append((start if start is not None else float(w[0]), edge_at[i]))
            ends.append((open_lo, False))
            start = None
    if start is not None:
        ranges.append((start, float(w[-1])))
        ends.append((open_lo, True))
    return ranges, ends


def _mode_ranges(
    w: np.ndarray,
    eigs: list[SpeedEigen],
    fn: _EdgeFunctions,
    thr: float,
    xtol: float,
    edge_at: dict[int, float],
) -> list[dict[str, Any]]:
    """Unstable ranges of each growing mode: growing eigenvalues chained from grid speed to
    grid speed (linear assignment on the extrapolated eigenvalue); where their number
    changes, the edge is the root of the k-th largest growth rate (the union's refined
    edge where a single growing mode appears or disappears)."""
    sets = []
    for e in eigs:
        f = _folded(np.asarray(e.eigenvalues))
        sets.append(f[f.real > thr])
    chains: list[dict[str, Any]] = []
    active: list[dict[str, Any]] = []
    for s_, cur in enumerate(sets):
        still: list[dict[str, Any]] = []
        used: set[int] = set()
        if active and cur.size:
            pred = []
            for ch in active:
                h = ch["hist"]
                slope = (h[-1] - h[-2]) / (w[s_ - 1] - w[s_ - 2]) if len(h) >= 2 else 0.0
                pred.append(h[-1] + slope * (w[s_] - w[s_ - 1]))
            cost = np.abs(np.asarray(pred)[:, None] - cur[None, :])
            rows, cols = scipy.optimize.linear_sum_assignment(cost)
            for r, c in zip(rows, cols, strict=True):
                active[r]["hist"].append(cur[c])
                active[r]["last"] = s_
                still.append(active[r])
                used.add(int(c))
        chains.extend(ch for ch in active if ch not in still)
        active = still
        active.extend(
            {"first": s_, "last": s_, "hist": [cur[c]]} for c in range(cur.size) if c not in used
        )
    chains.extend(active)
    roots: dict[int, list[float]] = {}

    def edges_in(i: int) -> list[float]:
        if i not in roots:
            n0, n1 = sets[i].size, sets[i + 1].size
            if i in edge_at and {n0, n1} == {0, 1}:
                roots[i] = [edge_at[i]]
                return roots[i]
            found = []
            for k in range(min(n0, n1), max(n0, n1)):
                try:
                    found.append(
                        float(
                            scipy.optimize.brentq(
                                fn.kth_growth, w[i], w[i + 1], args=(k,), xtol=xtol
                            )
                        )
                    )
                except ValueError:
                    found.append(float(0.5 * (w[i] + w[i + 1])))
            roots[i] = sorted(found)
        return roots[i]

    out = []
    for ch in chains:
        i0, i1 = ch["first"], ch["last"]
        lo = float(w[0]) if i0 == 0 else (edges_in(i0 - 1) or [0.5 * (w[i0 - 1] + w[i0])])[0]
        hi = float(w[-1]) if i1 == w.size - 1 else (edges_in(i1) or [0.5 * (w[i1] + w[i1 + 1])])[-1]
        out.append(
            {
                "range_rad_s": (float(lo), float(hi)),
                "open_ends": (i0 == 0, i1 == w.size - 1),
                "max_growth_1_per_s": float(max(np.real(ch["hist"]))),
            }
        )
    out.sort(key=lambda d: d["range_rad_s"])
    return out
