import json

import numpy as np
import pytest

from rotorlab.cli import main
from rotorlab.io import Recording, write_recording
from rotorlab.ordertrack import PHASE_CONVENTION


@pytest.fixture
def mcap_file(synth, tmp_path):
    # two dwells (600, 1200 rpm, 6 s) and a 1 s ramp; disk_y/disk_z probe pair, 5 kHz,
    # stored in micrometres; 1X 50 um at 40 deg on y, forward circular orbit
    prof = synth.stepped([600.0, 1200.0], dwell_s=6.0, ramp_s=1.0)
    fs = 5000.0
    t = np.arange(int(prof.kt[-1] * fs)) / fs
    th = prof.theta(t)
    y = 50.0 * np.cos(th - np.radians(40.0)) + 3.0
    z = 50.0 * np.cos(th - np.radians(130.0))
    rec = Recording.from_arrays(
        probes={"disk_y": (y, fs, 0.0, 0.3), "disk_z": (z, fs, 90.0, 0.3)},
        tacho_times_s=prof.pulses(),
        metadata={"dwell_setpoints_rpm": [600.0, 900.0, 1200.0]},
        unit="um",
    )
    path = tmp_path / "run.mcap"
    write_recording(rec, path)
    return path


def test_cli_track_json_csv_units(mcap_file, tmp_path, capsys):
    assert main(["track", str(mcap_file), "--json", "--orders", "0,1"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["speed_source"] == "keyphasor" and data["n_dwells"] == 2
    assert "phase lag" in data["phase_convention"]
    rows = [r for r in data["rows"] if r["segment"] == "dwell" and r["order"] == 1]
    assert len(rows) == 4
    y = [r for r in rows if r["probe"] == "disk_y"]
    # noise-free: 50 um 0-peak at 40 deg, exactly (float64 through the um->m conversion)
    for r in y:
        assert r["amplitude_m"] == pytest.approx(50e-6, rel=1e-9)
        assert r["phase_deg"] == pytest.approx(40.0, abs=1e-7)
    nd = [r for r in data["rows"] if r["flags"] == "no_data"]
    assert {r["speed_rpm"] for r in nd} == {900.0}
    out = tmp_path / "track.csv"
    assert main(["track", str(mcap_file), "--csv", str(out), "--units", "um-pp"]) == 0
    assert "wrote" in capsys.readouterr().out
    text = out.read_text()
    # the first line is the header; the phase convention is a column (pandas reads it as is)
    header = text.splitlines()[0].split(",")
    assert {"speed_rpm", "amplitude_m", "amplitude_um_pp", "phase_deg", "flags"} <= set(header)
    assert header[-1] == "phase_convention"
    import pandas as pd

    df = pd.read_csv(out)
    assert (df["phase_convention"] == PHASE_CONVENTION).all()
    r = df[(df.segment == "dwell") & (df.order == 1) & (df.probe == "disk_y")]
    assert np.allclose(r.amplitude_um_pp, 100.0, rtol=1e-9)  # 2 x 50 um 0-peak
    # text output names the convention, unstable ranges and resonances
    assert main(["track", str(mcap_file), "--slow-roll", "600"]) == 0
    txt = capsys.readouterr().out
    assert "phase lag" in txt and "unstable ranges: none" in txt and "slow-roll" in txt


def test_cli_track_bad_input(tmp_path, capsys):
    assert main(["track", str(tmp_path / "missing.mcap")]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["track", "x.mcap", "--orders", "1,a"])
    assert e.value.code == 2


def test_cli_track_format_option_and_json_file(mcap_file, tmp_path, capsys):
    import shutil

    odd = tmp_path / "run.dat"
    shutil.copy(mcap_file, odd)
    assert main(["track", str(odd), "--no-ramps"]) == 2  # suffix unknown: error, exit 2
    assert "format" in capsys.readouterr().err
    out = tmp_path / "t.json"
    assert main(["track", str(odd), "--format", "mcap", "--no-ramps", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["n_dwells"] == 2 and all(r["segment"] != "ramp" for r in data["rows"])
    assert mcap_file.stat().st_size == odd.stat().st_size  # input untouched
