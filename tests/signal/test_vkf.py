import numpy as np
import pytest

from rotorlab.signal.vkf import vkf_weight, vold_kalman


def test_vkf_bandwidth_is_minus_3db():
    # stationary line offset by half the bandwidth from the order: amplitude 1/sqrt(2)
    fs, bw = 1000.0, 4.0
    t = np.arange(20000) / fs
    th = 2 * np.pi * 25.0 * t
    x = np.cos(th + 2 * np.pi * (bw / 2) * t)  # order 1 shifted by +bw/2
    out = vold_kalman(x, th, sample_rate_hz=fs, order=1, bandwidth_hz=bw)
    mid = slice(5000, 15000)
    assert np.mean(out.amplitude_m[mid]) == pytest.approx(1 / np.sqrt(2), rel=0.01)
    assert vkf_weight(bw, fs) > 0


def test_vkf_tracks_run_up_through_resonance(synth):
    # run-up 300 -> 1500 rpm at 100 rpm/s; 1X = 10 um runout + 50 um H(r) (zeta 0.2, r =
    # rpm/1000), 2X = 10 um; 1 % noise. 2 Hz bandwidth: the envelope (time scale ~ 2 s)
    # passes with < 0.5 % attenuation, 2X and the images at >= 2 x 5 Hz away are
    # suppressed by > 40 dB. The edge transient of the smoothing lasts ~2 / bandwidth = 1 s
    # (measured: 1.5 % at 0.5 s, < 0.1 % after 1 s); interior points: 1 % / 1 deg.
    fs = 5000.0
    prof = synth.Profile([0.0, 12.0], [300.0, 1500.0])
    t = np.arange(int(12.0 * fs)) / fs
    th = prof.theta(t)
    r = prof.rpm(t) / 1000.0
    X1 = 10e-6 * np.exp(-1j * 0.35) + 50e-6 * r**2 / (1 - r**2 + 0.4j * r)
    x = (X1 * np.exp(1j * th)).real + 10e-6 * np.cos(2 * th - 0.5)
    x = x + np.random.default_rng(3).normal(0, 0.3e-6, t.size)
    out = vold_kalman(x, th, sample_rate_hz=fs, order=1, bandwidth_hz=2.0)
    m = (t > 1.0) & (t < 11.0)
    err = np.abs(out.amplitude_m[m] / np.abs(X1[m]) - 1)
    dphi = (out.phase_deg[m] - np.degrees(-np.angle(X1[m])) + 180) % 360 - 180
    print(
        f"\n[vkf ramp 100 rpm/s] max 1X amplitude error {err.max() * 100:.3f} %, phase {np.abs(dphi).max():.3f} deg"
    )
    assert err.max() < 0.01 and np.abs(dphi).max() < 1.0
    two = vold_kalman(x, th, sample_rate_hz=fs, order=2, bandwidth_hz=2.0)
    assert np.abs(two.amplitude_m[m] / 10e-6 - 1).max() < 0.01
    assert len(out.to_dataframe(step=100)) == int(np.ceil(t.size / 100))
