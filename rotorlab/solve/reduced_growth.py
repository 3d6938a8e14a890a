"""Grid speeds of a conservative system's reduced stability sweep: eigenvalues only where
nothing grows.

At a grid speed the stability sweep needs the largest growth rate of the watched basic
eigenvalues (the copies whose eigenvector lives in harmonic block u = 0, below the
cutoff) only to compare it with the threshold. The basic eigenvalues are a subset of the
reduced Hill matrix's whole spectrum, so when *every* eigenvalue of it has
``|Re| <= thr`` the speed is stable by the selection's own criterion, whichever copies
it would select: the eigenvectors (about 40 % of the reduced eigenproblem's cost) are not
needed. Only where some eigenvalue grows does the speed fall back to the reduced solve
with eigenvectors (:meth:`rotorlab.solve.reduced_hill.ReducedHill.eigen`), which selects
the basic copies as before.

A conservative (Hamiltonian) system's stable exponents are imaginary (their computed
real parts are round-off), so the value reported at such a speed, the largest ``|Re|``
of the eigenvalues below the cutoff, is round-off too, like the basic copies' value it
bounds. Damped systems are not treated this way: their growth rates are negative and
different for each mode, and the basic copies' largest one is reported (and searched
for narrow ranges at local maxima), so it needs the selection.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.solve.reduced_hill import ReducedHill
from rotorlab.solve.speed_results import SpeedEigen


class GrowthOnlyHill:
    """A :class:`ReducedHill` whose unchecked, unrefined solves are eigenvalue-only where
    no eigenvalue of the reduced Hill matrix grows (module docstring).

    Every other attribute and method is the wrapped solver's; the truncation checks and
    every refined solve are its own. Use it as the ``solver`` of a
    :class:`rotorlab.solve.reduced_sweep.ReducedSweep` of a conservative system.

    Parameters
    ----------
    solver
        The reduced solver of a conservative system (``solver.hamiltonian``).
    threshold
        Growth rate [1/s] at or below which a speed is stable; it must not exceed the
        threshold the results are judged with (e.g. ``1e-9`` times the full model's
        highest natural frequency, the lower bound of the default).
    """

    def __init__(self, solver: ReducedHill, threshold: float) -> None:
        self.solver = solver
        self.threshold = float(threshold)
        self.growth_only = 0  # speeds solved without eigenvectors
        self.with_vectors = 0  # unchecked speeds solved with eigenvectors
        self._grew = False

    def __getattr__(self, name: str) -> Any:
        return getattr(self.solver, name)

    def eigen_converged(
        self,
        omega: float,
        start: int,
        *,
        tol: float,
        u_max: int,
        check: bool = True,
        refine: bool = False,
        **options: Any,
    ) -> tuple[SpeedEigen, int]:
        """:meth:`ReducedHill.eigen_converged` (``options`` passed on); unchecked and
        unrefined, the speed is solved for eigenvalues only unless one of them grows (or
        one grew at the previous such speed: then the eigenvectors are computed at once).

        Where a check had to raise U above ``start``, the U returned for the next speed is
        not below the one used (the solver steps down by one when the raised U passed by a
        factor 100; at the next speed ``start`` would fail again, and every speed would
        be a check speed).
        """
        if check or refine or self._grew:
            e, U = self.solver.eigen_converged(
                omega, start, tol=tol, u_max=u_max, check=check, refine=refine, **options
            )
            used = int(e.info["harmonics"])
            if check and used > int(min(max(start, 1), u_max)):
                U = max(U, used)
            if not (check or refine):
                self.with_vectors += 1
            self._grew = bool(e.max_growth > self.threshold)
            return e, U
        U = int(min(max(start, 1), u_max))
        lam, _ = self.solver.reduced_spectrum(float(omega), U, vectors=False)
        if lam.size and float(np.max(np.abs(lam.real))) > self.threshold:
            self._grew = True
            return self.eigen_converged(
                omega, start, tol=tol, u_max=u_max, check=check, refine=refine, **options
            )
        self.growth_only += 1
        watched = lam[np.abs(lam) <= self.solver.cutoff_rad_s]
        g = float(np.max(np.abs(watched.real))) if watched.size else -np.inf
        info = {
            "harmonics": U,
            "growth_only": True,
            "reduction_error": 0.0,
            "refine_residual": 0.0,
            "refined": False,
            "continued": False,
            "converged": None,
            "convergence_error": None,
            "n_coordinates": int(self.solver.reduction.system.ndof),
            "cutoff_rad_s": self.solver.cutoff_rad_s,
        }
        # no eigenvalues: which copies are basic is not known here (nothing grows, so
        # the per-mode ranges and edges need none of them)
        return (
            SpeedEigen(
                omega=float(omega),
                eigenvalues=np.zeros(0, dtype=complex),
                max_growth=g,
                method="hill-reduced",
                info=info,
            ),
            U,
        )
