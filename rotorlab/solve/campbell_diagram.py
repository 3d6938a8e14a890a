"""Campbell diagram: fixed-frame eigenvalues versus speed, branches followed by continuity.

Branches are followed by the MAC of the mode shapes plus the distance to the
linearly extrapolated eigenvalue, assigned with
:func:`scipy.optimize.linear_sum_assignment` (:func:`rotorlab.solve.grid.track_branches`),
not by sorting; fixed-frame Hill exponents are drawn as lines with their harmonic
copies (:mod:`rotorlab.solve.lines`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.grid import (
    choose_method,
    eigen_grid,
    method_options,
    resolve_system,
    speed_grid,
    track_branches,
)
from rotorlab.solve.reduced_sweep import reduced_pays
from rotorlab.solve.results import CampbellResult
from rotorlab.solve.speed_results import SpeedEigen


def _number_branches(lam: np.ndarray) -> np.ndarray:
    """1, 2, ... for branches with mean Im >= 0 (ascending); -1, -2, ... mirrored."""
    mean = np.nanmean(lam.imag, axis=0)
    mean_abs = np.nanmean(np.abs(lam), axis=0)
    numbers = np.zeros(lam.shape[1], dtype=int)
    pos = np.flatnonzero(mean >= 0)
    neg = np.flatnonzero(mean < 0)
    for rank, b in enumerate(pos[np.lexsort((mean_abs[pos], mean[pos]))]):
        numbers[b] = rank + 1
    for rank, b in enumerate(neg[np.lexsort((mean_abs[neg], -mean[neg]))]):
        numbers[b] = -(rank + 1)
    return numbers


def _whirl_of(system: PeriodicSystem, eig: SpeedEigen) -> np.ndarray:
    w = eig.info.get("whirl")
    if w is not None and len(w) == len(eig.eigenvalues):
        return np.asarray(w, dtype=object)
    if eig.modes is not None and np.size(system.lateral_dofs):
        from rotorlab.solve.constant import whirl_labels

        try:
            return whirl_labels(system, eig.omega, eig.eigenvalues, eig.modes)
        except (SolverError, IndexError, ValueError):
            pass
    return np.full(len(eig.eigenvalues), "", dtype=object)


def _fold(
    system: PeriodicSystem, eig: SpeedEigen
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """One speed's eigenvalues folded to ``Im >= 0`` with conjugate duplicates removed.

    A real system's free vibration ``phi e^{Lambda t} + c.c.`` is one motion for
    ``Lambda`` and ``conj(Lambda)``; methods differ in which of the two (or both)
    they list, so the Campbell diagram shows ``Re + j|Im|`` once. Mode shapes
    are conjugated with their eigenvalue; whirl labels are unchanged by it.
    """
    lam = np.asarray(eig.eigenvalues)
    whirl = _whirl_of(system, eig)
    neg = lam.imag < 0
    vals = np.where(neg, np.conj(lam), lam)
    vecs = None
    if eig.modes is not None:
        vecs = np.where(neg[None, :], np.conj(eig.modes), eig.modes)
    order = np.lexsort((vals.real, vals.imag))
    keep: list[int] = []
    for i in order:
        if keep and abs(vals[i] - vals[keep[-1]]) <= 1e-9 * max(1.0, abs(vals[i])):
            continue
        keep.append(int(i))
    k = np.array(keep, dtype=int)
    return vals[k], None if vecs is None else vecs[:, k], whirl[k]


def _with_sidebands(system: PeriodicSystem, eig: SpeedEigen, enabled: bool) -> SpeedEigen:
    """Hill result plus the ``2 Omega`` images of the low modes (the thesis' convention).

    A periodic system's free vibration of exponent ``lambda`` contains every frequency
    ``Im(lambda) + 2 u Omega``. For a basic eigenvalue with ``-2 Omega < Im(lambda) < 0``
    the copy ``lambda + j 2 Omega`` has a positive frequency ``2 Omega - |Im(lambda)|``;
    the thesis lists it as an eigenvalue of its own (Table 7.2, F.1 at 700 rpm:
    54.5 = 2 Omega - 92.0 and 78.4 = 2 Omega - 68.2 rad/s next to 68.2 and 92.0). These
    copies are added with whirl label ``"sideband"`` (a zero mode-shape column: they are
    tracked by their eigenvalue). The rule uses no eigenvector weights, so each line is
    continuous in speed.
    """
    if not enabled or eig.method != "hill" or eig.omega == 0.0 or system.frame != "fixed":
        return eig
    from dataclasses import replace

    lam = np.asarray(eig.eigenvalues)
    sel = (lam.imag < 0) & (lam.imag > -2.0 * eig.omega)
    if not np.any(sel):
        return eig
    side = lam[sel] + 2j * eig.omega
    # inside a parametric tongue the locked exponents sit at Im = -Omega: their image is
    # the conjugate of an eigenvalue already listed (equal to round-off, not to 1e-9)
    known = np.concatenate([lam, np.conj(lam)])
    tol = 1e-7 * max(float(np.max(np.abs(side))), 1.0)
    side = side[np.abs(side[:, None] - known[None, :]).min(axis=1) > tol]
    if side.size == 0:
        return eig
    whirl = _whirl_of(system, eig)
    modes = eig.modes
    if modes is not None:
        modes = np.concatenate([modes, np.zeros((modes.shape[0], side.size), complex)], axis=1)
    info = dict(eig.info)
    info["whirl"] = np.concatenate([whirl, np.full(side.size, "sideband", dtype=object)])
    return replace(eig, eigenvalues=np.concatenate([lam, side]), modes=modes, info=info)


def campbell(
    system_or_model: Any,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    method: str = "auto",
    harmonics: Any = "auto",
    executor: Any = None,
    frame: str = "auto",
    stiffness: str | None = None,
    mac_weight: float = 1.0,
    sidebands: bool = True,
    progress: Callable[[int], None] | None = None,
    full: bool = False,
    **opts: Any,
) -> CampbellResult:
    """Campbell diagram: fixed-frame eigenvalues versus speed, tracked by continuity.

    Each speed's eigenvalues are folded to ``Im >= 0`` (one entry per conjugate
    pair), so a branch is one physical mode; inside an unstable range a locked
    mode splits into a growing and a decaying branch at the same frequency, so
    the number of branches present can change with speed (absent: NaN).

    Parameters
    ----------
    system_or_model
        A :class:`PeriodicSystem` or a model with ``.assemble(frame=..., stiffness=...)``.
    speeds_rad_s
        Strictly increasing speeds [rad/s].
    method
        ``"auto"`` (constant if the system has constant coefficients, else
        ``"hill"``), ``"constant"``, ``"hill"`` or ``"floquet"``.
    harmonics
        Passed to the eigen method (Hill truncation U or ``"auto"``).
    executor
        Anything with ``.map(fn, iterable)`` (or ``.submit``); None: serial.
    frame, stiffness
        Passed to ``model.assemble`` when a model is given.
    mac_weight
        Weight of the mode-shape MAC in the tracking cost.
    sidebands
        Hill, fixed frame: also show the ``2 Omega - |Im(lambda)|`` images of the modes
        below ``2 Omega`` (whirl ``"sideband"``; the thesis lists them as eigenvalues,
        e.g. Table 7.2's 54.5 and 78.4 rad/s of the F.1 rotor at 700 rpm). False:
        basic eigenvalues only.
    progress
        Called with the number of speeds done as they finish (e.g. ``tqdm.update``).
    full
        Periodic FE systems (fixed frame, at least
        :data:`~rotorlab.solve.reduced_sweep.MIN_DOF` DOFs, Hill with automatic U) are
        solved by default by the reduced sweep (:mod:`rotorlab.solve.reduced_sweep`:
        reduced Hill, every value refined on the full model; ``info["reduction"]`` states
        its error); True: dense full-order Hill at every speed (the slower former path).
    **opts
        Further options of the eigen method.

    Returns
    -------
    CampbellResult
    """
    w = speed_grid(speeds_rad_s)
    system = resolve_system(system_or_model, frame=frame, stiffness=stiffness)
    if not full and reduced_pays(system, w.size, method=method, harmonics=harmonics, opts=opts):
        from rotorlab.solve.reduced_sweep import campbell_reduced

        return campbell_reduced(system, w, sidebands=sidebands, progress=progress, **opts)
    name = choose_method(system, method)
    eigs = eigen_grid(name, system, method_options(harmonics, opts), w, executor, progress)
    if name == "hill" and all("harmonic_energy" in e.info for e in eigs):
        return _campbell_lines(system, w, eigs, sidebands, harmonics)
    folded = [_fold(system, _with_sidebands(system, e, sidebands)) for e in eigs]
    idx = track_branches(
        w,
        [f[0] for f in folded],
        [f[1] for f in folded],
        mac_weight=mac_weight,
    )
    S, B = idx.shape
    lam = np.full((S, B), complex(np.nan, np.nan))
    whirl = np.full((S, B), "", dtype=object)
    ndof = eigs[0].modes.shape[0] if all(e.modes is not None for e in eigs) else 0
    modes = np.full((S, ndof, B), complex(np.nan, np.nan)) if ndof else None
    for s, (vals, vecs, wl) in enumerate(folded):
        for b in range(B):
            k = idx[s, b]
            if k < 0:
                continue
            lam[s, b] = vals[k]
            whirl[s, b] = wl[k]
            if modes is not None:
                modes[s, :, b] = vecs[:, k]
    return CampbellResult(
        speeds_rad_s=w,
        eigenvalues=lam,
        whirl=whirl,
        mode_numbers=_number_branches(lam),
        modes=modes,
        method=name,
        frame=system.frame,
        model=system.name,
        info={"per_speed": [e.info for e in eigs], "harmonics": harmonics},
    )


def _campbell_lines(
    system: PeriodicSystem, w: np.ndarray, eigs: list[SpeedEigen], sidebands: bool, harmonics
) -> CampbellResult:
    """Campbell result of fixed-frame Hill exponents tracked with their harmonic copies
    (rule: :mod:`rotorlab.solve.lines`)."""
    from rotorlab.solve.lines import campbell_lines

    lines = campbell_lines(w, eigs, [_whirl_of(system, e) for e in eigs], sidebands=sidebands)
    return CampbellResult(
        speeds_rad_s=w,
        mode_numbers=_number_branches(lines["eigenvalues"]),
        method="hill",
        frame=system.frame,
        model=system.name,
        info={
            "per_speed": [
                {k: v for k, v in e.info.items() if k not in ("harmonic_energy", "dominant_modes")}
                for e in eigs
            ],
            "harmonics": harmonics,
            "line_rule": lines.pop("rule"),
        },
        **lines,
    )
