import numpy as np
import pytest

from rotorlab.errors import RecordingError
from rotorlab.signal.keyphasor import (
    clean_pulses,
    pulses_from_speed,
    speed_from_pulses,
    tacholess_speed,
)


def test_clean_pulses_repairs_missed_doubled_jittered(synth):
    prof = synth.Profile([0, 20, 40], [900, 900, 1500])  # dwell then 30 rpm/s ramp
    p = prof.pulses()
    q, n_miss, n_dbl = synth.corrupt_pulses(p, missed=0.01, doubled=0.01, jitter_s=5e-6)
    clean, rep = clean_pulses(q)
    assert rep.n_missed_inserted == n_miss and rep.n_doubles_removed == n_dbl
    assert rep.n_outliers_removed == 0 and rep.n_gaps == 0
    assert clean.size == p.size
    # every true pulse recovered: kept ones within jitter (5 us rms -> 6 sigma = 30 us),
    # inserted ones by linear interpolation between neighbours; at 30 rpm/s over two
    # revolutions of ~50 ms the interpolation error is alpha T^2 / 4 / omega ~ 20 us, so
    # 60 us bounds both with margin.
    assert np.max(np.abs(clean - p)) < 60e-6
    # jitter estimate from third differences: 5 us true; inserted pulses (interpolated,
    # no jitter) and the MAD's sampling error (~2 % for 1000 values) keep it within 20 %
    assert rep.jitter_rms_s == pytest.approx(5e-6, rel=0.2)


def test_clean_pulses_bounce_doubles_and_gap():
    T = 0.05
    p = np.arange(400) * T
    bounce = p[50:60] + 1e-4  # edge bounce right after the true pulse
    gap = np.concatenate([p[:200], p[200:] + 0.123])  # pause of 3.46 revolutions
    clean, rep = clean_pulses(np.concatenate([p, bounce]))
    assert rep.n_doubles_removed == 10 and np.allclose(clean, p)
    clean2, rep2 = clean_pulses(gap)
    assert rep2.n_gaps == 1 and rep2.n_missed_inserted == 0 and clean2.size == 400
    sp = speed_from_pulses(clean2, gap_after=rep2.gap_after)
    assert sp.rpm.size == 398 and np.allclose(sp.rpm, 60 / T)


def test_clean_pulses_errors():
    with pytest.raises(RecordingError, match="at least 3"):
        clean_pulses(np.array([0.0, 1.0]))
    with pytest.raises(RecordingError, match="pulse 1"):
        clean_pulses(np.array([0.0, np.nan, 1.0, 2.0]))


def test_pulses_from_speed_and_tacholess(synth):
    # constant 1234 rpm speed channel -> pulses every 60/1234 s exactly
    t = np.linspace(0, 5, 501)
    w = np.full_like(t, 1234 * 2 * np.pi / 60)
    p = pulses_from_speed(t, w)
    assert np.allclose(np.diff(p), 60 / 1234, rtol=1e-12)
    # tacho-less: 1X line of a noisy 1X+2X signal; resolution of a 10 s record zero
    # padded 4x with parabolic refinement is far below 0.01 Hz = 0.6 rpm
    fs = 5000.0
    tt = np.arange(int(10 * fs)) / fs
    th = 1234 / 60 * 2 * np.pi * tt
    x = np.cos(th - 0.3) + 0.4 * np.cos(2 * th) + np.random.default_rng(0).normal(0, 0.1, tt.size)
    w_est = tacholess_speed(x, fs, rpm_min=600, rpm_max=1800)
    assert w_est * 60 / (2 * np.pi) == pytest.approx(1234, abs=0.6)
