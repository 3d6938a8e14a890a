"""A small hand-built CorrelationResult (no solver, no recording): fast and independent
of the correlation engine, so report tests check the writer alone."""

from __future__ import annotations

import numpy as np
import pytest

from rotorlab.correlate.result import (
    CorrelationResult,
    CurveMetrics,
    ParameterUpdate,
    RangePair,
    ResonancePair,
    RuleResult,
    SpeedScaleFit,
    UnbalanceFit,
    UpdateResult,
)
from rotorlab.features import Resonance, UnstableRange
from rotorlab.ordertrack import OrderTrack


def _sdof(rpm, n_res, zeta, scale):
    """Unbalance-type response X(r) = scale r^2 / (1 - r^2 + 2 j zeta r), r = rpm / n_res."""
    r = rpm / n_res
    return scale * r**2 / (1.0 - r**2 + 2j * zeta * r)


def _track(source, rpm, n_y, n_z, zeta, flags_at=None, label=""):
    rows = []
    for probe, n_res in (("disk_y", n_y), ("disk_z", n_z)):
        for order, sc in ((1, 1e-4), (2, 2e-5)):
            x = _sdof(rpm * order / 2 if order == 2 else rpm, n_res, zeta, sc)
            for s, v in zip(rpm, x, strict=True):
                fl = ""
                if flags_at and s in flags_at:
                    fl = flags_at[s]
                rows.append((s, probe, order, v, fl))
    s, p, o, x, f = zip(*rows, strict=True)
    return OrderTrack.from_complex(
        source=source, label=label, speed_rpm=s, probe=p, order=o, amplitude=x, flags=f
    )


def build_result(*, with_update=True, kind="recording") -> CorrelationResult:
    meas_rpm = np.arange(100.0, 1501.0, 50.0)
    pred_rpm = np.arange(100.0, 1501.0, 10.0)
    meas = _track(
        "measured",
        meas_rpm,
        620.0,
        1010.0,
        0.05,
        flags_at={700.0: "clipped", 850.0: "unstable", 900.0: "unstable"},
        label="rig.mcap",
    )
    pred = _track("model", pred_rpm, 600.0, 990.0, 0.03, label="laval")
    fl = pred.flags.copy()
    fl[(pred.speed_rpm >= 830) & (pred.speed_rpm <= 880)] = "unstable"
    pred.flags = fl
    m1 = Resonance("measured", "disk_y", 0.0, 1, 621.4, 1.0e-3, 170.0, (590.0, 650.0), 25.0, 10.4)
    p1 = Resonance("model", "disk_y", 0.0, 1, 600.2, 1.7e-3, 178.0, (585.0, 615.0), 0.5, 20.0)
    m2 = Resonance("measured", "disk_z", 90.0, 1, 1012.0, 0.9e-3, 160.0, None, 25.0, 9.0)
    p3 = Resonance("model", "disk_z", 90.0, 2, 1980.0, float("inf"), unbounded=True)
    r_m = UnstableRange("measured", 825.0, 925.0, 25.0, 25.0, max_growth_1_per_s=0.8)
    r_p = UnstableRange("model", 835.0, 885.0, 5.0, 5.0, max_growth_1_per_s=1.3)
    r_m2 = UnstableRange("measured", 1400.0, 1500.0, 25.0, float("nan"), open_hi=True)
    upd = None
    if with_update:
        upd = UpdateResult(
            parameters=[
                ParameterUpdate(
                    "bearings.k_y_N_per_m", 1.0e5, 1.071e5, 0.002e5, 1e4, 1e6, False, "N/m"
                ),
                ParameterUpdate(
                    "damping.external_N_s_per_m", 2.0, 0.0, 0.05, 0.0, 100.0, True, "N s/m"
                ),
            ],
            before={"edge_rms_rpm": 25.8, "resonance_rms_rpm": 16.3},
            after={"edge_rms_rpm": 9.6, "resonance_rms_rpm": 2.1},
            converged=True,
            message="`xtol` termination condition is satisfied.",
            n_evaluations=37,
            updated_model_toml='name = "laval_updated"\n[bearings]\nk_y_N_per_m = 107100.0\n',
            warnings=["damping.external_N_s_per_m hit its lower bound 0"],
        )
    res = CorrelationResult(
        measured_kind=kind,
        inputs={
            ("test_log" if kind == "testlog" else "recording"): {
                "path": "recordings/rig.mcap",
                "sha256": "ab" * 32,
            },
            "model": {"path": "analysis/models/laval.toml", "sha256": "cd" * 32, "name": "laval"},
            "rotorlab_version": "0.1.0",
        },
        measured=None if kind == "testlog" else meas,
        predicted=pred,
        measured_resonances=[m1, m2],
        predicted_resonances=[p1, p3],
        resonance_pairs=[
            ResonancePair(m1, p1, 21.2, 3.532, "paired"),
            ResonancePair(m2, None, float("nan"), float("nan"), "measured_only"),
            ResonancePair(None, p3, float("nan"), float("nan"), "predicted_only"),
        ],
        measured_ranges=[r_m, r_m2],
        predicted_ranges=[r_p],
        range_pairs=[
            RangePair(r_m, r_p, -10.0, 40.0, 0.5, "paired"),
            RangePair(r_m2, None, float("nan"), float("nan"), float("nan"), "measured_only"),
        ],
        curve_metrics=[
            CurveMetrics("disk_y", 1, 27, (100.0, 1500.0), 0.1234, 12.5, 0.912),
            CurveMetrics(
                "disk_z", 2, 27, (100.0, 1500.0), 0.301, float("nan"), 0.5, "amplitude only"
            ),
        ],
        unbalance_fit=[UnbalanceFit("disk", 1.02e-5, 3.5, 1e-7, 0.4, 1e-5, 0.0, 54)],
        speed_scale=SpeedScaleFit(1.0353, 0.004, 1, 1.0718, 0.008),
        rules=[
            RuleResult(
                "critical speed within ±5 % of predicted", True, "±5 %", "disk_y 1X: +3.53 %"
            ),
            RuleResult(
                "measured peak amplitude not above predicted",
                False,
                "A_meas <= A_pred",
                "disk_y 1X: 2.00 vs 3.40 um",
            ),
            RuleResult(
                "split criticals bracketed", None, "both branches seen", "only one branch measured"
            ),
        ],
        update=upd,
        campbell=None,
        warnings=["disk_z 2X: predicted resonance 1980 rpm outside the measured speeds"],
        notes=["1X compared after the unbalance fit"],
        options={"operating_range_rpm": [1100.0, 1300.0], "slow_roll_rpm": None},
        operating_margins=[
            {
                "probe": "disk_y",
                "order": 1,
                "speed_rpm": 621.4,
                "margin_pct": 43.5,
                "required_pct": 16.0,
                "passed": True,
            }
        ],
    )
    return res


def _load_parser():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).with_name("htmlparse.py")
    spec = importlib.util.spec_from_file_location("report_htmlparse", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.parse_report


@pytest.fixture(scope="session")
def make_result():
    """``build_result(with_update=True, kind="recording")`` -> a fresh CorrelationResult."""
    return build_result


@pytest.fixture(scope="session")
def parse_html():
    """``parse_html(path)`` -> the report read back by html.parser (tests/report/htmlparse.py)."""
    return _load_parser()
