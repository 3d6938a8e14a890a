"""Speed sweeps: Campbell diagram with mode tracking, stability ranges, forced response.

Each sweep evaluates a per-speed method (:mod:`rotorlab.solve.methods`) on a grid
of speeds (optionally in parallel through any executor with ``.map(fn, iterable)``,
e.g. :class:`concurrent.futures.ProcessPoolExecutor` or rotorlab.parallel's
adapters) and then refines what lies between grid points with scipy:

* Campbell: branches are followed by continuity (MAC of the mode shapes plus the
  distance to the linearly extrapolated eigenvalue, assigned with
  :func:`scipy.optimize.linear_sum_assignment`), not by sorting.
* Stability: edges of unstable ranges by :func:`scipy.optimize.brentq` on the
  growth rate; narrow ranges hidden between grid points are searched for at
  local maxima of the growth rate with :func:`scipy.optimize.minimize_scalar`.
* Response: resonance peaks refined with :func:`scipy.optimize.minimize_scalar`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
import scipy.optimize

from rotorlab.errors import SolverError
from rotorlab.features import Resonance, curve_peaks, half_power_band
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.results import CampbellResult, ResponseResult
from rotorlab.solve.types import SpeedEigen, SpeedResponse
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S

# --------------------------------------------------------------------------- helpers


def resolve_system(
    system_or_model: Any, *, frame: str = "auto", stiffness: str | None = None
) -> PeriodicSystem:
    """The :class:`PeriodicSystem` of a system or of a model (``model.assemble(...)``).

    ``frame`` and, when given, ``stiffness`` (Laval models: ``"exact"`` or
    ``"linearized"``) are passed to ``assemble``.
    """
    if isinstance(system_or_model, PeriodicSystem):
        if frame not in ("auto", system_or_model.frame):
            raise SolverError(
                f"a {system_or_model.frame}-frame system was given but frame={frame!r} was asked for; "
                "pass the model instead so that it can be assembled in that frame",
                key="frame",
            )
        return system_or_model
    assemble = getattr(system_or_model, "assemble", None)
    if assemble is None:
        raise SolverError(
            f"expected a PeriodicSystem or a rotor model with .assemble(), got {type(system_or_model).__name__}"
        )
    kwargs: dict[str, Any] = {"frame": frame}
    if stiffness is not None:
        kwargs["stiffness"] = stiffness
    try:
        return assemble(**kwargs)
    except TypeError as exc:
        raise SolverError(
            f"model.assemble does not accept {sorted(kwargs)}: {exc}", key="stiffness"
        ) from None


def choose_method(system: PeriodicSystem, method: str, *, kind: str = "eigen") -> str:
    """Resolve ``"auto"``: ``"constant"`` for constant systems, else ``"hill"``."""
    if method == "auto":
        return "hill" if system.is_periodic else "constant"
    return method


def _lookup(method: str, kind: str) -> Callable:
    from rotorlab.solve import methods

    try:
        return methods.eigen_method(method) if kind == "eigen" else methods.response_method(method)
    except ValueError as exc:
        raise SolverError(str(exc), key="method") from None
    except (ModuleNotFoundError, AttributeError) as exc:
        raise SolverError(
            f"{kind} method {method!r} is not available in this installation ({exc}); "
            "use --method constant for constant-coefficient systems",
            key="method",
        ) from None


def _eigen_at(
    method: str, system: PeriodicSystem, opts: dict[str, Any], omega: float
) -> SpeedEigen:
    return _lookup(method, "eigen")(system, float(omega), **opts)


def _response_at(
    method: str, system: PeriodicSystem, load: str, opts: dict[str, Any], omega: float
) -> SpeedResponse:
    return _lookup(method, "response")(system, float(omega), load=load, **opts)


def _warm(method: str, opts: dict[str, Any]) -> bool:
    """Whether consecutive speeds can warm-start the Hill truncation ladder."""
    return method == "hill" and opts.get("harmonics", "auto") in ("auto", None)


def next_start_harmonics(eig: SpeedEigen, tol: float) -> int | None:
    """First U to try at the next speed of a sweep (``eigen_hill(start_harmonics=...)``).

    The U that converged here, one rung lower when the convergence error was already
    below ``tol / 100`` (so the truncation can come down again as the speed changes),
    None (cold ladder) when this speed did not converge.
    """
    info = eig.info
    if not info.get("converged", False) or "harmonics" not in info:
        return None
    U = int(info["harmonics"])
    if U < 2:
        return None
    if float(info.get("convergence_error", np.inf)) <= 1e-2 * tol:
        return max(2, U - 1)
    return U


def _eigen_chunk(
    method: str,
    system: PeriodicSystem,
    opts: dict[str, Any],
    omegas: Sequence[float],
    progress: Callable[[int], None] | None = None,
) -> list[SpeedEigen]:
    """Eigen results at consecutive speeds; Hill with auto U warm-starts from the last speed."""
    fn = _lookup(method, "eigen")
    if not _warm(method, opts):
        return _map(None, lambda om: fn(system, float(om), **opts), omegas, progress)
    from rotorlab.solve.hill import DEFAULT_TOL

    tol = float(opts.get("tol", DEFAULT_TOL))
    out: list[SpeedEigen] = []
    start: int | None = opts.get("start_harmonics")
    for om in omegas:
        e = fn(system, float(om), **{**opts, "start_harmonics": start})
        out.append(e)
        start = next_start_harmonics(e, tol)
        if progress is not None:
            progress(1)
    return out


def eigen_grid(
    method: str,
    system: PeriodicSystem,
    opts: dict[str, Any],
    speeds: np.ndarray,
    executor: Any,
    progress: Callable[[int], None] | None = None,
) -> list[SpeedEigen]:
    """Eigen results on a speed grid, in contiguous chunks (one per worker).

    Within a chunk the speeds run in order, so Hill with ``harmonics="auto"`` starts
    each speed's truncation ladder at the U that converged at the previous speed
    (:func:`next_start_harmonics`) instead of at U = 1; an executor gets three
    chunks per worker (``executor.workers``, default 2). ``progress(n)`` is called as
    ``n`` more speeds are done.
    """
    w = [float(x) for x in speeds]
    workers = 1 if executor is None else int(getattr(executor, "workers", 2) or 2)
    if not _warm(method, opts):
        return _map(executor, functools.partial(_eigen_at, method, system, opts), w, progress)
    if workers <= 1:
        return _eigen_chunk(method, system, opts, w, progress)
    # a few chunks per worker balance the uneven per-speed cost; each starts cold
    n_chunks = max(1, min(len(w), 3 * workers))
    chunks = [list(c) for c in np.array_split(np.asarray(w), n_chunks)]
    parts = _map(
        executor, functools.partial(_eigen_chunk, method, system, opts), chunks, progress, size=len
    )
    return [e for part in parts for e in part]


def _map(
    executor: Any,
    fn: Callable,
    items: Iterable,
    progress: Callable[[int], None] | None = None,
    *,
    size: Callable[[Any], int] | None = None,
) -> list:
    """``fn`` over ``items`` on ``executor`` (:func:`rotorlab.parallel.map_items`)."""
    from rotorlab.parallel import map_items

    return map_items(executor, fn, items, progress=progress, size=size)


def _method_opts(method: str, harmonics: Any, opts: dict[str, Any]) -> dict[str, Any]:
    out = dict(opts)
    if harmonics is not None:
        out["harmonics"] = harmonics
    return out


def _speeds(speeds_rad_s: Sequence[float] | np.ndarray) -> np.ndarray:
    w = np.asarray(speeds_rad_s, dtype=float).ravel()
    if w.size == 0:
        raise SolverError("no speeds given", key="speeds")
    if np.any(w < 0) or np.any(np.diff(w) <= 0):
        raise SolverError("speeds must be >= 0 and strictly increasing", key="speeds")
    return w


# --------------------------------------------------------------------------- Campbell


def _mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(Ba, Bb) modal assurance criterion between the columns of a and b."""
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, 0.0)


def track_branches(
    speeds: np.ndarray,
    eigenvalues: list[np.ndarray],
    modes: list[np.ndarray | None],
    *,
    mac_weight: float = 1.0,
) -> np.ndarray:
    """Column permutations that follow each eigenvalue branch across speeds.

    Parameters
    ----------
    speeds
        (S,) speeds [rad/s].
    eigenvalues
        Per speed, the (B,) eigenvalues (B may vary; missing entries become NaN).
    modes
        Per speed, (ndof, B) mode shapes or None.
    mac_weight
        Weight of ``1 - MAC`` against the normalised eigenvalue distance.

    Returns
    -------
    numpy.ndarray
        (S, B) index array: ``eigenvalues[s][idx[s, b]]`` is branch ``b``
        (-1 where a branch has no eigenvalue at that speed).

    Notes
    -----
    The cost of pairing branch ``b`` (predicted value ``p_b`` by linear
    extrapolation of its last two points) with a new eigenvalue ``l_k`` is
    ``|p_b - l_k| / scale + mac_weight * (1 - MAC(phi_b, phi_k))`` with
    ``scale`` the median spacing of the new eigenvalues, solved as a linear
    assignment problem.
    """
    B = max(len(e) for e in eigenvalues)
    S = len(eigenvalues)
    idx = -np.ones((S, B), dtype=int)
    idx[0, : len(eigenvalues[0])] = np.arange(len(eigenvalues[0]))
    hist = np.full((S, B), complex(np.nan, np.nan))
    hist[0, : len(eigenvalues[0])] = eigenvalues[0]
    last_mode: list[np.ndarray | None] = [None] * B
    if modes[0] is not None:
        for b in range(len(eigenvalues[0])):
            last_mode[b] = modes[0][:, b]
    for s in range(1, S):
        new = np.asarray(eigenvalues[s])
        prev = hist[s - 1]
        pred = prev.copy()
        if s >= 2:
            h0, h1 = speeds[s - 1] - speeds[s - 2], speeds[s] - speeds[s - 1]
            slope = (hist[s - 1] - hist[s - 2]) / h0
            ok = np.isfinite(slope)
            pred[ok] = prev[ok] + slope[ok] * h1
        # distance in units of each candidate's own gap to its nearest neighbour: the
        # low modes of an FE rotor are tens of rad/s apart, the high ones thousands
        gap = np.abs(new[:, None] - new[None, :])
        gap[np.diag_indices_from(gap)] = np.inf
        gap = gap.min(axis=1) if new.size > 1 else np.ones(new.size)
        floor = 1e-6 * float(np.max(np.abs(new), initial=1.0))
        scale = np.maximum(np.where(np.isfinite(gap), gap, 1.0), max(floor, 1e-9))
        fill = np.where(np.isfinite(pred), pred, 0.0)
        cost = np.abs(fill[:, None] - new[None, :]) / scale[None, :]
        cost[~np.isfinite(pred), :] = 1e6
        if modes[s] is not None and mac_weight:
            for b in range(B):
                if last_mode[b] is not None and last_mode[b].shape[0] == modes[s].shape[0]:
                    cost[b, :] += mac_weight * (1.0 - _mac(last_mode[b][:, None], modes[s])[0])
        rows, cols = scipy.optimize.linear_sum_assignment(cost)
        for b, k in zip(rows, cols, strict=True):
            idx[s, b] = k
            hist[s, b] = new[k]
            if modes[s] is not None:
                last_mode[b] = modes[s][:, k]
    return idx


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
        from rotorlab.solve.modal import whirl_labels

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
    **opts
        Further options of the eigen method.

    Returns
    -------
    CampbellResult
    """
    w = _speeds(speeds_rad_s)
    system = resolve_system(system_or_model, frame=frame, stiffness=stiffness)
    name = choose_method(system, method)
    eigs = eigen_grid(name, system, _method_opts(name, harmonics, opts), w, executor, progress)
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


# --------------------------------------------------------------------------- response


def _amplitude_at(
    method: str,
    system: PeriodicSystem,
    load: str,
    opts: dict[str, Any],
    probe: str,
    order: int,
    omega: float,
) -> float:
    try:
        r = _response_at(method, system, load, opts, omega)
    except SolverError:
        return 1e300  # exactly singular: an undamped resonance
    x = r.probe_orders.get(probe, {}).get(order, 0.0)
    return float(abs(x))


def response_sweep(
    system_or_model: Any,
    speeds_rad_s: Sequence[float] | np.ndarray,
    *,
    load: str = "unbalance",
    method: str = "auto",
    harmonics: Any = "auto",
    executor: Any = None,
    frame: str = "auto",
    stiffness: str | None = None,
    refine_peaks: bool = True,
    flag_unstable: bool = True,
    rpm_tol: float = 0.01,
    peak_rel_min: float = 1e-3,
    progress: Callable[[int], None] | None = None,
    **opts: Any,
) -> ResponseResult:
    """Steady-state response versus speed at every probe and order.

    Parameters
    ----------
    system_or_model, speeds_rad_s, method, harmonics, executor, frame, stiffness, **opts
        As for :func:`campbell`; ``method`` names a response method
        (``"constant"``, ``"hill"``, ``"timeint"``).
    load
        ``"unbalance"``, ``"gravity"`` or ``"both"``.
    refine_peaks
        Refine each grid-local maximum of ``|X_m|`` with bounded
        :func:`scipy.optimize.minimize_scalar` to ``rpm_tol`` [rpm].
    peak_rel_min
        Peaks smaller than this fraction of the largest amplitude seen at the
        same probe (any order, on the grid) are dropped (the weak higher orders
        of periodic systems peak at every resonance).
    flag_unstable
        Also run the eigen method (same ``method`` name when it has one, else
        ``"auto"``) and flag speeds whose free vibrations grow.
    progress
        Called with the number of speed evaluations done as they finish: ``len(speeds)``
        responses, then (``flag_unstable``) ``len(speeds)`` eigen-analyses.

    Returns
    -------
    ResponseResult
    """
    w = _speeds(speeds_rad_s)
    system = resolve_system(system_or_model, frame=frame, stiffness=stiffness)
    name = choose_method(system, method)
    mopts = _method_opts(name, harmonics, opts)
    responses: list[SpeedResponse] = _map(
        executor, functools.partial(_response_at, name, system, load, mopts), w, progress
    )
    probe_orders: dict[str, dict[int, np.ndarray]] = {}
    for p in system.probes:
        orders = sorted({m for r in responses for m in r.probe_orders.get(p.name, {})})
        probe_orders[p.name] = {
            m: np.array([complex(r.probe_orders.get(p.name, {}).get(m, 0.0)) for r in responses])
            for m in orders
        }
    unstable = np.zeros(w.size, dtype=bool)
    growth_tol = None
    if flag_unstable:
        from rotorlab.solve.methods import EIGEN_METHODS

        ename = name if name in EIGEN_METHODS else choose_method(system, "auto")
        eopts = _method_opts(ename, harmonics, opts)
        eigs = eigen_grid(ename, system, eopts, w, executor, progress)
        scale = max(float(np.max(np.abs(e.eigenvalues))) for e in eigs)
        growth_tol = 1e-9 * max(scale, 1.0)
        unstable = np.array([e.max_growth > growth_tol for e in eigs])
    peaks = _response_peaks(
        name, system, load, mopts, w, probe_orders, unstable, refine_peaks, rpm_tol, peak_rel_min
    )
    return ResponseResult(
        speeds_rad_s=w,
        load=load,
        probe_orders=probe_orders,
        unstable=unstable,
        peaks=peaks,
        method=name,
        frame=system.frame,
        model=system.name,
        info={"growth_tol": growth_tol, "harmonics": harmonics},
    )


def is_undamped(system: PeriodicSystem, *, rtol: float = 1e-12) -> bool:
    """True when the system dissipates no energy: every term of its velocity matrix is
    skew-symmetric (gyroscopic/Coriolis only), so resonance peaks are unbounded."""
    terms = system.C.terms
    scale = max((float(np.max(np.abs(a))) for a in terms.values()), default=0.0)
    scale = max(scale, max(float(np.max(np.abs(a))) for a in system.K.terms.values()) * 1e-12)
    return all(float(np.max(np.abs(a + a.T))) <= rtol * max(scale, 1e-300) for a in terms.values())


def _response_peaks(
    name: str,
    system: PeriodicSystem,
    load: str,
    mopts: dict[str, Any],
    w: np.ndarray,
    probe_orders: dict[str, dict[int, np.ndarray]],
    unstable: np.ndarray,
    refine: bool,
    rpm_tol: float,
    peak_rel_min: float,
) -> list[Resonance]:
    """Resonances of every probe order by the rule of :mod:`rotorlab.features`, refined with bounded Brent; unbounded (amplitude inf) when undamped."""
    undamped = is_undamped(system)
    dirs = {p.name: float(p.direction_deg) for p in system.probes}
    rpm = w * RAD_S_TO_RPM
    keep = np.ones(w.size, dtype=bool)  # every grid point (the Hill steady state exists
    # also where free vibrations grow; callers drop peaks inside unstable ranges)
    xtol = float(rpm_tol) * RPM_TO_RAD_S
    out: list[Resonance] = []
    for p, orders in probe_orders.items():
        top = max(
            (float(np.max(np.abs(x[keep]))) for x in orders.values() if keep.any()), default=0.0
        )
        for m, x in orders.items():
            amp = np.abs(x)[keep]
            ws, rs = w[keep], rpm[keep]
            if not np.any(amp > 0) or np.max(amp) < peak_rel_min * top:
                continue
            for i in curve_peaks(rs, amp):
                speed, a_pk = float(ws[i]), float(amp[i])
                if refine:
                    f = functools.partial(_amplitude_at, name, system, load, mopts, p, m)
                    res = scipy.optimize.minimize_scalar(
                        lambda om, f=f: -f(om),
                        bounds=(float(ws[i - 1]), float(ws[i + 1])),
                        method="bounded",
                        options={"xatol": xtol},
                    )
                    speed, a_pk = float(res.x), float(-res.fun)
                if a_pk < peak_rel_min * top:  # refined: an undamped peak grows without bound
                    continue
                band = None if undamped else half_power_band(rs, amp, int(i), peak_m=a_pk)
                s_rpm = speed * RAD_S_TO_RPM
                out.append(
                    Resonance(
                        source="model",
                        probe=p,
                        direction_deg=dirs.get(p, float("nan")),
                        order=int(m),
                        speed_rpm=s_rpm,
                        amplitude_m=float("inf") if undamped else a_pk,
                        band_rpm=band,
                        uncertainty_rpm=float(rpm_tol)
                        if refine
                        else 0.25 * float(rs[i + 1] - rs[i - 1]),
                        amplification_factor=float("inf")
                        if undamped
                        else (float("nan") if band is None else s_rpm / (band[1] - band[0])),
                        unbounded=undamped,
                    )
                )
    out.sort(key=lambda pk: (pk.speed_rpm, pk.probe, pk.order))
    return out


# stability lives in its own module (rotorlab.solve.ranges); re-exported lazily here
# (a module-level import would be circular: ranges uses the helpers above)
def __getattr__(name: str) -> Any:
    if name in ("stability", "critical_speeds"):
        from rotorlab.solve import ranges

        return getattr(ranges, name)
    raise AttributeError(f"module 'rotorlab.solve.sweep' has no attribute {name!r}")
