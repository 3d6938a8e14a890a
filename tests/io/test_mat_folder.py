"""A folder of one-file-per-dwell .mat files as one stepped recording (thesis §4.3 protocol)."""

import numpy as np
import pytest
import scipy.io

from rotorlab.io import Recording, read_recording
from rotorlab.io.matlab.writer import write_mat

FS = 1000.0
NS = 1_000_000_000
PATTERN = r"run_(?P<rpm>\d+)rpm\.mat"
# Thesis §4.3.3: "the rotor was run from 50 rpm up to 1350 rpm in steps of 50 rpm".
THESIS_SPEEDS = np.arange(50.0, 1351.0, 50.0)


def _dwell(rpm, seconds=2.5, t0_s=0.0, phase=0.3):
    """1X whirl at the set-point speed, y in mm and z in mm, keyphasor at theta = 0."""
    n = int(seconds * FS)
    t = np.arange(n) / FS
    w = 2 * np.pi * rpm / 60.0
    y = 0.1 * np.cos(w * t - phase)
    z = 0.1 * np.sin(w * t - phase)
    tacho = t0_s + np.arange(0.0, seconds, 60.0 / rpm)
    return y, z, tacho


def _write_dwell(path, rpm, *, version="5", t0_s=0.0, with_setpoint=False, **kw):
    y, z, tacho = _dwell(rpm, t0_s=t0_s, **kw)
    meta = {"rig": "Laval rig", "dwell_setpoints_rpm": (rpm,)} if with_setpoint else None
    rec = Recording.from_arrays(
        probes={
            "y": {
                "samples": y,
                "sample_rate_hz": FS,
                "direction_deg": 0.0,
                "axial_position_m": 0.25,
                "unit": "mm",
                "t0_s": t0_s,
            },
            "z": {
                "samples": z,
                "sample_rate_hz": FS,
                "direction_deg": 90.0,
                "axial_position_m": 0.25,
                "unit": "mm",
                "t0_s": t0_s,
            },
        },
        tacho_times_s=tacho,
        metadata=meta,
        t0_s=t0_s,
    )
    write_mat(rec, path, version=version)
    return y, z


def test_thesis_stepped_run_from_file_names(tmp_path):
    """27 dwells 50..1350 rpm, written in scrambled order, read back ordered by speed."""
    data = {}
    rng = np.random.default_rng(0)
    for rpm in rng.permutation(THESIS_SPEEDS):
        data[rpm] = _write_dwell(
            tmp_path / f"run_{int(rpm):04d}rpm.mat", rpm, version="7.3" if rpm % 100 else "5"
        )  # mixed versions
    with read_recording(tmp_path, pattern=PATTERN) as rec:
        assert rec.format_name == "mat-folder"
        assert rec.metadata.dwell_setpoints_rpm == tuple(THESIS_SPEEDS)
        segs = rec.segments("y")
        assert len(segs) == 27 and [s.n_samples for s in segs] == [2500] * 27
        table = rec.metadata.extra["segments"]
        assert [r["file"] for r in table] == [f"run_{int(r):04d}rpm.mat" for r in THESIS_SPEEDS]
        # samples of each dwell come back bit-exact from its file, in speed order
        y_all = rec.read_raw("y")
        np.testing.assert_array_equal(y_all, np.concatenate([data[r][0] for r in THESIS_SPEEDS]))
        # a read across a dwell boundary concatenates the two files, with the break marked
        s = rec.read("z", t_start=2.4, t_stop=2.6)
        np.testing.assert_array_equal(
            s.samples, np.r_[data[50.0][1][2400:], data[100.0][1][:100]] * 1e-3
        )
        assert s.breaks == (100,)
        # independent physics check of the time placement: the keyphasor inside each
        # segment gives back its file's set-point (pulse times rounded to 1 ns; relative
        # speed error <= 1 ns / 44 ms period at 1350 rpm ~ 2e-8, so 1e-7 is safe)
        for seg, rpm in zip(segs, THESIS_SPEEDS, strict=True):
            t_a = (seg.t0_ns - rec.start_ns) / NS
            pulses = rec.tacho_times(t_start=t_a, t_stop=t_a + seg.n_samples / FS)
            assert pulses.size == len(np.arange(0.0, 2.5, 60.0 / rpm))
            assert abs(60.0 / np.median(np.diff(pulses)) - rpm) < rpm * 1e-7
        # streaming never mixes two dwells in one block
        for block in rec.iter_blocks(["y", "z"], block_s=1.0):
            seg = segs[block.segment]
            assert seg.start <= block.start and block.start + block.n_samples <= seg.stop
        warnings = rec.summary().warnings
        assert any("placed end to end" in w for w in warnings)


def test_time_order_keeps_pauses_as_gaps(tmp_path):
    """Run-down: speeds fall with time; files carry absolute t0, pauses stay gaps."""
    starts = {1200.0: 100.0, 900.0: 110.0, 600.0: 120.0}  # 2.5 s dwells, 7.5 s pauses
    for rpm, t0 in starts.items():
        _write_dwell(tmp_path / f"dwell_{int(rpm)}.mat", rpm, t0_s=t0, with_setpoint=True)
    with read_recording(tmp_path, order="time") as rec:
        assert rec.metadata.dwell_setpoints_rpm == (1200.0, 900.0, 600.0)  # from meta struct
        assert [s.t0_ns for s in rec.segments("y")] == [100 * NS, 110 * NS, 120 * NS]
        gaps = rec.summary().gaps
        assert [round(g["gap_s"], 9) for g in gaps if g["probe"] == "y"] == [7.5, 7.5]
        s = rec.read("y", t_start=2.0, t_stop=10.5)  # last 0.5 s of dwell 1, first 0.5 of 2
        assert s.samples.size == 1000 and s.breaks == (500,)
        np.testing.assert_allclose(np.diff(s.times())[[0, 499, 500]], [1e-3, 7.501, 1e-3])
    with read_recording(tmp_path) as rec:  # files with start times default to time order
        assert rec.metadata.dwell_setpoints_rpm == (1200.0, 900.0, 600.0)
    with pytest.raises(Exception, match=r"dwell_900.mat.*after.*dwell_600.mat.*order='time'"):
        read_recording(tmp_path, order="speed")  # would run time backwards


def test_speed_from_a_variable_via_mapping_folder_table(tmp_path):
    """Foreign dwell files: variables ch1/ch2, set-point in 'rpm_set'; options in [folder]."""
    for k, rpm in enumerate((700.0, 500.0)):
        y, z, _ = _dwell(rpm)
        scipy.io.savemat(
            tmp_path / f"m{k}.mat",
            {"ch1": y[:, None], "ch2": z[:, None], "rpm_set": rpm, "Fs": FS},
        )
    (tmp_path / "README.txt").write_text("operator notes")
    mapping = {
        "probes": {
            "h": {
                "variable": "ch1",
                "unit": "mm",
                "direction_deg": 0,
                "sample_rate_variable": "Fs",
            },
            "v": {
                "variable": "ch2",
                "unit": "mm",
                "direction_deg": 90,
                "sample_rate_variable": "Fs",
            },
        },
        "folder": {"speed_variable": "rpm_set", "ignore": ["*.txt"]},
    }
    with read_recording(tmp_path, mapping=mapping) as rec:
        assert rec.metadata.dwell_setpoints_rpm == (500.0, 700.0)
        assert [r["file"] for r in rec.metadata.extra["segments"]] == ["m1.mat", "m0.mat"]
        assert any("README.txt" in w for w in rec.summary().warnings)
        assert not rec.has_tacho


def test_folder_needs_a_speed_source(tmp_path):
    for rpm in (300.0, 400.0):
        _write_dwell(tmp_path / f"d{int(rpm)}.mat", rpm)  # no set-point variable, no pattern
    with pytest.raises(Exception, match=r"d300.mat.*dwell speed.*expected pattern="):
        read_recording(tmp_path)


def test_folder_probes_must_agree(tmp_path):
    _write_dwell(tmp_path / "run_0100rpm.mat", 100.0)
    y, _, _ = _dwell(200.0)
    rec = Recording.from_arrays(probes={"y": (y, 2 * FS, 0.0, 0.25)}, unit="mm")
    write_mat(rec, tmp_path / "run_0200rpm.mat")
    with pytest.raises(Exception, match=r"run_0200rpm.mat.*expected the same probes"):
        read_recording(tmp_path, pattern=PATTERN)


def test_folder_converts_to_mcap_with_segments(tmp_path):
    """Folder -> MCAP (what `rotorlab convert dwells/ out.mcap` does): dwells stay segments."""
    folder = tmp_path / "dwells"
    folder.mkdir()
    for rpm, t0 in ((400.0, 10.0), (450.0, 20.0)):
        _write_dwell(folder / f"run_{int(rpm):04d}rpm.mat", rpm, t0_s=t0)
    from rotorlab.io import write_recording

    with read_recording(folder, pattern=PATTERN) as rec:
        out = write_recording(rec, tmp_path / "stepped.mcap")
        y = rec.read_raw("y")
        segs = rec.segments("y")
        tacho = rec.tacho_times_ns()
    with read_recording(out) as back:
        np.testing.assert_array_equal(back.read_raw("y"), y)
        assert [(s.start, s.n_samples, s.t0_ns) for s in back.segments("y")] == [
            (s.start, s.n_samples, s.t0_ns) for s in segs
        ]
        np.testing.assert_array_equal(back.tacho_times_ns(), tacho)
        assert back.metadata.dwell_setpoints_rpm == (400.0, 450.0)


@pytest.mark.parametrize("version", ["5", "7.3"])
def test_stepped_recording_to_dwell_folder_and_back_is_lossless(tmp_path, version):
    """Three dwells with pauses; keyphasor and speed run on through the pauses (like an MCAP
    logger). Written as one file per dwell and read back: every sample, pulse and speed value."""
    from rotorlab.io.backend import ArrayBackend, ProbeInfo, RecordingMetadata, SampleRun
    from rotorlab.io.matlab.writer import write_mat_folder

    t0 = 1_765_000_000 * NS
    segs = [
        SampleRun(0, 1500, t0),
        SampleRun(1500, 1500, t0 + 4 * NS),
        SampleRun(3000, 1000, t0 + 9 * NS),
    ]
    rng = np.random.default_rng(3)
    y, z = rng.standard_normal(4000), rng.standard_normal(4000)
    probes = {
        "y": (ProbeInfo("y", "um", 0.0, 0.25, FS, 4000, 0.0, None, t0), y),
        "z": (ProbeInfo("z", "um", 90.0, 0.25, FS, 4000, 0.0, None, t0), z),
    }
    tacho = t0 + np.cumsum(rng.integers(90_000_000, 110_000_000, 100))  # ~10 s of pulses
    speed = (
        ProbeInfo("speed", "rpm", np.nan, np.nan, 10.0, 105, 0.0, None, t0),
        rng.uniform(500, 700, 105),
    )
    meta = RecordingMetadata(rig="Laval rig", dwell_setpoints_rpm=(500.0, 600.0, 700.0))
    rec = Recording(
        ArrayBackend(
            probes, tacho_ns=tacho, speed=speed, metadata=meta, segments={"y": segs, "z": segs}
        )
    )
    out = write_mat_folder(rec, tmp_path / "dwells", version=version)
    assert sorted(p.name for p in out.iterdir()) == [
        "dwell_000_500rpm.mat",
        "dwell_001_600rpm.mat",
        "dwell_002_700rpm.mat",
    ]
    with read_recording(out) as back:
        for name, data in (("y", y), ("z", z)):
            np.testing.assert_array_equal(back.read_raw(name), data)
            assert back.segments(name) == segs
        np.testing.assert_array_equal(back.tacho_times_ns(), tacho)
        np.testing.assert_array_equal(back.read_speed_raw(), speed[1])
        assert back.speed_info.t0_ns == t0 and back.speed_info.sample_rate_hz == 10.0
        assert back.metadata.dwell_setpoints_rpm == (500.0, 600.0, 700.0)
        assert back.start_ns == rec.start_ns
    with pytest.raises(Exception, match=r"dwells.*not empty.*expected"):
        write_mat_folder(rec, out)  # never overwrites


def test_streaming_a_v5_folder_keeps_one_file_cached(tmp_path):
    """Bounded memory: while streaming, only the current dwell file's variables stay loaded."""
    for rpm in (300.0, 400.0, 500.0, 600.0):
        _write_dwell(tmp_path / f"run_{int(rpm):04d}rpm.mat", rpm, version="5")
    with read_recording(tmp_path, pattern=PATTERN) as rec:
        stores = [b.store for b in rec.backend._backends]
        most = 0
        for _ in rec.iter_blocks(["y"], block_s=0.5):
            most = max(most, sum(bool(s._cache) for s in stores))
        assert most == 1  # one file at a time (4 files, 2.5 s each, 0.5 s blocks)
