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

from rotorlab._warnings import recorded_warnings
from rotorlab.correlate.predict_inputs import (
    CorrelationInputError,
    UnbalancePlane,
    assemble_system,
    check_speeds,
    dense_grid,
    match_probes,
    measured_grid,
    unbalance_planes,
)
from rotorlab.correlate.predict_solver import (
    BasisSolver,
    compose_track,
    refine_grid,
    refine_resonance,
)
from rotorlab.features import Resonance, UnstableRange, find_resonances
from rotorlab.ordertrack import OrderTrack
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S

__all__ = ["CorrelationInputError", "Prediction", "UnbalancePlane", "predict"]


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
    from rotorlab.solve.constant import is_undamped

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
    base = assemble_system(model, stiffness)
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
        solver = BasisSolver(model, stiffness, planes, method, harmonics, has_gravity)
    u = (
        dict(unbalance)
        if unbalance is not None
        else {p.name: p.magnitude_kg_m * np.exp(1j * math.radians(p.angle_deg)) for p in planes}
    )
    undamped = is_undamped(base)
    tick("prediction: stability", 0.0)
    with recorded_warnings() as caught:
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
    pred = compose_track(solver, keys, speeds, grid, u, probe_map, use_orders, ranges)
    res = find_resonances(
        pred, orders=[m for m in use_orders if m > 0], directions_deg=dirs, min_amplitude_rel=1e-3
    )
    if refine and res:
        tick("prediction: refining peaks", 0.6)
        res = [refine_resonance(solver, r, u, probe_map, speeds, rpm_tol, undamped) for r in res]
        speeds = refine_grid(dense, [r.speed_rpm for r in res])
        pred = compose_track(solver, keys, speeds, grid, u, probe_map, use_orders, ranges)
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
