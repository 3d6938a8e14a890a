"""Hill's method for periodic-coefficient systems: eigenvalues, stability, forced responses.

Thesis §3.2, §6.2 (eq. 6.58-6.77), Appendix E. The eigenproblem and the basic
eigenvalue selection live in :mod:`rotorlab.solve.hill_eigenproblem`; this module adds
the truncation control (U by convergence), the frame conversion and the forced
responses, and implements the registry entries ``hill`` of
:mod:`rotorlab.solve.methods`.
"""

from __future__ import annotations

import functools
import warnings
from typing import Literal

import numpy as np
import scipy.linalg
import scipy.optimize

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem
from rotorlab.solve.forced import load_harmonics
from rotorlab.solve.hill_eigenproblem import (
    block_energy,
    hill_eig,
    hill_eigenproblem,
    select_basic,
    shift_vector_blocks,
    toeplitz_blocks,
)
from rotorlab.solve.speed_results import SpeedEigen, SpeedResponse, probe_orders_from_harmonics
from rotorlab.units import RAD_S_TO_RPM

Criterion = Literal["basic", "max_real"]

#: default relative tolerance on the basic eigenvalues / response harmonics between U and U + 1
DEFAULT_TOL = 1e-6
#: eigenvectors with |harmonic centroid| up to this count as central (robust growth rate)
CENTRAL_CENTROID = 0.6
#: modes with |lambda_0| > HIGH_FACTOR * 2 Omega (U + 1) are matched to the averaged system
HIGH_FACTOR = 2.0
#: smallest default for the largest truncation tried when ``harmonics="auto"``
DEFAULT_U_MAX = 10
#: the default largest U keeps the Hill matrix at most this size (first-order form)
MAX_AUTO_SIZE = 600


def default_u_max(ndof: int) -> int:
    """Largest U tried by default: up to 40, bounded by a Hill matrix of ``MAX_AUTO_SIZE``."""
    by_size = (MAX_AUTO_SIZE // (2 * ndof) - 1) // 2
    return max(DEFAULT_U_MAX, min(40, by_size))


def _next_u(U: int) -> int:
    return U + max(1, U // 4)


def _sort_key(lam: np.ndarray) -> np.ndarray:
    return np.lexsort((lam.real, np.round(np.abs(lam.imag), 9)))


def _solve_once(system: PeriodicSystem, omega: float, U: int, previous: np.ndarray | None) -> dict:
    n = system.ndof
    A, B = hill_eigenproblem(system, omega, U)
    lam, vec = hill_eig(A, B, U)
    prev_sys = None
    if previous is not None and system.frame == "fixed":
        # rotating frame: the copy reported is decided by the fixed-frame dominance rule
        prev_sys = np.asarray(previous)
    reference = None
    if U > 0 and system.is_periodic:
        A0, B0 = hill_eigenproblem(system, omega, 0)
        reference = scipy.linalg.eigvals(A0) if B0 is None else scipy.linalg.eigvals(A0, B0)
        if not np.all(np.isfinite(reference)):
            reference = None
    idx, shift = select_basic(
        lam, vec, n, U, omega, previous=prev_sys, reference=reference, high_factor=HIGH_FACTOR
    )
    nb = 2 * U + 1
    centroid = np.arange(-U, U + 1) @ block_energy(vec, n, U)
    central = np.abs(centroid) <= CENTRAL_CENTROID
    g_central = float(np.max(lam.real[central], initial=-np.inf))
    basic = lam[idx] + 1j * 2.0 * omega * shift
    blocks = np.empty((nb, n, idx.size), dtype=complex)
    for a, (i, m) in enumerate(zip(idx, shift, strict=True)):
        v = shift_vector_blocks(vec[:, i], int(m), nb)
        blocks[:, :, a] = v.reshape(nb, 2 * n)[:, :n]
    mask = np.ones(lam.size, dtype=bool)
    mask[idx] = False
    return {
        "all": lam,
        "g_central": g_central,
        "basic": basic,
        "modes": blocks[U],
        "blocks": blocks,
        "redundant": lam[mask],
        "U": U,
        "low_limit": HIGH_FACTOR * 2.0 * abs(omega) * (U + 1),
    }


def _fixed_frame_images(
    system: PeriodicSystem,
    omega: float,
    lam: np.ndarray,
    blocks: np.ndarray,
    previous: np.ndarray | None,
    tie_tol: float = 1e-6,
) -> np.ndarray:
    """Fixed-frame eigenvalue of each rotating-frame basic eigenvalue: its dominant image.

    A rotating-frame Hill mode ``exp(lambda t) sum_u X_u exp(j 2 u Omega t)`` is seen
    in the fixed frame (``y + j z = exp(j s Omega t)(eta + j zeta)``) at
    ``lambda + j (2u + s) Omega`` with weight ``|a.X_u + j b.X_u|`` and at
    ``lambda + j (2u - s) Omega`` with weight ``|a.X_u - j b.X_u|`` (a, b: the
    lateral DOF rows). The dominant image is reported; for U = 0 this is the rule of
    :func:`rotorlab.solve.constant.eigen_constant`, including its treatment of ties
    (real rotating-frame eigenvalues: split +/- in order of decreasing real part),
    unless ``previous`` decides a tie by proximity.
    """
    s = system.rotation_sign
    lat = np.asarray(system.lateral_dofs, dtype=int).reshape(-1, 2)
    if lat.size == 0:
        return lam + 1j * s * omega
    U = (blocks.shape[0] - 1) // 2
    a = blocks[:, lat[:, 0], :]
    b = blocks[:, lat[:, 1], :]
    F = np.linalg.norm(a + 1j * b, axis=1)  # (nb, nvec)
    B = np.linalg.norm(a - 1j * b, axis=1)
    u = np.arange(-U, U + 1)[:, None]
    cand = np.concatenate(
        [lam[None, :] + 1j * (2 * u + s) * omega, lam[None, :] + 1j * (2 * u - s) * omega]
    )
    w = np.concatenate([F, B])
    order = np.argsort(-w, axis=0, kind="stable")
    cols = np.arange(lam.size)
    best, second = order[0], order[1]
    out = cand[best, cols]
    tie = np.abs(w[best, cols] - w[second, cols]) <= tie_tol * np.maximum(
        w[best, cols] + w[second, cols], 1e-300
    )
    idx = np.flatnonzero(tie)
    if idx.size:
        if previous is not None and len(previous):
            for i in idx:
                c1, c2 = cand[best[i], i], cand[second[i], i]
                out[i] = (
                    c1 if np.min(np.abs(previous - c1)) <= np.min(np.abs(previous - c2)) else c2
                )
        else:
            srt = idx[np.argsort(-lam[idx].real, kind="stable")]
            for k, i in enumerate(srt):
                c1, c2 = cand[best[i], i], cand[second[i], i]
                up1, up2 = (c1.imag - lam[i].imag) * s, (c2.imag - lam[i].imag) * s
                plus, minus = (c1, c2) if up1 >= up2 else (c2, c1)
                out[i] = plus if k % 2 == 0 else minus
    return out


def _all_eigenvalues(system: PeriodicSystem, omega: float, U: int) -> np.ndarray:
    """Every eigenvalue of the Hill matrix of truncation ``U`` (no eigenvectors)."""
    A, B = hill_eigenproblem(system, omega, U)
    return hill_eig(A, B, U, vectors=False)[0]


def _convergence_error(lower: dict, nxt: dict, omega: float, solve_lower) -> float:
    """Relative change of the basic eigenvalues from one truncation to the next.

    Each basic eigenvalue of the higher truncation ``nxt`` inside the lower harmonic
    window (``|lambda| <= 4 Omega (U_lower + 1)``; above it the basic choice is by
    proximity to the averaged system, see
    :func:`~rotorlab.solve.hill_eigenproblem.select_basic`) is compared with the nearest
    eigenvalue of the lower truncation. A basic eigenvalue is a central copy (its
    eigenvector lives in the low harmonic blocks), so the lower truncation holds the
    same copy at nearly the same place, and the lower truncation needs no basic
    selection (``lower["all"]`` suffices: no eigenvectors). The scale is the largest
    compared ``|lambda|``. When no eigenvalue lies in the window (very low speed),
    the basic sets of both truncations are paired one to one modulo ``j 2 Omega``
    (:func:`scipy.optimize.linear_sum_assignment`), the lower one from
    ``solve_lower()`` (with eigenvectors) unless ``lower`` has it.
    """
    b = nxt["basic"]
    lim = HIGH_FACTOR * 2.0 * abs(omega) * (lower["U"] + 1)
    in_window = np.abs(b) <= lim
    if omega and np.any(in_window):
        b = b[in_window]
        d = np.abs(b[:, None] - lower["all"][None, :]).min(axis=1)
        return float(np.max(d)) / max(float(np.max(np.abs(b))), 1e-300)
    a = lower["basic"] if "basic" in lower else solve_lower()["basic"]
    if a.size != b.size:
        return np.inf
    d = a[:, None] - b[None, :]
    if omega:
        d = d - 2j * omega * np.round(d.imag / (2.0 * omega))
    d = np.abs(d)
    r, c = scipy.optimize.linear_sum_assignment(d)
    scale = max(float(np.max(np.abs(b), initial=0.0)), 1e-300)
    return float(np.max(d[r, c], initial=0.0)) / scale


def _prev_u(U: int) -> int:
    """The rung below ``U`` on the ladder of :func:`_next_u` (>= 1)."""
    lo = max(1, U - 1)
    while lo > 1 and _next_u(lo - 1) >= U:
        lo -= 1
    return lo


def frozen_system(system: PeriodicSystem) -> PeriodicSystem:
    """The constant system of a rotor at standstill (Omega = 0, angle 0: the t = 0 matrices).

    At Omega = 0 the period pi/Omega is infinite and Hill's harmonic balance degenerates
    (every copy coincides); the physical system is the one frozen at its angle.
    """
    from dataclasses import replace

    n = system.ndof

    def frozen(a):
        return PeriodicMatrix.constant(a.evaluate(0.0, 0.0)) if a.terms else PeriodicMatrix.zeros(n)

    loads = {k: PeriodicForce(n, {(0, 0): f.evaluate(0.0, 0.0)}) for k, f in system.loads.items()}
    return replace(system, M=frozen(system.M), C=frozen(system.C), K=frozen(system.K), loads=loads)


def eigen_hill(
    system: PeriodicSystem,
    omega: float,
    *,
    harmonics: int | str = "auto",
    criterion: Criterion = "basic",
    tol: float = DEFAULT_TOL,
    u_max: int | None = None,
    previous: SpeedEigen | None = None,
    start_harmonics: int | None = None,
    **_ignored,
) -> SpeedEigen:
    """Hill eigen-analysis of a periodic system at one speed.

    Parameters
    ----------
    system
        Equations of motion (fixed or rotating frame).
    omega
        Shaft speed [rad/s].
    harmonics
        Truncation ``U`` (harmonics ``-U..U`` of 2*Omega) or ``"auto"``: U is raised
        until the basic
        eigenvalues change by less than ``tol * max|lambda|`` from one U to the next
        (U + max(1, U // 4)).
        Auto starts at U = 1 (0 for constant systems). Only eigenvalues inside the
        harmonic window (``|lambda| <= 4 Omega (U + 1)``) enter the test when there are
        any: the high modes of an FE shaft are picked by proximity to the averaged
        system and converge far more slowly without mattering for stability.
    criterion
        ``"basic"`` (default): ``max_growth`` is the largest real part of the basic
        eigenvalues. ``"max_real"``: the largest real part over *all* eigenvalues of
        the truncated Hill matrix (the thesis' criterion; it has truncation-edge
        artefacts).
    tol
        Relative convergence tolerance on the basic eigenvalues (auto U).
    u_max
        Largest U tried with ``harmonics="auto"`` (default :func:`default_u_max`:
        10..40, bounded by a Hill matrix of 600); a :class:`ConvergenceWarning` is
        issued when the tolerance is not reached there.
    previous
        Result at a nearby speed; used to pick the continuous copy when an
        eigenvector is spread evenly over two harmonic blocks.
    start_harmonics
        ``harmonics="auto"`` only: the first U tried (warm start in a sweep: the U that
        converged at the previous speed): the ladder starts with the rung below it
        (eigenvalues only) compared with it, and goes up when that fails. Default 2
        (U = 1 against U = 2: the cold ladder).

    Returns
    -------
    SpeedEigen
        Basic eigenvalues in the fixed frame (rotating-frame eigenvalues plus
        ``j s Omega``), redundant eigenvalues likewise, ``info`` with
        ``harmonics``, ``converged``, ``criterion``, ``convergence_error``,
        ``max_real_all``.
    """
    if criterion not in ("basic", "max_real"):
        raise ValueError(f"criterion must be 'basic' or 'max_real', got {criterion!r}")
    omega = float(omega)
    if omega == 0.0 and system.is_periodic:
        system = frozen_system(system)  # standstill: the rotor rests at its reference angle
    prev_eigs = None if previous is None else np.asarray(previous.eigenvalues)
    converged = True
    err = 0.0
    if harmonics == "auto" or harmonics is None:
        if not system.is_periodic or omega == 0.0:
            U = 0 if not system.is_periodic else 1
            res = _solve_once(system, omega, U, prev_eigs)
        else:
            converged = False
            if u_max is None:
                u_max = default_u_max(system.ndof)
            start = 2 if start_harmonics is None else int(min(max(start_harmonics, 2), u_max))
            # the rung below the start only needs its eigenvalues (see _convergence_error)
            lower_u = _prev_u(start)
            lower = {"U": lower_u, "all": _all_eigenvalues(system, omega, lower_u)}
            U = start
            while True:
                res = _solve_once(system, omega, U, prev_eigs)
                err = _convergence_error(
                    lower,
                    res,
                    omega,
                    functools.partial(_solve_once, system, omega, lower["U"], prev_eigs),
                )
                if err <= tol:
                    converged = True
                    break
                if U >= u_max:
                    break
                lower = res
                U = min(_next_u(U), u_max)
            if not converged:
                warnings.warn(
                    ConvergenceWarning(
                        f"Hill truncation not converged at U={U} (relative change {err:.2e} > {tol:.1e}) "
                        f"at {omega * RAD_S_TO_RPM:.3f} rpm",
                        what=f"Hill truncation not converged (relative change > {tol:.1e} at U={U})",
                        speed_rad_s=omega,
                    ),
                    stacklevel=2,
                )
    else:
        U = int(harmonics)
        if U < 0:
            raise ValueError(f"harmonics must be >= 0 or 'auto', got {harmonics!r}")
        res = _solve_once(system, omega, U, prev_eigs)
    shift = 1j * system.rotation_sign * omega if system.frame == "rotating" else 0.0
    if system.frame == "rotating":
        basic = _fixed_frame_images(system, omega, res["basic"], res["blocks"], prev_eigs)
    else:
        basic = res["basic"]
    order = _sort_key(basic)
    basic = basic[order]
    modes = res["modes"][:, order]
    extra: dict = {}
    if system.frame == "fixed":
        # harmonic content of each basic eigenvector: displacement energy per block
        # (u = -U..U: frequency Im(lambda) + 2 u Omega) and the dominant block's shape
        bl = res["blocks"][:, :, order]
        en = np.sum(np.abs(bl) ** 2, axis=1)
        tot = en.sum(axis=0)
        en = en / np.where(tot > 0, tot, 1.0)
        dom = np.argmax(en, axis=0)
        extra = {
            "harmonic_energy": en,
            "dominant_modes": bl[dom, :, np.arange(dom.size)].T,
        }
    red = res["redundant"] + shift
    red = red[_sort_key(red)]
    max_real_all = float(np.max(res["all"].real))
    # robust growth: the basic eigenvalues plus every central copy (|centroid| <= 0.6), so an
    # unstable exponent whose eigenvector sits half-way between two blocks (inside a tongue,
    # Im = Omega mod 2 Omega) counts whichever copy the selection kept
    g_basic = max(float(np.max(basic.real)), res["g_central"])
    return SpeedEigen(
        omega=omega,
        eigenvalues=basic,
        max_growth=g_basic if criterion == "basic" else max_real_all,
        modes=modes,
        redundant=red,
        method="hill",
        info={
            "harmonics": U,
            "converged": converged,
            "convergence_error": err,
            "criterion": criterion,
            "max_real_all": max_real_all,
            "max_real_basic": g_basic,
            "frame": system.frame,
            **extra,
        },
    )


def max_growth_rate(system: PeriodicSystem, omega: float, **options) -> float:
    """``eigen_hill(system, omega, **options).max_growth`` (for root finding / charts)."""
    return eigen_hill(system, omega, **options).max_growth


# --------------------------------------------------------------------------- forced response


def _window_response(
    system: PeriodicSystem, omega: float, n0: int, f: np.ndarray, U: int
) -> dict[int, np.ndarray]:
    """Response to ``f exp(j n0 Omega t)`` on orders ``n0 + 2u``, ``u = -U..U`` (eq. 6.69-6.77)."""
    n = system.ndof
    Mk, Ck, Kk = system.matrices(omega)
    nb = 2 * U + 1
    orders = n0 + 2 * np.arange(-U, U + 1)
    w = orders * omega
    H = toeplitz_blocks(Kk, n, U)
    Cm = toeplitz_blocks(Ck, n, U)
    Mm = toeplitz_blocks(Mk, n, U)
    col = np.repeat(w, n)
    H = H + 1j * Cm * col[None, :] - Mm * (col**2)[None, :]
    rhs = np.zeros(nb * n, dtype=complex)
    rhs[U * n : (U + 1) * n] = f
    try:
        x = scipy.linalg.solve(H, rhs, check_finite=False)
    except scipy.linalg.LinAlgError as exc:
        raise SolverError(
            f"Hill forced-response matrix singular at {omega:.6g} rad/s (resonance)"
        ) from exc
    x = x.reshape(nb, n)
    return {int(o): x[i] for i, o in enumerate(orders)}


def _response_at_U(
    system: PeriodicSystem, omega: float, forcing: dict[int, np.ndarray], U: int
) -> dict[int, np.ndarray]:
    out: dict[int, np.ndarray] = {}

    def add(o: int, v: np.ndarray) -> None:
        out[o] = out[o] + v if o in out else v.copy()

    for n0, f in forcing.items():
        if n0 < 0:
            continue  # conjugate partner of n0 > 0
        part = _window_response(system, omega, n0, f, U)
        for o, v in part.items():
            add(o, v)
            if n0 > 0:
                add(-o, np.conj(v))  # response to conj(f) e^{-j n0 Omega t}
    if 0 in out:
        # n0 = 0 forcing is real: its window is conjugate-symmetric by itself
        pass
    return out


def _harm_error(a: dict[int, np.ndarray], b: dict[int, np.ndarray]) -> float:
    keys = set(a) | set(b)
    scale = max((float(np.max(np.abs(v))) for v in b.values()), default=0.0)
    if scale == 0.0:
        return 0.0
    z = None
    diff = 0.0
    for k in keys:
        va = a.get(k, z)
        vb = b.get(k, z)
        if va is None:
            d = float(np.max(np.abs(vb)))
        elif vb is None:
            d = float(np.max(np.abs(va)))
        else:
            d = float(np.max(np.abs(va - vb)))
        diff = max(diff, d)
    return diff / scale


def response_hill(
    system: PeriodicSystem,
    omega: float,
    *,
    load: str,
    harmonics: int | str = "auto",
    tol: float = DEFAULT_TOL,
    u_max: int | None = None,
    drop_below: float = 1e-14,
    **_ignored,
) -> SpeedResponse:
    """Steady-state forced response by harmonic balance (Hill), thesis eq. 6.69-6.77.

    Each forcing order ``n0`` (unbalance: +-1 fixed / 0 rotating; gravity: 0 fixed /
    +-1 rotating) is solved on its own window of orders ``n0 + 2u``, ``|u| <= U``
    (the "+Omega" and "-Omega" sequences of eq. 6.69-6.72; the -n0 sequence is the
    complex conjugate of the +n0 one) and the parts are superposed.

    Parameters
    ----------
    system
        Equations of motion.
    omega
        Shaft speed [rad/s].
    load
        ``"unbalance"``, ``"gravity"`` or ``"both"``.
    harmonics
        ``U`` or ``"auto"`` (raise U until the harmonics change by less than
        ``tol`` relative to the largest one).
    tol, u_max
        Convergence tolerance and largest U for ``"auto"``.
    drop_below
        Orders whose amplitude is below this fraction of the largest are dropped.

    Returns
    -------
    SpeedResponse
        Two-sided DOF harmonics in the system frame and fixed-frame probe orders
        (every order the solution carries: 1X, 3X ... for unbalance, 0X, 2X ... for
        gravity in the fixed frame).
    """
    omega = float(omega)
    if omega == 0.0 and system.is_periodic:
        system = frozen_system(system)  # standstill: the rotor rests at its reference angle
    forcing = load_harmonics(system, omega, load)
    converged = True
    err = 0.0
    if harmonics == "auto" or harmonics is None:
        U = 0 if not system.is_periodic else 1
        res = _response_at_U(system, omega, forcing, U)
        if system.is_periodic:
            converged = False
            if u_max is None:
                u_max = default_u_max(system.ndof)
            while U < u_max:
                U1 = min(_next_u(U), u_max)
                nxt = _response_at_U(system, omega, forcing, U1)
                err = _harm_error(res, nxt)
                res, U = nxt, U1
                if err <= tol:
                    converged = True
                    break
            if not converged:
                warnings.warn(
                    ConvergenceWarning(
                        f"Hill forced response not converged at U={U} (relative change {err:.2e} > {tol:.1e})",
                        what=f"Hill forced response not converged (relative change > {tol:.1e} at U={U})",
                        speed_rad_s=omega,
                    ),
                    stacklevel=2,
                )
    else:
        U = int(harmonics)
        res = _response_at_U(system, omega, forcing, U)
    big = max((float(np.max(np.abs(v))) for v in res.values()), default=0.0)
    res = {k: v for k, v in sorted(res.items()) if float(np.max(np.abs(v))) > drop_below * big}
    return SpeedResponse(
        omega=omega,
        load=load,
        dof_harmonics=res,
        probe_orders=probe_orders_from_harmonics(system, res),
        method="hill",
        info={
            "harmonics": U,
            "converged": converged,
            "convergence_error": err,
            "frame": system.frame,
        },
    )
