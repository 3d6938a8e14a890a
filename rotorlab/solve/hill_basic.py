"""Hill's method building blocks: harmonic-balance matrices and basic-eigenvalue selection.

First-order form of ``M(t) q'' + C(t) q' + K(t) q = 0`` with ``x = [q, q']``::

    P(t) x' = Q(t) x,   P = [[I, 0], [0, M]],   Q = [[0, I], [-K, -C]]

With ``x = exp(lambda t) sum_u X_u exp(j u 2 Omega t)``, ``u = -U..U``, balancing
``exp(j u 2 Omega t)`` gives (thesis eq. 6.58-6.66, Appendix E.1)::

    lambda P^ X = (Q^ - j 2 Omega P^ N) X,   N = blockdiag(u I)

with the block Toeplitz matrices ``P^[u, u'] = P_{u - u'}``, ``Q^[u, u'] = Q_{u - u'}``.
"""

from __future__ import annotations

import numpy as np

from rotorlab.model.system import PeriodicSystem


def toeplitz_blocks(parts: dict[int, np.ndarray], n: int, U: int) -> np.ndarray:
    """Block Toeplitz matrix ``T[u, u'] = A_{u - u'}`` for ``u, u' = -U..U``."""
    nb = 2 * U + 1
    T = np.zeros((nb * n, nb * n), dtype=complex)
    for k, a in parts.items():
        if abs(k) > 2 * U:
            continue
        for i in range(nb):
            j = i - k
            if 0 <= j < nb:
                T[i * n : (i + 1) * n, j * n : (j + 1) * n] += a
    return T


def hill_eigenproblem(
    system: PeriodicSystem, omega: float, U: int
) -> tuple[np.ndarray, np.ndarray | None]:
    """Hill matrices ``(A, B)`` with ``A X = lambda B X`` (``B`` is ``None`` when it is the identity).

    When the mass matrix is constant the problem is reduced to standard form
    ``(P0^-1 Q^ - j 2 Omega N) X = lambda X``.
    """
    n = system.ndof
    Mk, Ck, Kk = system.matrices(omega)
    eye = np.eye(n)
    zero = np.zeros((n, n))
    shifts = np.repeat(np.arange(-U, U + 1), 2 * n)
    if system.M.is_constant:
        M0 = Mk[0].real if not np.iscomplexobj(Mk[0]) or not np.any(Mk[0].imag) else Mk[0]
        keys = sorted(set(Ck) | set(Kk))
        rhs = np.hstack([np.hstack([Kk.get(k, zero), Ck.get(k, zero)]) for k in keys])
        sol = -np.linalg.solve(M0, rhs)  # one factorization for every harmonic
        q_parts: dict[int, np.ndarray] = {}
        for i, k in enumerate(keys):
            top = np.hstack([zero, eye if k == 0 else zero])
            q_parts[k] = np.vstack([top, sol[:, 2 * n * i : 2 * n * (i + 1)]])
        if 0 not in q_parts:
            q_parts[0] = np.vstack([np.hstack([zero, eye]), np.hstack([zero, zero])])
        A = toeplitz_blocks(q_parts, 2 * n, U)
        A[np.diag_indices_from(A)] -= 1j * 2.0 * omega * shifts
        return A, None
    p_parts: dict[int, np.ndarray] = {}
    q_parts = {}
    for k in sorted(set(Mk) | set(Ck) | set(Kk)):
        mm = Mk.get(k, zero)
        p_parts[k] = np.block([[eye if k == 0 else zero, zero], [zero, mm]])
        q_parts[k] = np.block(
            [[zero, eye if k == 0 else zero], [-Kk.get(k, zero), -Ck.get(k, zero)]]
        )
    P = toeplitz_blocks(p_parts, 2 * n, U)
    Q = toeplitz_blocks(q_parts, 2 * n, U)
    A = Q - 1j * 2.0 * omega * (P * shifts[None, :])
    return A, P


def block_energy(vectors: np.ndarray, n: int, U: int) -> np.ndarray:
    """Fraction of each eigenvector's displacement energy per harmonic block, shape (2U+1, nvec)."""
    nb = 2 * U + 1
    v = vectors.reshape(nb, 2 * n, -1)[:, :n, :]
    e = np.sum(np.abs(v) ** 2, axis=1)
    tot = e.sum(axis=0)
    tot[tot == 0] = 1.0
    return e / tot


def select_basic(
    lam: np.ndarray,
    vectors: np.ndarray,
    n: int,
    U: int,
    omega: float,
    *,
    previous: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the 2N basic eigenvalues among the 2N(2U+1) Hill eigenvalues.

    Criterion: the harmonic centroid ``c = sum_u u e_u`` of each eigenvector's
    displacement energy ``e_u``; a basic eigenvalue is the copy whose eigenvector is
    the most centred (|c| smallest; Lazarus & Thomas 2010), so it is also the copy
    least affected by the truncation at ``|u| = U``. Candidates are accepted in
    order of |c|; one that is a shifted copy ``lambda_j + j 2 Omega m`` (m != 0)
    of an accepted one with the same eigenvector shape shifted by m blocks is
    rejected. With ``previous`` (the basic fixed-frame-independent eigenvalues of a
    nearby speed), a nearly half-way eigenvector (|c| > 0.35) is replaced by the
    copy closest to the previous set.

    Returns
    -------
    (indices, shift)
        ``indices`` into ``lam`` of the basic eigenvalues and the integer block
        shift ``m`` to apply (``lambda + j 2 Omega m``, eigenvector blocks moved by m)
        that the continuity rule chose (0 unless ``previous`` moved it).
    """
    nb = 2 * U + 1
    energy = block_energy(vectors, n, U)
    u = np.arange(-U, U + 1)
    centroid = u @ energy
    order = np.argsort(np.abs(centroid), kind="stable")
    want = 2 * n
    accepted: list[int] = []
    vv = vectors.reshape(nb, 2 * n, -1)[:, :n, :]
    norms = np.sqrt(np.sum(np.abs(vv) ** 2, axis=(0, 1)))
    norms[norms == 0] = 1.0
    scale = max(float(np.max(np.abs(lam), initial=0.0)), 2.0 * abs(omega), 1e-300)
    for i in order:
        if len(accepted) == want:
            break
        dup = False
        for j in accepted:
            d = lam[i] - lam[j]
            if omega == 0.0:
                continue
            m = int(np.round(d.imag / (2.0 * omega)))
            if (
                m == 0
                or abs(m) >= nb
                or abs(d - 1j * 2.0 * omega * m) > 1e-6 * scale + 1e-3 * abs(2.0 * omega)
            ):
                continue
            # is vector i the vector j shifted by m blocks?  X_i[u] ~ X_j[u + m]
            a = vv[:, :, i]
            b = np.zeros_like(a)
            if m > 0:
                b[: nb - m] = vv[m:, :, j]
            else:
                b[-m:] = vv[: nb + m, :, j]
            overlap = abs(np.vdot(b.ravel(), a.ravel())) / (norms[i] * norms[j])
            if overlap > 0.5:
                dup = True
                break
        if not dup:
            accepted.append(int(i))
    if len(accepted) < want:  # degenerate: fill by centroid
        rest = [int(i) for i in order if int(i) not in accepted]
        accepted += rest[: want - len(accepted)]
    idx = np.array(accepted, dtype=int)
    shift = np.zeros(idx.size, dtype=int)
    if previous is not None and len(previous) and omega != 0.0:
        prev = np.asarray(previous)
        for a, i in enumerate(idx):
            if abs(centroid[i]) <= 0.35:
                continue
            cands = [0, -1, 1]
            dist = [np.min(np.abs(prev - (lam[i] + 1j * 2.0 * omega * mm))) for mm in cands]
            shift[a] = cands[int(np.argmin(dist))]
    return idx, shift


def shift_vector_blocks(vec: np.ndarray, m: int, nb: int) -> np.ndarray:
    """Eigenvector of the copy ``lambda + j 2 Omega m``: blocks moved by ``m`` (X'[u] = X[u + m])."""
    blocks = vec.reshape(nb, -1)
    out = np.zeros_like(blocks)
    if m == 0:
        return vec
    if m > 0:
        out[: nb - m] = blocks[m:]
    else:
        out[-m:] = blocks[: nb + m]
    return out.ravel()
