"""The model's side of a correlation: order tracks, resonances and unstable ranges predicted
at the measured probes and speeds (:func:`predict`).

The forced response is linear in the loads, also for periodic coefficients, so the model
is solved once per *basis* load: gravity (2X and the other even orders) and, per unbalance
plane, a unit unbalance (1 kg m) at 0 and at 90 deg from the rotor's reference axis (the
odd orders). Any unbalance vector's response is then a real linear combination of the two
basis responses of each plane (:mod:`rotorlab.correlate.unbalance` fits it); the model
file's own unbalance gives the nominal 1X.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotorlab.errors import RotorlabError
from rotorlab.features import (
    Resonance,
    UnstableRange,
    find_resonances,
    half_power_band,
    has_flag,
)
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


@dataclass
class Prediction:
    """Model prediction at the measured probes (see :func:`predict`).

    Attributes
    ----------
    track
        Model order track (``source="model"``; probe names are the *measured* names);
        extra column ``grid``: ``"measured"`` on the measured grid, ``"refine"`` at the
        points added around peaks. Order-1 rows hold the model file's unbalance response
        (``apply_unbalance`` replaces them).
    resonances
        Resonances by the rule of :mod:`rotorlab.features` on the stable speeds of the
        track, refined with the solver to ``rpm_tol``; unbounded when the model is
        undamped. Peaks inside predicted unstable ranges are left out (a rig cannot dwell
        there), which ``notes`` says.
    unstable_ranges
        Predicted unstable ranges (edges root-refined by :func:`rotorlab.solve.stability`).
    stability
        The :class:`~rotorlab.solve.results.StabilityResult`.
    basis
        ``{(plane, angle_deg): {(probe, order): (S,) complex}}`` unit-unbalance responses on
        ``speeds_rpm``; ``gravity`` the gravity response ``{(probe, order): (S,) complex}``.
    speeds_rpm
        The speeds of the responses (measured grid plus refinement points).
    planes
        The unbalance planes.
    probe_map
        Measured probe -> model probe.
    """

    track: OrderTrack
    resonances: list[Resonance]
    unstable_ranges: list[UnstableRange]
    stability: Any
    basis: dict[tuple[str, float], dict[tuple[str, int], np.ndarray]]
    gravity: dict[tuple[str, int], np.ndarray]
    speeds_rpm: np.ndarray
    measured_grid_rpm: np.ndarray
    planes: list[UnbalancePlane]
    probe_map: dict[str, str]
    directions_deg: dict[str, float]
    method: str
    undamped: bool
    campbell: Any = None
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def unbalance_response(
        self, unbalance: dict[str, complex], *, probe: str, order: int = 1
    ) -> np.ndarray:
        """(S,) complex response at ``probe`` (measured name) to the unbalance
        ``{plane: U exp(j angle)}`` [kg m] on :attr:`speeds_rpm`."""
        mp = self.probe_map[probe]
        x = np.zeros(self.speeds_rpm.size, dtype=complex)
        for pl in self.planes:
            u = complex(unbalance.get(pl.name, 0.0))
            b0 = self.basis[(pl.name, 0.0)].get((mp, order))
            b90 = self.basis[(pl.name, 90.0)].get((mp, order))
            if b0 is None or b90 is None:
                continue
            x = x + u.real * b0 + u.imag * b90
        return x

    def nominal_unbalance(self) -> dict[str, complex]:
        """The model file's unbalance ``{plane: U exp(j angle)}`` [kg m]."""
        return {
            p.name: p.magnitude_kg_m * np.exp(1j * math.radians(p.angle_deg)) for p in self.planes
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "n_solves": self.info.get("n_solves"),
            "method": self.method,
            "undamped": self.undamped,
            "probe_map": dict(self.probe_map),
            "planes": [dataclasses.asdict(p) for p in self.planes],
            "n_speeds": int(self.speeds_rpm.size),
            "measured_grid_rpm": [float(v) for v in self.measured_grid_rpm],
            "resonances": [r.to_dict() for r in self.resonances],
            "unstable_ranges": [r.to_dict() for r in self.unstable_ranges],
            "notes": list(self.notes),
            "warnings": list(self.warnings),
        }


# ----------------------------------------------------------------- model access


def _is_laval(model: Any) -> bool:
    from rotorlab.model.laval import LavalRotor

    return isinstance(model, LavalRotor)


def unbalance_planes(model: Any) -> list[UnbalancePlane]:
    """The model's unbalance planes: the Laval disk, or every FE disk with an unbalance
    (every disk when none has one)."""
    if _is_laval(model):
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
    if _is_laval(model):
        u, ph = values.get(0, (0.0, 0.0))
        return dataclasses.replace(model, unbalance=float(u), unbalance_phase_deg=float(ph))
    disks = []
    for i, d in enumerate(model.disks):
        u, ph = values.get(i, (0.0, 0.0))
        disks.append(dataclasses.replace(d, unbalance=float(u), unbalance_phase_deg=float(ph)))
    return dataclasses.replace(model, disks=type(model.disks)(disks))


def _assemble(model: Any, stiffness: str | None):
    from rotorlab.solve.grid import resolve_system

    if stiffness is not None and not _is_laval(model):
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

        def side(items):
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


# ----------------------------------------------------------------- solving


def _sweep(system, rpm, load, method, harmonics) -> dict[tuple[str, int], np.ndarray]:
    from rotorlab.solve import response_sweep

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = response_sweep(
            system,
            np.asarray(rpm, dtype=float) * RPM_TO_RAD_S,
            load=load,
            method=method,
            harmonics=harmonics,
            refine_peaks=False,
            flag_unstable=False,
        )
    out = {(p, int(m)): x for p, orders in r.probe_orders.items() for m, x in orders.items()}
    return out, r.method, [str(w.message) for w in caught]


class _Solver:
    """Per-load responses of the basis systems at arbitrary speeds (cached)."""

    def __init__(self, model, stiffness, planes, method, harmonics, has_gravity):
        self.method, self.harmonics = method, harmonics
        self.systems: dict[Any, Any] = {}
        base = _assemble(model, stiffness)
        self.base = base
        if has_gravity:
            self.systems["gravity"] = base
        for pl in planes:
            for ang in (0.0, 90.0):
                m = with_unbalance(model, {pl.index: (1.0, ang)})
                self.systems[(pl.name, ang)] = _assemble(m, stiffness)
        self.cache: dict[tuple[Any, float], dict] = {}
        self.messages: list[str] = []
        self.n_solves = 0
        self.used_method = ""

    def responses(self, key, rpm: np.ndarray) -> dict[tuple[str, int], np.ndarray]:
        rpm = np.asarray(rpm, dtype=float)
        todo = [float(s) for s in rpm if (key, float(s)) not in self.cache]
        if todo:
            load = "gravity" if key == "gravity" else "unbalance"
            res, name, msgs = _sweep(self.systems[key], todo, load, self.method, self.harmonics)
            self.used_method = name
            self.messages += msgs
            self.n_solves += len(todo)
            for i, s in enumerate(todo):
                self.cache[(key, s)] = {k: complex(v[i]) for k, v in res.items()}
        keys = (
            set().union(*(self.cache[(key, float(s))].keys() for s in rpm)) if rpm.size else set()
        )
        return {
            k: np.array([self.cache[(key, float(s))].get(k, 0.0) for s in rpm], dtype=complex)
            for k in keys
        }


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


def _refine_grid(grid: np.ndarray, peaks_rpm: Sequence[float]) -> np.ndarray:
    """Points added around each peak: the peak and +-1/4, +-1/2 of the local spacing."""
    extra = []
    for s in peaks_rpm:
        i = int(np.clip(np.searchsorted(grid, s), 1, grid.size - 1))
        h = float(grid[i] - grid[i - 1])
        extra += [s + f * h for f in (-0.5, -0.25, 0.0, 0.25, 0.5)]
    extra = np.array([e for e in extra if grid[0] < e < grid[-1]])
    return np.unique(np.round(np.concatenate([grid, extra]), 6))


def predict(
    model: Any,
    *,
    like: Any = None,
    speeds_rpm: Sequence[float] | None = None,
    probes: Sequence[str] | None = None,
    probe_info: dict[str, tuple[float, float]] | None = None,
    orders: Sequence[int] | None = None,
    stiffness: str | None = None,
    method: str = "auto",
    harmonics: Any = "auto",
    rpm_tol: float = 0.05,
    campbell: bool | str = "auto",
    refine: bool = True,
    unbalance: dict[str, complex] | None = None,
    reuse: Prediction | None = None,
    stability_grid_rpm: Sequence[float] | None = None,
    loads: Sequence[str] = ("gravity", "unbalance"),
    progress: Callable[[str, float], None] | None = None,
) -> Prediction:
    """Predict order tracks, resonances and unstable ranges where ``like`` was measured.

    Parameters
    ----------
    model
        A model (``load_model`` result) or a model file path.
    like
        Measured order track (:class:`~rotorlab.ordertrack.OrderTrack` or
        :class:`~rotorlab.signal.track.MeasuredTrack`) or a
        :class:`~rotorlab.correlate.testlog.TestLog`: gives speeds, probes and orders.
    speeds_rpm, probes, orders
        Override what ``like`` gives (``probes`` are measured names).
    probe_info
        Measured probe -> ``(direction_deg, axial_position_m)`` for matching probes that
        the model names differently (from the recording's probe table).
    stiffness
        Laval models: ``"exact"`` or ``"linearized"`` (None: the model's default).
    method, harmonics
        Solver method (``"auto"`` as the solvers choose: constant-coefficient methods for
        constant systems, Hill otherwise) and Hill harmonics.
    rpm_tol
        Refinement tolerance of peaks and range edges [rpm].
    campbell
        Also compute the Campbell diagram (``"auto"``: when the model has at most 8 DOFs).
    refine
        Refine peaks with the solver (off: grid-point peaks, parabola vertex).
    unbalance
        ``{plane: U exp(j angle)}`` [kg m] to use instead of the model file's (e.g. the
        fitted one); the order-1 rows and resonances then follow it.
    reuse
        A previous prediction of the *same* model: its solved responses are reused.
    stability_grid_rpm
        Speeds for the stability sweep (default: the measured grid).
    loads
        Basis loads to solve (``"gravity"``: even orders; ``"unbalance"``: odd orders and
        the unbalance basis); leaving one out saves its solves.
    progress
        Called as ``progress(stage, fraction)``.

    Returns
    -------
    Prediction
    """
    from rotorlab.correlate.testlog import TestLog
    from rotorlab.solve import stability as stability_fn
    from rotorlab.solve.response import is_undamped

    def tick(stage: str, f: float) -> None:
        if progress is not None:
            progress(stage, f)

    if isinstance(model, str) or hasattr(model, "__fspath__"):
        from rotorlab.model import load_model

        model = load_model(model)
    if like is None and speeds_rpm is None:
        raise CorrelationInputError(
            "predict needs like= (measured track or test log) or speeds_rpm="
        )
    grid, meas_probes, meas_orders = (
        measured_grid(like) if like is not None else (np.asarray(speeds_rpm, float), [], [1, 2])
    )
    if speeds_rpm is not None:
        grid = np.unique(np.asarray(speeds_rpm, dtype=float))
    if orders is not None:
        meas_orders = sorted({int(m) for m in orders})
    use_orders = sorted({m for m in meas_orders if m >= 0})
    base = _assemble(model, stiffness)
    model_probes = base.probes
    if not model_probes:
        raise CorrelationInputError(f"model {base.name!r} has no [[probes]]", key="probes")
    notes: list[str] = []
    warn: list[str] = []
    is_log = isinstance(like, TestLog)
    if is_log or (probes is None and not meas_probes):
        probe_map = {p.name: p.name for p in model_probes}
        if is_log:
            notes.append(
                "test log: the prediction is made at every model probe "
                f"({', '.join(probe_map)}); observations without a probe pair with any of them"
            )
    else:
        probe_map, unmatched = match_probes(
            list(probes or meas_probes), model_probes, probe_info=probe_info
        )
        if unmatched:
            warn.append(
                f"measured probes without a model counterpart (not compared): {', '.join(unmatched)}"
            )
        for a, b in probe_map.items():
            if a != b:
                notes.append(
                    f"measured probe {a!r} compared with model probe {b!r} (direction match)"
                )
    check_speeds(grid, base, use_orders or [1], where="measured speeds")
    dense = dense_grid(grid)
    if dense.size > grid.size:
        notes.append(
            f"the prediction adds {dense.size - grid.size} speeds in the gaps of the measured "
            f"grid wider than {1.5 * (grid[-1] - grid[0]) / 50:.3g} rpm, so that peaks and "
            "unstable ranges between measured speeds are found"
        )
    dirs = {
        a: next(p.direction_deg for p in model_probes if p.name == b) for a, b in probe_map.items()
    }
    planes = unbalance_planes(model) if "unbalance" in loads else []
    has_gravity = "gravity" in base.loads and "gravity" in loads
    if reuse is not None and reuse.info.get("solver") is not None:
        solver = reuse.info["solver"]
    else:
        solver = _Solver(model, stiffness, planes, method, harmonics, has_gravity)
    u = (
        dict(unbalance)
        if unbalance is not None
        else {p.name: p.magnitude_kg_m * np.exp(1j * math.radians(p.angle_deg)) for p in planes}
    )
    undamped = is_undamped(base)
    tick("prediction: stability", 0.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sgrid = dense if stability_grid_rpm is None else np.asarray(stability_grid_rpm, float)
        st = (
            reuse.stability
            if reuse is not None and stability_grid_rpm is None
            else stability_fn(
                base, sgrid * RPM_TO_RAD_S, method=method, harmonics=harmonics, rpm_tol=rpm_tol
            )
        )
    warn += sorted({f"stability: {w.message}" for w in caught})
    ranges = []
    for k, (lo, hi) in enumerate(st.unstable_ranges_rpm):
        oe = st.open_ends[k] if k < len(st.open_ends) else (False, False)
        m = (st.speeds_rad_s * RAD_S_TO_RPM >= lo - 1e-9) & (
            st.speeds_rad_s * RAD_S_TO_RPM <= hi + 1e-9
        )
        g = float(np.max(st.max_growth[m])) if m.any() else math.nan
        ranges.append(
            UnstableRange(
                source="model",
                lo_rpm=float(lo),
                hi_rpm=float(hi),
                lo_uncertainty_rpm=math.nan if oe[0] else float(rpm_tol),
                hi_uncertainty_rpm=math.nan if oe[1] else float(rpm_tol),
                open_lo=bool(oe[0]),
                open_hi=bool(oe[1]),
                max_growth_1_per_s=g,
            )
        )
    tick("prediction: responses", 0.3)
    keys = (["gravity"] if has_gravity else []) + [(p.name, a) for p in planes for a in (0.0, 90.0)]
    speeds = dense
    pred = _compose(solver, keys, speeds, grid, u, probe_map, use_orders, ranges)
    res = find_resonances(
        pred, orders=[m for m in use_orders if m > 0], directions_deg=dirs, min_amplitude_rel=1e-3
    )
    if refine and res:
        tick("prediction: refining peaks", 0.6)
        res = [_refine(solver, r, u, probe_map, speeds, rpm_tol, undamped) for r in res]
        speeds = _refine_grid(dense, [r.speed_rpm for r in res])
        pred = _compose(solver, keys, speeds, grid, u, probe_map, use_orders, ranges)
    elif undamped:
        res = [
            dataclasses.replace(
                r,
                amplitude_m=math.inf,
                unbounded=True,
                band_rpm=None,
                amplification_factor=math.inf,
            )
            for r in res
        ]
    inside = [r for r in res if any(rg.lo_rpm < r.speed_rpm < rg.hi_rpm for rg in ranges)]
    if inside:
        notes.append(
            "predicted peaks inside predicted unstable ranges are not resonances a rig can "
            "dwell at and are left out: "
            + ", ".join(f"{r.probe} {r.order}X {r.speed_rpm:.1f} rpm" for r in inside)
        )
        res = [r for r in res if r not in inside]
    if undamped:
        notes.append(
            "the model is undamped: its resonance peaks are unbounded (amplitude inf, "
            "amplification factor inf); compare speeds, not peak amplitudes"
        )
    cb = None
    if campbell is True or (campbell == "auto" and base.ndof <= 8):
        from rotorlab.solve import campbell as campbell_fn

        tick("prediction: Campbell", 0.9)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cb = campbell_fn(base, grid * RPM_TO_RAD_S, method=method, harmonics=harmonics)
    warn += sorted(set(solver.messages))
    tick("prediction: done", 1.0)
    basis = {k: solver.responses(k, speeds) for k in keys if k != "gravity"}
    gravity = solver.responses("gravity", speeds) if has_gravity else {}
    return Prediction(
        track=pred,
        resonances=sorted(res, key=lambda r: (r.speed_rpm, r.probe, r.order)),
        unstable_ranges=ranges,
        stability=st,
        basis=basis,
        gravity=gravity,
        speeds_rpm=speeds,
        measured_grid_rpm=grid,
        planes=planes,
        probe_map=probe_map,
        directions_deg=dirs,
        method=solver.used_method or st.method,
        undamped=undamped,
        campbell=cb,
        notes=notes,
        warnings=warn,
        info={
            "n_solves": solver.n_solves,
            "stiffness": stiffness,
            "model": base.name,
            "solver": solver,
            "unbalance": u,
        },
    )


def _compose(solver, keys, speeds, grid, u, probe_map, orders, ranges) -> OrderTrack:
    """Order track of the model (unbalance ``u`` + gravity) at ``speeds``."""
    resp = {k: solver.responses(k, speeds) for k in keys}
    total: dict[tuple[str, int], np.ndarray] = {}
    for k, r in resp.items():
        if k == "gravity":
            w = 1.0 + 0.0j
        else:
            up = complex(u.get(k[0], 0.0))
            w = up.real if k[1] == 0.0 else up.imag
        for pk, x in r.items():
            total[pk] = total.get(pk, 0.0) + w * x
    unstable = np.array([any(u.lo_rpm <= s <= u.hi_rpm for u in ranges) for s in speeds])
    on_grid = np.isin(np.round(speeds, 6), np.round(grid, 6))
    sp, pr, od, amp, fl, gr = [], [], [], [], [], []
    for meas, mp in probe_map.items():
        for m in orders:
            x = total.get((mp, m))
            if x is None:
                x = np.zeros(speeds.size, dtype=complex)
            sp.append(speeds)
            pr.append(np.full(speeds.size, meas, dtype=object))
            od.append(np.full(speeds.size, m, dtype=int))
            amp.append(x)
            fl.append(np.where(unstable, "unstable", ""))
            gr.append(np.where(on_grid, "measured", "refine"))
    return OrderTrack.from_complex(
        source="model",
        label=solver.base.name,
        speed_rpm=np.concatenate(sp),
        probe=np.concatenate(pr),
        order=np.concatenate(od),
        amplitude=np.concatenate(amp),
        flags=np.concatenate(fl).astype(object),
        extra={"grid": np.concatenate(gr).astype(object)},
    )


def _refine(solver, r: Resonance, u, probe_map, grid, rpm_tol, undamped) -> Resonance:
    """Refine one predicted peak with bounded Brent on the solver's amplitude."""
    import scipy.optimize

    mp = probe_map[r.probe]
    if r.order % 2 == 0 and "gravity" in solver.systems:
        keys = ["gravity"]
    else:
        keys = [(p, a) for p in u for a in (0.0, 90.0)]

    def amp(s: float) -> float:
        x = 0.0 + 0.0j
        for k in keys:
            v = solver.responses(k, np.array([s])).get((mp, r.order))
            if v is None:
                continue
            if k == "gravity":
                x += v[0]
            else:
                up = complex(u[k[0]])
                x += (up.real if k[1] == 0.0 else up.imag) * v[0]
        return abs(x)

    j = int(np.argmin(np.abs(grid - r.speed_rpm)))  # the grid point of the peak
    lo, hi = float(grid[max(j - 1, 0)]), float(grid[min(j + 1, grid.size - 1)])
    if not hi > lo:
        return r
    out = scipy.optimize.minimize_scalar(
        lambda s: -amp(s), bounds=(lo, hi), method="bounded", options={"xatol": rpm_tol}
    )
    s_pk, a_pk = float(out.x), float(-out.fun)
    if undamped:
        return dataclasses.replace(
            r,
            speed_rpm=s_pk,
            amplitude_m=math.inf,
            band_rpm=None,
            uncertainty_rpm=rpm_tol,
            amplification_factor=math.inf,
            unbounded=True,
        )
    band = r.band_rpm
    if band is None:
        band = half_power_band(np.array([lo, s_pk, hi]), np.array([amp(lo), a_pk, amp(hi)]), 1)
    af = s_pk / (band[1] - band[0]) if band is not None else math.nan
    return dataclasses.replace(
        r,
        speed_rpm=s_pk,
        amplitude_m=a_pk,
        band_rpm=band,
        uncertainty_rpm=rpm_tol,
        amplification_factor=af,
    )
