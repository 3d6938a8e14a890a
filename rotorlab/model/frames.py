"""Exact change of frame of equations of motion (thesis App. B, eq. 6.18-6.26, 6.39, 6.41).

Every element is constant in its *native* frame (shaft and disks: rotating; bearings
and external dampers: fixed). With ``phi = s Omega t`` and the block-diagonal rotation
``T(phi) = cos(phi) I + sin(phi) Jn`` (``Jn`` = 90-degree rotation of every (a, b) DOF
pair), ``q_fixed = T q_rot`` and, for constant native matrices,

* rotating -> fixed:  ``M' = T M T^T``, ``C' = T (C - 2 s Omega M Jn) T^T``,
  ``K' = T (K - Omega^2 M - s Omega C Jn) T^T``;
* fixed -> rotating:  ``M' = T^T M T``, ``C' = T^T (C + 2 s Omega M Jn) T``,
  ``K' = T^T (K - Omega^2 M + s Omega C Jn) T``.

With the projectors ``P± = (I ∓ j Jn) / 2`` (``T = e^{j phi} P+ + e^{-j phi} P-``) a
sandwich splits exactly into the harmonics k = 0, ±1 of ``2 Omega``::

    T X T^T = (P+ X P+ + P- X P-) + e^{2 j phi} P+ X P- + e^{-2 j phi} P- X P+
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

Poly = Mapping[int, np.ndarray]  # power of Omega -> constant matrix
Terms = dict[tuple[int, int], np.ndarray]


def pair_rotation_generator(n: int) -> np.ndarray:
    """``Jn``: block-diagonal ``[[0, -1], [1, 0]]`` on consecutive DOF pairs (n even)."""
    if n % 2:
        raise ValueError("DOF count must be even (pairs of lateral DOFs)")
    return np.kron(np.eye(n // 2), np.array([[0.0, -1.0], [1.0, 0.0]]))


def _jl(x: np.ndarray) -> np.ndarray:
    """``Jn @ x`` by row permutation (rows 2i <- -x[2i+1], 2i+1 <- x[2i])."""
    out = np.empty_like(x)
    out[0::2] = -x[1::2]
    out[1::2] = x[0::2]
    return out


def _jr(x: np.ndarray) -> np.ndarray:
    """``x @ Jn`` by column permutation."""
    out = np.empty_like(x)
    out[:, 0::2] = x[:, 1::2]
    out[:, 1::2] = -x[:, 0::2]
    return out


def _sandwich(x: np.ndarray, s: int, to: str) -> dict[int, np.ndarray]:
    """Harmonics ``{k: X_k}`` of ``T X T^T`` (to fixed) or ``T^T X T`` (to rotating).

    ``P+ X P+ + P- X P- = (X - Jn X Jn) / 2`` and
    ``P+ X P- = (X + Jn X Jn + j (X Jn - Jn X)) / 4`` (real X).
    """
    jxj = _jl(_jr(x))
    x0 = 0.5 * (x - jxj)
    up = 0.25 * ((x + jxj) + 1j * (_jr(x) - _jl(x)))
    if not np.any(up):
        return {0: x0}
    if to == "fixed":
        return {0: x0, s: up, -s: np.conj(up)}
    return {0: x0, -s: up, s: np.conj(up)}


def _add(terms: Terms, key: tuple[int, int], a: np.ndarray) -> None:
    terms[key] = terms[key] + a if key in terms else a


def convert_matrices(
    M: Poly, C: Poly, K: Poly, *, native: str, target: str, rotation_sign: int
) -> tuple[Terms, Terms, Terms]:
    """Express constant native-frame ``M, C, K`` (polynomials in Omega) in ``target``.

    Returns three ``{(p, k): matrix}`` term dicts for :class:`PeriodicMatrix`.
    """
    if native == target:
        conv = [{(p, 0): np.asarray(a, dtype=float) for p, a in poly.items()} for poly in (M, C, K)]
        return conv[0], conv[1], conv[2]
    if {native, target} != {"fixed", "rotating"}:
        raise ValueError(f"unknown frames {native!r} -> {target!r}")
    s = int(rotation_sign)
    sign = -1.0 if target == "fixed" else 1.0  # sign of the Jn terms
    m_out: Terms = {}
    c_out: Terms = {}
    k_out: Terms = {}

    def put(out: Terms, p: int, x: np.ndarray) -> None:
        if not np.any(x):
            return
        for k, a in _sandwich(x, s, target).items():
            _add(out, (p, k), a)

    for p, a in M.items():
        put(m_out, p, a)
        put(c_out, p + 1, sign * 2.0 * s * _jr(a))
        put(k_out, p + 2, -a)
    for p, a in C.items():
        put(c_out, p, a)
        put(k_out, p + 1, sign * s * _jr(a))
    for p, a in K.items():
        put(k_out, p, a)
    return m_out, c_out, k_out


def convert_force(
    terms: Mapping[tuple[int, int], np.ndarray], *, native: str, target: str, rotation_sign: int
) -> dict[tuple[int, int], np.ndarray]:
    """Express a native-frame force ``{(p, n): f}`` (orders n of Omega) in ``target``.

    ``T f``: order ``n + s`` gets ``P+ f`` and ``n - s`` gets ``P- f`` (to fixed);
    ``T^T f``: order ``n - s`` gets ``P+ f`` and ``n + s`` gets ``P- f`` (to rotating).
    """
    if native == target:
        return {k: np.asarray(v) for k, v in terms.items()}
    s = int(rotation_sign)
    out: dict[tuple[int, int], np.ndarray] = {}
    for (p, order), f in terms.items():
        jf = _jl(np.asarray(f)[:, None])[:, 0]
        fp, fm = 0.5 * (f - 1j * jf), 0.5 * (f + 1j * jf)  # P+ f, P- f
        plus, minus = (order + s, order - s) if target == "fixed" else (order - s, order + s)
        for key, vec in (((p, plus), fp), ((p, minus), fm)):
            out[key] = out[key] + vec if key in out else vec
    return out


def clean_terms(
    terms: Terms, *, rtol: float = 1e-12, floor: Mapping[int, float] | None = None
) -> Terms:
    """Zero entries that are round-off, relative to the largest term of the same power of
    Omega or to ``floor[p]`` (a physical scale for that power, e.g. the mass matrix for the
    Coriolis and centrifugal terms), whichever is larger.

    Make k = 0 terms real (they are real up to round-off by construction).
    """
    scale: dict[int, float] = dict(floor or {})
    for (p, _), a in terms.items():
        scale[p] = max(scale.get(p, 0.0), float(np.max(np.abs(a), initial=0.0)))
    out: Terms = {}
    for (p, k), a in terms.items():
        tol = rtol * scale[p]
        if k == 0:
            a = np.real(a).copy()
            a[np.abs(a) <= tol] = 0.0
            out[(p, k)] = a
        else:
            a = np.array(a, dtype=complex)
            a.real[np.abs(a.real) <= tol] = 0.0
            a.imag[np.abs(a.imag) <= tol] = 0.0
            out[(p, k)] = a
    # restore exact conjugate pairing after thresholding
    for (p, k), a in list(out.items()):
        if k > 0:
            out[(p, -k)] = np.conj(a)
    return out


def clean_force(terms: Mapping[tuple[int, int], np.ndarray], *, rtol: float = 1e-12) -> dict:
    """Round-off cleaning of force terms; order 0 made real, exact conjugate pairs."""
    scale = max((float(np.max(np.abs(f), initial=0.0)) for f in terms.values()), default=0.0)
    tol = rtol * scale
    out = {}
    for (p, n), f in terms.items():
        f = np.real(f).copy() if n == 0 else np.array(f, dtype=complex)
        if n == 0:
            f[np.abs(f) <= tol] = 0.0
        else:
            f.real[np.abs(f.real) <= tol] = 0.0
            f.imag[np.abs(f.imag) <= tol] = 0.0
        out[(p, n)] = f
    for (p, n), f in list(out.items()):
        if n > 0:
            out[(p, -n)] = np.conj(f)
    return out
