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

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.speed_results import SpeedEigen
from rotorlab.units import RAD_S_TO_RPM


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


def modal_basis(
    system: PeriodicSystem, n_modes: int, *, attachments: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Lowest undamped modes of the averaged part, optionally with attachment modes.

    Attachment (static) modes ``K0^-1 u`` for the column space ``u`` of the constant
    damping matrix and of the skew part of the constant stiffness (bearing damping and
    cross-coupling, concentrated at few DOFs) restore the local flexibility that modal
    truncation loses where large bearing forces act. The combined basis is
    re-orthogonalised into mass-normalised Ritz vectors.

    Parameters
    ----------
    system
        Full system.
    n_modes
        Number of modes (``1 <= n_modes <= ndof``).
    attachments
        Add the attachment modes (default True).

    Returns
    -------
    basis, frequencies
        ``(ndof, m)`` mass-normalised Ritz vectors (``m >= n_modes``) and their
        frequencies [rad/s].
    """
    n = system.ndof
    if not 1 <= n_modes <= n:
        raise SolverError(
            f"n_modes must be between 1 and {n}, got {n_modes}", key=system.name or None
        )
    m0 = np.real(system.M.terms.get((0, 0), np.zeros((n, n))))
    k0 = np.real(system.K.terms.get((0, 0), np.zeros((n, n))))
    c0 = np.real(system.C.terms.get((0, 0), np.zeros((n, n))))
    m0 = 0.5 * (m0 + m0.T)
    ks = 0.5 * (k0 + k0.T)
    w2, v = sla.eigh(ks, m0, subset_by_index=[0, n_modes - 1])
    if attachments and n_modes < n:
        cols = []
        scale = float(np.max(np.abs(k0)))
        for a, ref in ((c0, float(np.max(np.abs(c0)))), (k0 - k0.T, scale)):
            # only a genuine damping / cross-coupling part (not round-off asymmetry)
            if ref > 0 and float(np.max(np.abs(a))) > 1e-9 * max(ref, scale * 1e-12):
                u, sv, _ = np.linalg.svd(a)
                cols.append(u[:, sv > 1e-8 * sv[0]])
        if cols:
            u = np.hstack(cols)
            w = np.linalg.solve(ks, u)
            basis = np.hstack([v, w])
            q, r = np.linalg.qr(basis)
            q = q[:, np.abs(np.diag(r)) > 1e-10 * np.max(np.abs(np.diag(r)))]
            w2, y = sla.eigh(q.T @ ks @ q, q.T @ m0 @ q)
            v = q @ y
    return v, np.sqrt(np.clip(w2, 0.0, None))


def _project(pm: PeriodicMatrix, v: np.ndarray) -> PeriodicMatrix:
    return PeriodicMatrix(v.shape[1], {key: v.T @ a @ v for key, a in pm.terms.items()})


def reduce_system(system: PeriodicSystem, n_modes: int, *, attachments: bool = True) -> Reduction:
    """Galerkin projection of ``system`` on its ``n_modes`` lowest averaged modes.

    Parameters
    ----------
    system
        Full periodic system (either frame).
    n_modes
        Number of retained modes.
    attachments
        Add attachment modes of the bearing damping / cross-coupling (see :func:`modal_basis`).

    Returns
    -------
    Reduction
    """
    v, w = modal_basis(system, n_modes, attachments=attachments)
    m = v.shape[1]
    loads = {
        name: PeriodicForce(m, {key: v.T @ f for key, f in load.terms.items()})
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
        dof_labels=tuple(f"mode{i + 1}" for i in range(m)),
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


def _real_form_basis(n2: int, U: int) -> np.ndarray:
    """Unitary ``Q`` with ``Q^H A Q`` real for a real system's Hill matrix ``A``."""
    nb = 2 * U + 1
    Q = np.zeros((n2 * nb, n2 * nb), dtype=complex)
    eye = np.eye(n2) / np.sqrt(2.0)
    for i in range(nb):
        a = slice(i * n2, (i + 1) * n2)
        if i == U:
            Q[a, a] = np.eye(n2)
        elif i < U:
            b = slice((nb - 1 - i) * n2, (nb - i) * n2)
            Q[a, a], Q[b, a] = eye, eye
            Q[a, b], Q[b, b] = 1j * eye, -1j * eye
    return Q


def eigen_reduced_hill(
    system: PeriodicSystem,
    omega: float,
    *,
    n_modes: int = 16,
    harmonics: int | str = "auto",
    tol: float = 1e-6,
    u_max: int = 8,
    cutoff_rad_s: float | None = None,
    previous: SpeedEigen | None = None,
    selection: str = "dominant",
    real_form: bool = True,
    **_ignored: Any,
) -> SpeedEigen:
    """Hill's method on the modally reduced system, in standard eigenvalue form.

    The Hill matrices come from :func:`rotorlab.solve.hill_eigenproblem.hill_eigenproblem`
    on the reduced system; a periodic mass matrix (rotary inertia of a non-circular
    shaft in the fixed frame) gives a generalised problem ``A X = lambda P X`` that is
    turned into the standard one ``P^-1 A`` (``P`` is block Toeplitz of ``[[I, 0],
    [0, M_k]]``, well conditioned) -- several times faster than the QZ algorithm.
    Basic eigenvalues are the copies whose eigenvector has its largest displacement
    energy in the harmonic block u = 0 (``selection="dominant"``, vectorised; robust for
    the heavily overdamped bearing modes of FE rotors, whose copies cluster), or those
    of :func:`rotorlab.solve.hill_eigenproblem.select_basic` (``selection="select_basic"``).

    Parameters
    ----------
    system
        Full periodic system.
    omega
        Shaft speed [rad/s].
    n_modes
        Retained averaged modes (:func:`reduce_system`, cached per system).
    harmonics
        Hill truncation U, or ``"auto"``: raised from 1 until the basic eigenvalues with
        ``|lambda| <= cutoff_rad_s`` change by less than ``tol`` relative (each to its own modulus,
        at least ``Omega``) from U to U + 1.
    tol, u_max
        Convergence tolerance and the largest U tried (a :class:`ConvergenceWarning` when
        not reached).
    cutoff_rad_s
        Frequency range the convergence test watches [rad/s]; default: half the
        ``n_modes``-th Ritz frequency (modes near the truncation are not accurate anyway).
    previous
        Result at a nearby speed (continuity hint for ``selection="select_basic"``).
    selection
        ``"dominant"`` or ``"select_basic"``.
    real_form
        Solve the similar *real* matrix ``Q^H A Q`` (``Q`` pairs the harmonic blocks
        ``u`` and ``-u`` into cosine/sine parts; exact for real systems, whose Hill
        matrix satisfies ``conj(A) = Pi A Pi`` with ``Pi`` the block flip): LAPACK's
        real eig is ~2.5x faster than the complex one.

    Returns
    -------
    SpeedEigen
        Fixed-frame basic eigenvalues (``modes`` None), ``info`` with ``harmonics``,
        ``converged``, ``n_modes``, ``cutoff_rad_s``.
    """
    from rotorlab.solve.hill_eigenproblem import hill_eigenproblem, select_basic

    red = cached_reduction(system, n_modes)
    rs = red.system
    n = rs.ndof
    wk = np.sort(red.frequencies_rad_s)
    cutoff = (
        0.5 * float(wk[min(n_modes, wk.size) - 1]) if cutoff_rad_s is None else float(cutoff_rad_s)
    )
    shift = 1j * rs.rotation_sign * omega if rs.frame == "rotating" else 0.0
    prev = None if previous is None else np.asarray(previous.eigenvalues) - shift

    def solve(U: int) -> np.ndarray:
        A, B = hill_eigenproblem(rs, omega, U)
        if B is not None:
            A = np.linalg.solve(B, A)
        if real_form:
            Q = _real_form_basis(2 * n, U)
            lam, w = np.linalg.eig((np.conj(Q.T) @ A @ Q).real)
            vec = Q @ w
        else:
            lam, vec = np.linalg.eig(A)
        if selection == "select_basic":
            idx, sh = select_basic(lam, vec, n, U, omega, previous=prev)
            return lam[idx] + 2j * omega * sh
        # dominant harmonic block: the copy whose eigenvector lives in u = 0; inside a
        # parametric instability the exponent locks to Im = Omega (mod 2 Omega) and two
        # copies share the energy equally: both are kept (a tie within 10 %)
        e = np.sum(np.abs(vec.reshape(2 * U + 1, 2 * n, -1)[:, :n, :]) ** 2, axis=1)
        return lam[e[U] >= 0.9 * np.max(e, axis=0)]

    def watched_error(a: np.ndarray, b: np.ndarray) -> float:
        sel = np.abs(a) <= cutoff
        if not np.any(sel):
            return 0.0
        d = np.abs(a[sel][:, None] - b[None, :])
        return float(np.max(np.min(d, axis=1) / np.maximum(np.abs(a[sel]), omega)))

    converged, err = True, 0.0
    if harmonics == "auto":
        U = max(1, int(previous.info.get("harmonics", 2)) - 1) if previous is not None else 1
        basic = solve(U)
        converged = False
        while U < u_max:
            nxt = solve(U + 1)
            err = watched_error(nxt, basic)
            basic, U = nxt, U + 1
            if err <= tol:
                converged = True
                break
        if not converged:
            warnings.warn(
                ConvergenceWarning(
                    f"reduced Hill not converged at U={U} (change {err:.2e} > {tol:.1e}) at omega={omega:.6g} rad/s ({omega * RAD_S_TO_RPM:.3f} rpm)",
                    what=f"reduced Hill not converged (change > {tol:.1e} at U={U})",
                    speed_rad_s=omega,
                ),
                stacklevel=2,
            )
    else:
        U = int(harmonics)
        basic = solve(U)
    basic = basic + shift
    order = np.lexsort((basic.real, np.abs(basic.imag)))
    basic = basic[order]
    return SpeedEigen(
        omega=float(omega),
        eigenvalues=basic,
        max_growth=float(np.max(basic.real)),
        method="hill-reduced",
        info={
            "harmonics": U,
            "converged": converged,
            "convergence_error": err,
            "n_modes": n_modes,
            "cutoff_rad_s": cutoff,
        },
    )
