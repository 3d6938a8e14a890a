"""Continuation of refined eigenpairs from one speed to the next (reduced Campbell sweep).

:func:`continue_pairs` is :meth:`rotorlab.solve.reduced_hill.ReducedHill.continued`: the
previous speed's refined eigenpairs (extrapolated) are the starts of the full-order
refinement at the next speed, with no reduced eigenproblem, and None is returned where
the set of eigenvalues could change there (docs/reduced-sweep.md lists the rules).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.solve.reduced_truncation import (
    boundary_share,
    class_gaps,
    pad_blocks,
    selection_harmonics,
)
from rotorlab.solve.speed_results import SpeedEigen

#: continuation stops within this relative distance of the cutoff (an eigenvalue may
#: leave or enter the watched range)
CONTINUE_CUTOFF_MARGIN = 0.03
#: with one value per exponent (per-eigenvalue truncation): a continued eigenvector must
#: keep this MAC with the previous speed's (else it may have moved to another exponent's
#: harmonic copy, which is an eigenvalue of the same truncated operator)
CONTINUE_MAC = 0.98
#: ... and where a harmonic copy's share of an eigenvector's energy reaches this (the
#: selection keeps copies within 0.9)
CONTINUE_TIE = 0.75


def continue_pairs(
    solver: Any,
    omega: float,
    U: int,
    prev: SpeedEigen,
    before: SpeedEigen | None = None,
    *,
    boundary_limit: float | None = None,
    by_exponent: bool = False,
    refine_tol: float = 1e-10,
) -> SpeedEigen | None:
    """:meth:`~rotorlab.solve.reduced_hill.ReducedHill.continued` of ``solver`` (see there);
    ``refine_tol``: the refinement's convergence tolerance (a refinement that does not
    reach it stops the continuation)."""
    omega = float(omega)
    if selection_harmonics(prev) != U or "blocks" not in prev.info:
        return None
    if not prev.info.get("cutoff_margin", 0.0) > CONTINUE_CUTOFF_MARGIN:
        return None
    lam0 = np.asarray(prev.eigenvalues, dtype=complex)
    if lam0.size == 0:  # nothing to continue (at low speed all may be unconverged)
        return None
    xb = prev.info["blocks"]
    ut = (xb.shape[0] - 1) // 2  # blocks padded to the largest per-eigenvalue U
    if not by_exponent and not untied(solver, xb, ut):
        return None
    pred = lam0.copy()
    if (
        before is not None
        and selection_harmonics(before) == U
        and np.size(before.eigenvalues) == lam0.size
        and before.omega != prev.omega
    ):
        lb = np.asarray(before.eigenvalues)
        near = np.argmin(np.abs(lam0[:, None] - lb[None, :]), axis=1)
        if np.unique(near).size == lam0.size:  # one-to-one: extrapolate
            pred = lam0 + (lam0 - lb[near]) * (omega - prev.omega) / (prev.omega - before.omega)
    n = solver.system.ndof
    um = np.asarray(prev.info.get("mode_harmonics", np.full(lam0.size, ut)), dtype=int)
    out = np.empty(lam0.size, dtype=complex)
    full_blocks = np.zeros_like(xb)
    resid = 0.0
    shares = np.zeros(lam0.size)
    lims = np.full(lam0.size, np.inf if boundary_limit is None else boundary_limit)
    if boundary_limit is not None and np.size(prev.info.get("mode_limit", [])) == lam0.size:
        lims = np.asarray(prev.info["mode_limit"], dtype=float)  # per eigenvalue
    for a in range(lam0.size):
        if by_exponent:
            room = 0.6 * omega  # and the same eigenvector (below)
        else:
            others = np.delete(pred, a)
            room = 0.3 * min(float(np.min(np.abs(others - pred[a]), initial=np.inf)), 2.0 * omega)
        x0 = pad_blocks(xb[:, :, a], int(um[a])).reshape(-1)
        li, xi, _, stp = solver.refine(omega, int(um[a]), pred[a], x0)
        if not stp <= refine_tol or abs(li - pred[a]) > room:
            return None
        if by_exponent and abs(np.vdot(x0, xi)) ** 2 < CONTINUE_MAC * float(
            np.vdot(x0, x0).real * np.vdot(xi, xi).real
        ):
            return None  # not the continuation of this eigenvector: another mode's copy
        xi = xi.reshape(-1, n)
        shares[a] = boundary_share(xi)
        if boundary_limit is not None and shares[a] > lims[a]:
            return None  # this eigenpair needs a larger truncation
        out[a], resid = li, max(resid, stp)
        full_blocks[:, :, a] = pad_blocks(xi, ut)
    scale = np.maximum(np.abs(out), omega)
    if np.any(out.imag < -1e-9 * np.abs(out)) or np.any(
        np.abs(out) > (1.0 - CONTINUE_CUTOFF_MARGIN) * solver.cutoff_rad_s
    ):
        return None
    if by_exponent:
        if out.size and np.any(class_gaps(out, omega) <= 1e-6 * scale):
            return None
    elif out.size > 1:
        gap = np.abs(out[:, None] - out[None, :]) + np.diag(np.full(out.size, np.inf))
        if np.any(np.min(gap, axis=1) <= 1e-6 * scale):
            return None
    if not by_exponent and not untied(solver, full_blocks, ut):
        return None
    res = solver.assemble(
        omega,
        ut,
        out,
        full_blocks,
        reduced=None,
        mode_harmonics=um,
        boundary=shares,
        per_value={"mode_limit": lims} if boundary_limit is not None else None,
    )
    res.info["selection_harmonics"] = int(U)
    res.info.update(
        reduction_error=prev.info["reduction_error"],
        refine_residual=resid,
        refined=True,
        cutoff_margin=prev.info["cutoff_margin"],
        continued=True,
    )
    return res


def untied(solver: Any, blocks: np.ndarray, U: int) -> bool:
    """Whether no other harmonic copy of these eigenvectors is near being selected.

    The selection's measure is the modal-coordinate energy per harmonic block (the
    eigenvectors projected on the reduction basis); a copy shifted by k blocks has the
    energies shifted by k and is selected once its block-0 energy reaches 0.9 of its
    largest: True while every eigenvector's energy is largest in block u = 0 and its
    second-largest block holds less than ``CONTINUE_TIE`` of that.
    """
    if blocks.shape[2] == 0:
        return True
    q = np.einsum("mn,unk->umk", solver.modal_projection(), blocks)
    em = np.sum(np.abs(q) ** 2, axis=1)
    srt = np.sort(em, axis=0)
    return bool(np.all(np.argmax(em, axis=0) == U) and np.all(srt[-2] < CONTINUE_TIE * srt[-1]))
