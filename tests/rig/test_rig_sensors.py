"""The measurement chain: each imperfection does what docs/rig.md says, and is recorded.

Runout is checked at a slow roll with no unbalance and no gravity (the probes then read
the runout alone), against the closed form of docs/rig.md in the phase-lag convention;
the sensor bandwidth against the digital Butterworth response at 1X; noise, quantisation,
range, jitter and dropouts against their stated values (statistical tolerances given at
each assertion).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.rig import KeyphasorModel, RunoutOrder, SensorModel, schedule_from_dict, simulate
from rotorlab.signal.keyphasor import clean_pulses
from rotorlab.signal.track import track

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def _rotor(**kw):
    r = load_model(MODELS / "laval2dof_aniso.toml")
    return dataclasses.replace(r, d_ext_y=20.0, d_ext_z=20.0, **kw)


def _dwell(rpm, revs=30, settle=6.0, fs=2000.0):
    return schedule_from_dict(
        {
            "logger": {"sample_rate_hz": fs, "unit": "m"},
            "run": {"ramp_rate_rpm_per_s": 400.0},
            "steps": [{"kind": "dwell", "speed_rpm": rpm, "settle_s": settle, "revolutions": revs}],
        }
    )


def _orders(rec, orders=(1, 2)):
    df = track(rec, orders=orders).to_dataframe()
    return {
        (r["probe"], r["order"]): r["amplitude_m"] * np.exp(-1j * np.radians(r["phase_deg"]))
        for _, r in df.iterrows()
    }


def test_runout_at_slow_roll_in_the_phase_lag_convention():
    rotor = _rotor(unbalance=0.0, gravity=0.0)
    runout = (RunoutOrder(1, 15e-6, 75.0), RunoutOrder(2, 4e-6, 20.0))
    rec = simulate(rotor, _dwell(60.0, revs=8, settle=1.0), sensors=SensorModel(runout=runout))
    got = _orders(rec)
    for probe, th in (("disk_y", 0.0), ("disk_z", 90.0)):
        for r in runout:
            # a cos(n (theta_p - psi - alpha)) = a cos(n psi - n (theta_p - alpha)): lag n (theta_p - alpha)
            want = r.amplitude_m * np.exp(-1j * np.radians(r.order * (th - r.angle_deg)))
            assert abs(got[(probe, r.order)] - want) < 1e-9, (probe, r.order)
    meta = rec.metadata.extra["rig"]["schedule"]["sensors"]
    assert meta["runout"][0] == {"order": 1, "amplitude_m": 15e-6, "angle_deg": 75.0}


def test_bandwidth_is_the_butterworth_response_at_1x():
    from scipy.signal import butter, sosfreqz

    rotor = _rotor(gravity=0.0)
    fs = 2000.0
    ideal = _orders(simulate(rotor, _dwell(900.0), seed=0))
    bw = SensorModel(bandwidth_hz=60.0, bandwidth_order=2)
    filt = _orders(simulate(rotor, _dwell(900.0), seed=0, sensors=bw))
    sos = butter(2, 60.0, fs=fs, output="sos")
    _, h = sosfreqz(sos, worN=[15.0], fs=fs)  # 1X at 900 rpm
    for probe in ("disk_y", "disk_z"):
        ratio = filt[(probe, 1)] / ideal[(probe, 1)]
        # |H| = 0.998, phase lag 20.6 deg at 15 Hz; measured agreement 1e-5
        assert abs(ratio - h[0]) < 1e-4, (ratio, h[0])


def test_noise_quantisation_and_range():
    rotor = _rotor(gravity=0.0)
    sched = dataclasses.replace(_dwell(300.0), unit="um")
    s = SensorModel(noise_rms_m=2e-6, lsb_m=0.5e-6)
    a = simulate(rotor, sched, seed=0)
    b = simulate(rotor, sched, seed=0, sensors=s)
    x, y = a.read("disk_y").samples, b.read("disk_y").samples
    assert np.std(y - x) == pytest.approx(np.sqrt(2e-6**2 + 0.5e-6**2 / 12), rel=0.03)  # n ~ 2e4
    raw = b.read_raw("disk_y")
    assert np.allclose(raw / 0.5, np.round(raw / 0.5), atol=1e-9)
    assert b.metadata.extra["rig"]["schedule"]["sensors"]["noise_rms_m"] == 2e-6
    c = simulate(rotor, sched, seed=0, sensors=SensorModel(range_m=(-0.2e-3, 0.2e-3)))
    z = c.read("disk_y").samples
    assert z.max() == pytest.approx(0.2e-3) and np.mean(z >= 0.2e-3 - 1e-12) > 0.05
    df = track(c, orders=(1,)).to_dataframe()
    assert "clipped" in df[df.probe == "disk_y"]["flags"].iloc[0]


def test_same_seed_same_samples_other_seed_other_noise():
    rotor = _rotor(gravity=0.0)
    s = SensorModel(noise_rms_m=1e-6)
    a = simulate(rotor, _dwell(300.0, revs=5, settle=0.5), seed=1, sensors=s).read_raw("disk_y")
    b = simulate(rotor, _dwell(300.0, revs=5, settle=0.5), seed=1, sensors=s).read_raw("disk_y")
    c = simulate(rotor, _dwell(300.0, revs=5, settle=0.5), seed=2, sensors=s).read_raw("disk_y")
    assert np.array_equal(a, b) and not np.array_equal(a, c)


@pytest.mark.slow  # 3 s on a loaded 2-core machine
def test_keyphasor_jitter_and_dropouts():
    rotor = _rotor(gravity=0.0)
    sched = _dwell(1200.0, revs=4000, settle=0.2, fs=500.0)
    ideal = simulate(rotor, sched, seed=0, keyphasor=KeyphasorModel()).tacho_times()
    kp = KeyphasorModel(jitter_s=30e-6, dropout_probability=0.01)
    rec = simulate(rotor, sched, seed=0, keyphasor=kp)
    pulses = rec.tacho_times()
    n = ideal.size
    lost = n - pulses.size
    assert abs(lost - 0.01 * n) < 4 * np.sqrt(0.01 * n)  # binomial, 4 sigma
    _, repair = clean_pulses(pulses)
    assert repair.n_missed_inserted == lost
    assert repair.jitter_rms_s == pytest.approx(30e-6, rel=0.1)  # MAD estimate, n ~ 4000
    assert rec.metadata.extra["rig"]["schedule"]["keyphasor"] == kp.to_dict()
