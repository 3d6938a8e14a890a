"""Conformance of the dwell-folder format (``mat-folder``), reusing the shared checks.

tests/io/test_conformance.py runs every format with a registered writer; ``mat-folder`` is
written by :func:`rotorlab.io.matlab.writer.write_mat_folder`, so it is checked here with the
same :func:`check_recording` / :func:`check_lazy_matches_eager`.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from rotorlab.io import Recording, read_recording
from rotorlab.io.backend import ArrayBackend, SampleRun
from rotorlab.io.matlab.writer import write_mat_folder

_spec = importlib.util.spec_from_file_location(
    "conformance", Path(__file__).with_name("test_conformance.py")
)
conformance = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(conformance)

NS = 1_000_000_000


def _stepped(reference: Recording) -> Recording:
    """The shared reference cut into two dwells with a 1.5 s pause between them."""
    probes, segments = {}, {}
    n = next(iter(reference.probes.values())).n_samples
    for name, info in reference.probes.items():
        probes[name] = (info, reference.read_raw(name))
        segments[name] = [
            SampleRun(0, n // 2, info.t0_ns),
            SampleRun(
                n // 2,
                n - n // 2,
                info.t0_ns + round(n // 2 / info.sample_rate_hz * NS) + 3 * NS // 2,
            ),
        ]
    meta = reference.metadata.to_dict()
    meta["dwell_setpoints_rpm"] = [750.0, 760.0]
    sp = reference.speed_info
    speed = (sp, reference.read_speed_raw())
    return Recording(
        ArrayBackend(
            probes,
            tacho_ns=reference.tacho_times_ns(),
            speed=speed,
            metadata=type(reference.metadata).from_dict(meta),
            segments=segments,
        )
    )


@pytest.mark.parametrize("version", ["5", "7.3"])
@pytest.mark.parametrize("stepped", [False, True], ids=["one-dwell", "two-dwells"])
def test_mat_folder_conformance(tmp_path, version, stepped):
    ref = conformance.reference_recording()
    if stepped:
        ref = _stepped(ref)
    out = write_mat_folder(ref, tmp_path / "dwells", version=version)
    assert len(list(out.iterdir())) == (2 if stepped else 1)
    with read_recording(out) as back:
        assert back.format_name == "mat-folder"
        conformance.check_recording(ref, back)
        conformance.check_lazy_matches_eager(back)
        for name in ref.probes:
            assert back.segments(name) == ref.segments(name)
        again = write_mat_folder(back, tmp_path / "again", version=version)
    with read_recording(again) as twice:
        conformance.check_recording(ref, twice)
        np.testing.assert_array_equal(twice.read_speed_raw(), ref.read_speed_raw())
