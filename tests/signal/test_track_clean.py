"""Regression: clean stepped run-ups get no false flags.

The bundled sample (analysis/make_sample_recording.py) had every dwell flagged
``transient`` and a non-synchronous RMS growing with speed: the unfitted higher
synchronous orders (3X, 4X ... of the non-circular shaft, steady) were counted as
non-synchronous content, and the 4X line was taken as "the" non-synchronous line
whose band-passed envelope (filter edge effects over a short dwell) appeared to
decay. The truth here is built from explicit formulas (conftest.Profile: exact
angle and pulses of a piecewise-linear speed profile), not by rotorlab.signal.
"""

import numpy as np
import pytest

from rotorlab.io import Recording
from rotorlab.signal.track import track

FS = 5000.0
NOISE_M = 1e-6
LSB_M = 20e-3 / 65536  # 16-bit A/D over +-10 mm


def _quasi_steady(rpm):
    """Order amplitudes [m] and phase lags [rad] as smooth functions of speed (quasi-steady)."""
    w = np.asarray(rpm) / 60.0 * 2 * np.pi
    wn = 2 * np.pi * 400.0 / 60.0  # a resonance at 400 rpm, 3 % damping
    h = 1.0 / np.abs(1.0 - (w / wn) ** 2 + 0.06j * w / wn)
    return {
        1: (60e-6 * (w / wn) ** 2 * h, np.angle(1.0 - (w / wn) ** 2 - 0.06j * w / wn) * -1),
        2: (250e-6 + 100e-6 * (w / wn), 0.3 + 0.5 * w / wn),
        3: (20e-6 * h, 1.0 + 0.2 * w / wn),  # higher synchronous orders, not fitted
        4: (40e-6 * h, 2.0 - 0.3 * w / wn),
        5: (3e-6 + 0 * w, 0.5 + 0 * w),
    }


@pytest.fixture
def clean_runup(synth):
    # stepped run-up like the sample: 3 s dwells, 0.5 s linear ramps; at 100 rpm (5
    # revolutions, one speed sample per 0.6 s) the dwell must still be found
    rpms = [100.0, 200.0, 300.0, 330.0, 400.0, 450.0]  # 100 rpm: 1.7 speed samples per s
    prof = synth.stepped(rpms, dwell_s=3.0, ramp_s=0.5)
    t = np.arange(int(prof.kt[-1] * FS)) / FS
    th = prof.theta(t)
    rpm = prof.rpm(t)
    rng = np.random.default_rng(42)
    probes = {}
    for k, (name, x0) in enumerate((("disk_y", -20e-6), ("disk_z", 1.1e-3))):
        x = np.full(t.size, x0)
        for n, (A, phi) in _quasi_steady(rpm).items():
            x += (1.0 - 0.3 * k) * A * np.cos(n * th - phi - k)
        x += NOISE_M * rng.standard_normal(t.size)
        x = np.round(x / LSB_M) * LSB_M  # 16-bit quantization
        probes[name] = (x, FS, 90.0 * k, 0.2)
    rec = Recording.from_arrays(
        probes=probes, tacho_times_s=prof.pulses(), metadata={"dwell_setpoints_rpm": rpms}
    )
    return rec, rpms


def test_clean_stepped_runup_has_no_flags(clean_runup):
    rec, rpms = clean_runup
    df = track(rec, orders=(0, 1, 2)).to_dataframe()
    d = df[df.segment == "dwell"]
    assert sorted(set(np.round(d.speed_rpm))) == rpms
    for f in d["flags"]:
        assert not {"transient", "unstable"} & set(f.split(",")), f
    # Non-synchronous RMS = injected noise and quantization, sqrt(s^2 + LSB^2/12) = 1.0039 um.
    # Each dwell window has >= 1.6 s x 5 kHz = 8000 samples: the RMS estimate scatters by
    # 1/sqrt(2 N) <= 0.8 %; 4 % is 5 sigma. Before the fix: 2 to 56 um.
    expect = np.sqrt(NOISE_M**2 + LSB_M**2 / 12.0)
    print("\n[clean] nonsync rms um", np.round(d.nonsync_rms_m.to_numpy() * 1e6, 3).tolist())
    np.testing.assert_allclose(d.nonsync_rms_m, expect, rtol=0.04)
    # growth rates of a steady noise envelope are ~0: |g| well below the 0.2 1/s threshold
    # (a window of fewer than 5 revolutions, here the 2 settled ones at 100 rpm, leaves fewer
    # than 3 envelope points once the first and last are dropped: NaN, not judged)
    g = d.growth_rate_1_per_s.to_numpy()
    assert np.all(np.isfinite(g) == (d.n_revolutions.to_numpy() >= 5))
    assert np.all(np.abs(g[np.isfinite(g)]) < 0.1)
    # the reported 1X amplitude still matches the truth at the dwell speed within 5 LS
    # standard errors (the extra fitted orders are orthogonal over whole revolutions; at
    # 100 rpm, 2 revolutions of a 4 um 1X, one standard error is 0.45 %)
    for sp in rpms:
        row = d[(np.round(d.speed_rpm) == sp) & (d.order == 1) & (d.probe == "disk_y")]
        A1 = _quasi_steady(sp)[1][0]
        assert abs(row.amplitude_m.iloc[0] - A1) <= 5 * row.amplitude_std_m.iloc[0]
