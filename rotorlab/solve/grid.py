"""The speed grid shared by every sweep: system and method choice, per-speed calls,
warm starts, the chunked map over an executor, and branch tracking.

A sweep evaluates a per-speed method (:mod:`rotorlab.solve.methods`) on a grid of
speeds, optionally in parallel through any executor with ``.map(fn, iterable)``
(e.g. :class:`concurrent.futures.ProcessPoolExecutor` or the executors of
:mod:`rotorlab.parallel`). :mod:`rotorlab.solve.campbell_diagram`,
:mod:`rotorlab.solve.stability_ranges` and :mod:`rotorlab.solve.response` are built on
these helpers.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
import scipy.optimize

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.speed_results import SpeedEigen, SpeedResponse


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


def eigen_at(method: str, system: PeriodicSystem, opts: dict[str, Any], omega: float) -> SpeedEigen:
    """The eigen method ``method`` at speed ``omega`` [rad/s] (argument order for ``functools.partial``)."""
    return _lookup(method, "eigen")(system, float(omega), **opts)


def response_at(
    method: str, system: PeriodicSystem, load: str, opts: dict[str, Any], omega: float
) -> SpeedResponse:
    """The forced-response method ``method`` for ``load`` at speed ``omega`` [rad/s]."""
    return _lookup(method, "response")(system, float(omega), load=load, **opts)


def warm_starts(method: str, opts: dict[str, Any]) -> bool:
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
    if not warm_starts(method, opts):
        return executor_map(None, lambda om: fn(system, float(om), **opts), omegas, progress)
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
    if not warm_starts(method, opts):
        return executor_map(
            executor, functools.partial(eigen_at, method, system, opts), w, progress
        )
    if workers <= 1:
        return _eigen_chunk(method, system, opts, w, progress)
    # a few chunks per worker balance the uneven per-speed cost; each starts cold
    n_chunks = max(1, min(len(w), 3 * workers))
    chunks = [list(c) for c in np.array_split(np.asarray(w), n_chunks)]
    parts = executor_map(
        executor, functools.partial(_eigen_chunk, method, system, opts), chunks, progress, size=len
    )
    return [e for part in parts for e in part]


def executor_map(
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


def method_options(harmonics: Any, opts: dict[str, Any]) -> dict[str, Any]:
    """``opts`` with ``harmonics`` added (when not None): the options of one method call."""
    out = dict(opts)
    if harmonics is not None:
        out["harmonics"] = harmonics
    return out


def speed_grid(speeds_rad_s: Sequence[float] | np.ndarray) -> np.ndarray:
    """The speeds [rad/s] as a 1-D float array, checked: non-empty, >= 0, strictly increasing."""
    w = np.asarray(speeds_rad_s, dtype=float).ravel()
    if w.size == 0:
        raise SolverError("no speeds given", key="speeds")
    if np.any(w < 0) or np.any(np.diff(w) <= 0):
        raise SolverError("speeds must be >= 0 and strictly increasing", key="speeds")
    return w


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


def ranges_from_mask(
    w: np.ndarray, mask: np.ndarray, edge: Callable[[int], float]
) -> tuple[list[tuple[float, float]], list[tuple[bool, bool]]]:
    """Ranges where ``mask`` is True on the speed grid ``w``, and whether each end is open
    (the range reaches the grid's end); ``edge(i)`` is the refined edge between w[i] and w[i+1]."""
    ranges: list[tuple[float, float]] = []
    ends: list[tuple[bool, bool]] = []
    start = float(w[0]) if mask[0] else None
    open_lo = bool(mask[0])
    for i in range(w.size - 1):
        if mask[i] == mask[i + 1]:
            continue
        x = edge(i)
        if mask[i + 1]:
            start, open_lo = x, False
        else:
            ranges.append((start if start is not None else float(w[0]), x))
            ends.append((open_lo, False))
            start = None
    if start is not None:
        ranges.append((start, float(w[-1])))
        ends.append((open_lo, True))
    return ranges, ends
