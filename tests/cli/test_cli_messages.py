"""The CLI under a careless user: messages in the user's words, recovery, outputs, pipes.

Every test runs ``python -m rotorlab ...`` in a subprocess from the repository root (the
``cli`` fixture also fails on any Python traceback) and checks the exit status and the
key words of the message: what was wrong, in the CLI's option names, and what to do.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "analysis" / "models"
RECORDING = ROOT / "recordings" / "sample_runup.mcap"
LAVAL2 = "analysis/models/laval2dof_rigid.toml"  # type = "laval": fast
FE = "analysis/models/f3_two_disk.toml"  # FE rotor model


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def truncated(tmp_path_factory) -> Path:
    """``head -c 1000000 recordings/sample_runup.mcap > t.mcap`` (the cut is inside chunk 2)."""
    p = tmp_path_factory.mktemp("trunc") / "t.mcap"
    p.write_bytes(RECORDING.read_bytes()[:1_000_000])
    return p


# ------------------------------------------------------------------ model path


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_recording_given_as_model_names_file_and_expectation(cli):
    p = cli("campbell", "recordings/sample_runup.mcap", "--rpm", "0:100:50")
    assert p.returncode == 2
    assert "sample_runup.mcap" in p.stderr and "a recording (MCAP)" in p.stderr
    assert "TOML" in p.stderr and "rotorlab ingest" in p.stderr
    assert "codec" not in p.stderr  # no UnicodeDecodeError wording


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_folder_given_as_model(cli):
    p = cli("stability", "analysis/models", "--rpm", "0:100:50")
    assert p.returncode == 2
    assert "is a folder" in p.stderr and "TOML" in p.stderr and "Errno" not in p.stderr


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_stiffness_on_fe_model_says_it_applies_to_laval_models(cli):
    p = cli("stability", FE, "--rpm", "0:100:50", "--stiffness", "linearized")
    assert p.returncode == 2
    assert "--stiffness applies to Laval models" in p.stderr
    assert "unexpected keyword" not in p.stderr and "assemble" not in p.stderr


# ------------------------------------------------------------------ --rpm wording


def test_rpm_list_not_increasing_names_option_and_problem(cli):
    p = cli("stability", LAVAL2, "--rpm", "100,50,200")
    assert p.returncode == 2
    assert "--rpm '100,50,200'" in p.stderr and "50 rpm follows 100 rpm" in p.stderr
    assert "[speeds]" not in p.stderr


@pytest.mark.parametrize("argv", [["--rpm", "-100:1500:10"], ["--rpm=-100:1500:10"]])
def test_negative_rpm_start_gets_a_proper_message(cli, argv):
    p = cli("stability", LAVAL2, *argv)
    assert p.returncode == 2
    assert "expected one argument" not in p.stderr
    assert "START is -100 rpm" in p.stderr and ">= 0 rpm" in p.stderr


# ------------------------------------------------------------------ formats, MATLAB


def test_unknown_suffix_lists_formats_in_cli_words(cli, tmp_path):
    f = tmp_path / "run.xyz"
    f.write_bytes(RECORDING.read_bytes()[:4096])
    p = cli("ingest", f)
    assert p.returncode == 2
    assert "suffix '.xyz'" in p.stderr and "mcap (.mcap), mat (.mat)" in p.stderr
    assert "--format" in p.stderr and "pass format=" not in p.stderr and "{" not in p.stderr
    p = cli("convert", RECORDING, tmp_path / "out.xyz")
    assert p.returncode == 2 and "--to F" in p.stderr


@pytest.mark.slow  # 1 s on a loaded 2-core machine
def test_junk_mat_file_does_not_leak_internal_exception(cli, tmp_path):
    f = tmp_path / "x.mat"
    f.write_bytes(b"x" * 126)  # scipy's header probe raised IndexError on it
    p = cli("ingest", f)
    assert p.returncode == 2
    assert "index out of range" not in p.stderr
    assert "not a MATLAB .mat file" in p.stderr and "126 bytes" in p.stderr


# ------------------------------------------------------------------ extras, pipes, outputs


def test_missing_distributed_names_the_extra(tmp_path):
    # a plain `pip install .` has no `distributed`: hide it from the import system
    code = (
        "import sys; sys.modules['distributed'] = None; "
        "from rotorlab.cli import main; sys.exit(main())"
    )
    p = subprocess.run(
        [sys.executable, "-c", code, "chart", "--dask-scheduler", "tcp://127.0.0.1:9"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "Traceback" not in p.stderr
    assert p.returncode == 2
    assert "'distributed'" in p.stderr and "pip install '.[dask]'" in p.stderr


def test_pyproject_has_a_dask_extra_and_keeps_it_in_test():
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    assert any(d.startswith("dask[distributed]") for d in extras["dask"])
    assert any(d.startswith("dask[distributed]") for d in extras["test"])


@pytest.mark.slow  # 2 s on a loaded 2-core machine
@pytest.mark.parametrize(
    "argv, read",
    [
        (["ingest", "recordings/sample_runup.mcap", "--json"], 0),  # reader gone at once
        (["track", "recordings/sample_runup.mcap", "--json"], 10),  # `| head -c 10`
    ],
)
def test_closed_stdout_exits_quietly_like_unix_tools(argv, read):
    p = subprocess.Popen(
        [sys.executable, "-m", "rotorlab", *argv],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    if read:
        p.stdout.read(read)
    p.stdout.close()
    err = p.stderr.read().decode()
    p.stderr.close()
    code = p.wait(timeout=60)
    assert err == ""  # no "[Errno 32] Broken pipe", no traceback
    assert code == 141  # 128 + SIGPIPE, what a shell reports for `yes | head`


@pytest.mark.slow  # 2 s on a loaded 2-core machine
@pytest.mark.parametrize(
    "argv",
    [
        ["track", "recordings/sample_runup.mcap", "--csv", "{d}/x.csv"],
        ["stability", LAVAL2, "--rpm", "0:100:50", "--csv", "{d}/x.csv"],
        ["campbell", LAVAL2, "--rpm", "0:100:50", "--plot", "{d}/x.png"],
        ["convert", "recordings/sample_runup.mcap", "{d}/x.mcap"],
    ],
)
def test_missing_output_folder_is_refused_not_created(cli, tmp_path, argv):
    d = tmp_path / "nonexistent" / "dir"
    p = cli(*[a.format(d=d) for a in argv])
    assert p.returncode == 2
    assert "does not exist" in p.stderr and "create it first" in p.stderr
    assert not (tmp_path / "nonexistent").exists()


# ------------------------------------------------------------------ units


@pytest.mark.slow  # 4 s on a loaded 2-core machine
def test_track_units_one_system_per_output(cli, resonant_mcap):
    p = cli("track", resonant_mcap, "--json")
    assert p.returncode == 0
    res = json.loads(p.stdout)["resonances"]
    first = res[0]
    m = cli("track", resonant_mcap)
    assert m.returncode == 0
    header = next(ln for ln in m.stdout.splitlines() if ln.lstrip().startswith("speed_rpm"))
    assert "amplitude_m" in header and "_um" not in header
    line = next(ln for ln in m.stdout.splitlines() if ln.startswith("resonance speeds"))
    assert " um " not in line and f"{first['amplitude_m']:.3g} m 0-pk" in line
    u = cli("track", resonant_mcap, "--units", "um-pp")
    assert u.returncode == 0
    header = next(ln for ln in u.stdout.splitlines() if ln.lstrip().startswith("speed_rpm"))
    cols = header.split()
    assert {"amplitude_um_pp", "amplitude_std_um_pp", "nonsync_rms_um"} <= set(cols)
    assert not [c for c in cols if c.endswith("_m")]  # no metre column beside the um ones
    line = next(ln for ln in u.stdout.splitlines() if ln.startswith("resonance speeds"))
    # 1X peak: pk-pk = 2 x 0-peak
    assert f"{first['amplitude_m'] * 2e6:.3g} um pk-pk" in line and " m 0-pk" not in line


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_track_csv_um_pp_converts_every_length_column(cli, tmp_path):
    import numpy as np
    import pandas as pd

    out = tmp_path / "t.csv"
    p = cli("track", "recordings/sample_runup.mcap", "--csv", out, "--units", "um-pp")
    assert p.returncode == 0
    first = out.read_text().splitlines()[0]
    # the first line is the header (no comment line); the units are in the column names
    assert "amplitude_um_pp" in first.split(",") and "phase_convention" in first.split(",")
    df = pd.read_csv(out)
    k = np.where(df["order"] == 0, 1e6, 2e6)
    np.testing.assert_allclose(df["amplitude_std_um_pp"], df["amplitude_std_m"] * k, rtol=1e-12)
    np.testing.assert_allclose(df["nonsync_rms_um"], df["nonsync_rms_m"] * 1e6, rtol=1e-12)


# ------------------------------------------------------------------ --recover


@pytest.mark.slow  # 1 s on a loaded 2-core machine
def test_ingest_recover_reports_what_was_salvaged(cli, truncated):
    before = digest(truncated)
    p = cli("ingest", truncated, "--recover")
    assert p.returncode == 0
    assert "probe disk_y: unit mm, 5000 Hz, 297500 samples" in p.stdout
    assert "salvaged bytes 0-623316 (1 complete chunks" in p.stdout
    assert "no message of /probe/disk_z, /speed, /tacho was complete" in p.stdout
    j = cli("ingest", truncated, "--recover", "--json")
    assert j.returncode == 0
    d = json.loads(j.stdout)
    assert [pr["name"] for pr in d["probes"]] == ["disk_y"]
    assert all(pr["sample_rate_hz"] == 5000.0 and pr["t0_s"] >= 0 for pr in d["probes"])
    assert d["speed_channel"] is None and d["tacho"] is None
    assert digest(truncated) == before  # the input is never modified


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_truncated_file_advice_can_be_followed(cli, truncated):
    for cmd in ("ingest", "track"):
        p = cli(cmd, truncated)
        assert p.returncode == 2 and "--recover" in p.stderr
    # track --recover exists; the salvaged part has no speed reference: it says what to add
    p = cli("track", truncated, "--recover")
    assert p.returncode == 2 and "--tacholess-rpm" in p.stderr
    p = cli("track", truncated, "--recover", "--tacholess-rpm", "100:1500")
    assert p.returncode == 0 and "speed source: tacholess" in p.stdout


def test_convert_recover_writes_the_salvaged_recording(cli, truncated, tmp_path):
    out = tmp_path / "salv.mcap"
    p = cli("convert", truncated, out, "--recover")
    assert p.returncode == 0, p.stderr
    assert "1 probes (disk_y), 297500 samples" in p.stdout and "salvage:" in p.stdout
    q = cli("ingest", out, "--json")  # a complete file now, no --recover needed
    assert q.returncode == 0
    d = json.loads(q.stdout)
    assert [(pr["name"], pr["n_samples"]) for pr in d["probes"]] == [("disk_y", 297500)]


def test_nothing_to_salvage_does_not_suggest_a_mapping(cli, tmp_path):
    f = tmp_path / "short.mcap"
    f.write_bytes(RECORDING.read_bytes()[:3000])
    p = cli("ingest", f, "--recover")
    assert p.returncode == 2
    assert "nothing to salvage" in p.stderr and "--map" not in p.stderr
