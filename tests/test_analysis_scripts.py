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
