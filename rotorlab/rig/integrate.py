"""Time integration of a periodic rotor model along a speed profile (fixed frame).

Equation (fixed frame, N DOFs)::

    M(psi, W) q'' + C(psi, W) q' + K(psi, W) q = f(psi, W, W') + f_stop(q)

with the rotor angle ``psi(t)`` and speed ``W(t) = psi'`` from a
:class:`rotorlab.rig.profile.SpeedProfile` (closed form, exact during acceleration).
The coefficients are those of :class:`rotorlab.model.system.PeriodicSystem` with the
constant-speed phase ``W t`` replaced by ``psi(t)`` and the speed powers ``W**p``
evaluated at the instantaneous speed::

    A(t) = sum Omega(t)**p A[p, k] exp(j k 2 psi(t)),
    f(t) = sum F[p, n] c_p,n(t) exp(j n psi(t)),   c = W**p, except
    c_2,n = W**2 - j W' / n  (n != 0)

The last line is the exact inertial load of an unbalance (``-(1/n^2) d^2/dt^2 e^{j n psi}``),
so the forcing includes the tangential term ``m eps W'`` during acceleration.
**Neglected under angular acceleration**: terms proportional to ``W'`` in the
coefficient matrices themselves (e.g. ``J_p W'`` couplings of disk tilts in FE models,
from differentiating the gyroscopic term; the 2-DOF Laval models have none, so for them
the equation is exact), and the torsional degree of freedom (the speed is imposed).

**Scheme** (linear part exact in structure, fixed step ``h``): the state
``x = [q, q', 1]`` obeys ``x' = A~(t) x`` with the load as the last column of ``A~``,
advanced by a fourth-order Magnus integrator with the two Gauss-Legendre nodes
``c = 1/2 -+ sqrt(3)/6``:

* ``"magnus4"``: ``x+ = expm(h/2 (A1 + A2) + sqrt(3)/12 h^2 [A2, A1]) x``;
* ``"cf4"``: the commutator-free form (Blanes & Moan 2006)
  ``x+ = expm(h (b2 A1 + b1 A2)) expm(h (b1 A1 + b2 A2)) x``, ``b1,2 = 1/4 +- sqrt(3)/6``,
  which stays bounded for stiff FE models (``h |lambda| >> 1``);

both have global error O(h^4) (tested in tests/rig). ``"auto"`` takes magnus4 when
``h`` times the spectral radius of ``A~`` is at most 1, else cf4. Constant coefficients
with constant forcing are integrated exactly whatever ``h``.

**Stopper** contact (non-smooth, :mod:`rotorlab.rig.stopper`) is added by Strang
splitting: a half-step velocity kick ``q' += h/2 M0^-1 f_stop(q, q')`` before and after each
linear step (``M0`` the mean mass matrix). That is second order while in contact and
first order at the contact onset instants; stable while ``h sqrt(k_c / m) < 2``
(simulate keeps it below 0.5).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from rotorlab.model.system import PeriodicSystem
from rotorlab.rig.profile import SpeedProfile

_G = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)
_B = (0.25 + math.sqrt(3.0) / 6.0, 0.25 - math.sqrt(3.0) / 6.0)
SCHEMES = ("auto", "magnus4", "cf4")


@dataclass
class Contact:
    """Stopper data for the integrator (SI): DOF indices, centre, clearance, stiffness."""

    dofs: tuple[int, int]
    centre: tuple[float, float]
    clearance: float
    stiffness: float
    friction: float = 0.0
    shaft_radius: float = 0.0
    rotation_sign: int = 1


@dataclass
class Chunk:
    """Integrated states at consecutive steps.

    Attributes
    ----------
    i0
        Global index of the first step end in ``q`` (time ``(i0) * h``; index 0 is the
        initial state).
    q
        (steps, N) displacements at the step ends.
    contact
        (steps,) True where the stopper pushed at that step.
    """

    i0: int
    q: np.ndarray
    contact: np.ndarray


class _Terms:
    """``sum c(t) A_term`` evaluated in batches (conjugate pairs folded into ``2 Re``)."""

    def __init__(self, terms: dict[tuple[int, int], np.ndarray], shape: tuple[int, ...]) -> None:
        keys, mats = [], []
        for (p, k), a in terms.items():
            if k < 0 and (p, -k) in terms:
                continue  # folded into its k > 0 partner
            factor = 2.0 if k > 0 and (p, -k) in terms else 1.0
            keys.append((p, k))
            mats.append(factor * np.asarray(a, dtype=complex))
        self.keys = keys
        self.shape = shape
        stack = np.array(mats) if mats else np.zeros((0, *shape), dtype=complex)
        self.re = np.ascontiguousarray(stack.real)
        self.im = np.ascontiguousarray(stack.imag)
        self.constant = all(k == 0 and p == 0 for p, k in self.keys)

    def values(self, w: np.ndarray, phases: np.ndarray, dw: np.ndarray | None = None) -> np.ndarray:
        if not self.keys:
            return np.zeros((w.size, *self.shape))
        cr = np.empty((w.size, len(self.keys)))
        ci = np.empty((w.size, len(self.keys)))
        for j, (p, k) in enumerate(self.keys):
            c = w**p if p else np.ones_like(w)
            if dw is not None and p == 2 and k != 0:
                c = w * w - 1j * dw / k
            c = c * np.exp(1j * k * phases)
            cr[:, j], ci[:, j] = c.real, c.imag
        return np.tensordot(cr, self.re, axes=1) - np.tensordot(ci, self.im, axes=1)


class LinearRig:
    """First-order, load-augmented form ``x' = A~(t) x`` of a fixed-frame system on a profile.

    Parameters
    ----------
    system
        Fixed-frame :class:`PeriodicSystem`.
    profile
        Speed profile.
    loads
        Names of the system's loads to apply (absent names are ignored).
    """

    def __init__(
        self,
        system: PeriodicSystem,
        profile: SpeedProfile,
        *,
        loads: tuple[str, ...] = ("unbalance", "gravity"),
    ) -> None:
        if system.frame != "fixed":
            raise ValueError(
                "the rig integrates in the fixed frame; assemble the model with frame='fixed'"
            )
        self.system = system
        self.profile = profile
        n = system.ndof
        self.n = n
        self.K = _Terms(dict(system.K.terms), (n, n))
        self.C = _Terms(dict(system.C.terms), (n, n))
        self.M = _Terms(dict(system.M.terms), (n, n))
        fterms: dict[tuple[int, int], np.ndarray] = {}
        for name in loads:
            f = system.loads.get(name)
            if f is None:
                continue
            for key, v in f.terms.items():
                fterms[key] = fterms[key] + v if key in fterms else np.asarray(v, dtype=complex)
        self.F = _Terms(fterms, (n,))
        m0 = np.real(system.M.harmonics(0.0)[0]) if system.M.terms else np.eye(n)
        self.m0_inv = np.linalg.inv(m0)
        self.m_constant = self.M.constant

    def matrices(self, ts: np.ndarray) -> np.ndarray:
        """``A~(t)`` at all ``ts``: ``(len(ts), 2N+1, 2N+1)``."""
        n = self.n
        psi, w, dw = self.profile.at(ts)
        two = 2.0 * psi
        K = self.K.values(w, two)
        C = self.C.values(w, two)
        f = self.F.values(w, psi, dw)
        rhs = np.concatenate([K, C, f[:, :, None]], axis=2)
        if self.m_constant:
            sol = self.m0_inv @ rhs
        else:
            sol = np.linalg.solve(self.M.values(w, two), rhs)
        a = np.zeros((ts.size, 2 * n + 1, 2 * n + 1))
        a[:, :n, n : 2 * n] = np.eye(n)
        a[:, n : 2 * n, : 2 * n] = -sol[:, :, : 2 * n]
        a[:, n : 2 * n, 2 * n] = sol[:, :, 2 * n]
        return a

    def spectral_radius(self, ts: np.ndarray) -> float:
        """Largest eigenvalue magnitude of ``A~`` over ``ts`` (the unforced block)."""
        a = self.matrices(ts)[:, : 2 * self.n, : 2 * self.n]
        return float(np.max(np.abs(np.linalg.eigvals(a)), initial=0.0))

    def step_matrices(self, t0: np.ndarray, h: float, scheme: str) -> np.ndarray:
        """Propagators ``E_i`` with ``x(t0_i + h) = E_i x(t0_i)`` (linear part).

        The exponentials are taken of the balanced matrices ``D A D^-1`` with
        ``D = diag(1, 1/w_s, 1)`` (``w_s`` the mean-stiffness frequency scale), so that
        displacement and velocity blocks have comparable norms.
        """
        A1 = self._balanced(self.matrices(t0 + _G[0] * h))
        A2 = self._balanced(self.matrices(t0 + _G[1] * h))
        if scheme == "magnus4":
            comm = A2 @ A1 - A1 @ A2
            E = expm_batch(0.5 * h * (A1 + A2) + (math.sqrt(3.0) / 12.0) * h * h * comm)
        else:
            E = expm_batch(h * (_B[1] * A1 + _B[0] * A2)) @ expm_batch(
                h * (_B[0] * A1 + _B[1] * A2)
            )
        d = self._scale
        return E * (1.0 / d)[None, :, None] * d[None, None, :]

    @property
    def _scale(self) -> np.ndarray:
        if not hasattr(self, "_d"):
            n = self.n
            a = self.matrices(np.zeros(1))[0]
            ws = math.sqrt(max(float(np.max(np.abs(np.linalg.eigvals(a[n : 2 * n, :n])))), 1e-12))
            self._d = np.concatenate([np.ones(n), np.full(n, 1.0 / ws), [1.0]])
        return self._d

    def _balanced(self, a: np.ndarray) -> np.ndarray:
        d = self._scale
        return a * d[None, :, None] / d[None, None, :]


def expm_batch(x: np.ndarray, *, degree: int = 16) -> np.ndarray:
    """Matrix exponentials of a stack ``(m, k, k)`` by scaling and squaring of the Taylor series.

    One scaling ``2^-s`` for the whole stack brings every 1-norm to <= 1; the degree-16
    Taylor polynomial then has a truncation error below ``1/17! = 2.8e-15`` relative.
    (``scipy.linalg.expm`` takes about 0.7 ms per 5x5 matrix of this kind here, 50x more.)
    """
    norm = float(np.max(np.abs(x).sum(axis=1), initial=0.0))
    s = max(0, math.ceil(math.log2(norm))) if norm > 1.0 else 0
    y = x / (2.0**s)
    eye = np.eye(x.shape[-1])
    e = eye + y / degree
    for k in range(degree - 1, 0, -1):
        e = eye + (y @ e) / k
    for _ in range(s):
        e = e @ e
    return e


def choose_scheme(rig: LinearRig, h: float, scheme: str) -> str:
    """Resolve ``"auto"``: magnus4 when ``h * spectral radius <= 1``, else cf4."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r}; expected one of {SCHEMES}")
    if scheme != "auto":
        return scheme
    ts = np.linspace(0.0, max(rig.profile.t_end, 1e-3), 7)
    return "magnus4" if h * rig.spectral_radius(ts) <= 1.0 else "cf4"


def integrate(
    rig: LinearRig,
    *,
    step_s: float,
    n_steps: int,
    x0: np.ndarray,
    contact: Contact | None = None,
    scheme: str = "auto",
    chunk_steps: int = 2048,
    progress: Callable[[int], None] | None = None,
) -> Iterator[Chunk]:
    """Integrate ``n_steps`` fixed steps of ``step_s`` from ``t = 0``; yields :class:`Chunk`.

    Parameters
    ----------
    rig
        The linear system on its profile.
    step_s
        Step ``h`` [s].
    n_steps
        Number of steps.
    x0
        Initial state ``[q, q']`` (2N,).
    contact
        Stopper (``None``: no stopper).
    scheme
        ``"auto"``, ``"magnus4"`` or ``"cf4"`` (module docstring).
    chunk_steps
        Steps per batch of propagators (memory ``chunk_steps (2N+1)^2`` doubles).
    progress
        Called with the number of steps done after each chunk.
    """
    n = rig.n
    h = float(step_s)
    scheme = choose_scheme(rig, h, scheme)
    x = np.concatenate([np.asarray(x0, dtype=float), [1.0]])
    if contact is not None:
        ia, ib = contact.dofs
        cy, cz = contact.centre
        clr, kc = contact.clearance, contact.stiffness
        mu, rs, sg = contact.friction, contact.shaft_radius, contact.rotation_sign
        cols = rig.m0_inv[:, [ia, ib]] * (0.5 * h)  # half-step kick per unit force
        va = n + np.arange(n)
        via, vib = n + ia, n + ib

        def kick(x: np.ndarray, w: float) -> bool:
            dy, dz = x[ia] - cy, x[ib] - cz
            r = math.hypot(dy, dz)
            if r <= clr:
                return False
            nrm = kc * (r - clr)
            ny, nz = dy / r, dz / r
            fy, fz = -nrm * ny, -nrm * nz
            if mu:
                ty, tz = -sg * nz, sg * ny  # tangent in the rotation sense
                slide = x[via] * ty + x[vib] * tz + w * rs
                ft = -mu * nrm * math.tanh(slide / 1e-3)
                fy += ft * ty
                fz += ft * tz
            x[va] += cols @ np.array([fy, fz])
            return True

    done = 0
    while done < n_steps:
        m = min(chunk_steps, n_steps - done)
        t0 = (done + np.arange(m)) * h
        E = rig.step_matrices(t0, h, scheme)
        q = np.empty((m, n))
        hit = np.zeros(m, dtype=bool)
        if contact is None:
            for i in range(m):
                x = E[i] @ x
                q[i] = x[:n]
        else:
            w_ends = rig.profile.at(np.concatenate([t0, [t0[-1] + h]]))[1].tolist()
            for i in range(m):
                hit_a = kick(x, w_ends[i])
                x = E[i] @ x
                hit_b = kick(x, w_ends[i + 1])
                hit[i] = hit_a or hit_b
                q[i] = x[:n]
        if not np.all(np.isfinite(x)):
            raise FloatingPointError(
                f"integration diverged at t = {(done + m) * h:.4f} s (step {h:g} s, scheme {scheme}); "
                "use a smaller step"
            )
        yield Chunk(done + 1, q, hit)
        done += m
        if progress is not None:
            progress(done)


def final_state(chunks: Iterator[Chunk]) -> np.ndarray:
    """Consume ``chunks`` and return the displacements at the last step."""
    last = None
    for c in chunks:
        last = c.q[-1]
    return last
