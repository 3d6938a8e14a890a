"""Engine parts against closed forms: unbalance fit, curve metrics, speed scale, pairing,
API 684 margins, model key paths."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from rotorlab.correlate import predict
from rotorlab.correlate.metrics import curve_metrics
from rotorlab.correlate.pairing import jaccard, pair_ranges, pair_resonances
from rotorlab.correlate.result import ResonancePair
from rotorlab.correlate.rules import required_margin_pct, separation_margins
from rotorlab.correlate.scale import speed_scale
from rotorlab.correlate.unbalance import fit_unbalance, subtract_slow_roll
from rotorlab.features import Resonance, UnstableRange
from rotorlab.model.params import ParameterKeyError, dump_toml, resolve, set_values
from rotorlab.ordertrack import OrderTrack

from .conftest import MODELS


def _as_measured(track: OrderTrack, *, noise=0.0, seed=0, runout=0.0) -> OrderTrack:
    rng = np.random.default_rng(seed)
    x = track.complex_amplitude() + runout
    x = x + noise * (rng.standard_normal(x.size) + 1j * rng.standard_normal(x.size))
    t = OrderTrack.from_complex(
        source="measured",
        label="m",
        speed_rpm=track.speed_rpm,
        probe=track.probe,
        order=track.order,
        amplitude=x,
    )
    return t


@pytest.fixture(scope="module")
def aniso_pred():
    # periodic system (non-circular shaft in anisotropic bearings, exact Laval stiffness):
    # the 1X is still linear in the unbalance vector
    return predict(
        MODELS / "laval2dof_aniso.toml",
        speeds_rpm=np.arange(150.0, 560.0, 20.0),
        stiffness="exact",
        orders=(1, 2),
        campbell=False,
    )


@pytest.mark.slow  # 3 s on a loaded 2-core machine
def test_unbalance_fit_recovers_a_known_unbalance_exactly(aniso_pred):
    u_true = 3.1e-4 * np.exp(1j * math.radians(123.0))
    p = predict(
        MODELS / "laval2dof_aniso.toml",
        speeds_rpm=aniso_pred.speeds_rpm,
        stiffness="exact",
        orders=(1, 2),
        unbalance={"disk": u_true},
        reuse=aniso_pred,
        campbell=False,
    )
    meas = _as_measured(p.track)
    fits, u, _notes = fit_unbalance(meas, aniso_pred)
    (f,) = fits
    assert f.magnitude_kg_m == pytest.approx(abs(u_true), rel=1e-9)
    assert f.angle_deg == pytest.approx(123.0, abs=1e-7)
    assert f.model_magnitude_kg_m == pytest.approx(2.125e-3)
    # with noise: the standard errors are an honest scale of the error
    noisy = _as_measured(p.track, noise=2e-7, seed=3)
    (g,), _, _ = fit_unbalance(noisy, aniso_pred)
    assert abs(g.magnitude_kg_m - abs(u_true)) < 4 * g.magnitude_std_kg_m
    assert abs(g.angle_deg - 123.0) < 4 * g.angle_std_deg
    assert 0 < g.magnitude_std_kg_m < 0.05 * abs(u_true)


def test_tacholess_rows_give_amplitude_only(aniso_pred):
    meas = _as_measured(aniso_pred.track)
    meas.phase_deg = np.full(len(meas), np.nan)
    meas.flags = np.full(len(meas), "tacholess", dtype=object)
    (f,), _, notes = fit_unbalance(meas, aniso_pred)
    assert f.amplitude_only and math.isnan(f.angle_deg)
    assert f.magnitude_kg_m == pytest.approx(2.125e-3, rel=1e-9)
    assert any("tacholess" in n for n in notes)
    (c1,) = [c for c in curve_metrics(meas, aniso_pred.track, orders=(1,)) if c.probe == "disk_y"]
    assert (
        math.isnan(c1.phase_rms_deg)
        and c1.frac == pytest.approx(1.0)
        and "amplitudes only" in c1.notes
    )


def test_curve_metrics_closed_forms(aniso_pred):
    same = _as_measured(aniso_pred.track)
    for c in curve_metrics(same, aniso_pred.track):
        assert c.log_amplitude_rms == pytest.approx(0.0, abs=1e-12)
        assert c.phase_rms_deg == pytest.approx(0.0, abs=1e-9) and c.frac == pytest.approx(1.0)
    # a factor 2 in amplitude and a 30 deg phase-lag shift: log10(2), 30 deg, FRAC still 1
    x = aniso_pred.track.complex_amplitude() * 2 * np.exp(-1j * math.radians(30.0))
    shifted = OrderTrack.from_complex(
        source="measured",
        label="m",
        speed_rpm=aniso_pred.track.speed_rpm,
        probe=aniso_pred.track.probe,
        order=aniso_pred.track.order,
        amplitude=x,
    )
    for c in curve_metrics(shifted, aniso_pred.track):
        assert c.log_amplitude_rms == pytest.approx(math.log10(2.0))
        assert c.phase_rms_deg == pytest.approx(30.0)
        assert c.frac == pytest.approx(1.0)


def test_slow_roll_subtraction_removes_a_runout_vector(aniso_pred):
    meas = _as_measured(aniso_pred.track, runout=5e-6 * np.exp(1j * 0.7))
    clean, msg = subtract_slow_roll(meas, 150.0)
    ref = _as_measured(aniso_pred.track).complex_amplitude()
    at = aniso_pred.track.speed_rpm == 150.0
    x0 = {
        (p, m): ref[at & (aniso_pred.track.probe == p) & (aniso_pred.track.order == m)][0]
        for p in ("disk_y", "disk_z")
        for m in (1, 2)
    }
    expect = np.array(
        [
            ref[i] - x0[(p, m)]
            for i, (p, m) in enumerate(zip(meas.probe, meas.order, strict=True))
            if m > 0
        ]
    )
    assert np.allclose(clean.complex_amplitude()[meas.order > 0], expect, atol=1e-15)
    assert "150 rpm" in msg


def _res(speed, order=1, probe="p", unc=2.0):
    return Resonance("measured", probe, 0.0, order, speed, uncertainty_rpm=unc)


def test_speed_scale_closed_form():
    pred = [Resonance("model", "p", 0.0, 1, s) for s in (300.0, 600.0, 900.0)]
    meas = [_res(1.05 * s) for s in (300.0, 600.0, 900.0)]
    fit = speed_scale(pair_resonances(meas, pred))
    assert fit.factor == pytest.approx(1.05) and fit.stiffness_factor == pytest.approx(1.1025)
    # exact data: the std is the propagated measurement uncertainty 2 rpm / sqrt(sum p^2)
    assert fit.std == pytest.approx(2.0 / math.sqrt(300.0**2 + 600.0**2 + 900.0**2))
    assert speed_scale([ResonancePair(None, pred[0], math.nan, math.nan, "predicted_only")]) is None


def test_pairing_by_order_probe_and_proximity():
    pred = [
        Resonance("model", "y", 0.0, 1, 300.0),
        Resonance("model", "z", 90.0, 1, 330.0),
        Resonance("model", "y", 0.0, 2, 150.0),
        Resonance("model", "y", 0.0, 1, 800.0),
    ]
    meas = [_res(310.0, probe="y"), _res(335.0, probe="z"), _res(500.0, probe="y")]
    pairs = pair_resonances(meas, pred, speed_range_rpm=(100.0, 1000.0))
    st = {(p.status, (p.measured or p.predicted).speed_rpm) for p in pairs}
    assert ("paired", 310.0) in st and ("paired", 335.0) in st
    assert ("measured_only", 500.0) in st  # 500 vs 800: 37 % off: no pair
    assert ("predicted_only", 800.0) in st
    assert all(p.predicted is None or p.predicted.order == 1 for p in pairs)  # 2X not an order seen
    (py,) = [p for p in pairs if p.status == "paired" and p.measured.probe == "y"]
    assert py.error_rpm == pytest.approx(10.0) and py.error_pct == pytest.approx(10 / 3)


def test_range_pairing_and_jaccard():
    assert jaccard((0, 10), (5, 15)) == pytest.approx(5 / 15)
    m = [
        UnstableRange("testlog", 615, 695),
        UnstableRange("testlog", 760, 820),
        UnstableRange("testlog", 1200, 1250),
    ]
    p = [
        UnstableRange("model", 650, 682),
        UnstableRange("model", 759, 806),
        UnstableRange("model", 400, 410),
    ]
    pairs = pair_ranges(m, p)
    st = [(x.status, (x.measured or x.predicted).lo_rpm) for x in pairs]
    assert ("paired", 615) in st and ("paired", 760) in st
    assert ("measured_only", 1200) in st and ("predicted_only", 400) in st
    (a,) = [x for x in pairs if x.status == "paired" and x.measured.lo_rpm == 615]
    assert (a.lo_error_rpm, a.hi_error_rpm) == (-35, 13) and a.jaccard == pytest.approx(32 / 80)


def test_api684_margins():
    # API 684: AF < 2.5 needs no margin; below: 17 (1 - 1/(AF - 1.5)); above: +10
    assert required_margin_pct(2.0, above=False) == 0.0
    assert required_margin_pct(11.5, above=False) == pytest.approx(17 * 0.9)
    assert required_margin_pct(11.5, above=True) == pytest.approx(10 + 17 * 0.9)
    assert required_margin_pct(math.inf, above=True) == pytest.approx(27.0)
    r = [
        Resonance("measured", "p", 0.0, 1, 700.0, amplification_factor=11.5),
        Resonance("measured", "p", 0.0, 1, 1500.0, amplification_factor=11.5),
        Resonance("measured", "p", 0.0, 1, 950.0, amplification_factor=11.5),
    ]
    m = separation_margins(r, (900.0, 1100.0))
    assert m[0]["margin_pct"] == pytest.approx(100 * 200 / 900) and m[0]["passed"]
    assert m[1]["margin_pct"] == pytest.approx(100 * 400 / 1100) and m[1]["passed"]
    assert m[2]["side"] == "inside" and not m[2]["passed"]


def test_key_paths_set_and_round_trip():
    data = tomllib.loads((MODELS / "laval_aniso.toml").read_text())
    ref = resolve(data, "bearings[*].k_yy_N_per_m")
    assert ref.initial == 11520.0 and len(ref.locations) == 2 and ref.unit == "N_per_m"
    new = tomllib.loads(dump_toml(set_values(data, {ref: 12000.0})))
    assert [b["k_yy_N_per_m"] for b in new["bearings"]] == [12000.0, 12000.0]
    assert data["bearings"][0]["k_yy_N_per_m"] == 11520.0  # the input is not modified
    assert resolve(data, "bearings[right].k_zz_N_per_m").locations == (
        ("bearings", 1, "k_zz_N_per_m"),
    )
    assert resolve(data, "shaft[0].section.flat_distance_m").initial == 0.0065
    with pytest.raises(ParameterKeyError, match="no entry named 'middle'"):
        resolve(data, "bearings[middle].k_yy_N_per_m")


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_correlate_a_track_against_its_own_model(aniso_pred):
    # the measured side IS the model (with another unbalance): zero errors, perfect curves,
    # the unbalance recovered, progress reported, both tracks in the data frame
    import json

    import rotorlab

    u_true = 4.0e-4 * np.exp(1j * math.radians(-70.0))
    p = predict(
        MODELS / "laval2dof_aniso.toml",
        speeds_rpm=aniso_pred.speeds_rpm,
        stiffness="exact",
        orders=(1, 2),
        unbalance={"disk": u_true},
        reuse=aniso_pred,
        campbell=False,
    )
    meas = _as_measured(p.track)
    meas.flags = p.track.flags.copy()
    keep = np.isin(meas.speed_rpm, aniso_pred.measured_grid_rpm)
    meas = meas.take(keep)
    stages = []
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_aniso.toml",
        track=meas,
        stiffness="exact",
        campbell=False,
        progress=lambda s, f: stages.append((s, f)),
    )
    (f,) = r.unbalance_fit
    assert f.magnitude_kg_m == pytest.approx(4.0e-4, rel=1e-6)
    assert f.angle_deg == pytest.approx(290.0, abs=1e-4)
    paired = [q for q in r.resonance_pairs if q.status == "paired"]
    assert paired and all(abs(q.error_rpm) < 0.5 * 20.0 for q in paired)  # within a grid step
    for c in r.curve_metrics:
        assert c.log_amplitude_rms < 1e-6 and c.frac == pytest.approx(1.0)
    fr = [x for _s, x in stages]
    assert fr[0] == 0.0 and fr[-1] == 1.0 and fr == sorted(fr)
    df = r.to_dataframe()
    assert set(df["source"]) == {"measured", "model"} and len(df) == len(meas) + len(r.predicted)
    json.dumps(r.to_dict(), allow_nan=False)
