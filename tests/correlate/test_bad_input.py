"""Inputs that do not fit: clear errors naming file, key and value; never silently empty."""

from __future__ import annotations

import numpy as np
import pytest

import rotorlab
from rotorlab.correlate import CorrelationInputError, TestLogError, load_test_log
from rotorlab.model.params import ParameterKeyError
from rotorlab.ordertrack import OrderTrack

from .conftest import MODELS, TESTLOGS


def _track(probes=("disk_y",), speeds=(300.0, 400.0, 500.0)):
    s = np.repeat(np.asarray(speeds, float), len(probes))
    p = np.tile(np.asarray(probes, dtype=object), len(speeds))
    return OrderTrack(
        source="measured",
        label="t",
        speed_rpm=s,
        probe=p,
        order=np.ones(s.size, int),
        amplitude_m=np.full(s.size, 1e-5),
        phase_deg=np.zeros(s.size),
        flags=[""] * s.size,
    )


def test_no_common_probe_lists_both_sides():
    with pytest.raises(CorrelationInputError) as e:
        rotorlab.correlate(
            model=MODELS / "laval2dof_rigid.toml", track=_track(("prox_a", "prox_b"))
        )
    msg = str(e.value)
    assert "no common probe" in msg
    assert "prox_a" in msg and "prox_b" in msg  # measured side
    assert "disk_y (direction 0 deg" in msg and "disk_z (direction 90 deg" in msg  # model side


def test_probe_matched_by_direction():
    from rotorlab.correlate.predict_inputs import match_probes
    from rotorlab.model import load_model

    sys = load_model(MODELS / "laval2dof_rigid.toml").assemble()
    mapping, unmatched = match_probes(
        ["horiz", "vert", "axial"],
        sys.probes,
        probe_info={"horiz": (0.0, np.nan), "vert": (90.0, np.nan)},
    )
    assert mapping == {"horiz": "disk_y", "vert": "disk_z"} and unmatched == ["axial"]


def test_speeds_outside_model_validity():
    # the FE mesh of F.1 (6 elements) cannot represent 2X at 2e6 rpm
    tr = _track(speeds=(1e3, 1e6, 2e6))
    with pytest.raises(CorrelationInputError) as e:
        rotorlab.correlate(model=MODELS / "laval_rigid.toml", track=tr)
    assert "outside the model's validity" in str(e.value) and "speed_rpm" in str(e.value)
    with pytest.raises(CorrelationInputError, match="must be > 0 rpm"):
        rotorlab.correlate(
            model=MODELS / "laval2dof_rigid.toml", track=_track(speeds=(-10.0, 100.0, 200.0))
        )


def test_model_track_is_not_a_measurement():
    t = _track()
    t.source = "model"
    with pytest.raises(CorrelationInputError, match="expected 'measured'"):
        rotorlab.correlate(model=MODELS / "laval2dof_rigid.toml", track=t)


def test_exactly_one_measured_side():
    with pytest.raises(CorrelationInputError, match="exactly one"):
        rotorlab.correlate(model=MODELS / "laval2dof_rigid.toml")
    with pytest.raises(CorrelationInputError, match="exactly one"):
        rotorlab.correlate(
            model=MODELS / "laval2dof_rigid.toml",
            track=_track(),
            test_log=TESTLOGS / "thesis_rigid.toml",
        )


def test_bad_operating_range():
    with pytest.raises(CorrelationInputError, match="operating_range_rpm"):
        rotorlab.correlate(
            model=MODELS / "laval2dof_rigid.toml",
            test_log=TESTLOGS / "thesis_rigid.toml",
            operating_range_rpm="1200:900",
        )


@pytest.mark.parametrize(
    ("text", "key", "what"),
    [
        (
            "[[unstable_ranges]]\nrange_rpm = [900.0, 800.0]\n",
            "unstable_ranges[0].range_rpm",
            "backwards",
        ),
        (
            "[[unstable_ranges]]\nrange_rpm = [600.0, 700.0]\n[[unstable_ranges]]\nrange_rpm = [650.0, 800.0]\n",
            "unstable_ranges[1]",
            "overlap",
        ),
        (
            "[[resonances]]\norder = 2\nbnd_rpm = [1.0, 2.0]\n",
            "resonances[0].bnd_rpm",
            "did you mean 'band_rpm'",
        ),
        (
            "[[resonances]]\norder = 2\nspeed_rpm = 'fast'\n",
            "resonances[0].speed_rpm",
            "finite number",
        ),
        ("[[resonances]]\nspeed_rpm = 400.0\n", "resonances[0].order", "missing required key"),
        (
            "[[resonances]]\norder = 1\nspeed_rpm = 400.0\ndirection = 'vertikal'\n",
            "resonances[0].direction",
            "unknown direction",
        ),
        (
            "[speed_range]\nlo_rpm = 100.0\nhi_rpm = 500.0\n[[resonances]]\norder = 1\nspeed_rpm = 600.0\n",
            "resonances[0]",
            "outside speed_range",
        ),
        ("name = 'x'\n", None, "observes nothing"),
        ("[[resonances]\n", None, "not valid TOML"),
    ],
)
def test_bad_test_log(tmp_path, text, key, what):
    f = tmp_path / "log.toml"
    f.write_text(text)
    with pytest.raises(TestLogError) as e:
        load_test_log(f)
    msg = str(e.value)
    assert str(f) in msg and what in msg
    if key is not None:
        assert f"[{key}]" in msg
    assert f.read_text() == text  # never modified


def test_missing_test_log(tmp_path):
    with pytest.raises(TestLogError, match="file not found"):
        load_test_log(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    ("keys", "what"),
    [
        ("bearings.k_x_N_per_m", "did you mean 'k_z_N_per_m'"),
        ("name", "not a number"),
        ("bearings.k_y_N_per_m=3:2", "LO < HI"),
        ("damping.external_N_s_per_m", "give bounds"),
        ("probes[7].direction_deg", "out of range"),
        ("shaft..I_eta_m4", "malformed"),
    ],
)
def test_bad_update_key(keys, what):
    with pytest.raises(ParameterKeyError) as e:
        rotorlab.correlate(
            model=MODELS / "laval2dof_aniso.toml",
            test_log=TESTLOGS / "thesis_aniso.toml",
            stiffness="exact",
            update=keys,
        )
    msg = str(e.value)
    assert what in msg
    assert "laval2dof_aniso.toml" in msg or "LO < HI" in msg or "malformed" in msg


def test_unknown_key_lists_close_valid_keys():
    with pytest.raises(ParameterKeyError) as e:
        rotorlab.correlate(
            model=MODELS / "laval2dof_aniso.toml",
            test_log=TESTLOGS / "thesis_aniso.toml",
            stiffness="exact",
            update="bearing.k_y_N_per_m",
        )
    assert "close valid keys: bearings.k_y_N_per_m" in str(e.value)


def test_test_log_probe_not_in_model(tmp_path):
    f = tmp_path / "log.toml"
    f.write_text("[[resonances]]\norder = 2\nspeed_rpm = 450.0\nprobe = 'vertical'\n")
    with pytest.raises(CorrelationInputError) as e:
        rotorlab.correlate(model=MODELS / "laval2dof_rigid.toml", test_log=f)
    msg = str(e.value)
    assert str(f) in msg and "'vertical'" in msg and "disk_y" in msg and "disk_z" in msg
