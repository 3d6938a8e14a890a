"""One dwell detector: ``rotorlab ingest`` (the summary) and ``rotorlab track`` agree.

Both segment the speed with :func:`rotorlab.segmentation.segment_rpm`; on the bundled recordings
(clean keyphasor trains, no repairs) they see the same per-revolution speed samples, so the
dwell spans must be identical and the dwell speeds equal to rounding (the summary computes
``60 / dt``, the tracker ``2 pi / dt`` in rad/s converted to rpm: a few ulp apart).
"""

from pathlib import Path

import numpy as np
import pytest

from rotorlab.io import read_recording
from rotorlab.signal.track import track

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"


@pytest.mark.parametrize("name", ["sample_runup.mcap", "thesis_rig_rigid.mcap"])
def test_summary_and_track_report_the_same_dwells(name):
    with read_recording(RECORDINGS / name) as rec:
        steps = rec.summary().dwell_steps
        measured = track(rec, orders=(1,))
    dwells = [s for s in measured.segments if s.kind == "dwell"]
    assert len(steps) == len(dwells) >= 10
    for step, seg in zip(steps, dwells, strict=True):
        assert (step.t_start_s, step.t_stop_s) == (seg.t_start_s, seg.t_stop_s)
        assert step.speed_rpm == pytest.approx(seg.mean_rpm, rel=1e-12)
        assert step.n_revolutions == pytest.approx(seg.n_revolutions, rel=1e-12)


def test_missed_pulse_is_bridged_and_a_partial_gap_splits():
    from rotorlab.io.summary import find_dropouts, per_rev_speed_samples

    period = 0.1  # 600 rpm
    t = np.arange(200) * period
    one_missed = np.delete(t, 50)  # interval 49 -> 51 is two revolutions
    tm, rpm, breaks = per_rev_speed_samples(one_missed, find_dropouts(one_missed))
    assert tm.size == t.size - 1 and breaks.size == 0  # as if the pulse were there
    np.testing.assert_allclose(rpm, 600.0, rtol=1e-12)
    np.testing.assert_allclose(tm, t[:-1] + 0.5 * period, rtol=0, atol=1e-12)
    # 2.5 periods is no whole number of revolutions: left out, the speed split there
    partial = np.concatenate([t[:100], t[100:] + 1.5 * period])
    tm, rpm, breaks = per_rev_speed_samples(partial, find_dropouts(partial))
    assert tm.size == partial.size - 2
    np.testing.assert_allclose(breaks, [t[99] + 1.25 * period], rtol=0, atol=1e-12)
