"""Dwell order estimation against explicit truth signals (acceptance)."""

import numpy as np
import pytest

from rotorlab.signal.keyphasor import clean_pulses
from rotorlab.signal.orders import (
    fit_orders,
    fit_orders_uniform,
    per_revolution_rms,
    shaft_angle,
)

FS = 20_000.0
A1, PHI1 = 50e-6, 40.0
A2, PHI2 = 30e-6, 300.0
X0 = 12e-6
# SNR 20 dB: noise power = synchronous AC power / 100
NOISE = np.sqrt((A1**2 + A2**2) / 2 / 100)
# Tolerances of the acceptance criterion
AMP_TOL, PH_TOL_DEG, RPM_TOL = 1e-3, 0.1, 0.05


def _dwell(synth, pulses_fn=None):
    # 40 s at 1200 rpm with +-0.5 rpm speed wobble (0.5 s knots): 800 revolutions,
    # 800 000 samples, so the LS standard error of the 2X amplitude is
    # NOISE * sqrt(2/N) / A2 = 2.2e-4 (4.6 sigma below the 0.1 % tolerance).
    prof = synth.stepped([1200.0], dwell_s=40.0, ramp_s=0.0, wobble_rpm=0.5, seed=3)
    t = np.arange(int(40.0 * FS)) / FS
    th = prof.theta(t)
    x = synth.signal(t, th, x0=X0, comps=[(1, A1, PHI1), (2, A2, PHI2)], noise_rms=NOISE, seed=4)
    p = prof.pulses()
    return prof, t, x, p


@pytest.mark.parametrize("corrupt", [False, True])
def test_dwell_amplitude_phase_speed_within_acceptance(synth, corrupt):
    prof, t, x, p_true = _dwell(synth)
    p = p_true
    if corrupt:  # 1 % missed, 1 % doubled pulses, 5 us jitter
        p, n_miss, n_dbl = synth.corrupt_pulses(p_true, missed=0.01, doubled=0.01, jitter_s=5e-6)
        assert n_miss > 3 and n_dbl > 3
        p, rep = clean_pulses(p)
        assert rep.n_missed_inserted == n_miss and rep.n_doubles_removed == n_dbl
    m = (t >= p[0]) & (t < p[-1])
    fit = fit_orders(x[m], shaft_angle(t[m], p), orders=(0, 1, 2))
    amp, ph = fit.amplitude_m[0], fit.phase_deg[0]
    assert fit.n_revolutions == p.size - 1
    # standard errors well below the tolerances (this is what makes the test meaningful)
    assert fit.amplitude_std_m[0, 2] / A2 < AMP_TOL / 4
    assert fit.phase_std_deg[0, 2] < PH_TOL_DEG / 4
    # the LS standard error is the right size: NOISE*sqrt(2/N) to 5 % (residual variance
    # estimated from 8e5 samples; Gram matrix ~ N/2 I)
    assert fit.amplitude_std_m[0, 1] == pytest.approx(NOISE * np.sqrt(2 / fit.n_samples), rel=0.05)
    assert abs(amp[1] / A1 - 1) <= AMP_TOL and abs(amp[2] / A2 - 1) <= AMP_TOL
    assert abs(ph[1] - PHI1) <= PH_TOL_DEG and abs(ph[2] - PHI2) <= PH_TOL_DEG
    # offset: SE = NOISE/sqrt(N) = 4.6e-9 m; 5e-8 m is 10 sigma
    assert amp[0] == pytest.approx(X0, abs=5e-8) and np.isnan(ph[0])
    # speed: whole revolutions / time between first and last pulse vs the exact mean
    rpm = 60.0 * (p.size - 1) / (p[-1] - p[0])
    assert abs(rpm - prof.mean_rpm(p_true[0], p_true[-1])) <= RPM_TOL
    # residual is the noise: RMS within 1 % (8e5 samples)
    assert fit.residual_rms_m[0] == pytest.approx(NOISE, rel=0.01)


def test_fit_is_leakage_free_on_whole_revolutions_and_multi_probe():
    # Noise-free 1X, 2X, 3X at arbitrary phases on exactly 7 revolutions of 100 samples:
    # the fit must be exact to rounding (1e-12 relative), for two probes at once.
    th = 2 * np.pi * np.arange(700) / 100
    x1 = 2.0 + 1.0 * np.cos(th - 1.0) + 0.5 * np.cos(2 * th - 4.0) + 0.1 * np.cos(3 * th - 0.2)
    x2 = -1.0 + 0.3 * np.cos(th - 2.5)
    fit, r = fit_orders(np.column_stack([x1, x2]), th, orders=(3, 0, 1, 2), return_residual=True)
    assert fit.orders == (3, 0, 1, 2)
    np.testing.assert_allclose(fit.amplitude_m[0], [0.1, 2.0, 1.0, 0.5], rtol=1e-12)
    np.testing.assert_allclose(fit.phase_deg[0, [0, 2, 3]], np.degrees([0.2, 1.0, 4.0]), rtol=1e-10)
    np.testing.assert_allclose(fit.amplitude_m[1], [0.0, -1.0, 0.3, 0.0], atol=1e-12)
    assert np.max(np.abs(r)) < 1e-12
    df = fit.to_dataframe(["a", "b"])
    assert len(df) == 8 and list(df.probe[:4]) == ["a"] * 4
    np.testing.assert_allclose(df.amplitude_m[:4], [0.1, 2.0, 1.0, 0.5], rtol=1e-12)
    # complex amplitude follows the model convention x = Re(X e^{j n theta})
    assert fit.complex_m[0, 2] == pytest.approx(1.0 * np.exp(-1j * 1.0), abs=1e-12)


def test_per_revolution_rms_of_growing_sine():
    # r = e^{s t} sin(5.3 theta) over 50 revolutions: per-revolution RMS is
    # e^{s t_mid}/sqrt(2) to within the in-revolution growth and non-integer cycles.
    fs, f_rot, s = 10_000.0, 10.0, 0.5
    t = np.arange(int(5 * fs)) / fs
    th = 2 * np.pi * f_rot * t
    r = np.exp(s * t) * np.sin(2 * np.pi * 53.0 * t)
    tm, rms = per_revolution_rms(th, r, t)
    assert tm.size == 50
    np.testing.assert_allclose(rms, np.exp(s * tm) / np.sqrt(2), rtol=0.02)


@pytest.mark.parametrize("orders", [(0, 1, 2), (1,), (2, 0, 3), (4, 2)])
def test_uniform_fast_fit_equals_generic_fit(orders):
    # The fast path (cumprod phasor, closed-form per-revolution Gram, LS identity for the
    # per-revolution RSS) must give the generic design-matrix LS solution: same samples
    # (whole revolutions between the first and last pulse), irregular revolutions
    # (+-2 % period jitter), two probes. Agreement to 1e-9 relative (rounding of the
    # normal equations and of the running product over 2e5 samples is ~1e-12).
    rng = np.random.default_rng(9)
    fs, t0 = 20_000.0, 0.01234
    t = t0 + np.arange(200_000) / fs
    pul = np.cumsum(np.r_[0.02, 0.05 + rng.uniform(-0.001, 0.001, 250)])
    pul = pul[pul < t[-1]]
    th = shaft_angle(t, pul)
    X = np.vstack(
        [
            1e-5 + 3e-5 * np.cos(th - 1) + 1e-5 * np.cos(2 * th - 2) + rng.normal(0, 1e-6, t.size),
            2e-5 * np.cos(th + 0.3) + 4e-6 * np.cos(4 * th) + rng.normal(0, 1e-6, t.size),
        ]
    )
    uf = fit_orders_uniform(X, t0_s=t0, sample_rate_hz=fs, pulse_times_s=pul, orders=orders)
    m = (t >= pul[0]) & (t < pul[-1])
    ref, r = fit_orders(X[:, m].T, th[m], orders=orders, return_residual=True)
    assert uf.fit.n_samples == ref.n_samples and uf.fit.n_revolutions == pul.size - 1
    np.testing.assert_allclose(uf.fit.complex_m, ref.complex_m, rtol=0, atol=1e-9 * 3e-5)
    np.testing.assert_allclose(uf.fit.amplitude_std_m, ref.amplitude_std_m, rtol=1e-8)
    tm, rr = per_revolution_rms(th[m], r, t[m])
    np.testing.assert_allclose(uf.rev_rms_m, rr, rtol=1e-8)
    np.testing.assert_allclose(uf.rev_t_mid_s, tm, atol=1e-12)
    np.testing.assert_allclose(uf.residual(0).T, r, atol=1e-15)
    k = 100
    np.testing.assert_allclose(
        uf.residual(k, probe=1), r[uf.rev_start[k] - uf.rev_start[0] :, 1], atol=1e-15
    )
