"""The scripts in analysis/ run in CI and regenerate the committed files exactly.

A script that silently drifts from the data it claims to have made would make every
test pinned to those files meaningless, so each generator is re-run here.
"""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from rotorlab.io import read_recording

ROOT = Path(__file__).resolve().parents[1]


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_f2_model_generator_reproduces_committed_files():
    gen = _load(ROOT / "analysis" / "models" / "make_f2_models.py")
    n = 0
    for shaft in gen.SHAFTS:
        for bearing in gen.BEARINGS:
            committed = (ROOT / "analysis" / "models" / f"f2_{shaft}_{bearing}.toml").read_text()
            assert gen.render(shaft, bearing) == committed, (shaft, bearing)
            n += 1
    assert n == 45


@pytest.mark.slow
def test_sample_recording_script_regenerates_the_bundled_samples(tmp_path):
    out = tmp_path / "sample.mcap"
    subprocess.run(
        [sys.executable, str(ROOT / "analysis" / "make_sample_recording.py"), "--out", str(out)],
        check=True,
        capture_output=True,
        text=True,
    )
    bundled = ROOT / "recordings" / "sample_runup.mcap"
    with read_recording(out) as new, read_recording(bundled) as old:
        assert list(new.probes) == list(old.probes)
        for name in old.probes:
            a, b = new.read(name).samples, old.read(name).samples
            assert a.shape == b.shape
            assert (a == b).all(), name  # deterministic generator: bit-identical samples
        assert (new.tacho_times() == old.tacho_times()).all()
        assert new.metadata.dwell_setpoints_rpm == old.metadata.dwell_setpoints_rpm


@pytest.mark.slow  # 15 s on a loaded 2-core machine
def test_thesis_rig_script_regenerates_the_bundled_recordings(tmp_path):
    """Full generation takes ~45 s (two runs of ~650-850 s simulated), so CI runs the
    script's --fast mode: the same run up to 200 rpm, whose samples must equal the first
    samples of the bundled files bit for bit (the simulation is causal and every random
    stream is drawn per probe / per keyphasor effect, so a prefix of the schedule gives a
    prefix of the data)."""
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "analysis" / "make_thesis_rig_recordings.py"),
            "--fast",
            "--out-dir",
            str(tmp_path),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    for name in ("thesis_rig_rigid.mcap", "thesis_rig_aniso.mcap"):
        with (
            read_recording(tmp_path / name) as new,
            read_recording(ROOT / "recordings" / name) as old,
        ):
            assert list(new.probes) == list(old.probes)
            assert new.start_ns == old.start_ns
            for p in old.probes:
                a = new.read_raw(p)
                assert a.size > 50_000
                b = old.read_raw(p, start=0, stop=a.size)
                assert (a == b).all(), (name, p)  # bit-identical prefix
            t_new = new.tacho_times_ns()
            t_old = old.tacho_times_ns()
            assert (t_new == t_old[: t_new.size]).all()
            assert new.metadata.extra["rig"]["truth"] == old.metadata.extra["rig"]["truth"]
            sp = new.metadata.dwell_setpoints_rpm
            assert old.metadata.dwell_setpoints_rpm[: len(sp)] == sp
    folder = tmp_path / "thesis_rig_aniso_mat"
    bundled = ROOT / "recordings" / "thesis_rig_aniso_mat"
    with read_recording(folder) as new, read_recording(bundled) as old:
        n = new.probes["disk_y"].n_samples
        assert (new.read_raw("disk_z") == old.read_raw("disk_z", start=0, stop=n)).all()
