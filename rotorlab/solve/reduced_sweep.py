"""Fast Campbell sweeps of periodic FE rotors (reduced model, full-order values).

Per speed (:class:`rotorlab.solve.reduced_hill.ReducedHill`): the reduced Hill problem
finds the basic eigenvalues below the watched cutoff, each is refined on the full
model's Hill operator at the same truncation U (residual inverse iteration: a banded
LU per eigenvalue instead of the dense full-order eigenproblem), and U is controlled by
a full-order check (the refined eigenpairs refined again at U + 1) every
``check_every`` speeds. The values are those of the full-order Hill method at that U;
the reduction's own error (the refinement's correction) and what is left after the
refinement are reported in ``info["reduction"]``.

Stability (edges as roots of full-order functions) is in
:mod:`rotorlab.solve.reduced_stability`; docs/reduced-sweep.md describes both. The
sweep runs serially (U is continued from speed to speed); an executor given to the
public sweeps is not used by it.

:func:`reduced_pays` says when this path is the default of
:func:`rotorlab.solve.campbell`, :func:`rotorlab.solve.stability` and (for its
stability flags) :func:`rotorlab.solve.response_sweep`.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.grid import speed_grid
from rotorlab.solve.reduced_hill import DEFAULT_MODES, ReducedHill
from rotorlab.solve.reduced_truncation import (
    BOUNDARY_LIMIT,
    class_distance,
    class_gaps,
    converge_modes,
    harmonics_guess,
    nearest_limits,
    selection_harmonics,
)
from rotorlab.solve.results import CampbellResult
from rotorlab.solve.speed_results import SpeedEigen
from rotorlab.units import RAD_S_TO_RPM

#: smallest model (DOFs) for which the reduced path is the default
MIN_DOF = 20
#: smallest grid (speeds) for which the reduced path is the default
MIN_SPEEDS = 10
#: default relative tolerance of the truncation check (as the full path's Hill)
DEFAULT_TOL = 1e-6
#: default largest U
DEFAULT_U_MAX = 10
#: default relative tolerance of the per-eigenvalue truncation (Campbell): a tenth of the
#: 1e-4 to which frequencies are wanted
DEFAULT_MODE_TOL = 1e-5
#: full-order truncation check every this many speeds (and wherever U changed)
CHECK_EVERY = 8
#: options of the full path the reduced path understands (others: full path)
_KNOWN = {
    "tol",
    "u_max",
    "n_modes",
    "cutoff_rad_s",
    "check_every",
    "start_harmonics",
    "continuation",
    "mode_truncation",
    "mode_tol",
}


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


def _standstill(solver: ReducedHill) -> SpeedEigen:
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
    """A reduced sweep over a speed grid (U continued from speed to speed).

    Parameters
    ----------
    system
        Periodic fixed-frame system.
    n_modes, cutoff_rad_s
        Retained averaged modes and watched range (:meth:`ReducedHill.build`).
    tol, u_max
        Truncation check tolerance (relative) and the largest U.
    check_every
        Full-order truncation check every this many speeds (and where U changed).
    start_harmonics
        U tried at the first speed (default 2).
    continuation
        When every speed is refined (Campbell): between the truncation-check speeds,
        start the full-order refinement from the
        previous speed's refined eigenpairs (extrapolated) instead of solving the reduced
        problem (:meth:`ReducedHill.continued`; it falls back to the reduced solve where
        the set of eigenvalues could change). At the next reduced solve the continuation
        is compared with it; if the sets differ, the continued speeds since the last
        reduced solve are solved again by the reduced model.
    mode_truncation
        When every speed is refined (Campbell): each eigenvalue at its own truncation
        (:func:`rotorlab.solve.reduced_truncation.converge_modes`: its eigenvector's
        outermost harmonic blocks hold at most ``BOUNDARY_LIMIT`` of its energy, and at
        the check speeds it changes by at most ``tol`` from ``U_m`` to ``U_m + 1``);
        eigenvalues not converged by ``u_max`` are not reported. False: every eigenvalue
        at the speed's U (converged inside the harmonic window only, like the full path).
    mode_tol
        Largest relative change from ``U_m`` to ``U_m + 1`` of an eigenvalue at the check
        speeds (per-eigenvalue truncation; default 1e-5, a tenth of the 1e-4 to which
        the frequencies are wanted).
    """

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
        continuation: bool = True,
        mode_truncation: bool = True,
        mode_tol: float = DEFAULT_MODE_TOL,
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
        self.continuation = bool(continuation)
        self.mode_truncation = bool(mode_truncation)
        self.mode_tol = float(mode_tol)
        self.per_mode = False  # set by grid(): per-eigenvalue truncation in this run
        self.unconverged: list[float] = []
        self.recomputed = 0

    def _continue(self, om: float, U: int, out: list[SpeedEigen]) -> SpeedEigen | None:
        """The previous speed's refined eigenpairs continued to ``om`` (None: not safe)."""
        prev = out[-1]
        if not prev.info.get("refined") or prev.omega == 0.0:
            return None
        before = out[-2] if len(out) > 1 and out[-2].info.get("refined") else None
        limit = BOUNDARY_LIMIT if self.per_mode else None
        return self.solver.continued(
            om, U, prev, before, boundary_limit=limit, by_exponent=self.per_mode
        )

    def _same_set(self, e: SpeedEigen, out: list[SpeedEigen]) -> bool:
        """Per-eigenvalue truncation only: whether the continued set, carried on to the
        speed of the reduced solve ``e``, holds the same exponents as ``e`` (one to one,
        modulo ``j 2 Omega`` and conjugation, to 10 ``tol``: both are converged full-order
        values) -- where the extrapolation of :meth:`_agrees` was not close enough
        (veering modes)."""
        if not self.per_mode or not out or not out[-1].info.get("continued"):
            return False
        c = self._continue(float(e.omega), selection_harmonics(out[-1]), out)
        a = np.asarray(e.eigenvalues, dtype=complex)
        if c is None or np.size(c.eigenvalues) != a.size:
            return False
        if a.size == 0:
            return True
        d = class_distance(np.asarray(c.eigenvalues)[:, None], a[None, :], float(e.omega))
        match = np.argmin(d, axis=1)
        ok = d[np.arange(a.size), match] <= 10.0 * self.tol * np.abs(a[match])
        return bool(np.unique(match).size == a.size and np.all(ok))

    def _solve(
        self, om: float, U: int, *, check: bool, refine: bool, prev: SpeedEigen | None
    ) -> tuple[SpeedEigen, int]:
        """The reduced solve at ``om`` (:meth:`ReducedHill.eigen_converged`), then, with
        per-eigenvalue truncation, each eigenvalue at its own converged truncation."""
        checked: list = []
        # the per-eigenvalue options only with per-eigenvalue truncation (a wrapped solver
        # of the stability sweep sees the plain call)
        extra = (
            {"guess": harmonics_guess(prev, U, u_max=self.u_max), "checked": checked}
            if self.per_mode
            else {}
        )
        e, nxt = self.solver.eigen_converged(
            om, U, tol=self.tol, u_max=self.u_max, check=check, refine=refine, **extra
        )
        if self.per_mode:
            e = converge_modes(
                self.solver,
                e,
                tol=self.mode_tol,
                u_max=self.u_max,
                measure=check,
                checked=checked,
                limits=nearest_limits(prev, e.eigenvalues),
            )
        return e, nxt

    def _agrees(self, om: float, e: SpeedEigen, out: list[SpeedEigen]) -> bool:
        """Whether the reduced solve ``e`` at ``om`` selected the set the continuation
        carried: as many eigenvalues, each within 30 % of the distance to the nearest
        other one (and of ``2 Omega``) of one of the previous speeds' values extrapolated
        to ``om`` (one to one; the truncation U may have changed at ``e``). With
        per-eigenvalue truncation the sets hold one value per exponent and the distances
        are taken modulo ``j 2 Omega`` and conjugation."""
        prev = out[-1]
        a = np.asarray(prev.eigenvalues, dtype=complex)
        b = np.asarray(e.eigenvalues, dtype=complex)
        if a.size != b.size:
            return False
        if a.size == 0:
            return True
        if len(out) > 1 and np.size(out[-2].eigenvalues) == a.size and out[-2].omega != prev.omega:
            lb = np.asarray(out[-2].eigenvalues)
            near = np.argmin(np.abs(a[:, None] - lb[None, :]), axis=1)
            if np.unique(near).size == a.size:
                a = a + (a - lb[near]) * (om - prev.omega) / (prev.omega - out[-2].omega)
        if self.per_mode:  # one value per exponent, any harmonic copy
            d = class_distance(a[:, None], b[None, :], om)
            spacing = class_gaps(a, om, own=False)
        else:
            d = np.abs(a[:, None] - b[None, :])
            spacing = np.min(
                np.abs(a[:, None] - a[None, :]) + np.diag(np.full(a.size, np.inf)), axis=1
            )
        match = np.argmin(d, axis=1)
        if np.unique(match).size != a.size:
            return False
        room = 0.3 * np.minimum(spacing, 2.0 * om)
        return bool(np.all(d[np.arange(a.size), match] <= room))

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
        full model too (else they keep the reduced model's values), and with
        ``continuation`` those whose set of eigenvalues cannot change are continued from
        the previous speed (:meth:`ReducedHill.continued`) instead of solved by the
        reduced model.
        """
        out: list[SpeedEigen] = []
        U, last_check = self.start, -self.check_every
        since: list[int] = []  # continued speeds since the last reduced solve
        # continuation only where every speed is refined anyway (a refinement costs
        # about as much as the reduced solve it saves when the values are not needed)
        cont = self.continuation and refine_all
        refine = refine_all
        self.per_mode = self.mode_truncation and refine_all
        for i, om in enumerate(w):
            if om == 0.0:
                out.append(_standstill(self.solver))
                since = []
                if progress is not None:
                    progress(1)
                continue
            prev = out[-1] if out else None
            check = i - last_check >= self.check_every or U != (
                selection_harmonics(prev) if prev else None
            )
            e = None
            if cont and not check and prev is not None:
                e = self._continue(float(om), U, out)
            if e is not None:
                e.info["converged"], e.info["convergence_error"] = None, None
                since.append(i)
            else:
                e, U = self._solve(float(om), U, check=check, refine=refine, prev=prev)
                if check:
                    last_check = i
                    if not e.info["converged"]:
                        self.unconverged.append(float(om))
                if since and not self._agrees(float(om), e, out) and not self._same_set(e, out):
                    # the reduced solve selected another set than the continuation carried:
                    # the continued speeds since the last reduced solve are solved again
                    for j in since:
                        Uj = selection_harmonics(out[j])
                        out[j], _ = self._solve(
                            float(w[j]), Uj, check=False, refine=refine, prev=out[j - 1]
                        )
                    self.recomputed += len(since)
                since = []
            out.append(e)
            if progress is not None:
                progress(1)
        self._warn()
        self._warn_unreported(out)
        return out

    def _warn_unreported(self, out: list[SpeedEigen]) -> None:
        """A warning naming the speeds where eigenvalues were not reported (their Hill
        truncation was not converged by ``u_max``)."""
        where = [e for e in out if e.info.get("unconverged_eigenvalues")]
        if not where:
            return
        n = sum(len(e.info["unconverged_eigenvalues"]) for e in where)
        shown = ", ".join(f"{e.omega * RAD_S_TO_RPM:.1f}" for e in where[:5])
        warnings.warn(
            ConvergenceWarning(
                f"{n} eigenvalues at {len(where)} speeds ({shown}{' ...' if len(where) > 5 else ''}"
                f" rpm) not reported: their Hill truncation is not converged by U={self.u_max} "
                "(the API's u_max option raises it; --method floquet has no truncation)",
                what=f"eigenvalues not reported: Hill truncation not converged by U={self.u_max}",
                speed_rad_s=where[0].omega,
            ),
            stacklevel=3,
        )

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

    def summary(self, eigs: list[SpeedEigen]) -> dict[str, Any]:
        """The reduction and its measured errors (``info["reduction"]`` of the results)."""
        red = self.solver.reduction
        ce = [e.info.get("convergence_error") for e in eigs]
        ce = [c for c in ce if c is not None]
        mc = [e.info["mode_truncation_change"] for e in eigs if "mode_truncation_change" in e.info]
        return {
            "n_modes": int(min(red.system.ndof, len(red.frequencies_rad_s))),
            "coordinates": int(red.system.ndof),
            "full_dof": int(self.system.ndof),
            "cutoff_rad_s": float(self.solver.cutoff_rad_s),
            "max_reduction_error": float(max(e.info["reduction_error"] for e in eigs)),
            "max_refine_residual": float(max(e.info["refine_residual"] for e in eigs)),
            "refined_speeds": int(sum(1 for e in eigs if e.info.get("refined"))),
            "continued_speeds": int(sum(1 for e in eigs if e.info.get("continued"))),
            "recomputed_speeds": int(self.recomputed),
            "max_truncation_change": float(max(ce)) if ce else None,
            "max_mode_truncation_change": float(max(mc)) if mc else None,
            "unreported_eigenvalues": int(
                sum(len(e.info.get("unconverged_eigenvalues", [])) for e in eigs)
            ),
            "unreported_speeds": int(sum(1 for e in eigs if e.info.get("unconverged_eigenvalues"))),
            "truncation_checks": len(ce),
            "per_speed_reduction_error": [
                float(e.info["reduction_error"]) if e.info.get("refined") else None for e in eigs
            ],
            "basis": (
                (
                    "values are full-order Hill eigenvalues, each at its own Hill truncation "
                    "(its eigenvector's outermost harmonic blocks hold <= "
                    f"{BOUNDARY_LIMIT:.0e} of its energy; unreported_eigenvalues: not "
                    f"converged by U={self.u_max}): "
                    if self.per_mode
                    else "values are full-order Hill eigenvalues at the U of each speed: "
                )
                + "the reduced "
                "model's eigenpairs refined on the full model; max_reduction_error is the "
                "reduced model's own relative error (removed by the refinement), "
                "max_refine_residual the last relative refinement step (what is left); "
                f"only eigenvalues with |lambda| <= {self.solver.cutoff_rad_s:.4g} rad/s are computed"
            ),
        }


def _clean(info: dict[str, Any]) -> dict[str, Any]:
    drop = (
        "harmonic_energy",
        "dominant_modes",
        "blocks",
        "reduced_eigenvalues",
        "cutoff_margin",
        "boundary_share",
    )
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
    from rotorlab.solve.constant import whirl_labels
    from rotorlab.solve.lines import campbell_lines

    w = speed_grid(speeds_rad_s)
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
