"""rotorlab's .mat export (v5 and v7.3): bit-exact round trips, file structure, laziness."""

import tracemalloc

import h5py
import numpy as np
import pytest
import scipy.io

from rotorlab.io import Recording, read_recording, write_recording
from rotorlab.io.backend import ArrayBackend, ProbeInfo, RecordingMetadata, SampleRun
from rotorlab.io.matlab.backend import open_mat
from rotorlab.io.matlab.writer import write_mat

FS = 5000.0
NS = 1_000_000_000
VERSIONS = ["5", "7.3"]


def _awkward_samples(n, seed):
    """float64 values that expose any lossy path: tiny, huge, -0.0, subnormal, NaN, inf."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n) * 10.0 ** rng.integers(-9, 3, n)
    x[:6] = [-0.0, 5e-324, np.nan, np.inf, -np.inf, 1.0 + 2.0**-52]
    return x


def _recording(n=12_345):
    y = _awkward_samples(n, 1)
    z = _awkward_samples(n, 2)
    t0 = 1_765_610_000_123_456_789  # epoch ns with all digits significant (not float-exact)
    probes = {
        "disk_y": (ProbeInfo("disk_y", "mm", 0.0, 0.35, FS, n, 0.0, None, t0), y),
        "disk_z": (ProbeInfo("disk_z", "um", 90.0, 0.35, FS, n, 0.0, "laser", t0), z),
    }
    tacho = t0 + np.cumsum(np.full(80, 40_000_001, dtype=np.int64))  # 1499.99996 rpm, in ns
    speed = (
        ProbeInfo("speed", "rpm", np.nan, np.nan, 40.0, 100, 0.0, None, t0),
        np.linspace(1490.0, 1510.0, 100),
    )
    meta = RecordingMetadata(
        rig="Laval rig (thesis 4.3)",
        rotor_model="laval_aniso",
        rotation_sense="positive_x",
        gravity_direction_deg=90.0,
        dwell_setpoints_rpm=(1500.0,),
        notes="µ-probe test – non-ASCII text",
        extra={"operator": "A. Tester", "run": 7},
    )
    return Recording(ArrayBackend(probes, tacho_ns=tacho, speed=speed, metadata=meta)), y, z


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("version", VERSIONS)
def test_round_trip_is_bit_exact(tmp_path, version):
    rec, y, z = _recording()
    out = write_mat(rec, tmp_path / "rt.mat", version=version)
    with open_mat(out) as back:
        # bit patterns equal (covers -0.0, NaN payload, subnormals): exact, no tolerance
        np.testing.assert_array_equal(_bits(back.read_raw("disk_y")), _bits(y))
        np.testing.assert_array_equal(_bits(back.read_raw("disk_z")), _bits(z))
        np.testing.assert_array_equal(back.tacho_times_ns(), rec.tacho_times_ns())
        np.testing.assert_array_equal(back.read_speed_raw(), rec.read_speed_raw())
        assert back.probes == rec.probes  # units, directions, positions, t0_ns, sensor
        sb, sr = back.speed_info, rec.speed_info
        assert (sb.unit, sb.sample_rate_hz, sb.n_samples, sb.t0_ns) == (
            sr.unit,
            sr.sample_rate_hz,
            sr.n_samples,
            sr.t0_ns,
        )
        m = back.metadata
        assert (m.rig, m.rotor_model, m.rotation_sense, m.notes) == (
            rec.metadata.rig,
            rec.metadata.rotor_model,
            rec.metadata.rotation_sense,
            rec.metadata.notes,
        )
        assert m.gravity_direction_deg == 90.0 and m.dwell_setpoints_rpm == (1500.0,)
        assert m.extra["operator"] == "A. Tester" and m.extra["run"] == 7
        assert m.extra["mat_version"] == version
        # SI conversion on top of the exact file values: mm -> m is the factor 1e-3 exactly
        s = back.read("disk_y", t_start=0.5, t_stop=0.6)
        np.testing.assert_array_equal(s.samples, y[2500:3000] * 1e-3)


@pytest.mark.parametrize("version", VERSIONS)
def test_segments_round_trip(tmp_path, version):
    """A recording with a gap (two dwells) keeps its segment table exactly."""
    n = 3000
    y = np.arange(n, dtype=float)
    segs = [SampleRun(0, 1000, 0), SampleRun(1000, 2000, 7 * NS)]
    info = ProbeInfo("y", "m", 0.0, 0.1, 1000.0, n, 0.0, None, 0)
    rec = Recording(ArrayBackend({"y": (info, y)}, segments={"y": segs}))
    out = write_mat(rec, tmp_path / "seg.mat", version=version)
    with open_mat(out) as back:
        assert back.segments("y") == segs
        s = back.read("y", t_start=0.5, t_stop=7.5)
        # samples 500..999 (first dwell) then 1000..1499 (second dwell after the 6 s pause)
        np.testing.assert_array_equal(s.samples, np.r_[500:1000, 1000:1500].astype(float))
        assert s.breaks == (500,)


def test_v5_file_is_what_scipy_and_matlab_expect(tmp_path):
    """Independent reader: scipy.io.loadmat sees N x 1 doubles, a units struct, int64 times."""
    rec, y, _ = _recording(n=1000)
    out = write_mat(rec, tmp_path / "a.mat", version="5")
    assert out.read_bytes()[:19] == b"MATLAB 5.0 MAT-file"
    m = scipy.io.loadmat(out, simplify_cells=False)
    assert m["disk_y"].shape == (1000, 1) and m["disk_y"].dtype == np.float64
    np.testing.assert_array_equal(_bits(m["disk_y"][:, 0]), _bits(y))
    assert m["units"]["disk_y"][0, 0][0] == "mm"
    assert m["tacho_times_ns"].dtype == np.int64 and m["tacho_times_ns"].shape == (80, 1)
    # seconds copy for MATLAB users: within float64 resolution of ~1.8e9 s (2.4e-7 s)
    np.testing.assert_allclose(
        m["tacho_times"][:, 0], rec.tacho_times_ns() / 1e9, rtol=0, atol=5e-7
    )
    assert m["rotorlab_layout"][0] == "rotorlab-mat 1"


def test_v73_file_has_matlab_structure(tmp_path):
    """The parts MATLAB needs: header in a 512-byte user block, MATLAB_class, transposed shapes."""
    rec, y, _ = _recording(n=1000)
    out = write_mat(rec, tmp_path / "b.mat", version="7.3")
    raw = out.read_bytes()
    assert raw[:19] == b"MATLAB 7.3 MAT-file"
    assert raw[124:128] == b"\x00\x02IM"  # version 0x0200, little-endian marker
    assert raw[512:520] == b"\x89HDF\r\n\x1a\n"
    assert scipy.io.matlab.matfile_version(str(out)) == (2, 0)
    with pytest.raises(NotImplementedError):  # scipy refuses v7.3 files: proves it is one
        scipy.io.loadmat(out)
    with h5py.File(out, "r") as f:
        assert f.userblock_size == 512
        ds = f["disk_y"]
        assert ds.shape == (1, 1000) and ds.attrs["MATLAB_class"] == b"double"  # N x 1 column
        np.testing.assert_array_equal(_bits(ds[0, :]), _bits(y))
        unit = f["units"]["disk_y"]
        assert unit.dtype == np.uint16 and unit.attrs["MATLAB_class"] == b"char"
        assert unit.attrs["MATLAB_int_decode"] == 2
        assert "".join(map(chr, unit[:, 0])) == "mm"
        assert f["units"].attrs["MATLAB_class"] == b"struct"
        fields = ["".join(c.astype(str)) for c in f["units"].attrs["MATLAB_fields"]]
        assert fields == ["disk_y", "disk_z", "tacho_times", "rpm"]
        assert f["t0_ns"].attrs["MATLAB_class"] == b"int64" and f["t0_ns"].shape == (1, 1)


def test_v73_window_read_is_lazy(tmp_path):
    """A window of a 2M-sample (16 MB) probe allocates ~the window, not the variable."""
    n = 2_000_000
    y = np.arange(n, dtype=np.float64)
    rec = Recording.from_arrays(probes={"y": (y, 20_000.0, 0.0, 0.0)})
    out = write_mat(rec, tmp_path / "big.mat", version="7.3", compress=False)
    with read_recording(out) as back:
        tracemalloc.start()
        s = back.read("y", t_start=50.0, t_stop=50.1)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    np.testing.assert_array_equal(s.samples, y[1_000_000:1_002_000])
    # window = 2000 samples = 16 kB; a whole-variable read would allocate >= 16 MB.
    # 1 MB leaves room for h5py/numpy bookkeeping while failing any full read.
    assert peak < 1_000_000, peak


@pytest.mark.parametrize("version", VERSIONS)
def test_registry_round_trip_and_version_detection(tmp_path, version):
    rec, y, _ = _recording(n=500)
    out = write_recording(rec, tmp_path / "r.mat", version=version)
    with read_recording(out) as back:
        assert back.format_name == ("mat-v73" if version == "7.3" else "mat-v5")
        np.testing.assert_array_equal(_bits(back.read_raw("disk_y")), _bits(y))


@pytest.mark.parametrize("version", VERSIONS)
def test_written_files_are_atomic_and_inputs_unchanged(tmp_path, version):
    rec, _, _ = _recording(n=500)
    target = tmp_path / "x.mat"
    target.write_bytes(b"old")

    class Boom(Exception):
        pass

    def failing(*a, **k):
        raise Boom

    rec.backend.read_samples = failing  # fail in the middle of writing
    with pytest.raises(Boom):
        write_mat(rec, target, version=version)
    assert target.read_bytes() == b"old"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mat"]  # no temp file left


def test_v5_summary_reads_no_probe_samples(tmp_path, monkeypatch):
    """Opening + summarising a v5 file loads only the small variables, never the probes."""
    rec, _, _ = _recording(n=20_000)
    out = write_mat(rec, tmp_path / "s.mat", version="5")
    loaded = []
    real = scipy.io.loadmat

    def spy(*a, **k):
        loaded.extend(k.get("variable_names") or ["<all>"])
        return real(*a, **k)

    monkeypatch.setattr(scipy.io, "loadmat", spy)
    with read_recording(out) as back:
        summary = back.summary()
        assert not {"disk_y", "disk_z", "<all>"} & set(loaded), loaded
        assert [p["n_samples"] for p in summary.probes] == [20_000, 20_000]  # from whosmat
        back.read("disk_y", t_start=0.0, t_stop=0.001)
    assert loaded.count("disk_y") == 1 and "disk_z" not in loaded  # loaded on demand, once


@pytest.mark.parametrize("version", VERSIONS)
def test_mcap_to_mat_to_mcap_is_lossless(tmp_path, version):
    """Conversion through the registry (what `rotorlab convert` does) keeps every bit."""
    rec, y, z = _recording(n=7_000)
    a = write_recording(rec, tmp_path / "a.mcap")
    with read_recording(a) as from_mcap:
        b = write_recording(from_mcap, tmp_path / "b.mat", version=version)
    with read_recording(b) as from_mat:
        c = write_recording(from_mat, tmp_path / "c.mcap")
        assert from_mat.probes == rec.probes
    with read_recording(c) as back:
        np.testing.assert_array_equal(_bits(back.read_raw("disk_y")), _bits(y))
        np.testing.assert_array_equal(_bits(back.read_raw("disk_z")), _bits(z))
        np.testing.assert_array_equal(back.tacho_times_ns(), rec.tacho_times_ns())
        np.testing.assert_array_equal(back.read_speed_raw(), rec.read_speed_raw())
        assert back.metadata.rig == rec.metadata.rig
        assert back.metadata.dwell_setpoints_rpm == (1500.0,)
