"""Per-eigenvalue Hill truncation of the reduced Campbell sweep.

The reduced sweep's truncation ``U`` (:meth:`rotorlab.solve.reduced_hill.ReducedHill.
eigen_converged`) is chosen, as the dense full path's, by the eigenvalues inside the
harmonic window ``|lambda| <= 4 Omega (U + 1)``. An eigenvalue far above that window
(the higher modes of an FE rotor at low speed) has its eigenvector spread over many
harmonic blocks (the frozen rotor's frequency changes with its angle: a frequency
modulation at ``2 Omega`` whose index grows like ``1 / Omega``) and is *not* converged
at that U. Here each eigenpair gets its own truncation ``U_m >= U``: it is refined on the
full model (:meth:`~rotorlab.solve.reduced_hill.ReducedHill.refine`, the start padded
with zero blocks) at increasing ``U_m`` until its outermost harmonic blocks ``u = +-U_m``
hold at most ``limit`` of its displacement energy (:func:`boundary_share`). With
``measure`` (the sweep's check speeds) the eigenpair is also refined at ``U_m + 1`` and
the relative change must be at most ``tol``, else ``U_m`` goes on up. An eigenpair
that does not pass by ``u_max`` is not reported (it is listed in
``info["unconverged_eigenvalues"]``): a value that is not converged in the truncation
is never given as a frequency.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rotorlab.solve.speed_results import SpeedEigen

#: default ``limit``: largest energy share of an outermost harmonic block. On F.1 (0-1500
#: rpm) the relative change from U to U + 1 stayed below 0.15 times this share (mostly
#: 0.003-0.03), so 1e-6 keeps the change below ~1.5e-7.
BOUNDARY_LIMIT = 1e-5
#: largest per-eigenvalue limit (set from the change measured at a check speed)
LIMIT_CAP = 1e-2
#: a guess ``U_m`` is lowered by one at the next speed when the share is below this
#: fraction of ``limit`` (each harmonic lowers the share by 10-100x on F.1)
DOWN_FACTOR = 1e-3
#: at most this many harmonics are added at once when an eigenpair's truncation is raised
MAX_JUMP = 3
#: two refined eigenvalues closer than this (relative, modulo ``j 2 Omega`` and
#: conjugation) are one exponent (tie copies of the reduced selection): reported once
SAME_REL = 1e-5


def pad_blocks(x: np.ndarray, U: int) -> np.ndarray:
    """Harmonic blocks ``(2 V + 1, ...)`` centred in ``(2 U + 1, ...)``: zero blocks added
    (``U >= V``) or the outer blocks cut (``U < V``)."""
    V = (x.shape[0] - 1) // 2
    if U == V:
        return x
    if U < V:
        return x[V - U : V + U + 1]
    out = np.zeros((2 * U + 1, *x.shape[1:]), dtype=complex)
    out[U - V : U + V + 1] = x
    return out


def boundary_share(x: np.ndarray) -> float:
    """Largest share of the displacement energy of harmonic blocks ``x`` (``(2U + 1, n)``)
    in one of the two outermost blocks ``u = +-U``: what the truncation cuts off."""
    e = np.sum(np.abs(x) ** 2, axis=1)
    tot = float(e.sum())
    return float(max(e[0], e[-1])) / tot if tot > 0 else 0.0


def class_distance(a: np.ndarray, b: np.ndarray, omega: float) -> np.ndarray:
    """Distance between the exponents ``a`` and ``b`` modulo ``j 2 Omega`` and conjugation
    (``lambda + j 2 k Omega`` and ``conj(lambda)`` describe the same real motion of a
    real ``pi / Omega``-periodic system), broadcast."""
    a = np.asarray(a, dtype=complex)
    b = np.asarray(b, dtype=complex)
    out = np.full(np.broadcast(a, b).shape, np.inf)
    for z in (b, np.conj(b)):
        d = a - z
        if omega > 0:
            d = d - 2j * omega * np.round(d.imag / (2.0 * omega))
        out = np.minimum(out, np.abs(d))
    return out


def class_gaps(lam: np.ndarray, omega: float, *, own: bool = True) -> np.ndarray:
    """Per exponent, the distance (modulo ``j 2 Omega`` and conjugation) to the nearest other
    one and (``own``) to its own conjugate's copies (a collision there: a tongue edge)."""
    lam = np.asarray(lam, dtype=complex)
    d = class_distance(lam[:, None], lam[None, :], omega)
    d[np.diag_indices_from(d)] = np.inf
    out = np.min(d, axis=1, initial=np.inf)
    if own:
        c = 2.0 * np.abs(lam.imag)
        if omega > 0:
            c = 2.0 * np.abs(lam.imag - omega * np.round(lam.imag / omega))
        out = np.minimum(out, c)
    return out


def same_exponent(a: complex, xa: np.ndarray, b: complex, xb: np.ndarray, omega: float) -> bool:
    """Whether ``(a, xa)`` and ``(b, xb)`` (harmonic blocks ``(2U + 1, n)``) are copies of one
    exponent: ``b = a + j 2 k Omega`` (or its conjugate) to ``SAME_REL`` and the eigenvector
    blocks shifted by ``k`` (reversed and conjugated) parallel (MAC >= 0.99). Copies of two
    different exponents may line up modulo ``j 2 Omega`` at some speed; their vectors differ.
    """
    if float(class_distance(a, b, omega)) > SAME_REL * abs(a) or omega <= 0:
        return False
    U = max(xa.shape[0], xb.shape[0])
    for conj in (False, True):
        z, y = (np.conj(b), np.conj(xb[::-1])) if conj else (b, xb)
        k = int(np.round((z.imag - a.imag) / (2.0 * omega)))
        if abs(z - a - 2j * omega * k) > SAME_REL * abs(a):
            continue
        W = (U - 1) // 2 + abs(k)
        pa, pb = pad_blocks(xa, W), pad_blocks(y, W)
        # z = a + j 2 k Omega: its blocks are a's moved by k (z's block u is a's u + k)
        pa = np.roll(pa, -k, axis=0)
        num = abs(np.vdot(pa.ravel(), pb.ravel())) ** 2
        den = float(np.vdot(pa.ravel(), pa.ravel()).real * np.vdot(pb.ravel(), pb.ravel()).real)
        if den > 0 and num / den >= 0.99:
            return True
    return False


def harmonics_to_add(x: np.ndarray, limit: float, *, most: int = MAX_JUMP) -> int:
    """How many harmonics to add to blocks ``x`` (``(2U + 1, n)``) for the outermost-block
    energy share to fall to ``limit``: geometric decay at the ratio of the outermost to
    the next block's energy (a Hill eigenvector's decay only gets faster further out,
    so this overestimates, by at most ``most``; at least 1)."""
    e = np.sum(np.abs(x) ** 2, axis=1)
    tot = float(e.sum())
    if x.shape[0] < 3 or tot <= 0:
        return 1
    lo, hi = float(max(e[0], e[-1])) / tot, float(max(e[1], e[-2])) / tot
    if lo <= limit:
        return 1
    r = lo / hi if hi > 0 else 1.0
    if not 0.0 < r < 0.5:
        return 1
    return int(min(max(np.ceil(np.log(limit / lo) / np.log(r)), 1), most))


def selection_harmonics(e: SpeedEigen) -> int:
    """The truncation of the reduced selection of a result (``info["harmonics"]`` unless
    the eigenpairs were refined at larger per-mode truncations)."""
    return int(e.info.get("selection_harmonics", e.info["harmonics"]))


def converge_modes(
    solver: Any,
    e: SpeedEigen,
    *,
    tol: float,
    u_max: int,
    limit: float = BOUNDARY_LIMIT,
    measure: bool = False,
    checked: list | None = None,
    limits: np.ndarray | None = None,
) -> SpeedEigen:
    """Each refined eigenpair of ``e`` at its own converged truncation (module docstring).

    Parameters
    ----------
    solver
        The :class:`~rotorlab.solve.reduced_hill.ReducedHill` that made ``e``.
    e
        A refined result (``info["blocks"]``, ``info["mode_harmonics"]``).
    tol
        Largest relative change from ``U_m`` to ``U_m + 1`` (``measure`` only).
    u_max
        Largest ``U_m``.
    limit
        Largest energy share of an outermost harmonic block.
    measure
        Also refine at ``U_m + 1`` and require the change to be at most ``tol``.
    limits
        Per eigenvalue of ``e``, its own ``limit`` (``info["mode_limit"]`` of a
        neighbouring speed, :func:`nearest_limits`); a check (``measure``) sets it to the
        share at which the measured change would reach ``tol / 10`` (between ``limit`` and
        ``LIMIT_CAP``).
    checked
        Refined pairs at ``U + 1`` already known (per eigenvalue or None, from
        :meth:`~rotorlab.solve.reduced_hill.ReducedHill.truncation_error`).

    Returns
    -------
    SpeedEigen
        The eigenpairs that passed, at their ``U_m`` (``info["mode_harmonics"]``,
        ``info["boundary_share"]``, ``info["unconverged_eigenvalues"]``; with ``measure``
        ``info["mode_truncation_change"]``, the largest change of a reported one).
    """
    om = float(e.omega)
    lam = np.asarray(e.eigenvalues, dtype=complex)
    xb = e.info["blocks"]
    n = xb.shape[1]
    um = np.asarray(e.info.get("mode_harmonics", np.full(lam.size, (xb.shape[0] - 1) // 2)))
    vals: list[complex] = []
    vecs: list[np.ndarray] = []
    us: list[int] = []
    shares: list[float] = []
    dropped: list[complex] = []
    worst = 0.0
    resid = float(e.info.get("refine_residual", 0.0))

    def refined(li: complex, x: np.ndarray, U: int) -> tuple[complex, np.ndarray]:
        nonlocal resid
        l2, x2, _, stp = solver.refine(om, U, li, pad_blocks(x, U).reshape(-1))
        resid = max(resid, stp)
        return l2, x2.reshape(-1, n)

    if not checked or len(checked) != lam.size:
        checked = [None] * lam.size
    en = np.sum(np.abs(xb) ** 2, axis=1)
    share0 = en[(xb.shape[0] - 1) // 2] / np.maximum(en.sum(axis=0), 1e-300)
    lims = np.full(lam.size, float(limit))
    if limits is not None and np.size(limits) == lam.size:
        lims = np.asarray(limits, dtype=float)
    new_lims: list[float] = []
    low = selection_harmonics(e)
    for a in np.argsort(-share0, kind="stable"):  # the most central copy first
        U = int(um[a])
        known = checked[a] if U == int(e.info["harmonics"]) else None
        li, x = lam[a], pad_blocks(xb[:, :, a], U)
        b = boundary_share(x)
        lim = float(lims[a])
        while b > lim and U < u_max:
            U = min(U + harmonics_to_add(x, lim), u_max)
            li, x = refined(li, x, U)
            b = boundary_share(x)
        ok = b <= lim
        change = 0.0
        if ok and measure and U > low:
            # the check also tries one harmonic less: kept where the change to U is
            # within tol / 10 (so that the share limit set from it, below, admits it)
            l0, x0 = refined(li, x, U - 1)
            c0 = abs(li - l0) / max(abs(li), om, 1e-300)
            if c0 <= 0.1 * tol:
                known = (li, x)  # U's pair is the U - 1 pair's check at U + 1
                U, li, x = U - 1, l0, x0
                b = boundary_share(x)
        while ok and measure:
            if U >= u_max:  # no U + 1 to compare with: the boundary test alone
                break
            l2, x2 = known if known is not None else refined(li, x, U + 1)
            known = None
            change = abs(l2 - li) / max(abs(l2), om, 1e-300)
            if change <= tol:
                # the share this eigenpair may reach before its change would reach tol
                # (ratio change / share as measured, with a factor 10 to spare)
                lim = (
                    float(np.clip(tol * b / (10.0 * change), limit, LIMIT_CAP))
                    if change
                    else LIMIT_CAP
                )
                break
            U, li, x = U + 1, l2, x2
            b = boundary_share(x)
            ok = U < u_max
        if not ok:
            dropped.append(complex(li))
            continue
        if any(same_exponent(li, x, v, y, om) for v, y in zip(vals, vecs, strict=True)):
            continue  # another copy of an exponent already reported
        vals.append(complex(li))
        vecs.append(x)
        us.append(U)
        shares.append(b)
        new_lims.append(lim)
        worst = max(worst, change)
    ut = max(us, default=int(e.info["harmonics"]))
    blocks = np.zeros((2 * ut + 1, n, len(vals)), dtype=complex)
    for a, x in enumerate(vecs):
        blocks[:, :, a] = pad_blocks(x, ut)
    out = np.asarray(vals, dtype=complex)
    res = solver.assemble(
        om,
        ut,
        out,
        blocks,
        reduced=None,
        mode_harmonics=np.asarray(us),
        boundary=np.asarray(shares),
        per_value={"mode_limit": np.asarray(new_lims, dtype=float)},
    )
    keep = (
        "reduction_error",
        "refined",
        "cutoff_margin",
        "continued",
        "converged",
        "convergence_error",
    )
    res.info.update({k: e.info[k] for k in keep if k in e.info})
    res.info.update(
        selection_harmonics=selection_harmonics(e),
        refine_residual=resid,
        unconverged_eigenvalues=dropped,
    )
    if measure:
        res.info["mode_truncation_change"] = worst
    return res


def harmonics_guess(
    prev: SpeedEigen | None,
    U: int,
    *,
    limit: float = BOUNDARY_LIMIT,
    u_max: int | None = None,
) -> Callable[[complex], int]:
    """Truncation to refine an eigenvalue at, from a neighbouring speed's result: the
    ``mode_harmonics`` of its nearest eigenvalue there (one lower where that one's
    boundary share was below ``DOWN_FACTOR * limit``), at least ``U``; ``u_max`` where the
    nearest one was not converged by ``u_max`` there (``info["unconverged_eigenvalues"]``:
    tried at ``u_max`` at once, not step by step)."""
    if prev is None or "mode_harmonics" not in prev.info:
        return lambda lam: U
    pv = np.asarray(prev.eigenvalues, dtype=complex)
    pu = np.asarray(prev.info["mode_harmonics"], dtype=int)
    pb = np.asarray(prev.info.get("boundary_share", np.full(pv.size, np.inf)), dtype=float)
    if pb.size != pv.size:
        pb = np.full(pv.size, np.inf)
    pl = np.asarray(prev.info.get("mode_limit", np.full(pv.size, limit)), dtype=float)
    if pl.size != pv.size:
        pl = np.full(pv.size, limit)
    pu = pu - np.where(pb < DOWN_FACTOR * pl, 1, 0)
    lost = np.asarray(prev.info.get("unconverged_eigenvalues", []), dtype=complex)
    if u_max is not None and lost.size:
        pv = np.concatenate([pv, lost])
        pu = np.concatenate([pu, np.full(lost.size, int(u_max))])
    if pv.size == 0:
        return lambda lam: U

    def guess(lam: complex) -> int:
        return max(U, int(pu[int(np.argmin(np.abs(pv - lam)))]))

    return guess


def nearest_limits(prev: SpeedEigen | None, lam: np.ndarray) -> np.ndarray | None:
    """Per eigenvalue ``lam``, the ``info["mode_limit"]`` of the nearest eigenvalue of a
    neighbouring speed's result (None: none known)."""
    if prev is None or np.size(prev.info.get("mode_limit", [])) == 0:
        return None
    pv = np.asarray(prev.eigenvalues, dtype=complex)
    pl = np.asarray(prev.info["mode_limit"], dtype=float)
    lam = np.asarray(lam, dtype=complex)
    if pv.size != pl.size or lam.size == 0:
        return None
    return pl[np.argmin(np.abs(lam[:, None] - pv[None, :]), axis=1)]
