"""The one resonance / unstable-range rule (rotorlab.features) on both sides."""

import json
import math

import numpy as np
import pytest

from rotorlab.features import (
    Resonance,
    UnstableRange,
    curve_resonances,
    feature_rows,
    find_resonances,
    find_unstable_ranges,
    unstable_runs,
)
from rotorlab.model import load_model
from rotorlab.ordertrack import OrderTrack
from rotorlab.solve import response_sweep
from rotorlab.units import RPM_TO_RAD_S

MODELS = __import__("pathlib").Path(__file__).resolve().parents[1] / "analysis" / "models"


def _sdof(s, wn=800.0, zeta=0.02):
    return 1.0e-5 / (1 - (s / wn) ** 2 + 2j * zeta * s / wn)


def test_sdof_peak_refined_and_half_power_af():
    # |H| of a single-DOF system peaks at wn sqrt(1 - 2 zeta^2) = 799.68 rpm; API 684
    # half-power AF ~ 1 / (2 zeta) = 25 for small zeta (exactly 24.99 for zeta = 0.02).
    s = np.arange(100.0, 1500.0, 10.0)
    x = _sdof(s)
    tr = OrderTrack.from_complex(
        source="measured",
        label="t",
        speed_rpm=s,
        probe=["p"] * s.size,
        order=[1] * s.size,
        amplitude=x,
    )
    (r,) = find_resonances(tr, orders=(1,))
    assert r.speed_rpm == pytest.approx(800.0 * math.sqrt(1 - 2 * 0.02**2), abs=1.0)
    assert r.amplification_factor == pytest.approx(25.0, rel=0.05)  # 10 rpm grid, interpolated
    # phase lag turns through ~90 deg between the half-power points (up to one grid step)
    assert 70.0 < r.phase_change_deg < 135.0
    assert not r.unbounded
    d = json.loads(json.dumps(r.to_dict()))
    assert d["order"] == 1 and d["band_rpm"][0] < d["speed_rpm"] < d["band_rpm"][1]


def test_same_rule_ignores_noise_and_scales():
    # the log-prominence rule finds the same peak at any amplitude scale, not 2 % noise bumps
    rng = np.random.default_rng(1)
    s = np.arange(100.0, 1500.0, 10.0)
    a = np.abs(_sdof(s)) * (1 + 0.02 * rng.standard_normal(s.size))
    for scale in (1.0, 1e6):
        res = curve_resonances(s, a * scale, None, source="measured", probe="p", order=1)
        assert len(res) == 1 and abs(res[0].speed_rpm - 800) < 10


def test_unstable_runs_midpoint_edges_and_open_ends():
    s = np.arange(0.0, 1000.0, 50.0)
    u = (s >= 600) & (s <= 800) | (s >= 950)
    nd = s == 700  # a skipped dwell inside the run does not split it
    (a, b) = unstable_runs(s, u & ~nd, no_data=nd)
    assert (a.lo_rpm, a.hi_rpm) == (575.0, 825.0)
    assert a.lo_uncertainty_rpm == 25.0 and not a.open_lo and not a.open_hi
    assert b.open_hi and b.hi_rpm == 950.0 and math.isnan(b.hi_uncertainty_rpm)
    assert json.loads(json.dumps(b.to_dict()))["hi_uncertainty_rpm"] is None


def test_find_unstable_ranges_on_a_model_track():
    tr = OrderTrack(
        source="model",
        label="m",
        speed_rpm=[100, 200, 300, 400],
        probe=["p"] * 4,
        order=[1] * 4,
        amplitude_m=[1, 1, 1, 1],
        phase_deg=[0] * 4,
        flags=["", "unstable", "unstable", ""],
    )
    (r,) = find_unstable_ranges(tr)
    assert isinstance(r, UnstableRange) and (r.lo_rpm, r.hi_rpm) == (150.0, 350.0)
    assert r.source == "model"


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_undamped_peaks_unbounded_and_unstable_speeds_in_json():
    # laval2dof_aniso is undamped: the 2X gravity resonances (thesis 4.2: ~330 and ~450 rpm)
    # are unbounded; the JSON lists the unstable grid speeds (thesis 4.2.2 ranges ~615-990)
    model = load_model(MODELS / "laval2dof_aniso.toml")
    rpm = np.arange(300.0, 1000.0, 10.0)
    r = response_sweep(model, rpm * RPM_TO_RAD_S, load="gravity")
    twos = [p for p in r.peaks if p.order == 2 and p.probe == "disk_z"]
    assert twos and all(isinstance(p, Resonance) and p.unbounded for p in twos)
    assert all(math.isinf(p.amplitude_m) for p in twos)
    assert min(abs(p.speed_rpm - 333.9) for p in twos) < 1.0
    d = json.loads(json.dumps(r.to_dict()))
    assert d["peaks"][0]["amplitude_m"] is None and d["peaks"][0]["unbounded"] is True
    uns = np.array(d["unstable_speeds_rpm"])
    assert uns.size == r.unstable.sum() > 0
    assert np.all((uns > 600) & (uns < 1000))


@pytest.mark.slow  # 33 s on a loaded 2-core machine
def test_damped_peaks_are_bounded():
    model = load_model(MODELS / "f2_uniform_elastic.toml")
    rpm = np.arange(500.0, 2500.0, 100.0)
    r = response_sweep(model, rpm * RPM_TO_RAD_S, load="unbalance", flag_unstable=False)
    assert r.peaks and not any(p.unbounded for p in r.peaks)
    assert all(math.isfinite(p.amplitude_m) for p in r.peaks)


def _measured(speeds, segs, flags, amps=None, probe="disk_y"):
    n = len(speeds)
    return OrderTrack(
        source="measured",
        label="t",
        speed_rpm=np.asarray(speeds, dtype=float),
        probe=np.full(n, probe, dtype=object),
        order=np.ones(n, dtype=int),
        amplitude_m=np.full(n, 1e-4) if amps is None else np.asarray(amps, dtype=float),
        phase_deg=np.zeros(n),
        flags=np.asarray(flags, dtype=object),
        extra={"segment": np.asarray(segs, dtype=object)},
    )


def test_dwells_decide_when_there_are_dwells():
    # dwells every 10 rpm, unstable at 640-660; ramp rows between them through the range
    # (fast ramp, rotor on its stopper): some flagged, some not. Dwell rule: one range,
    # edges midway to the neighbouring stable dwells, +- half the spacing; a no_data dwell
    # inside does not break it; ramp rows alone (< 3 dwells) are used as they are.
    dw = np.arange(600.0, 701.0, 10.0)
    fl = ["unstable" if 640 <= s <= 660 else "" for s in dw]
    fl[dw.tolist().index(650.0)] = "no_data"
    rs = np.arange(601.0, 700.0, 3.0)
    rf = ["unstable" if int(s) % 2 else "" for s in rs]  # alternating: fragments
    t = _measured(np.r_[dw, rs], ["dwell"] * dw.size + ["ramp"] * rs.size, fl + rf)
    assert feature_rows(t).tolist() == [True] * dw.size + [False] * rs.size
    (r,) = find_unstable_ranges(t)
    assert (r.lo_rpm, r.hi_rpm, r.lo_uncertainty_rpm, r.hi_uncertainty_rpm) == (
        635.0,
        665.0,
        5.0,
        5.0,
    )
    ramp_only = _measured(np.r_[dw[:2], rs], ["dwell"] * 2 + ["ramp"] * rs.size, ["", ""] + rf)
    assert feature_rows(ramp_only).all()
    assert len(find_unstable_ranges(ramp_only)) > 5  # the ramp rows decide (fragments)
    # resonance: a ramp peak between dwells is not a dwell peak
    amps = np.r_[np.full(dw.size, 1e-4), np.where(np.abs(rs - 622) < 2, 5e-3, 1e-4)]
    t2 = _measured(
        np.r_[dw, rs], ["dwell"] * dw.size + ["ramp"] * rs.size, [""] * (dw.size + rs.size), amps
    )
    assert find_resonances(t2, orders=(1,)) == []
    assert len(find_resonances(t2.subset(~feature_rows(t2)), orders=(1,))) == 1


def test_sustained_dwells_bridge_but_do_not_make_a_range():
    s = np.arange(800.0, 1001.0, 25.0)
    u = np.isin(s, [825.0, 900.0])
    br = np.isin(s, [850.0, 875.0, 925.0, 950.0])
    (r,) = unstable_runs(s, u, bridge=br)
    assert (r.lo_rpm, r.hi_rpm) == (812.5, 912.5)  # trailing sustained dwells do not extend
    assert unstable_runs(s, np.zeros_like(u), bridge=br) == []
