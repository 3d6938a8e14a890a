import numpy as np
import pytest

from rotorlab.signal.keyphasor import speed_from_pulses
from rotorlab.signal.segment import segment_speed, segments_to_dataframe


def test_stepped_profile_dwells_ramps_and_settling(synth):
    # Dwells of 8 s at 600/900/1200 rpm joined by 2 s ramps (150 rpm/s); each dwell
    # starts with an exponentially decaying 5 rpm overshoot (time constant 2 s): its slope
    # (<= 2.5 rpm/s) passes the steadiness test after ~0.5 s, but it stays outside the
    # 1 rpm settling band until 2 ln 5 = 3.22 s, which the settling criterion must exclude.
    prof = synth.stepped([600.0, 900.0, 1200.0], dwell_s=8.0, ramp_s=2.0)
    kt = np.linspace(0, prof.kt[-1], 6001)
    base = prof.rpm(kt)
    over = np.zeros_like(kt)
    for t_on in (10.0, 20.0):
        tau = kt - t_on
        over += np.where(tau >= 0, 5.0 * np.exp(-tau / 2.0), 0.0)
    prof2 = synth.Profile(kt, base + over)
    sp = speed_from_pulses(prof2.pulses())
    segs = segment_speed(sp, max_rate_rpm_per_s=2.0, settle_tol_rpm=1.0)
    dwells = [s for s in segs if s.kind == "dwell"]
    assert [round(s.mean_rpm) for s in dwells] == [600, 900, 1200]
    for s, nominal in zip(dwells, (600.0, 900.0, 1200.0), strict=True):
        # settled: all within the 1 rpm band around the plateau (median of the last quarter,
        # which still carries <= 5 e^{-6/2} = 0.25 rpm of the overshoot)
        assert s.max_rpm - nominal <= 1.25 and nominal - s.min_rpm <= 1.0
        assert s.n_revolutions == pytest.approx(s.mean_rpm / 60 * s.duration_s, rel=1e-3)
    for d, t_on in zip(dwells[1:], (10.0, 20.0), strict=True):
        # settled start = first revolution after the overshoot is below 1 rpm above the
        # plateau estimate (plateau carries 0.07..0.25 rpm of overshoot, so the start lies
        # between 2 ln(5/1.25) and 2 ln 5 after the step; one revolution = 67 ms slack)
        assert (
            t_on + 2.0 * np.log(5.0 / 1.25) - 0.07 <= d.t_start_s <= t_on + 2.0 * np.log(5.0) + 0.07
        )
        assert d.settle_s > 2.0
    ramps = [s for s in segs if s.kind == "ramp"]
    # the ramps between dwells cover the steps (they also hold the excluded settling)
    between = [r for r in ramps if dwells[0].t_stop_s <= r.t_start_s < dwells[2].t_start_s]
    assert len(between) == 2
    for r, (lo, hi) in zip(between, ((600, 900), (900, 1200)), strict=True):
        assert r.min_rpm <= lo + 1 and r.max_rpm >= hi and r.rate_rpm_per_s > 20.0
        assert r.settle_s == 0.0
    df = segments_to_dataframe(segs)
    assert {"mean_rpm", "std_rpm", "duration_s", "n_revolutions", "settle_s"} <= set(df.columns)
