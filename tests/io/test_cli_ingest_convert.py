"""``rotorlab ingest`` and ``rotorlab convert`` (in-process through rotorlab.cli.main)."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from rotorlab.cli import main
from rotorlab.io import read_recording, write_recording

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"


@pytest.fixture(scope="module")
def stepped(tmp_path_factory):
    """Two dwells (600 rpm for 4 s, 1200 rpm for 4 s), keyphasor, 2 probes at 2 kHz."""
    from rotorlab.io import Recording

    fs = 2000.0
    p1 = np.arange(0.0, 4.0, 0.1)
    p2 = 4.0 + np.arange(0.0, 4.0, 0.05)
    n = 16000
    rng = np.random.default_rng(3)
    rec = Recording.from_arrays(
        probes={
            "disk_y": (rng.normal(size=n) * 1e-6, fs, 0.0, 0.2),
            "disk_z": (rng.normal(size=n) * 1e-3, fs, 90.0, 0.2),
        },
        tacho_times_s=np.concatenate([p1, p2]),
        metadata={"rig": "cli", "dwell_setpoints_rpm": [600.0, 1200.0]},
        unit="mm",
    )
    path = tmp_path_factory.mktemp("cli") / "stepped.mcap"
    write_recording(rec, path)
    return path


def test_ingest_text_and_json(stepped, capsys):
    assert main(["ingest", str(stepped)]) == 0
    out = capsys.readouterr().out
    assert "probe disk_y: unit mm, 2000 Hz, 16000 samples" in out
    assert "keyphasor: 120 pulses" in out
    assert main(["ingest", "--json", str(stepped)]) == 0
    d = json.loads(capsys.readouterr().out)
    # the pulse spacing is exact (ns rounding): dwell speeds within 1e-3 rpm
    np.testing.assert_allclose(
        [s["speed_rpm"] for s in d["dwell_steps"]], [600.0, 1200.0], atol=1e-3
    )
    assert d["duration_s"] == pytest.approx(8.0)  # 16000 samples / 2 kHz
    assert d["metadata"]["dwell_setpoints_rpm"] == [600.0, 1200.0]
    assert d["scanned"] is False


def test_ingest_bad_file_exits_2_with_clear_message(capsys):
    p = BAD / "mcap_truncated.mcap"
    h = hashlib.sha256(p.read_bytes()).hexdigest()
    assert main(["ingest", str(p)]) == 2
    err = capsys.readouterr().err
    assert str(p) in err and "truncated" in err and "--recover" in err
    assert main(["ingest", "--recover", "--json", str(p)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert any(w.startswith("recovered") for w in d["warnings"])
    assert hashlib.sha256(p.read_bytes()).hexdigest() == h  # input untouched


def test_ingest_scan_reports_nan_run(capsys):
    assert main(["ingest", "--scan", str(BAD / "mcap_nan_run.mcap")]) == 0
    out = capsys.readouterr().out
    assert "NaN runs: 1" in out and "samples 1234-1299" in out


def test_convert_mcap_mat_mcap_is_bit_exact(stepped, tmp_path, capsys):
    mat = tmp_path / "x.mat"
    back = tmp_path / "back.mcap"
    assert main(["convert", str(stepped), str(mat)]) == 0
    assert main(["convert", str(mat), str(back)]) == 0
    assert "wrote" in capsys.readouterr().out
    with read_recording(stepped) as a, read_recording(mat) as m, read_recording(back) as b:
        for name in a.probes:
            np.testing.assert_array_equal(m.read_raw(name), a.read_raw(name))
            np.testing.assert_array_equal(b.read_raw(name), a.read_raw(name))
            assert b.probes[name].unit == "mm"
        np.testing.assert_array_equal(b.tacho_times_ns(), a.tacho_times_ns())
        assert b.metadata.dwell_setpoints_rpm == (600.0, 1200.0)
    # refuses to overwrite without --force
    assert main(["convert", str(stepped), str(mat)]) == 2
    assert "--force" in capsys.readouterr().err


def test_convert_gapped_mcap_to_dwell_folder_and_back(tmp_path, capsys):
    """Two dwells with a 1.5 s pause: MCAP -> .mat folder -> MCAP keeps samples and segments."""
    from rotorlab.io import Recording, SampleRun
    from rotorlab.io.backend import ArrayBackend, ProbeInfo

    fs, n, t0 = 1000.0, 4000, 1_700_000_000_000_000_000
    rng = np.random.default_rng(5)
    segs = [SampleRun(0, 2000, t0), SampleRun(2000, 2000, t0 + 3_500_000_000)]
    probes = {
        name: (ProbeInfo(name, "um", d, 0.2, fs, n, t0 / 1e9, None, t0), rng.normal(size=n))
        for name, d in (("disk_y", 0.0), ("disk_z", 90.0))
    }
    pulses = t0 + np.concatenate([np.arange(0, 2e9, 1e8), 3.5e9 + np.arange(0, 2e9, 5e7)]).astype(
        np.int64
    )
    from rotorlab.io import RecordingMetadata

    rec = Recording(
        ArrayBackend(
            probes,
            tacho_ns=pulses,
            segments={k: segs for k in probes},
            metadata=RecordingMetadata(dwell_setpoints_rpm=(600.0, 1200.0)),
        )
    )
    src = write_recording(rec, tmp_path / "gapped.mcap")
    folder = tmp_path / "dwells"
    back = tmp_path / "back.mcap"
    assert main(["convert", str(src), str(folder)]) == 0
    assert len(list(folder.glob("*.mat"))) == 2
    assert main(["convert", str(folder), str(back)]) == 0
    with read_recording(src) as a, read_recording(back) as b:
        assert [(s.start, s.n_samples, s.t0_ns) for s in b.segments("disk_y")] == [
            (0, 2000, t0),
            (2000, 2000, t0 + 3_500_000_000),
        ]
        for name in probes:
            np.testing.assert_array_equal(b.read_raw(name), probes[name][1])
        np.testing.assert_array_equal(b.tacho_times_ns(), pulses)
        assert [g["gap_s"] for g in b.summary().gaps] == pytest.approx([1.5, 1.5])  # both probes
        # a window across the pause holds only real samples, with the break marked
        w = b.read("disk_y", t_start=1.5, t_stop=4.0)
        assert w.samples.size == 500 + 500 and w.breaks == (500,)
        np.testing.assert_array_equal(
            w.samples, a.read("disk_y", t_start=1.5, t_stop=4.0).samples * 1
        )
