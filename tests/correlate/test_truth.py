"""Known truth: a synthetic recording of a damped "true" Laval model (bearing k_y 10 % above
the nominal model's, unbalance 100 x smaller at 40 deg) correlated with the nominal model:
the speed-scale fit finds the true/nominal resonance-speed ratio, model updating recovers
the stiffness, and the unbalance fit the true unbalance."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import rotorlab
from rotorlab.correlate import predict
from rotorlab.correlate.pairing import pair_resonances
from rotorlab.correlate.scale import speed_scale
from rotorlab.signal.track import TrackOptions

from .conftest import ANGLE_TRUE_DEG, K_Y_NOMINAL, K_Y_TRUE, U_NOMINAL, U_TRUE

# default flag options: the 1 um rms white noise on ~1 mm signals has no spectral line,
# so its envelope "growth" is not judged (rotorlab.signal.flags, min_prominence)
OPTIONS = TrackOptions(ramps=False)


@pytest.fixture(scope="module")
def result(truth):
    return rotorlab.correlate(
        model=truth["nominal"],
        recording=truth["recording"],
        track_options=OPTIONS,
        update="bearings.k_y_N_per_m",
        operating_range_rpm=(800.0, 1000.0),
    )


@pytest.mark.slow
def test_speed_scale_detects_the_stiffness_error(result, truth):
    assert U_NOMINAL / U_TRUE == pytest.approx(100.0) and K_Y_TRUE / K_Y_NOMINAL > 1.1
    # truth: the same pairing and fit applied to the true model's own resonances (true
    # unbalance) against the nominal model's as this correlation predicts them (with the
    # unbalance fitted to the recording: the 1X peaks of the split critical near 650-670 rpm
    # move with the unbalance angle, so the nominal model's 1X resonance speeds are only
    # defined together with an unbalance), same grid, the measured uncertainties
    like = result.measured
    pt = predict(truth["true"], like=like)
    (fit,) = result.unbalance_fit
    u = {"disk": fit.magnitude_kg_m * np.exp(1j * math.radians(fit.angle_deg))}
    pn = predict(truth["nominal"], like=like, unbalance=u)
    unc = {
        (p.measured.probe, p.measured.order): p.measured.uncertainty_rpm
        for p in result.resonance_pairs
        if p.measured
    }
    true_res = [
        dataclasses.replace(r, uncertainty_rpm=unc.get((r.probe, r.order), 5.0))
        for r in pt.resonances
    ]
    ref = speed_scale(pair_resonances(true_res, pn.resonances))
    assert ref.n_pairs == result.speed_scale.n_pairs == 4  # 1X and 2X at both probes
    # within 0.5 % of the true/nominal ratio (the measured peaks are parabola vertices on a
    # 10 rpm dwell grid, the predicted ones solver-refined: ~1 rpm in ~500 rpm)
    assert result.speed_scale.factor == pytest.approx(ref.factor, rel=5e-3)
    # the gravity (2X) resonances need no unbalance: horizontal 2X ratio ~ sqrt of the
    # stiffness ratio seen by that mode, vertical unchanged (the z bearings are stiff)
    two = {
        p.measured.probe: p for p in result.resonance_pairs if p.measured and p.measured.order == 2
    }
    assert two["disk_y"].error_pct > 1.5 and abs(two["disk_z"].error_pct) < 0.2
    assert result.speed_scale.factor > 1.0  # the rig is stiffer than the nominal model


@pytest.mark.slow
def test_update_recovers_stiffness_and_unbalance(result):
    (p,) = result.update.parameters
    assert p.key == "bearings.k_y_N_per_m" and p.unit == "N_per_m" and not p.at_bound
    assert p.initial == K_Y_NOMINAL
    assert p.final == pytest.approx(K_Y_TRUE, rel=0.01)  # within 1 % of the truth
    assert abs(p.final - K_Y_TRUE) < 3 * p.std + 0.002 * K_Y_TRUE  # std is an honest scale
    assert result.update.converged
    assert (
        result.update.after["resonance_rms_error_rpm"]
        < result.update.before["resonance_rms_error_rpm"] / 3
    )
    (fit,) = result.update.unbalance_fit_after
    assert fit.magnitude_kg_m == pytest.approx(U_TRUE, rel=0.05)  # within 5 %
    dang = (fit.angle_deg - ANGLE_TRUE_DEG + 180) % 360 - 180
    assert abs(dang) < 5.0  # within 5 deg
    assert fit.model_magnitude_kg_m == pytest.approx(U_NOMINAL)
    # the updated model file round-trips and carries the fitted value
    import tomllib

    data = tomllib.loads(result.update.updated_model_toml)
    assert data["bearings"]["k_y_N_per_m"] == pytest.approx(p.final)


@pytest.mark.slow
def test_curve_metrics_and_json(result):
    d = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert d["measured_kind"] == "recording" and d["inputs"]["recording"]["sha256"]
    cm = {(c["probe"], c["order"]): c for c in d["curve_metrics"]}
    assert set(cm) == {("disk_y", 1), ("disk_y", 2), ("disk_z", 1), ("disk_z", 2)}
    for c in cm.values():
        assert 0.0 <= c["frac"] <= 1.0 and c["n_points"] >= 58  # ~ one row per dwell (61)
    # the 2X at z barely depends on k_y: near-perfect agreement even before updating
    assert cm[("disk_z", 2)]["frac"] > 0.999 and cm[("disk_z", 2)]["log_amplitude_rms"] < 0.01
    df = result.to_dataframe()
    assert set(df["source"]) == {"measured", "model"}
    margins = d["operating_margins"]
    assert margins and all(m["side"] == "below" for m in margins)


@pytest.mark.slow
def test_white_noise_is_not_flagged_unstable(result):
    # the recording is a steady-state response plus white noise: nothing grows
    from rotorlab.features import has_flag

    assert not has_flag(result.measured.flags, "unstable").any()
    assert result.measured_ranges == []
