"""What a prediction is made of: the model's unbalance planes and assembled system, the
measured probes matched to the model's, and the speed grid (measured, checked against the
model's validity, densified in wide gaps).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotorlab.errors import RotorlabError
from rotorlab.features import has_flag
from rotorlab.ordertrack import OrderTrack
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S


class CorrelationInputError(RotorlabError):
    """Measured data and model do not fit together (probes, speeds, options)."""


@dataclass(frozen=True)
class UnbalancePlane:
    """An unbalance plane of the model: where a fitted unbalance acts.

    ``magnitude_kg_m`` and ``angle_deg`` are the model file's own unbalance there.
    """

    name: str
    index: int
    magnitude_kg_m: float
    angle_deg: float


# ----------------------------------------------------------------- model access


def is_laval(model: Any) -> bool:
    """True for a :class:`~rotorlab.model.laval.LavalRotor`."""
    from rotorlab.model.laval import LavalRotor

    return isinstance(model, LavalRotor)


def unbalance_planes(model: Any) -> list[UnbalancePlane]:
    """The model's unbalance planes: the Laval disk, or every FE disk with an unbalance
    (every disk when none has one)."""
    if is_laval(model):
        return [UnbalancePlane("disk", 0, float(model.unbalance), float(model.unbalance_phase_deg))]
    disks = list(model.disks)
    if not disks:
        raise CorrelationInputError(
            f"model {model.name!r} has no disks: no unbalance plane to fit", key="disks"
        )
    use = [i for i, d in enumerate(disks) if d.unbalance] or list(range(len(disks)))
    return [
        UnbalancePlane(
            disks[i].name or f"disks[{i}]",
            i,
            float(disks[i].unbalance),
            float(disks[i].unbalance_phase_deg),
        )
        for i in use
    ]


def with_unbalance(model: Any, values: dict[int, tuple[float, float]]) -> Any:
    """A copy of ``model`` whose unbalance planes ``{index: (kg m, deg)}`` are set and
    whose other disks carry no unbalance."""
    if is_laval(model):
        u, ph = values.get(0, (0.0, 0.0))
        return dataclasses.replace(model, unbalance=float(u), unbalance_phase_deg=float(ph))
    disks = []
    for i, d in enumerate(model.disks):
        u, ph = values.get(i, (0.0, 0.0))
        disks.append(dataclasses.replace(d, unbalance=float(u), unbalance_phase_deg=float(ph)))
    return dataclasses.replace(model, disks=type(model.disks)(disks))


def assemble_system(model: Any, stiffness: str | None) -> Any:
    """The model's periodic system (``stiffness``: Laval models only)."""
    from rotorlab.solve.grid import resolve_system

    if stiffness is not None and not is_laval(model):
        raise CorrelationInputError(
            "stiffness='exact'/'linearized' applies to type = 'laval' models only",
            key="stiffness",
        )
    return resolve_system(model, frame="auto", stiffness=stiffness)


# ----------------------------------------------------------------- probes


def match_probes(
    measured: Sequence[str],
    model_probes: Sequence[Any],
    *,
    probe_info: dict[str, tuple[float, float]] | None = None,
    direction_tol_deg: float = 5.0,
    position_tol_m: float = 5e-3,
) -> tuple[dict[str, str], list[str]]:
    """Map measured probes onto model probes: by name, else by direction (and axial
    position when both sides give it).

    Returns ``(mapping, unmatched)``; raises :class:`CorrelationInputError` listing both
    sides when no measured probe matches.
    """
    info = probe_info or {}
    by_name = {p.name: p for p in model_probes}
    out: dict[str, str] = {}
    unmatched = []
    for name in measured:
        if name in by_name:
            out[name] = name
            continue
        d, x = info.get(name, (math.nan, math.nan))
        hits = []
        if math.isfinite(d):
            for p in model_probes:
                dd = abs((p.direction_deg - d + 180.0) % 360.0 - 180.0)
                xp = getattr(p, "axial_position_m", math.nan)
                if dd <= direction_tol_deg and (
                    not (math.isfinite(x) and math.isfinite(xp)) or abs(x - xp) <= position_tol_m
                ):
                    hits.append(p)
        if len(hits) > 1 and math.isfinite(x):
            hits = [min(hits, key=lambda p: abs(p.axial_position_m - x))]
        if len(hits) == 1:
            out[name] = hits[0].name
        else:
            unmatched.append(name)
    if not out:

        def side(items: Any) -> str:
            return ", ".join(items) or "(none)"

        meas = side(
            f"{n} (direction {info.get(n, (math.nan,))[0]:g} deg, axial "
            f"{info.get(n, (math.nan, math.nan))[1]:g} m)"
            for n in measured
        )
        mod = side(
            f"{p.name} (direction {p.direction_deg:g} deg, axial "
            f"{getattr(p, 'axial_position_m', math.nan):g} m)"
            for p in model_probes
        )
        raise CorrelationInputError(
            "no common probe: no measured probe matches a model probe by name, nor by "
            f"direction (+-{direction_tol_deg:g} deg) and axial position (+-{position_tol_m:g} m). "
            f"Measured: {meas}. Model: {mod}",
            key="probes",
        )
    return out, unmatched


# ----------------------------------------------------------------- grids


def measured_grid(like: Any) -> tuple[np.ndarray, list[str], list[int]]:
    """``(speeds_rpm, probes, orders)`` of a measured order track or a test log."""
    from rotorlab.correlate.testlog import TestLog

    if isinstance(like, TestLog):
        if like.speed_range_rpm is None:
            lo = min(
                [r.speed_rpm for r in like.resonances] + [r.lo_rpm for r in like.unstable_ranges]
            )
            hi = max(
                [r.speed_rpm for r in like.resonances] + [r.hi_rpm for r in like.unstable_ranges]
            )
            lo, hi = max(0.5 * lo, 1.0), 1.5 * hi
            step = (hi - lo) / 100.0
        else:
            lo, hi = like.speed_range_rpm
            step = like.speed_step_rpm or (hi - lo) / 100.0
        n = int(math.floor((hi - lo) / step + 1e-9))
        grid = lo + step * np.arange(n + 1)
        probes = sorted({r.probe for r in like.resonances}) or ["any"]
        orders = sorted({1, 2} | set(like.orders()))
        return grid, probes, orders
    track = like.to_ordertrack() if hasattr(like, "to_ordertrack") else like
    if not isinstance(track, OrderTrack):
        raise CorrelationInputError(
            f"like= must be an OrderTrack, a MeasuredTrack or a TestLog, got {type(like).__name__}"
        )
    ok = np.isfinite(track.speed_rpm) & ~has_flag(track.flags, "no_data")
    grid = np.unique(np.round(track.speed_rpm[ok], 6))
    return grid, sorted({str(p) for p in track.probe}), sorted({int(m) for m in track.order})


def check_speeds(grid_rpm: np.ndarray, system: Any, orders: Sequence[int], *, where: str) -> None:
    """Reject speeds the model cannot represent: non-positive speeds, and for FE models
    speeds whose highest order excites frequencies above a third of the mesh's highest
    natural frequency at standstill (the mesh does not resolve them)."""
    if grid_rpm.size == 0:
        raise CorrelationInputError(f"{where}: no usable speeds (every row is flagged no_data)")
    bad = grid_rpm[~(grid_rpm > 0)]
    if bad.size:
        raise CorrelationInputError(
            f"{where}: speeds must be > 0 rpm, got {bad[:5].tolist()} rpm", key="speed_rpm"
        )
    if system.ndof <= 2:
        return
    import scipy.linalg

    M, _C, K = (np.real(h[0]) for h in system.matrices(0.0))
    try:
        ev = scipy.linalg.eigh(0.5 * (K + K.T), 0.5 * (M + M.T), eigvals_only=True)
    except (np.linalg.LinAlgError, ValueError):
        return
    w_max = math.sqrt(max(float(ev.max()), 0.0))
    limit = w_max / 3.0 / max(max(orders), 1) * RAD_S_TO_RPM
    over = grid_rpm[grid_rpm > limit]
    if over.size:
        raise CorrelationInputError(
            f"{where}: speeds up to {grid_rpm.max():g} rpm are outside the model's validity: "
            f"order {max(orders)} at {over[0]:g} rpm excites "
            f"{over[0] * max(orders) * RPM_TO_RAD_S:.4g} rad/s, above a third of the mesh's "
            f"highest natural frequency ({w_max:.4g} rad/s); refine the model's elements",
            key="speed_rpm",
        )


def dense_grid(grid_rpm: np.ndarray, *, n: int = 50) -> np.ndarray:
    """The measured grid with every gap wider than 1.5 ``span / n`` filled evenly to at
    most ``span / n`` (peaks and unstable ranges between coarse dwells would otherwise be
    missed or merged)."""
    g = np.asarray(grid_rpm, dtype=float)
    if g.size < 2:
        return g
    step = (g[-1] - g[0]) / n
    extra = []
    for a, b in zip(g[:-1], g[1:], strict=True):
        if b - a > 1.5 * step:
            k = int(np.ceil((b - a) / step))
            extra.append(np.linspace(a, b, k + 1)[1:-1])
    if not extra:
        return g
    return np.unique(np.round(np.concatenate([g, *extra]), 6))
