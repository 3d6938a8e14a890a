"""Floquet theory for periodic-coefficient rotor systems.

The equation of motion ``M(t) q'' + C(t) q' + K(t) q = 0`` (period ``T = pi/Omega``)
is written in first-order form ``x' = A(t) x`` with ``x = [q, q']`` and
``A = [[0, I], [-M^-1 K, -M^-1 C]]`` (``M(t)`` may itself be periodic: it is solved at
every evaluation instant). The fundamental matrix over one period, the *monodromy*
``Phi(T)``, is computed by the sixth-order Magnus integrator (three Gauss-Legendre
nodes per step, one matrix exponential per step, see :func:`magnus_steps`),
``Phi_{i+1} = expm(Omega_6) Phi_i``. It is exact for constant coefficients (whatever
the step) and its global error is O(h^6) for periodic ones. With ``steps="auto"`` the step count is doubled until the
Floquet multipliers of two successive step counts agree to ``tol`` (absolute, on the
multipliers); the estimate of the remaining error is reported in ``info``.

Multipliers ``rho`` give the exponents ``lambda = ln(rho)/T + j 2 Omega k``; the
branch ``k`` is chosen (``branch="harmonic"``, default) as the one whose periodic
Floquet mode ``p(t) = exp(-lambda t) x(t)`` has its displacement energy in the
harmonic ``u = 0`` of ``2 Omega`` -- the same criterion Hill's method uses to pick
the basic eigenvalue from its shifted copies. ``branch="principal"`` keeps
``|Im lambda| <= Omega``; a ``hint`` (e.g. Hill's basic eigenvalues, or a previous
speed's result) picks the branch closest to the hint. Stability does not depend on
the branch: the system is asymptotically stable when ``max |rho| < 1``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.system import PeriodicForce, PeriodicSystem
from rotorlab.solve.speed_results import SpeedEigen

_S15 = math.sqrt(15.0)
_G6 = (0.5 - _S15 / 10.0, 0.5 + _S15 / 10.0)
_G4 = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)
_B4 = (0.25 + math.sqrt(3.0) / 6.0, 0.25 - math.sqrt(3.0) / 6.0)


class _Harmonic:
    """Fast real evaluation of ``sum_k A_k exp(j k w t)`` from its k >= 0 parts."""

    def __init__(self, parts: dict[int, np.ndarray], w: float, shape: tuple[int, ...]) -> None:
        self.const = np.real(parts.get(0, np.zeros(shape))).astype(float)
        ks = sorted(k for k in parts if k > 0)
        self.ks = np.array(ks, dtype=float)
        self.stack = np.array([2.0 * parts[k] for k in ks], dtype=complex)
        self.w = w
        self.constant = len(ks) == 0

    def __call__(self, t: float) -> np.ndarray:
        if self.constant:
            return self.const
        ph = np.exp(1j * self.ks * self.w * t)
        return self.const + np.tensordot(ph, self.stack, axes=1).real

    def batch(self, ts: np.ndarray) -> np.ndarray:
        """Values at all instants ``ts``: array ``(len(ts),) + shape``."""
        if self.constant:
            return np.broadcast_to(self.const, (len(ts), *self.const.shape))
        ph = np.exp(1j * np.outer(ts, self.ks) * self.w)
        return self.const + np.tensordot(ph, self.stack, axes=1).real


@dataclass
class FirstOrder:
    """First-order form of a :class:`PeriodicSystem` at one speed, with an optional load.

    The state is ``x = [q, q', c]`` where ``c`` (only with a load) holds the forcing
    oscillator states ``[1, cos(n Omega t), sin(n Omega t), ...]``; then the forced
    problem is the homogeneous linear system ``x' = A(t) x`` and one propagator
    serves both free and forced analyses.
    """

    n: int
    omega: float
    M: _Harmonic
    C: _Harmonic
    K: _Harmonic
    forces: list[tuple[int, np.ndarray]]
    m_const_lu: Any
    period_s: float

    @property
    def n_state(self) -> int:
        return 2 * self.n + self.n_forcing

    @property
    def n_forcing(self) -> int:
        return sum(1 if order == 0 else 2 for order, _ in self.forces)

    def matrix(self, t: float) -> np.ndarray:
        """``A(t)`` of the (possibly augmented) first-order system."""
        n = self.n
        K, C = self.K(t), self.C(t)
        if self.m_const_lu is not None:
            rhs_solve = lambda b: sla.lu_solve(self.m_const_lu, b)  # noqa: E731
        else:
            lu = sla.lu_factor(self.M(t))
            rhs_solve = lambda b: sla.lu_solve(lu, b)  # noqa: E731
        ns = self.n_state
        a = np.zeros((ns, ns))
        a[:n, n : 2 * n] = np.eye(n)
        if self.forces:
            f = np.column_stack([fv for _, fv in self._force_columns()])
            sol = rhs_solve(np.hstack([K, C, f]))
        else:
            sol = rhs_solve(np.hstack([K, C]))
        a[n : 2 * n, :n] = -sol[:, :n]
        a[n : 2 * n, n : 2 * n] = -sol[:, n : 2 * n]
        if self.forces:
            a[n : 2 * n, 2 * n :] = sol[:, 2 * n :]
            j = 2 * n
            for order, _ in self.forces:
                if order == 0:
                    j += 1
                    continue
                w = order * self.omega
                a[j, j + 1] = -w  # d cos/dt = -w sin
                a[j + 1, j] = w  # d sin/dt = w cos
                j += 2
        return a

    def matrices(self, ts: np.ndarray) -> np.ndarray:
        """``A(t)`` at all instants ``ts``: array ``(len(ts), n_state, n_state)``."""
        n, nt, ns = self.n, len(ts), self.n_state
        parts = [self.K.batch(ts), self.C.batch(ts)]
        if self.forces:
            f = np.column_stack([fv for _, fv in self._force_columns()])
            parts.append(np.broadcast_to(f, (nt, *f.shape)))
        rhs = np.concatenate(parts, axis=2)
        if self.m_const_lu is not None:
            m_inv = sla.lu_solve(self.m_const_lu, np.eye(n))
            sol = m_inv @ rhs
        else:
            sol = np.linalg.solve(self.M.batch(ts), rhs)
        a = np.zeros((nt, ns, ns))
        a[:, :n, n : 2 * n] = np.eye(n)
        a[:, n : 2 * n, : 2 * n] = -sol[:, :, : 2 * n]
        if self.forces:
            a[:, n : 2 * n, 2 * n :] = sol[:, :, 2 * n :]
            j = 2 * n
            for order, _ in self.forces:
                if order == 0:
                    j += 1
                    continue
                w = order * self.omega
                a[:, j, j + 1] = -w
                a[:, j + 1, j] = w
                j += 2
        return a

    def _force_columns(self):
        # f(t) = F0 + sum_{n>0} 2 Re(F_n e^{j n W t}) = F0 + sum 2 Re F_n cos - 2 Im F_n sin
        for order, fv in self.forces:
            if order == 0:
                yield order, np.real(fv)
            else:
                yield order, 2.0 * np.real(fv)
                yield order, -2.0 * np.imag(fv)

    def forcing_state0(self) -> np.ndarray:
        """Initial oscillator states at t = 0: 1 for order 0, (cos, sin) = (1, 0)."""
        out = []
        for order, _ in self.forces:
            out.extend([1.0] if order == 0 else [1.0, 0.0])
        return np.array(out)


def first_order(
    system: PeriodicSystem, omega: float, *, load: PeriodicForce | None = None
) -> FirstOrder:
    """Build the first-order form of ``system`` at speed ``omega`` [rad/s].

    Parameters
    ----------
    system
        The assembled equations of motion.
    omega
        Shaft speed [rad/s], > 0.
    load
        Optional periodic load (period ``2 pi/Omega``); its orders become oscillator
        states appended to ``x``.

    Returns
    -------
    FirstOrder
    """
    Mh, Ch, Kh = system.matrices(omega)
    n = system.ndof
    w2 = 2.0 * omega
    M = _Harmonic(Mh, w2, (n, n))
    lu = sla.lu_factor(M.const) if M.constant else None
    forces: list[tuple[int, np.ndarray]] = []
    if load is not None:
        for order, fv in sorted(load.harmonics(omega).items()):
            if order >= 0 and np.any(fv):
                forces.append((order, np.asarray(fv, dtype=complex)))
    return FirstOrder(
        n=n,
        omega=omega,
        M=M,
        C=_Harmonic(Ch, w2, (n, n)),
        K=_Harmonic(Kh, w2, (n, n)),
        forces=forces,
        m_const_lu=lu,
        period_s=math.pi / omega,
    )


def magnus_steps(fo: FirstOrder, t_end: float, steps: int) -> np.ndarray:
    """Sixth-order Magnus step propagators ``E_i`` over ``[0, t_end]`` in ``steps`` steps.

    Three Gauss-Legendre nodes per step (Blanes, Casas & Ros 2000, as written in
    Blanes et al., Phys. Rep. 470 (2009) eq. 253)::

        a1 = h A2,  a2 = sqrt(15) h/3 (A3 - A1),  a3 = 10 h/3 (A3 - 2 A2 + A1)
        C1 = [a1, a2],  C2 = -1/60 [a1, 2 a3 + C1]
        Omega_6 = a1 + a3/12 + 1/240 [-20 a1 - a3 + C1, a2 + C2]

    Returns an array ``(steps, n_state, n_state)`` with ``x(t_{i+1}) = E_i x(t_i)``.
    """
    h = t_end / steps
    ns = fo.n_state
    out = np.empty((steps, ns, ns))
    constant = fo.M.constant and fo.C.constant and fo.K.constant
    if constant and not fo.forces:
        out[:] = sla.expm(h * fo.matrix(0.0))
        return out
    t0 = np.arange(steps) * h
    chunk = max(1, 4096 // max(ns, 1))
    for lo in range(0, steps, chunk):
        tt = t0[lo : lo + chunk]
        A1 = fo.matrices(tt + _G6[0] * h)
        A2 = fo.matrices(tt + 0.5 * h)
        A3 = fo.matrices(tt + _G6[1] * h)
        a1 = h * A2
        a2 = (_S15 * h / 3.0) * (A3 - A1)
        a3 = (10.0 * h / 3.0) * (A3 - 2.0 * A2 + A1)
        c1 = a1 @ a2 - a2 @ a1
        b = 2.0 * a3 + c1
        c2 = -(a1 @ b - b @ a1) / 60.0
        x = -20.0 * a1 - a3 + c1
        y = a2 + c2
        out[lo : lo + chunk] = sla.expm(a1 + a3 / 12.0 + (x @ y - y @ x) / 240.0)
    return out


def cf4_steps(fo: FirstOrder, t_end: float, steps: int) -> np.ndarray:
    """Fourth-order commutator-free Magnus steps (Blanes & Moan 2006, two exponentials).

    ``E_i = expm(h (b2 A1 + b1 A2)) expm(h (b1 A1 + b2 A2))`` (the right factor acts
    first), ``b1,2 = 1/4 +- sqrt(3)/6``, A1, A2 at the two Gauss nodes. Each exponent is close to ``h A / 2`` (no commutator
    terms), so stiff, heavily damped systems (``h |lambda| >> 1``) stay bounded where the
    commutator terms of :func:`magnus_steps` blow up. Global error O(h^4).
    """
    h = t_end / steps
    ns = fo.n_state
    out = np.empty((steps, ns, ns))
    t0 = np.arange(steps) * h
    chunk = max(1, 4096 // max(ns, 1))
    for lo in range(0, steps, chunk):
        tt = t0[lo : lo + chunk]
        A1 = fo.matrices(tt + _G4[0] * h)
        A2 = fo.matrices(tt + _G4[1] * h)
        first = sla.expm(h * (_B4[0] * A1 + _B4[1] * A2))
        second = sla.expm(h * (_B4[1] * A1 + _B4[0] * A2))
        out[lo : lo + chunk] = second @ first
    return out


#: integration schemes: step function and order
SCHEMES = {"magnus6": (magnus_steps, 6), "cf4": (cf4_steps, 4)}


def choose_scheme(
    fo: FirstOrder, t_end: float, steps: int, *, limit: int = 1024
) -> tuple[str, int]:
    """Scheme and starting step count.

    Magnus-6 is accurate and safe while a step spans at most about two units of the
    fastest eigenvalue (``h max|lambda| <= 2``); when that needs more than ``limit``
    steps (stiff, heavily damped FE models) the commutator-free CF4 scheme is used.
    """
    n2 = 2 * fo.n
    ts = np.linspace(0, fo.period_s, 4, endpoint=False)
    lam = np.linalg.eigvals(fo.matrices(ts)[:, :n2, :n2])
    rad = float(np.max(np.abs(lam), initial=0.0))
    need = int(math.ceil(rad * t_end / 2.0))
    if need <= max(limit, steps):
        return "magnus6", max(steps, need)
    return "cf4", steps


def cumulative(step_mats: np.ndarray) -> np.ndarray:
    """Fundamental matrices ``Phi(t_i)``, i = 0..steps (``Phi(t_0) = I``)."""
    steps, ns, _ = step_mats.shape
    phi = np.empty((steps + 1, ns, ns))
    phi[0] = np.eye(ns)
    for i in range(steps):
        phi[i + 1] = step_mats[i] @ phi[i]
    return phi


def match_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance between the values of ``a`` and ``b`` paired one to one
    (:func:`scipy.optimize.linear_sum_assignment` on ``|a_i - b_j|``)."""
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    return float(np.max(cost[r, c], initial=0.0))


def _initial_steps(fo: FirstOrder, t_end: float, minimum: int) -> int:
    # oscillation of the coefficients: >= 8 steps per period of the highest harmonic
    kmax = max([0.0, *fo.M.ks, *fo.C.ks, *fo.K.ks])
    return max(minimum, int(8 * kmax * t_end / fo.period_s))


def monodromy(
    system: PeriodicSystem,
    omega: float,
    *,
    steps: int | str = "auto",
    tol: float = 1e-10,
    min_steps: int = 32,
    max_steps: int = 4096,
    scheme: str = "auto",
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Monodromy matrix of the free system over one coefficient period ``pi/Omega``.

    Parameters
    ----------
    system
        Periodic system.
    omega
        Shaft speed [rad/s], > 0.
    steps
        Number of Magnus steps, or ``"auto"`` (double from ``min_steps`` until the
        multipliers change by less than ``tol``).
    tol
        Convergence tolerance on the multipliers (absolute).
    min_steps, max_steps
        Bounds of the automatic step count.
    scheme
        ``"magnus6"``, ``"cf4"`` (commutator-free, for stiff heavily damped systems) or
        ``"auto"`` (:func:`choose_scheme`).

    Returns
    -------
    phi_T, phi_nodes, info
        ``Phi(T)`` (2N x 2N), the fundamental matrices at the step nodes
        ``(steps + 1, 2N, 2N)`` and a dict with ``steps``, ``error_estimate``,
        ``converged``, ``scheme``.
    """
    if not omega > 0:
        raise SolverError(f"Floquet analysis needs a positive speed, got omega = {omega!r} rad/s")
    fo = first_order(system, omega)
    T = fo.period_s
    n = int(steps) if steps != "auto" else _initial_steps(fo, T, min_steps)
    if scheme == "auto":
        scheme, n = ("magnus6", n) if not system.is_periodic else choose_scheme(fo, T, n)
    if scheme not in SCHEMES:
        raise SolverError(
            f"unknown integration scheme {scheme!r}; expected 'auto' or one of {sorted(SCHEMES)}"
        )
    step_fn, order = SCHEMES[scheme]
    if steps != "auto":
        phi = cumulative(step_fn(fo, T, n))
        return (
            phi[-1],
            phi,
            {"steps": n, "error_estimate": float("nan"), "converged": None, "scheme": scheme},
        )
    if not system.is_periodic:
        phi = cumulative(magnus_steps(fo, T, min_steps))
        return (
            phi[-1],
            phi,
            {"steps": min_steps, "error_estimate": 0.0, "converged": True, "scheme": scheme},
        )
    phi = cumulative(step_fn(fo, T, n))
    rho = np.linalg.eigvals(phi[-1])
    err = float("inf")
    while True:
        n2 = 2 * n
        if n2 > max_steps:
            warnings.warn(
                ConvergenceWarning(
                    f"Floquet monodromy at omega={omega:.6g} rad/s ({omega * 30 / math.pi:.3f} rpm) not converged to {tol:g} "
                    f"with {n} {scheme} steps (last change {err:.3g})",
                    what=f"Floquet monodromy not converged to {tol:g} with {n} {scheme} steps",
                    speed_rad_s=omega,
                ),
                stacklevel=3,
            )
            return (
                phi[-1],
                phi,
                {"steps": n, "error_estimate": err, "converged": False, "scheme": scheme},
            )
        phi2 = cumulative(step_fn(fo, T, n2))
        rho2 = np.linalg.eigvals(phi2[-1])
        # Richardson: error(n2) ~ change / (2^order - 1)
        err = match_error(rho, rho2) / (2.0**order - 1.0)
        n, phi, rho = n2, phi2, rho2
        if err <= tol:
            return (
                phi[-1],
                phi,
                {"steps": n, "error_estimate": err, "converged": True, "scheme": scheme},
            )


def _dominant_harmonic(
    phi_nodes: np.ndarray, v: np.ndarray, lam0: complex, T: float, ndof: int, lam_avg: np.ndarray
) -> int:
    """Harmonic u of 2 Omega carrying most displacement energy of the Floquet mode.

    The mode is sampled at the ``n`` step nodes, so the FFT knows u only modulo ``n``
    when the eigen-frequency exceeds the sampling band (many steps would be needed to
    resolve, say, a 1000 rad/s mode at 5 rad/s). Among the aliases ``u + j n`` the one
    closest to an eigenvalue ``lam_avg`` of the time-averaged system is taken; when the
    band is wide enough that choice is the FFT peak itself.
    """
    steps = phi_nodes.shape[0] - 1
    t = np.arange(steps) * (T / steps)
    x = phi_nodes[:-1, :ndof, :] @ v  # (steps, ndof)
    p = x * np.exp(-lam0 * t)[:, None]
    spec = np.fft.fft(p, axis=0)
    energy = np.sum(np.abs(spec) ** 2, axis=1)
    u = int(np.argmax(energy))
    u = u if u <= steps // 2 else u - steps
    w2 = 2.0 * math.pi / T
    reach = float(np.max(np.abs(lam_avg.imag), initial=0.0)) + abs(lam0.imag)
    jmax = int(math.ceil(reach / (w2 * steps))) + 1
    cand = u + steps * np.arange(-jmax, jmax + 1)
    lam_c = lam0 + 1j * w2 * cand
    dist = np.min(np.abs(lam_c[:, None] - lam_avg[None, :]), axis=1)
    return int(cand[np.argmin(dist)])


def _averaged_eigenvalues(system: PeriodicSystem, omega: float) -> np.ndarray:
    Mh, Ch, Kh = system.matrices(omega)
    n = system.ndof
    m0 = np.real(Mh[0])
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -np.linalg.solve(m0, np.real(Kh[0]))
    a[n:, n:] = -np.linalg.solve(m0, np.real(Ch.get(0, np.zeros((n, n)))))
    return np.linalg.eigvals(a)


def eigen_floquet(
    system: PeriodicSystem,
    omega: float,
    *,
    steps: int | str = "auto",
    tol: float = 1e-10,
    max_steps: int = 4096,
    scheme: str = "auto",
    reduce_modes: int | None = None,
    branch: str = "harmonic",
    hint: np.ndarray | None = None,
    previous: SpeedEigen | None = None,
    harmonics: Any = None,
    **_ignored: Any,
) -> SpeedEigen:
    """Floquet eigen-analysis at one speed.

    Parameters
    ----------
    system
        Periodic (or constant) system in either frame.
    omega
        Shaft speed [rad/s]. At ``omega == 0`` the coefficients are constant and the
        eigenvalues of ``A`` are returned directly.
    steps, tol, max_steps, scheme
        Integration control (see :func:`monodromy`).
    reduce_modes
        Run on the Galerkin projection on this many averaged modes
        (:func:`rotorlab.solve.reduction.reduce_system`); ``modes`` are then modal
        coordinates expanded back to the full DOFs.
    branch
        ``"harmonic"`` (default: the branch whose Floquet mode lives in harmonic
        u = 0, like Hill's basic eigenvalue) or ``"principal"`` (``|Im| <= Omega`` in
        the system frame).
    hint
        Eigenvalues in the fixed frame (e.g. Hill's basic ones); when given, each
        exponent takes the branch closest to the nearest hint value.
    previous
        A :class:`SpeedEigen` of a nearby speed; its eigenvalues are used as ``hint``.
    harmonics
        Ignored (Floquet has no truncation); accepted so sweeps can pass it.

    Returns
    -------
    SpeedEigen
        Fixed-frame exponents, ``max_growth = max ln|rho| / T`` and ``info`` with
        ``multipliers``, ``period_s``, ``steps``, ``error_estimate``, ``converged``,
        ``branch``, ``stable``.
    """
    n = system.ndof
    shift = 1j * system.rotation_sign * omega if system.frame == "rotating" else 0.0
    if omega == 0:
        fo = first_order(system, 1.0)
        lam, vec = sla.eig(fo.matrix(0.0))
        lam_fixed = lam + 0.0j
        order = np.lexsort((lam_fixed.real, np.abs(lam_fixed.imag)))
        return SpeedEigen(
            omega=0.0,
            eigenvalues=lam_fixed[order],
            max_growth=float(np.max(lam.real)),
            modes=vec[:n, order],
            method="floquet",
            info={"multipliers": None, "period_s": math.inf, "steps": 0, "branch": "constant"},
        )
    basis = None
    if reduce_modes is not None:
        from rotorlab.solve.reduction import cached_reduction

        red = cached_reduction(system, int(reduce_modes))
        system, basis = red.system, red.basis
        n = system.ndof
    phi_T, phi_nodes, minfo = monodromy(
        system, omega, steps=steps, tol=tol, max_steps=max_steps, scheme=scheme
    )
    T = math.pi / omega
    rho, vecs = sla.eig(phi_T)
    if np.any(rho == 0):
        raise SolverError(f"singular monodromy matrix at omega={omega:.6g} rad/s")
    lam0 = np.log(rho.astype(complex)) / T
    if previous is not None and hint is None:
        hint = previous.eigenvalues
    k = np.zeros(len(rho), dtype=int)
    if hint is not None:
        hint_rot = np.asarray(hint, dtype=complex) - shift
        for i, l0 in enumerate(lam0):
            # branch k minimising the distance to the nearest hint
            kk = np.round((hint_rot.imag - l0.imag) / (2 * omega))
            d = np.abs(l0 + 2j * omega * kk - hint_rot)
            k[i] = int(kk[np.argmin(d)])
        used = "hint"
    elif branch == "harmonic":
        lam_avg = _averaged_eigenvalues(system, omega)
        for i in range(len(rho)):
            k[i] = _dominant_harmonic(phi_nodes, vecs[:, i], lam0[i], T, n, lam_avg)
        used = "harmonic"
    elif branch == "principal":
        used = "principal"
    else:
        raise SolverError(
            f"unknown Floquet branch rule {branch!r}; expected 'harmonic' or 'principal'"
        )
    lam = lam0 + 2j * omega * k + shift
    order = np.lexsort((lam.real, np.abs(lam.imag)))
    growth = float(np.max(np.log(np.abs(rho)))) / T
    info = {
        "multipliers": rho[order],
        "period_s": T,
        "branch": used,
        "branch_index": k[order],
        "stable": bool(np.max(np.abs(rho)) < 1.0),
        "reduced_modes": reduce_modes,
        **minfo,
    }
    return SpeedEigen(
        omega=float(omega),
        eigenvalues=lam[order],
        max_growth=growth,
        modes=vecs[:n, order] if basis is None else basis @ vecs[:n, order],
        method="floquet",
        info=info,
    )
