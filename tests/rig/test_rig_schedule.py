"""Schedule files: the documented format parses; every bad input names file and key."""

import math

import numpy as np
import pytest

from rotorlab.rig import ScheduleError, load_schedule
from rotorlab.units import RPM_TO_RAD_S as RPM

GOOD = """
[logger]
sample_rate_hz = 2000.0
unit = "um"
mode = "windows"

[run]
settle_s = 2.0
revolutions = 10
ramp_rate_rpm_per_s = 100.0

[[steps]]
kind = "stepped"
from_rpm = 100.0
to_rpm = 200.0
step_rpm = 50.0
extra_rpm = [175.0]

[[steps]]
kind = "pause"
duration_s = 1.5

[[steps]]
kind = "ramp"
to_rpm = 600.0
rate_rpm_per_s = 50.0
logged = true

[[steps]]
kind = "coast"
to_rpm = 100.0
time_constant_s = 20.0
rate_rpm_per_s = 2.0

[sensors]
noise_rms_um = 1.0
lsb_um = 0.3
range_mm = [-5.0, 5.0]
bandwidth_hz = 400.0

[[runout]]
order = 1
amplitude_um = 10.0
angle_deg = 30.0

[keyphasor]
jitter_us = 5.0
dropout_probability = 0.01

[stopper]
clearance_mm = 2.0
stiffness_N_per_m = 1e6
friction = 0.2
shaft_radius_mm = 4.0

[integration]
substeps = 2
scheme = "cf4"
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_good_schedule_and_its_profile(tmp_path):
    s = load_schedule(_write(tmp_path, GOOD))
    assert s.dwell_setpoints_rpm == [100.0, 150.0, 175.0, 200.0]
    assert s.unit == "um" and s.sample_rate_hz == 2000.0 and s.substeps == 2
    assert s.sensors.noise_rms_m == pytest.approx(1e-6)
    assert s.sensors.range_m == pytest.approx((-5e-3, 5e-3))
    assert s.stopper.clearance_m == pytest.approx(2e-3) and s.stopper.friction == 0.2
    assert s.keyphasor.jitter_s == pytest.approx(5e-6)
    prof = s.profile()
    kinds = [w.kind for w in prof.windows]
    assert kinds == ["dwell"] * 4 + ["ramp", "coast"]  # coast-downs are logged by default
    assert len(prof.pauses) == 1 and prof.pauses[0][1] - prof.pauses[0][0] == pytest.approx(1.5)


def test_profile_closed_forms(tmp_path):
    """Dwell revolutions, ramp rate, coast law and the angle psi(t) = integral of Omega."""
    s = load_schedule(_write(tmp_path, GOOD))
    prof = s.profile()
    w0 = prof.windows[0]
    psi, w, _ = prof.at(np.array([w0.t_start_s, w0.t_stop_s]))
    assert np.diff(psi)[0] == pytest.approx(10 * 2 * math.pi)  # 10 revolutions recorded
    assert w[0] == pytest.approx(100 * RPM)
    ramp = prof.windows[4]
    _, w, dw = prof.at(np.array([ramp.t_start_s + 0.1]))
    assert dw[0] == pytest.approx(50 * RPM)
    # psi is the integral of Omega over the whole profile (trapezoid on a fine grid)
    t = np.linspace(0, prof.t_end, 400001)
    psi, w, dw = prof.at(t)
    trap = np.concatenate([[0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    assert np.max(np.abs(psi - trap)) < 1e-6
    # coast-down: Omega' = -Omega / tau - a, and Omega' is the derivative of Omega
    c = prof.windows[5]
    tc = np.linspace(c.t_start_s + 0.01, c.t_stop_s - 0.01, 2001)
    _, wc, dwc = prof.at(tc)
    assert np.allclose(dwc, -wc / 20.0 - 2.0 * RPM, rtol=1e-12)
    assert np.allclose(np.gradient(wc, tc)[1:-1], dwc[1:-1], rtol=1e-5)
    assert wc[-1] == pytest.approx(100 * RPM, rel=1e-3)
    # keyphasor marks: psi = 2 pi k exactly
    kp = prof.angle_crossings(0.0, prof.t_end)
    assert np.max(np.abs(np.mod(prof.at(kp)[0] + math.pi, 2 * math.pi) - math.pi)) < 1e-9


BAD = [
    ("[logger]\nsample_rate = 1000.0\n", "logger.sample_rate", "missing unit"),
    ("[logger]\nsample_rate_hz = -5.0\n", "logger.sample_rate_hz", "> 0"),
    ('[logger]\nunit = "inch"\n', "logger.unit", "expected one of"),
    ("[run]\nsettle_sec = 2\n", "run.settle_sec", "did you mean 'settle_s'"),
    ("", "steps", "missing required key"),
    ('[[steps]]\nkind = "dwel"\nspeed_rpm = 100\n', "steps[0].kind", "kind must be one of"),
    ('[[steps]]\nkind = "dwell"\n', "steps[0].speed", "missing required value"),
    ('[[steps]]\nkind = "dwell"\nspeed_rpm = "fast"\n', "steps[0].speed_rpm", "expected a number"),
    ('[[steps]]\nkind = "dwell"\nspeed_rpm = 100\nrevolutions = 0\n', "steps[0]", "must record"),
    ('[[steps]]\nkind = "ramp"\nto_rpm = 100\n', "steps[0].rate", "missing required value"),
    (
        '[[steps]]\nkind = "ramp"\nto_rpm = 100\nrate_rpm_per_s = 5\nlogged = 1\n',
        "steps[0].logged",
        "expected bool",
    ),
    ('[[steps]]\nkind = "coast"\nto_rpm = 0\n', "steps[1]", "time_constant_s"),
    (
        '[[steps]]\nkind = "stepped"\nfrom_rpm = 100\nto_rpm = 200\nstep_rpm = 10\nextra_rpm = [5, -1]\n',
        "steps[0].extra_rpm[1]",
        "> 0",
    ),
    ("[sensors]\nrange_mm = [5.0, -5.0]\n", "sensors.range_mm", "low < high"),
    ("[sensors]\nrange_mm = 5.0\n", "sensors.range_mm", "expected a list of 2"),
    ("[keyphasor]\ndropout_probability = 1.5\n", "keyphasor.dropout_probability", "[0, 1)"),
    ("[stopper]\nclearance_mm = 2.0\n", "stopper.stiffness", "missing required value"),
    ("[[runout]]\namplitude_um = 5\n", "runout[0].order", "missing required key"),
    ('[integration]\nscheme = "rk4"\n', "integration.scheme", "expected one of"),
    ("[integration]\nsubsteps = 0\n", "integration.substeps", ">= 1"),
    ("colour = 3\n", "colour", "unknown key"),
]

DWELL = '[[steps]]\nkind = "dwell"\nspeed_rpm = 100.0\n'


@pytest.mark.parametrize(("text", "key", "words"), BAD)
def test_bad_input_names_file_and_key(tmp_path, text, key, words):
    body = text
    if "[[steps]]" not in text and text != "":
        body = text + DWELL
    if key == "steps[1]":  # coast after a dwell
        body = DWELL + text
    p = _write(tmp_path, body, "bad_schedule.toml")
    with pytest.raises(ScheduleError) as exc:
        load_schedule(p)
    msg = str(exc.value)
    assert "bad_schedule.toml" in msg
    assert f"[{key}" in msg, msg
    assert words in msg, msg


def test_unreadable_files(tmp_path):
    with pytest.raises(ScheduleError, match="no such schedule file"):
        load_schedule(tmp_path / "missing.toml")
    p = _write(tmp_path, "[logger\n", "broken.toml")
    with pytest.raises(ScheduleError, match=r"broken.toml: invalid TOML"):
        load_schedule(p)
