"""Modal reduction of periodic systems (Galerkin projection on low modes).

A finite-element rotor has many DOFs whose modes lie far above the speed range of
interest; Hill's matrix grows as ``2N(2U+1)`` and the Floquet propagator as ``2N``.
Projecting every coefficient matrix on the ``m`` lowest undamped modes of the
time-averaged, speed-independent part (``M_{0,0}``, symmetric part of ``K_{0,0}``)::

    q = V r,   M_r[p, k] = V^T M[p, k] V  (likewise C, K),   F_r[p, n] = V^T F[p, n]

keeps the periodic structure (the reduced system is again a :class:`PeriodicSystem`,
so every solver runs on it unchanged) while cutting the size to ``m``. The error is
that of modal truncation: small for eigenvalues well below the highest retained
mode; it is measured, not assumed (see ``benchmarks/bench_periodic_sweep.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap


@dataclass(frozen=True)
class Reduction:
    """A reduced system and the basis that maps it back.

    Attributes
    ----------
    system
        The reduced :class:`PeriodicSystem` (DOFs are modal coordinates ``mode1 ...``).
    basis
        ``(ndof, m)`` real basis ``V`` (mass-normalised), ``q = V r``.
    frequencies_rad_s
        Undamped natural frequencies of the retained modes [rad/s].
    """

    system: PeriodicSystem
    basis: np.ndarray
    frequencies_rad_s: np.ndarray

    def expand(self, r: np.ndarray) -> np.ndarray:
        """Full DOF vectors/mode shapes ``V r`` from reduced ones."""
        return self.basis @ r


def modal_basis(system: PeriodicSystem, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n_modes`` lowest undamped modes of the averaged, speed-independent part.

    Parameters
    ----------
    system
        Full system.
    n_modes
        Number of modes to keep (``1 <= n_modes <= ndof``).

    Returns
    -------
    basis, frequencies
        ``(ndof, n_modes)`` mass-normalised modes and their frequencies [rad/s].
    """
    n = system.ndof
    if not 1 <= n_modes <= n:
        raise SolverError(
            f"n_modes must be between 1 and {n}, got {n_modes}", key=system.name or None
        )
    m0 = np.real(system.M.terms.get((0, 0), np.zeros((n, n))))
    k0 = np.real(system.K.terms.get((0, 0), np.zeros((n, n))))
    m0 = 0.5 * (m0 + m0.T)
    k0 = 0.5 * (k0 + k0.T)
    w2, v = sla.eigh(k0, m0, subset_by_index=[0, n_modes - 1])
    return v, np.sqrt(np.clip(w2, 0.0, None))


def _project(pm: PeriodicMatrix, v: np.ndarray) -> PeriodicMatrix:
    return PeriodicMatrix(v.shape[1], {key: v.T @ a @ v for key, a in pm.terms.items()})


def reduce_system(system: PeriodicSystem, n_modes: int) -> Reduction:
    """Galerkin projection of ``system`` on its ``n_modes`` lowest averaged modes.

    Parameters
    ----------
    system
        Full periodic system (either frame).
    n_modes
        Number of retained modes.

    Returns
    -------
    Reduction
    """
    v, w = modal_basis(system, n_modes)
    loads = {
        name: PeriodicForce(n_modes, {key: v.T @ f for key, f in load.terms.items()})
        for name, load in system.loads.items()
    }
    probes = tuple(
        ProbeMap(p.name, p.direction_deg, p.axial_position_m, p.row_a @ v, p.row_b @ v)
        for p in system.probes
    )
    reduced = PeriodicSystem(
        system.frame,
        _project(system.M, v),
        _project(system.C, v),
        _project(system.K, v),
        loads=loads,
        probes=probes,
        dof_labels=tuple(f"mode{i + 1}" for i in range(n_modes)),
        rotation_sign=system.rotation_sign,
        name=f"{system.name} (reduced to {n_modes} modes)"
        if system.name
        else f"reduced to {n_modes} modes",
    )
    return Reduction(system=reduced, basis=v, frequencies_rad_s=w)


_CACHE: list[tuple[PeriodicSystem, int, Reduction]] = []


def cached_reduction(system: PeriodicSystem, n_modes: int) -> Reduction:
    """:func:`reduce_system` remembered for the last few systems (sweeps call it per speed)."""
    for sys_, m, red in _CACHE:
        if sys_ is system and m == n_modes:
            return red
    red = reduce_system(system, n_modes)
    _CACHE.append((system, n_modes, red))
    del _CACHE[:-4]
    return red
