"""Malformed model files: each error names the file, the key and what was expected."""

from pathlib import Path

import pytest

from rotorlab.errors import ModelFileError
from rotorlab.model import load_model

BAD = Path(__file__).resolve().parents[1] / "data" / "models_bad"

CASES = {
    "unknown_key": ("shaft[0].lenght_m", "did you mean 'length_m'"),
    "missing_unit": ("shaft[0].length", "missing unit"),
    "unknown_unit_suffix": ("shaft[0].length_in", "did you mean 'length_m'"),
    "negative_length": ("shaft[0].length_m", "must be > 0"),
    "zero_elements": ("shaft[0].n_elements", "integer >= 1"),
    "float_elements": ("shaft[0].n_elements", "expected int, got float"),
    "bearing_outside": ("bearings[1].position_m", "outside the shaft"),
    "disk_not_on_node": ("disks[0].position_m", "not on a node"),
    "probe_outside": ("probes[0].position_m", "outside the shaft"),
    "unknown_theory": ("beam_theory", "did you mean 'timoshenko'"),
    "unknown_shape": ("shaft[0].section.shape", "unknown value 'square'"),
    "wrong_type": ("materials.steel.E_Pa", "expected a number, got str"),
    "unknown_material": ("shaft[0].material", "did you mean 'steel'"),
    "rigid_with_stiffness": ("bearings[0].k_yy_N_per_m", "rigid bearing takes no stiffness"),
    "flats_too_far": ("shaft[0].section.flat_distance_m", "smaller than the diameter"),
    "shape_key_mismatch": ("shaft[0].section.diameter_m", "does not apply to shape 'rectangle'"),
    "bad_rotation": ("rotation", "expected one of ['negative_x', 'positive_x']"),
    "duplicate_probe": ("probes[1].name", "duplicate name 'disk_z'"),
    "missing_unit_bearing": ("bearings[0].k_yy", "k_yy_N_per_m"),
    "not_toml": (None, "not valid TOML"),
    "explicit_without_shear": ("shaft[0].section.shear_coefficient", "needs shear_coefficient"),
    "laval_missing_bearings": ("bearings", "needs a [bearings] table"),
}


def test_every_bad_file_has_a_case():
    assert {p.stem for p in BAD.glob("*.toml")} == set(CASES)
    assert len(CASES) >= 10


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_model_message(name):
    key, fragment = CASES[name]
    path = BAD / f"{name}.toml"
    before = path.read_bytes()
    with pytest.raises(ModelFileError) as info:
        load_model(path)
    err = info.value
    assert err.path == str(path)
    assert err.key == key
    assert fragment in err.reason
    assert str(path) in str(err)  # the message itself names the file
    assert path.read_bytes() == before  # input never modified


def test_toml_syntax_error_names_the_line():
    with pytest.raises(ModelFileError) as info:
        load_model(BAD / "not_toml.toml")
    assert info.value.offset == 15 and info.value.offset_unit == "line"  # the '= =' line
    assert "at line 15" in str(info.value)


def test_missing_file():
    with pytest.raises(ModelFileError, match="file not found"):
        load_model(BAD / "does_not_exist.toml")
