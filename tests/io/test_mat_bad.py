"""Bad .mat inputs (corpus in tests/data/bad/, made by tests/data/make_bad_mat.py).

Every case checks that the message names the file, the variable/key, the offset where one
exists, and what was expected; and that reading never modifies the input (hash before/after).
"""

import hashlib
import importlib.util
from pathlib import Path

import pytest

from rotorlab.errors import MappingError, RecordingError
from rotorlab.io import read_recording

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"
PATTERN = r"run_(?P<rpm>\d+)rpm\.mat"


def _generator():
    path = BAD.parent / "make_bad_mat.py"
    spec = importlib.util.spec_from_file_location("make_bad_mat", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _digest(path: Path) -> dict[str, str]:
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


def _fails(name, exc=RecordingError, **kw) -> str:
    """Read a corpus entry expecting ``exc``; check the input is unchanged; return message."""
    path = BAD / name
    before = _digest(path)
    with pytest.raises(exc) as info:
        read_recording(path, **kw)
    assert _digest(path) == before
    msg = str(info.value)
    assert "expected" in msg, msg
    return msg


def test_corpus_is_what_the_script_makes(tmp_path):
    """The committed corpus is reproducible byte for byte from the script."""
    made = _generator().make_bad_mat(tmp_path)
    assert len(made) == 13
    for p in made:
        committed = BAD / p.name
        fresh = sorted(_digest(p).values())
        assert sorted(_digest(committed).values()) == fresh, p.name


def test_empty_file():
    msg = _fails("mat_empty.mat")
    assert str(BAD / "mat_empty.mat") in msg and "at byte 0" in msg and "empty" in msg


def test_truncated_v5_names_variable_and_byte_offset():
    msg = _fails("mat_truncated.mat")
    # the cut is inside variable 'y' (element 4, which starts at byte 289 of this file)
    assert str(BAD / "mat_truncated.mat") in msg
    assert "[y]" in msg and "at byte 289" in msg and "bytes missing" in msg


def test_truncated_v73_reports_declared_size():
    msg = _fails("mat_v73_truncated.mat")
    size = (BAD / "mat_v73_truncated.mat").stat().st_size
    assert f"at byte {size}" in msg and "truncated" in msg and "superblock" in msg


def test_v73_file_on_the_v5_path():
    msg = _fails("mat_v73_for_v5_path.mat", format="mat", version="5")
    assert str(BAD / "mat_v73_for_v5_path.mat") in msg
    assert "at byte 0" in msg and "MATLAB 7.3 MAT-file" in msg and "v7.3 reader" in msg
    # the same file through the default path is fine (version from the header)
    with read_recording(BAD / "mat_v73_for_v5_path.mat") as rec:
        assert rec.probes["y"].n_samples == 1000


def test_none_of_the_mapped_variables_lists_what_is_there():
    listing = "ch1 (1000x1 double), ch2 (1000x1 double), Fs (1x1 double), kp_ms (10x1 double)"
    msg = _fails("mat_no_mapped_vars.mat", MappingError)  # no mapping, not rotorlab's layout
    assert listing in msg and "mapping" in msg
    mapping = {
        "probes": {
            "disk_y": {
                "variable": "disk_h",
                "unit": "mm",
                "direction_deg": 0,
                "sample_rate_hz": 1000,
            },
        }
    }
    msg = _fails("mat_no_mapped_vars.mat", MappingError, mapping=mapping)
    assert "[disk_h]" in msg and listing in msg


def test_unknown_unit_in_units_struct():
    msg = _fails("mat_unknown_unit.mat")
    assert "[units.z]" in msg and "'inch'" in msg and "'mm'" in msg


def test_missing_unit():
    msg = _fails("mat_missing_unit.mat")
    assert "[units.z]" in msg and "missing unit" in msg


def test_mismatched_lengths():
    msg = _fails("mat_length_mismatch.mat")
    assert "[z]" in msg and "at sample 999" in msg and "y has 1000, z has 999" in msg


def test_non_monotonic_tacho():
    msg = _fails("mat_tacho_nonmonotonic.mat")
    # element 5 was set to element 3's time (0.3 s) after element 4 (0.4 s) at 600 rpm
    assert "[tacho_times]" in msg and "at element 5" in msg and "0.3 s" in msg


def test_not_a_mat_file():
    msg = _fails("mat_not_a_mat.mat")
    assert "at byte 0" in msg and "not a MATLAB .mat file" in msg


def test_nan_run_is_reported_with_sample_offsets_and_kept():
    path = BAD / "mat_nan_run.mat"
    before = _digest(path)
    with read_recording(path) as rec:
        s = rec.summary(scan=True)
        y = rec.read("y").samples
    assert _digest(path) == before
    assert s.nan_runs == [{"probe": "y", "start_sample": 300, "n_samples": 50, "t_s": 0.3}]
    assert any("samples 300-349" in w for w in s.warnings)
    assert y.size == 1000  # nothing dropped; the run stays NaN
    assert int(sum(v != v for v in y)) == 50


def test_folder_with_a_non_mat_file():
    msg = _fails("mat_folder_stray_file")
    assert str(BAD / "mat_folder_stray_file" / "notes.txt") in msg and "[notes.txt]" in msg
    # with an ignore pattern the file is skipped and reported
    with read_recording(BAD / "mat_folder_stray_file", ignore="*.txt") as rec:
        assert rec.metadata.dwell_setpoints_rpm == (600.0, 650.0)
        assert any("notes.txt" in w for w in rec.summary().warnings)


def test_folder_where_a_file_name_does_not_match_the_pattern():
    msg = _fails("mat_folder_pattern_mismatch", pattern=PATTERN)
    assert str(BAD / "mat_folder_pattern_mismatch" / "run_700.mat") in msg
    assert "[run_700.mat]" in msg and PATTERN in msg
