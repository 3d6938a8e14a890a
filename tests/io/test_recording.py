"""The Recording object on the in-memory backend: windows, units, blocks, summary."""

import numpy as np
import pytest

from rotorlab.errors import RecordingError
from rotorlab.io import Recording, RecordingMetadata, SampleRun
from rotorlab.io.backend import ArrayBackend, ProbeInfo

FS = 1000.0


def _rec(n=5000, **kw):
    t = np.arange(n) / FS
    y = 1e-5 * np.cos(2 * np.pi * 10 * t)
    z = 1e-5 * np.sin(2 * np.pi * 10 * t)
    return (
        Recording.from_arrays(
            probes={"disk_y": (y, FS, 0.0, 0.2), "disk_z": (z, FS, 90.0, 0.2)}, **kw
        ),
        y,
        z,
    )


def test_window_indices_are_half_open_in_time():
    rec, y, _ = _rec()
    s = rec.read("disk_y", t_start=1.0, t_stop=2.0)
    # exact: samples k/FS with 1.0 <= t < 2.0 are k = 1000..1999
    assert s.samples.size == 1000
    assert s.t0_s == 1.0
    np.testing.assert_array_equal(s.samples, y[1000:2000])
    # times are t0 + k/fs in float64: equal to k/FS within rounding (1e-12 s << 1 ms period)
    np.testing.assert_allclose(s.times(), np.arange(1000, 2000) / FS, rtol=0, atol=1e-12)


def test_units_are_converted_and_unknown_unit_is_an_error():
    mm = np.array([1.0, 2.0, 3.0])
    rec = Recording.from_arrays(probes={"p": (mm, FS, 0.0, 0.0)}, unit="mm")
    np.testing.assert_array_equal(rec.read("p").samples, mm * 1e-3)  # exact factor 1e-3
    np.testing.assert_array_equal(rec.read_raw("p"), mm)  # file unit untouched
    with pytest.raises(RecordingError, match=r"\[p\].*unknown unit 'inch'.*expected one of"):
        Recording.from_arrays(probes={"p": (mm, FS, 0.0, 0.0)}, unit="inch")
    with pytest.raises(RecordingError, match=r"\[p\].*no unit"):
        Recording.from_arrays(probes={"p": (mm, FS, 0.0, 0.0)}, unit="")


def test_iter_blocks_covers_window_once_in_bounded_blocks():
    rec, y, z = _rec()
    blocks = list(rec.iter_blocks(block_s=0.3, t_start=0.5, t_stop=4.25))
    assert all(b.n_samples <= 300 for b in blocks)
    got_y = np.concatenate([b.samples["disk_y"] for b in blocks])
    np.testing.assert_array_equal(got_y, y[500:4250])
    times = np.concatenate([b.times() for b in blocks])
    np.testing.assert_allclose(
        times, np.arange(500, 4250) / FS, rtol=0, atol=1e-12
    )  # rounding only


def test_iter_blocks_refuses_mismatched_rates():
    rec = Recording.from_arrays(
        probes={"a": (np.zeros(10), 1000.0, 0.0, 0.0), "b": (np.zeros(20), 2000.0, 90.0, 0.0)}
    )
    with pytest.raises(RecordingError, match=r"\[b\].*never resamples"):
        list(rec.iter_blocks())
    assert any("different sample rates" in w for w in rec.summary().warnings)


def test_tacho_speed_and_dwell_summary():
    # two dwells: 600 rpm for 5 s then 1200 rpm for 5 s -> pulses every 0.1 s then 0.05 s
    p1 = np.arange(0, 5.0, 0.1)
    p2 = 5.0 + np.arange(0, 5.0, 0.05)
    pulses = np.concatenate([p1, p2])
    rec, _, _ = _rec(n=10000, tacho_times_s=pulses, metadata={"rig": "laval", "x": 1})
    assert rec.has_tacho and not rec.has_speed
    np.testing.assert_allclose(rec.tacho_times(t_start=5.0, t_stop=5.2), [5.0, 5.05, 5.1, 5.15])
    summ = rec.summary()
    speeds = [d.speed_rpm for d in summ.dwell_steps]
    # pulse spacing is exact up to ns rounding -> speeds within 1e-4 rpm
    np.testing.assert_allclose(speeds, [600.0, 1200.0], atol=1e-4)
    np.testing.assert_allclose(summ.speed_range_rpm, [600.0, 1200.0], atol=1e-4)
    assert summ.metadata["rig"] == "laval" and summ.metadata["extra"] == {"x": 1}
    d = summ.to_dict()
    assert d["tacho"]["n_pulses"] == pulses.size


def test_keyphasor_dropout_and_nan_run_are_reported():
    pulses = np.delete(np.arange(0, 10.0, 0.1), 37)  # pulse at 3.7 s missing
    y = np.zeros(10000)
    y[1234:1240] = np.nan
    rec = Recording.from_arrays(probes={"disk_y": (y, FS, 0.0, 0.2)}, tacho_times_s=pulses)
    summ = rec.summary(scan=True)
    assert any("dropout after t = 3.600000 s" in w for w in summ.warnings)
    assert summ.nan_runs == [
        {"probe": "disk_y", "start_sample": 1234, "n_samples": 6, "t_s": 1.234}
    ]
    assert np.isnan(rec.read("disk_y").samples[1234:1240]).all()  # kept, not dropped


def test_segments_window_and_gap_report():
    info = ProbeInfo("p", "m", 0.0, 0.0, FS, 200, 0.0, None, 0)
    data = np.arange(200.0)
    segs = [SampleRun(0, 100, 0), SampleRun(100, 100, 2_000_000_000)]  # second starts at 2 s
    rec = Recording(ArrayBackend({"p": (info, data)}, segments={"p": segs}))
    assert rec.duration_s == pytest.approx(2.1)
    # window in the gap: [0.15, 2.05) -> samples 100..149 only (0.1 s of data: first seg ends at 0.1)
    s = rec.read("p", t_start=0.05, t_stop=2.05)
    np.testing.assert_array_equal(s.samples, data[50:150])
    assert s.breaks == (50,)
    assert s.times()[50] == pytest.approx(2.0)
    blocks = list(rec.iter_blocks(block_s=1.0))
    assert [b.segment for b in blocks] == [0, 1] and blocks[1].t0_s == 2.0
    summ = rec.summary()
    assert summ.gaps[0]["sample"] == 100 and summ.gaps[0]["gap_s"] == pytest.approx(1.9)


def test_sample_time_follows_the_sample_runs():
    # FS = 1 kHz; the second run starts at 2 s, so sample 150 is at 2 s + 50 / FS.
    info = ProbeInfo("p", "m", 0.0, 0.0, FS, 200, 0.0, None, 0)
    segs = [SampleRun(0, 100, 0), SampleRun(100, 100, 2_000_000_000)]
    rec = Recording(ArrayBackend({"p": (info, np.zeros(200))}, segments={"p": segs}))
    assert rec.sample_time("p", 99) == pytest.approx(99 / FS, abs=1e-12)
    assert rec.sample_time("p", 150) == pytest.approx(2.0 + 50 / FS, abs=1e-12)
    with pytest.raises(RecordingError, match="sample index 200 outside 0..199"):
        rec.sample_time("p", 200)


def test_metadata_round_trip_dict():
    m = RecordingMetadata(rig="r", dwell_setpoints_rpm=(100.0, 200.0), extra={"k": "v"})
    assert RecordingMetadata.from_dict(m.to_dict()) == m
