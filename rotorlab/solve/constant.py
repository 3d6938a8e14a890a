"""Constant-coefficient eigenproblem (method ``"constant"``).

For a :class:`~rotorlab.model.system.PeriodicSystem` whose matrices have no
``exp(j k 2 Omega t)`` parts (circular rotor in the fixed frame, or a
non-circular rotor on rigid/isotropic bearings in the rotating frame), the free
vibrations ``q = phi exp(lambda t)`` solve the first-order generalized problem::

    [[I, 0], [0, M]] x' = [[0, I], [-K, -C]] x,   x = [q, q']

solved with :func:`scipy.linalg.eig` (as the standard problem with ``M^-1`` when
``M`` is positive definite: LAPACK then balances the matrix, which keeps the real
parts of undamped spectra at round-off level).

Reporting in the fixed frame
----------------------------
In the rotating frame a mode ``q(t) = phi exp(lambda t) + c.c.`` has, with
``a``/``b`` the eta/zeta rows of the lateral DOFs, ``w = eta + j zeta =
F exp(lambda t) + conj(B) exp(conj(lambda) t)`` where ``F = a.phi + j b.phi`` and
``B = a.phi - j b.phi``. The frame relation ``y + j z = exp(j s Omega t) w``
(s = ``rotation_sign``) gives the fixed-frame complex coordinate::

    y + j z = F exp((lambda + j s Omega) t) + conj(B) exp((conj(lambda) + j s Omega) t)

so a rotating-frame eigenvalue ``lambda`` is seen in the fixed frame at
``lambda + j s Omega`` with weight ``|F|`` and (for the real motion) at
``lambda - j s Omega`` with weight ``|B|`` (thesis eq. 4.6 is the first for
``s = +1``). The *basic* fixed-frame eigenvalue reported is the dominant one
(``|F| >= |B|``: ``lambda + j s Omega``, else ``lambda - j s Omega``); the other is
returned in ``SpeedEigen.redundant``. For the conjugate pair ``(conj(lambda),
conj(phi))`` the rule gives the conjugate value, so the reported set stays
closed under conjugation. Real rotating-frame eigenvalues (``|F| = |B|``, the
mode locked to the shaft: a forward whirl at exactly ``Omega`` in the fixed
frame) are split half to ``+ j Omega`` and half to ``- j Omega`` (the larger half of
the real parts to ``+ j Omega``), for the same reason.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.speed_results import SpeedEigen

_KNOWN_OPTIONS = {"harmonics", "tie_tol"}


def constant_matrices(
    system: PeriodicSystem, omega: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real ``(M, C, K)`` of a constant-coefficient system at speed ``omega`` [rad/s].

    Raises
    ------
    SolverError
        If the system has periodic (k != 0) coefficient parts.
    """
    if system.is_periodic:
        raise SolverError(
            f"method 'constant' needs constant coefficients, but the {system.frame}-frame system "
            f"of {system.name or 'the model'} has harmonics up to k = {system.max_harmonic} of 2*Omega; "
            "use method 'hill' or 'floquet' (or 'auto')",
            key="method",
        )
    M, C, K = (np.real(h[0]).astype(float) for h in system.matrices(float(omega)))
    return M, C, K


def energy_stable(M: np.ndarray, C: np.ndarray, K: np.ndarray, *, rtol: float = 1e-12) -> bool:
    """Whether ``M q'' + C q' + K q = 0`` provably has no growing solution (no eigen solve).

    True when ``M`` and ``K`` are symmetric positive definite and the symmetric
    (dissipative) part of ``C`` is positive semi-definite; the skew part of ``C``
    (gyroscopic, Coriolis) may be anything. Then the energy
    ``E = q'^T M q' / 2 + q^T K q / 2`` is positive definite and
    ``dE/dt = -q'^T ((C + C^T) / 2) q' <= 0`` (Lyapunov; Kelvin-Tait-Chetaev), so every
    eigenvalue has ``Re(lambda) <= 0``. False says nothing (a circulatory, i.e. skew,
    part of ``K`` or an indefinite ``K`` as in the rotating frame above a critical
    speed): solve the eigenproblem.

    Parameters
    ----------
    M, C, K
        Real (n, n) mass, velocity and stiffness matrices.
    rtol
        Asymmetry of ``M`` and ``K`` and negative damping up to ``rtol`` times the
        matrix's largest entry count as round-off. A perturbation of that relative
        size moves the real parts by about ``rtol * |lambda|``, three orders below the
        ``1e-9 * max |lambda|`` growth threshold of the sweeps.
    """

    def spd(a: np.ndarray) -> bool:
        scale = float(np.max(np.abs(a), initial=0.0))
        if scale == 0.0 or float(np.max(np.abs(a - a.T))) > rtol * scale:
            return False
        try:
            scipy.linalg.cho_factor(0.5 * (a + a.T), check_finite=False)
        except (scipy.linalg.LinAlgError, ValueError):
            return False
        return True

    if not (spd(M) and spd(K)):
        return False
    d = np.linalg.eigvalsh(0.5 * (C + C.T))
    return bool(d.size == 0 or d[0] >= -rtol * max(float(np.max(np.abs(d))), 1e-300))


def energy_stable_speeds(system: PeriodicSystem, speeds_rad_s: np.ndarray) -> np.ndarray:
    """:func:`energy_stable` at every speed of a constant-coefficient system (False: unproved).

    When mass, stiffness and the symmetric part of the velocity matrix do not depend
    on the speed (their ``Omega**p`` terms with ``p > 0`` are absent, or skew for the
    velocity matrix: gyroscopic), one check decides every speed; otherwise each speed
    is checked. Periodic systems: all False (the energy argument does not hold for
    time-varying coefficients: parametric excitation).
    """
    w = np.asarray(speeds_rad_s, dtype=float)
    if system.is_periodic:
        return np.zeros(w.size, dtype=bool)

    def static(pm, skew_ok: bool) -> bool:
        for (p, _k), a in pm.terms.items():
            if p == 0:
                continue
            if not skew_ok or float(np.max(np.abs(a + a.T))) > 0.0:
                return False
        return True

    if static(system.M, False) and static(system.K, False) and static(system.C, True):
        ok = energy_stable(*constant_matrices(system, float(w[0]) if w.size else 0.0))
        return np.full(w.size, ok, dtype=bool)
    return np.array([energy_stable(*constant_matrices(system, float(om))) for om in w], dtype=bool)


def whirl_weights(system: PeriodicSystem, modes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward/backward weights ``(|F|, |B|)`` of mode shapes (columns of ``modes``).

    ``F = a.phi + j b.phi`` and ``B = a.phi - j b.phi`` summed (2-norm) over every
    node's two lateral translations (``system.lateral_dofs``) in the system's frame.
    """
    lat = np.asarray(system.lateral_dofs, dtype=int).reshape(-1, 2)
    if lat.size == 0:
        raise SolverError(
            "the system lists no lateral DOF pairs (lateral_dofs); cannot tell whirl direction",
            key="lateral_dofs",
        )
    a = modes[lat[:, 0], :]
    b = modes[lat[:, 1], :]
    return np.linalg.norm(a + 1j * b, axis=0), np.linalg.norm(a - 1j * b, axis=0)


def whirl_labels(
    system: PeriodicSystem,
    omega: float,
    eigenvalues: np.ndarray,
    modes: np.ndarray,
    *,
    tie_tol: float = 1e-6,
) -> np.ndarray:
    """``"forward"``, ``"backward"`` or ``"planar"`` for fixed-frame eigenvalues.

    The dominant component of the fixed-frame complex coordinate ``y + j z`` turns at
    the signed rate ``nu = Im(Lambda) * sign(|F| - |B|)`` (positive: about +x). A
    whirl is *forward* when it turns with the shaft (``rotation_sign * nu > 0``).
    Rotating-frame modes with ``|F| = |B|`` (real rotating eigenvalue) are locked
    to the shaft: forward at ``Omega``. Fixed-frame ties are planar (linear) orbits.
    """
    F, B = whirl_weights(system, modes)
    s = system.rotation_sign
    out = np.empty(len(eigenvalues), dtype=object)
    for i, lam in enumerate(eigenvalues):
        tie = abs(F[i] - B[i]) <= tie_tol * max(F[i] + B[i], 1e-300)
        if tie:
            if system.frame == "rotating" and omega > 0:
                out[i] = "forward"
            else:
                out[i] = "planar"
            continue
        nu = lam.imag * (1.0 if F[i] > B[i] else -1.0)
        if nu == 0.0:
            out[i] = "planar"
        else:
            out[i] = "forward" if s * nu > 0 else "backward"
    return out


def _fixed_frame(
    system: PeriodicSystem, omega: float, lam: np.ndarray, modes: np.ndarray, tie_tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Map rotating-frame eigenvalues to basic and redundant fixed-frame ones."""
    shift = 1j * system.rotation_sign * omega
    F, B = whirl_weights(system, modes)
    sign = np.where(F >= B, 1.0, -1.0)
    tie = np.abs(F - B) <= tie_tol * np.maximum(F + B, 1e-300)
    idx = np.flatnonzero(tie)
    if idx.size:
        # real eigenvalues (real modes): split +/- so the set stays conjugate-closed
        # (the larger half of the real parts gets +j|Omega|, whatever the rotation sense,
        # so every growing locked mode shows at a positive frequency)
        order = idx[np.argsort(-lam[idx].real, kind="stable")]
        half = (order.size + 1) // 2
        sign[order] = system.rotation_sign * np.where(np.arange(order.size) < half, 1.0, -1.0)
    basic = lam + sign * shift
    redundant = lam - sign * shift
    return basic, redundant


def eigen_constant(system: PeriodicSystem, omega: float, **options: Any) -> SpeedEigen:
    """Eigenvalues and modes of a constant-coefficient system at one speed.

    Parameters
    ----------
    system
        Constant-coefficient system (``not system.is_periodic``), fixed or rotating frame.
    omega
        Shaft speed [rad/s], >= 0.
    **options
        ``harmonics`` is accepted for interface compatibility and ignored (no
        Fourier truncation is involved); ``tie_tol`` (default 1e-6) is the relative
        tolerance below which a mode counts as having equal forward and backward
        content.

    Returns
    -------
    SpeedEigen
        ``eigenvalues``: 2N fixed-frame eigenvalues (see module docstring), sorted
        by |imag| then real; ``modes``: the matching system-frame mode shapes,
        each scaled to unit largest component (made real positive);
        ``redundant``: the non-dominant fixed-frame images (rotating frame only);
        ``info["eigenvalues_system_frame"]``: the eigenvalues in the system's frame,
        same order; ``info["whirl"]``: forward/backward/planar labels.

    Raises
    ------
    SolverError
        Periodic system, unknown option, or a singular problem (no finite eigenvalues).
    """
    unknown = set(options) - _KNOWN_OPTIONS
    if unknown:
        raise SolverError(
            f"unknown option(s) {sorted(unknown)} for method 'constant'; known: {sorted(_KNOWN_OPTIONS)}"
        )
    tie_tol = float(options.get("tie_tol", 1e-6))
    omega = float(omega)
    M, C, K = constant_matrices(system, omega)
    n = system.ndof
    eye, zero = np.eye(n), np.zeros((n, n))
    try:
        # standard form with M^-1 (Cholesky): LAPACK geev balances it, which keeps the
        # real parts of undamped FE spectra at round-off (1e-10 1/s rather than 1e-3 1/s
        # with the unbalanced generalized form at |lambda| ~ 4e5 1/s)
        factor = scipy.linalg.cho_factor(M)
        lower = scipy.linalg.cho_solve(factor, np.hstack([K, C]))
        a_mat = np.block([[zero, eye], [-lower[:, :n], -lower[:, n:]]])
        lam, vec = scipy.linalg.eig(a_mat)
        info_form = "standard (M^-1, balanced)"
    except (scipy.linalg.LinAlgError, ValueError):
        a_mat = np.block([[zero, eye], [-K, -C]])
        b_mat = np.block([[eye, zero], [zero, M]])
        lam, vec = scipy.linalg.eig(a_mat, b_mat)
        info_form = "generalized (M not positive definite)"
    finite = np.isfinite(lam)
    if not np.any(finite):
        raise SolverError(
            f"no finite eigenvalues at Omega = {omega:g} rad/s (singular mass matrix?)"
        )
    lam, vec = lam[finite], vec[:n, finite]
    # normalise: largest component = 1 (real, positive)
    k = np.argmax(np.abs(vec), axis=0)
    vec = vec / vec[k, np.arange(vec.shape[1])]
    if system.frame == "rotating":
        basic, redundant = _fixed_frame(system, omega, lam, vec, tie_tol)
    else:
        basic, redundant = lam, None
    order = np.lexsort((-basic.imag, basic.real, np.round(np.abs(basic.imag), 9)))
    basic, lam, vec = basic[order], lam[order], vec[:, order]
    if redundant is not None:
        redundant = redundant[order]
    info: dict[str, Any] = {
        "frame": system.frame,
        "eigenvalues_system_frame": lam,
        "n_infinite": int(np.count_nonzero(~finite)),
        "form": info_form,
    }
    if system.lateral_dofs is not None and np.size(system.lateral_dofs):
        info["whirl"] = whirl_labels(system, omega, basic, vec, tie_tol=tie_tol)
    return SpeedEigen(
        omega=omega,
        eigenvalues=basic,
        max_growth=float(np.max(basic.real)),
        modes=vec,
        redundant=redundant,
        method="constant",
        info=info,
    )


def is_undamped(system: PeriodicSystem, *, rtol: float = 1e-12) -> bool:
    """True when the system dissipates no energy: every term of its velocity matrix is
    skew-symmetric (gyroscopic/Coriolis only), so resonance peaks are unbounded."""
    terms = system.C.terms
    scale = max((float(np.max(np.abs(a))) for a in terms.values()), default=0.0)
    scale = max(scale, max(float(np.max(np.abs(a))) for a in system.K.terms.values()) * 1e-12)
    return all(float(np.max(np.abs(a + a.T))) <= rtol * max(scale, 1e-300) for a in terms.values())
