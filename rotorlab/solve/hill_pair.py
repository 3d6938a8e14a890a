"""The two full-order Hill eigenvalues nearest a point: a parametric tongue's edge function.

Inside an undamped tongue two eigenvalue copies have collided and left the imaginary axis
(``mu = +-g + j w``); outside, they are two imaginary eigenvalues ``j w_a``, ``j w_b``. The
*discriminant* of the pair, ``q = ((mu_1 - mu_2) / 2)^2``, is ``g^2`` inside and
``-((w_a - w_b) / 2)^2`` outside: the signed square of the tongue's edge function, analytic
in speed through the edge (where the pair is defective and each eigenvalue on its own is
ill-conditioned, the pair's invariant subspace and ``q`` are not).

The pair is found by subspace iteration with the shift-inverted linearization of the
full model's Hill operator at truncation ``U``::

    Z(lambda)[u, v] = s_v^2 M_{u-v} + s_v C_{u-v} + K_{u-v},   s_v = lambda + j 2 v Omega,

on a two-dimensional subspace of the first-order states ``[x; lambda x]``: one banded LU of
``Z(sigma)`` per speed, two solves per step; it converges at the ratio of the pair's
distance from ``sigma`` to the third nearest eigenvalue's. The projected ``2 x 2`` matrix's
eigenvalues are eigenvalues of the full truncated Hill problem (those the dense
full-order Hill matrix has) once the subspace is invariant (residual below ``tol``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import zgbtrf, zgbtrs

from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.speed_results import SpeedEigen

#: relative residual of the invariant subspace at which the pair counts as converged
PAIR_TOL = 1e-11
#: subspace steps at most (per speed)
PAIR_STEPS = 40


@dataclass
class HillPair:
    """The pair of full-order Hill eigenvalues nearest ``sigma`` at one speed.

    Attributes
    ----------
    omega, harmonics
        Speed [rad/s] and truncation U.
    eigenvalues
        The two eigenvalues [1/s] (eigenvalues of the ``2 x 2`` projected matrix).
    discriminant
        ``((mu_1 - mu_2) / 2)^2`` (real part; real for a conservative system): ``g^2`` for a
        growing pair ``+-g + j w``, ``-(gap / 2)^2`` for two imaginary ones.
    residual
        Relative residual of the invariant subspace (what is left).
    converged
        Whether ``residual <= tol`` was reached.
    axis_offset
        ``|Re(mu_1 + mu_2)| / 2``: the pair's distance from the imaginary axis (round-off
        for the two exponents of a conservative system that collide, ``+-g + j w`` or
        ``j w_a``, ``j w_b``; a growing eigenvalue paired with an unrelated one shows).
    subspace
        Orthonormal basis of the pair's states ``[x; lambda x]`` (``2 n (2U + 1)`` x 2): the
        start at a neighbouring speed.
    steps
        Subspace steps used.
    """

    omega: float
    harmonics: int
    eigenvalues: np.ndarray
    discriminant: float
    residual: float
    converged: bool
    axis_offset: float
    subspace: np.ndarray
    steps: int

    @property
    def center(self) -> complex:
        """Mean of the two eigenvalues (the next shift)."""
        return complex(np.mean(self.eigenvalues))


class HillOperator:
    """The full model's Hill operator ``Z(lambda) = lambda^2 A2 + lambda A1 + A0`` at one
    speed and truncation U (harmonic-major unknowns ``(u + U) n + i``, ``u = -U .. U``):
    block-Toeplitz products and banded LU factorizations (LAPACK ``zgbtrf``)."""

    def __init__(self, system: PeriodicSystem, omega: float, U: int) -> None:
        Mk, Ck, Kk = system.matrices(float(omega))
        self.n, self.U, self.nb = system.ndof, int(U), 2 * int(U) + 1
        self.N = self.n * self.nb
        self.d = 2j * float(omega) * np.arange(-self.U, self.U + 1)
        keep = lambda parts: {k: np.asarray(a) for k, a in parts.items() if abs(k) < self.nb}  # noqa: E731
        self.M, self.C, self.K = keep(Mk), keep(Ck), keep(Kk)
        hmax = max((abs(k) for p in (self.M, self.C, self.K) for k in p), default=0)
        b_fe = 0
        for p in (self.M, self.C, self.K):
            for a in p.values():
                i, j = np.nonzero(a)
                if i.size:
                    b_fe = max(b_fe, int(np.max(np.abs(i - j))))
        self.bw = min(hmax * self.n + b_fe, self.N - 1)

    def _toeplitz(self, parts: dict[int, np.ndarray], x: np.ndarray) -> np.ndarray:
        """``sum_k P_k x_{u-k}`` per block u (x: ``(nb, n, m)``)."""
        out = np.zeros_like(x)
        for k, a in parts.items():
            if k >= 0:
                out[k:] += np.matmul(a, x[: self.nb - k])
            else:
                out[:k] += np.matmul(a, x[-k:])
        return out

    def shifted(self, sigma: complex, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``A2 y + (A1 + sigma A2) x`` for ``x``, ``y`` of shape ``(N, m)`` (``A1``: blocks
        ``2 d_v M_{u-v} + C_{u-v}``, ``d_v = j 2 v Omega``; ``A2``: ``M_{u-v}``)."""
        xb = x.reshape(self.nb, self.n, -1)
        yb = y.reshape(self.nb, self.n, -1)
        out = self._toeplitz(self.M, yb + (complex(sigma) + 2.0 * self.d)[:, None, None] * xb)
        out += self._toeplitz(self.C, xb)
        return out.reshape(self.N, -1)

    def factor(self, sigma: complex) -> tuple[np.ndarray, np.ndarray]:
        """Banded LU of ``Z(sigma)`` (``zgbtrf``; raises on an exactly singular matrix)."""
        n, nb, bw, N = self.n, self.nb, self.bw, self.N
        s = complex(sigma) + self.d  # s_v
        ab = np.zeros((3 * bw + 1, N), dtype=complex)
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        for k in set(self.M) | set(self.C) | set(self.K):
            v = np.arange(max(0, -k), min(nb, nb - k))
            blk = np.zeros((v.size, n, n), dtype=complex)
            sv = s[v][:, None, None]
            if k in self.M:
                blk += sv * sv * self.M[k]
            if k in self.C:
                blk += sv * self.C[k]
            if k in self.K:
                blk += self.K[k]
            # block (u, v) = (v + k, v): entry (i, j) at row u n + i, column v n + j
            off = k * n + i - j
            inside = np.abs(off) <= bw
            cols = v[:, None] * n + j[inside][None, :]
            ab[(2 * bw + off[inside])[None, :], cols] = blk[:, inside]
        lu, piv, info = zgbtrf(ab, bw, bw, overwrite_ab=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"Z(sigma) singular at sigma = {sigma}")
        return lu, piv

    def solve(self, factors: tuple[np.ndarray, np.ndarray], b: np.ndarray) -> np.ndarray:
        """``Z(sigma)^-1 b`` with :meth:`factor`'s result (``b``: ``(N, m)``)."""
        lu, piv = factors
        out = np.empty_like(b)
        for c in range(b.shape[1]):
            out[:, c], _ = zgbtrs(lu, self.bw, self.bw, b[:, c], piv)
        return out


def _orth(Y: np.ndarray) -> np.ndarray:
    q, _ = np.linalg.qr(Y)
    return q


def hill_pair(
    system: PeriodicSystem,
    omega: float,
    U: int,
    sigma: complex,
    start: np.ndarray | None = None,
    *,
    tol: float = PAIR_TOL,
    max_steps: int = PAIR_STEPS,
) -> HillPair:
    """The two full-order Hill eigenvalues nearest ``sigma`` at ``omega`` and truncation U.

    Parameters
    ----------
    system
        Periodic fixed-frame system (full model).
    omega, U
        Speed [rad/s] and truncation.
    sigma
        Shift [1/s]: the pair is the two eigenvalues nearest it.
    start
        Start subspace (``2 n (2U + 1)`` rows, one or two columns; e.g. a neighbouring
        speed's :attr:`HillPair.subspace`); completed by fixed pseudo-random columns.
    tol, max_steps
        Relative residual of the invariant subspace to reach, and the steps allowed.
    """
    op = HillOperator(system, omega, U)
    N = op.N
    sigma = complex(sigma)
    lu = op.factor(sigma)

    def apply(Q: np.ndarray) -> np.ndarray:
        # (A - sigma B)^-1 B [x; y] for A = [[0, I], [-A0, -A1]], B = [[I, 0], [0, A2]]:
        # z1 = -Z(sigma)^-1 (A2 y + (A1 + sigma A2) x), z2 = x + sigma z1
        x, y = Q[:N], Q[N:]
        z1 = -op.solve(lu, op.shifted(sigma, x, y))
        return np.vstack([z1, x + sigma * z1])

    rng = np.random.default_rng(12345)
    cols = [] if start is None else [np.asarray(start, dtype=complex).reshape(2 * N, -1)]
    have = 0 if start is None else cols[0].shape[1]
    if have < 2:
        cols.append(
            rng.standard_normal((2 * N, 2 - have)) + 1j * rng.standard_normal((2 * N, 2 - have))
        )
    Q = _orth(np.hstack(cols)[:, :2])
    res = np.inf
    H = np.eye(2, dtype=complex)
    steps = 0
    while steps < max_steps and not res <= tol:
        Y = apply(Q)
        H = Q.conj().T @ Y
        res = float(np.linalg.norm(Y - Q @ H) / max(np.linalg.norm(Y), 1e-300))
        Q = _orth(Y)
        steps += 1
    theta = np.linalg.eigvals(H)
    mu = sigma + 1.0 / theta
    # discriminant from the 2 x 2 matrix G = sigma I + H^-1 (eigenvalues mu): smooth through
    # the collision, where the two eigenvalues themselves are ill-conditioned
    G = sigma * np.eye(2) + np.linalg.inv(H)
    disc = complex(0.25 * (G[0, 0] - G[1, 1]) ** 2 + G[0, 1] * G[1, 0])
    return HillPair(
        omega=float(omega),
        harmonics=int(U),
        eigenvalues=mu,
        discriminant=float(disc.real),
        residual=res,
        converged=bool(res <= tol),
        axis_offset=float(abs((G[0, 0] + G[1, 1]).real) / 2.0),
        subspace=Q,
        steps=steps,
    )


class PairFailed(Exception):
    """The pair discriminant does not apply here (see :class:`PairDiscriminant`)."""


def _start_states(e: SpeedEigen, lock: complex, U: int) -> np.ndarray | None:
    """The two eigenvectors of ``e`` (a grid result with eigenvectors) nearest ``lock`` as
    first-order states ``[x; lambda x]`` at truncation ``U`` (zero blocks padded)."""
    lam = np.asarray(e.eigenvalues)
    blocks = e.info.get("blocks")
    Ue = int(e.info["harmonics"])
    if blocks is None or lam.size < 2 or Ue > U:
        return None
    idx = np.argsort(np.abs(lam - lock))[:2]
    n = blocks.shape[1]
    x = np.zeros((2 * U + 1, n, 2), dtype=complex)
    x[U - Ue : U + Ue + 1] = blocks[:, :, idx]
    x = x.reshape(-1, 2)
    return np.vstack([x, x * lam[idx]])


class PairDiscriminant:
    """A conservative system's tongue edge function near a growing eigenvalue: ``q(omega)``,
    the discriminant of the full-order pair (:func:`hill_pair`) at truncation U.

    ``inside`` is a grid result with eigenvectors at an unstable speed; its single growing
    eigenvalue (``Re > threshold``) sets the shift, its pair of eigenvectors the start.
    Each evaluation starts from the nearest speed evaluated before (its subspace, and the
    mean of its pair as the shift). :class:`PairFailed` is raised, so that the caller
    uses its general edge function, where this does not apply: not exactly one growing
    eigenvalue at ``inside`` (at construction), a pair not converged, or not symmetric
    about the imaginary axis (``axis_offset`` above ``threshold``: not the two colliding
    exponents).
    """

    def __init__(self, system: PeriodicSystem, inside: SpeedEigen, U: int, threshold: float):
        lam = np.asarray(inside.eigenvalues)
        grow = lam[lam.real > threshold]
        if grow.size != 1:
            raise PairFailed(f"{grow.size} growing eigenvalues at {inside.omega} rad/s")
        lock = complex(grow[0])
        self.system, self.U, self.threshold = system, int(U), float(threshold)
        self.center = 1j * lock.imag
        self.start = _start_states(inside, lock, self.U)
        self.pairs: list[HillPair] = []

    @property
    def evaluations(self) -> int:
        return len(self.pairs)

    def __call__(self, omega: float) -> float:
        om = float(omega)
        for p in self.pairs:
            if p.omega == om:
                return p.discriminant
        if self.pairs:
            near = min(self.pairs, key=lambda p: abs(p.omega - om))
            sub, sig = near.subspace, near.center
        else:
            sub, sig = self.start, self.center
        try:
            p = hill_pair(self.system, om, self.U, sig, sub)
        except np.linalg.LinAlgError as exc:
            raise PairFailed(str(exc)) from exc
        if not p.converged or p.axis_offset > self.threshold:
            raise PairFailed(f"pair at {om} rad/s: residual {p.residual:.1e}")
        self.pairs.append(p)
        return p.discriminant
