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


def _realify(A: np.ndarray, nb: int) -> np.ndarray:
    """``S^H A S`` for the unitary ``S`` that pairs harmonic blocks ``u`` and ``-u``.

    Real coefficients give ``A_{-k} = conj(A_k)``, so the block reversal ``J``
    (``X[u] -> X[-u]``) satisfies ``J A J = conj(A)`` and ``S^H A S`` is real with
    ``S = [Q+, j Q-]`` (orthonormal real bases of the +1 and -1 eigenspaces of ``J``).
    Column / row order: block 0, then ``(e_u + e_-u)/sqrt 2`` for u = 1..U, then
    ``j (e_u - e_-u)/sqrt 2`` for u = 1..U.
    """
    U = (nb - 1) // 2
    n = A.shape[0] // nb
    r2 = np.sqrt(0.5)
    hi = np.arange(U + 1, nb)  # blocks u = 1..U
    lo = U - np.arange(1, U + 1)  # blocks u = -1..-U
    a = A.reshape(nb, n, nb, n)
    c = np.concatenate(
        [
            a[:, :, U : U + 1],
            r2 * (a[:, :, hi] + a[:, :, lo]),
            1j * r2 * (a[:, :, hi] - a[:, :, lo]),
        ],
        axis=2,
    )
    r = np.concatenate(
        [c[U : U + 1], r2 * (c[hi] + c[lo]), -1j * r2 * (c[hi] - c[lo])],
        axis=0,
    )
    return r.reshape(A.shape)


def _unrealify(y: np.ndarray, nb: int) -> np.ndarray:
    """Hill eigenvectors ``X = S y`` from eigenvectors ``y`` of :func:`_realify`'s matrix."""
    U = (nb - 1) // 2
    n = y.shape[0] // nb
    r2 = np.sqrt(0.5)
    b = y.reshape(nb, n, -1)
    x = np.empty(b.shape, dtype=complex)
    x[U] = b[0]
    plus, minus = b[1 : U + 1], b[U + 1 :]
    x[U + 1 :] = r2 * (plus + 1j * minus)
    x[U - np.arange(1, U + 1)] = r2 * (plus - 1j * minus)
    return x.reshape(y.shape)


def hill_eig(
    A: np.ndarray, B: np.ndarray | None, U: int, *, vectors: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues (and right eigenvectors) of the Hill problem ``A X = lambda B X``.

    For a real periodic system (``A_{-k} = conj(A_k)``, checked to 1e-12 of the norm)
    the problem is first turned into an equivalent *real* one by the unitary
    similarity of :func:`_realify` (same eigenvalues; eigenvectors mapped back), which
    LAPACK solves about three times faster than the complex one; otherwise the
    complex problem is solved as it is. Infinite eigenvalues of a singular ``B`` are
    dropped. ``vectors=False`` skips the eigenvectors (returns None for them).
    """
    import scipy.linalg

    nb = 2 * U + 1
    mats = [A] if B is None else [A, B]
    real = []
    if U > 0 and np.iscomplexobj(A):
        for m in mats:
            r = _realify(m, nb)
            scale = max(float(np.max(np.abs(r))), 1e-300)
            if float(np.max(np.abs(r.imag))) > 1e-12 * scale:
                real = []
                break
            real.append(np.ascontiguousarray(r.real))
    use = real if real else mats
    lam, vec = (
        scipy.linalg.eig(use[0], None if B is None else use[1], right=vectors, check_finite=False)
        if vectors
        else (
            scipy.linalg.eigvals(use[0], None if B is None else use[1], check_finite=False),
            None,
        )
    )
    if B is not None:
        ok = np.isfinite(lam)
        lam = lam[ok]
        vec = None if vec is None else vec[:, ok]
    if vec is not None and real:
        vec = _unrealify(vec, nb)
    return lam, vec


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
    reference: np.ndarray | None = None,
    high_factor: float = 2.0,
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

    With ``reference`` (the 2N eigenvalues of the time-averaged system, U = 0), modes
    far above the harmonic window (``|lambda_0| > high_factor * 2 Omega (U + 1)``, e.g.
    the high bending modes of an FE shaft, whose near-degenerate copies LAPACK mixes
    so that centroids lose their meaning) are matched one-to-one to the nearest Hill
    eigenvalue (:func:`scipy.optimize.linear_sum_assignment` on ``|lambda - lambda_0|``),
    and every Hill eigenvalue that is a copy of such a mode (nearest to
    ``lambda_0 + j 2 Omega m`` of a high mode) leaves the pool; the centroid rule
    picks the rest.

    Returns
    -------
    (indices, shift)
        ``indices`` into ``lam`` of the basic eigenvalues and the integer block
        shift ``m`` to apply (``lambda + j 2 Omega m``, eigenvector blocks moved by m)
        that the continuity rule chose (0 unless ``previous`` moved it).
    """
    import scipy.optimize

    nb = 2 * U + 1
    energy = block_energy(vectors, n, U)
    u = np.arange(-U, U + 1)
    centroid = u @ energy
    order = np.argsort(np.abs(centroid), kind="stable")
    want = 2 * n
    accepted: list[int] = []
    if reference is not None and omega != 0.0 and len(reference) == want:
        ref = np.asarray(reference)
        high = np.abs(ref) > high_factor * 2.0 * abs(omega) * (U + 1)
        if np.any(high):
            # owner of every Hill eigenvalue: nearest lambda_0 + j 2 Omega m
            shifts = 2j * omega * np.arange(-2 * U, 2 * U + 1)
            dist = np.abs(lam[:, None, None] - ref[None, :, None] - shifts[None, None, :]).min(
                axis=2
            )
            owner = np.argmin(dist, axis=1)
            hk = np.flatnonzero(high)
            cost = np.abs(lam[None, :] - ref[hk, None])
            _, cols = scipy.optimize.linear_sum_assignment(cost)
            accepted = [int(c) for c in cols]
            drop = set(accepted) | set(np.flatnonzero(np.isin(owner, hk)).tolist())
            order = np.array([i for i in order if int(i) not in drop], dtype=int)
    vv = vectors.reshape(nb, 2 * n, -1)[:, :n, :]
    norms = np.sqrt(np.sum(np.abs(vv) ** 2, axis=(0, 1)))
    norms[norms == 0] = 1.0
    scale = max(float(np.max(np.abs(lam), initial=0.0)), 2.0 * abs(omega), 1e-300)
    tol_d = 1e-6 * scale + 1e-3 * abs(2.0 * omega)
    for i in order:
        if len(accepted) == want:
            break
        dup = False
        if omega != 0.0 and accepted:
            acc = np.asarray(accepted)
            d = lam[i] - lam[acc]
            m = np.round(d.imag / (2.0 * omega)).astype(int)
            close = (m != 0) & (np.abs(m) < nb) & (np.abs(d - 2j * omega * m) <= tol_d)
            for j, mj in zip(acc[close], m[close], strict=True):
                # is vector i the vector j shifted by m blocks?  X_i[u] ~ X_j[u + m]
                a_ = vv[:, :, i]
                b_ = np.zeros_like(a_)
                if mj > 0:
                    b_[: nb - mj] = vv[mj:, :, j]
                else:
                    b_[-mj:] = vv[: nb + mj, :, j]
                overlap = abs(np.vdot(b_.ravel(), a_.ravel())) / (norms[i] * norms[j])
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
