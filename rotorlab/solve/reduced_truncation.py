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
#: a guess ``U_m`` is lowered by one at the next speed when the share is below this
#: fraction of ``limit`` (each harmonic lowers the share by 10-100x on F.1)
DOWN_FACTOR = 1e-3
#: two refined eigenvalues closer than this (relative) are one (tie copies of the
#: reduced selection that converge to the same full-order eigenvalue)
SAME_REL = 1e-8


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
    for a in range(lam.size):
        U = int(um[a])
        known = checked[a] if U == int(e.info["harmonics"]) else None
        li, x = lam[a], pad_blocks(xb[:, :, a], U)
        b = boundary_share(x)
        while b > limit and U < u_max:
            U += 1
            li, x = refined(li, x, U)
            b = boundary_share(x)
        ok = b <= limit
        change = 0.0
        while ok and measure:
            if U >= u_max:  # no U + 1 to compare with: the boundary test alone
                break
            l2, x2 = known if known is not None else refined(li, x, U + 1)
            known = None
            change = abs(l2 - li) / max(abs(l2), om, 1e-300)
            if change <= tol:
                break
            U, li, x = U + 1, l2, x2
            b = boundary_share(x)
            ok = U < u_max
        if not ok or any(abs(li - v) <= SAME_REL * abs(li) for v in vals):
            if not ok:
                dropped.append(complex(li))
            continue
        vals.append(complex(li))
        vecs.append(x)
        us.append(U)
        shares.append(b)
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
    prev: SpeedEigen | None, U: int, *, limit: float = BOUNDARY_LIMIT
) -> Callable[[complex], int]:
    """Truncation to refine an eigenvalue at, from a neighbouring speed's result: the
    ``mode_harmonics`` of its nearest eigenvalue there (one lower where that one's
    boundary share was below ``DOWN_FACTOR * limit``), at least ``U``."""
    if prev is None or "mode_harmonics" not in prev.info or np.size(prev.eigenvalues) == 0:
        return lambda lam: U
    pv = np.asarray(prev.eigenvalues, dtype=complex)
    pu = np.asarray(prev.info["mode_harmonics"], dtype=int)
    pb = np.asarray(prev.info.get("boundary_share", np.full(pv.size, np.inf)), dtype=float)
    if pb.size != pv.size:
        pb = np.full(pv.size, np.inf)
    down = np.where(pb < DOWN_FACTOR * limit, 1, 0)

    def guess(lam: complex) -> int:
        a = int(np.argmin(np.abs(pv - lam)))
        return max(U, int(pu[a] - down[a]))

    return guess
