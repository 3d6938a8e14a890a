"""``rotorlab simulate``: writes MCAP or a .mat dwell folder; bad input exits 2 with file + key."""

from pathlib import Path

import numpy as np
import pytest

from rotorlab.cli import main
from rotorlab.io import read_recording

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"

SCHEDULE = """
[logger]
sample_rate_hz = 500.0
unit = "um"

[run]
settle_s = 0.5
revolutions = 4
ramp_rate_rpm_per_s = 400.0

[[steps]]
kind = "stepped"
from_rpm = 300.0
to_rpm = 400.0
step_rpm = 100.0

[sensors]
noise_rms_um = 0.5
lsb_um = 0.25

[keyphasor]
jitter_us = 10.0
"""


def _schedule(tmp_path, text=SCHEDULE):
    p = tmp_path / "run.toml"
    p.write_text(text)
    return p


def test_simulate_to_mcap_and_folder(tmp_path, capsys):
    sched = _schedule(tmp_path)
    out = tmp_path / "run.mcap"
    model = str(MODELS / "laval2dof_aniso.toml")
    assert (
        main(["simulate", model, "--schedule", str(sched), "--out", str(out), "--seed", "3"]) == 0
    )
    assert "wrote" in capsys.readouterr().out
    with read_recording(out) as rec:
        assert rec.metadata.dwell_setpoints_rpm == (300.0, 400.0)
        assert rec.metadata.extra["rig"]["seed"] == 3
        assert rec.probes["disk_y"].unit == "um"
        x = rec.read_raw("disk_y")
        assert np.allclose(x / 0.25, np.round(x / 0.25))  # quantised to the 0.25 um step
        assert len(rec.segments("disk_y")) == 2  # logger stopped between the two dwells
        assert rec.metadata.gravity_direction_deg == 90.0
    folder = tmp_path / "dwells"
    assert (
        main(["simulate", model, "--schedule", str(sched), "--out", str(folder), "--seed", "3"])
        == 0
    )
    with read_recording(folder) as rec, read_recording(out) as ref:
        assert len(list(folder.iterdir())) == 2
        assert np.array_equal(rec.read_raw("disk_z"), ref.read_raw("disk_z"))  # same seed, same run
    # never overwrite
    assert main(["simulate", model, "--schedule", str(sched), "--out", str(out)]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err


def test_bad_schedule_exits_2_naming_file_and_key(tmp_path, capsys):
    sched = _schedule(tmp_path, SCHEDULE.replace("step_rpm = 100.0", "step = 100.0"))
    out = tmp_path / "x.mcap"
    rc = main(
        [
            "simulate",
            str(MODELS / "laval2dof_aniso.toml"),
            "--schedule",
            str(sched),
            "--out",
            str(out),
        ]
    )
    assert rc == 2
    err = capsys.readouterr().err
    assert "run.toml" in err and "[steps[0].step]" in err and "missing unit" in err
    assert not out.exists()


def test_ctrl_c_leaves_no_output(tmp_path, capsys, monkeypatch):
    import rotorlab.rig

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(rotorlab.rig, "simulate", interrupted)
    out = tmp_path / "x.mcap"
    sched = _schedule(tmp_path)
    rc = main(
        [
            "simulate",
            str(MODELS / "laval2dof_aniso.toml"),
            "--schedule",
            str(sched),
            "--out",
            str(out),
        ]
    )
    assert rc == 130
    assert "interrupted" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow  # 3 s on a loaded 2-core machine
def test_fe_model_through_the_cli(tmp_path):
    """The API and CLI take FE models too (28 DOFs, stiff: cf4 scheme), on a short run."""
    text = SCHEDULE.replace("to_rpm = 400.0", "to_rpm = 300.0").replace(
        "settle_s = 0.5", "settle_s = 0.2"
    )
    sched = _schedule(tmp_path, text)
    out = tmp_path / "fe.mcap"
    assert (
        main(
            [
                "simulate",
                str(MODELS / "laval_aniso.toml"),
                "--schedule",
                str(sched),
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    with read_recording(out) as rec:
        assert rec.metadata.rotor_model == "laval_aniso"
        assert rec.metadata.extra["rig"]["integration"]["scheme"] == "cf4"
        x = rec.read("disk_z").samples
        assert np.all(np.isfinite(x)) and 1e-4 < np.mean(x) < 3e-3  # static sag under gravity
