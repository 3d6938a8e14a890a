"""``rotorlab correlate``: every bad input is a one-line error naming the option, file and
value (exit 2, no traceback); the verdict and the report come from the CorrelationResult."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from rotorlab.cli import main

ROOT = Path(__file__).resolve().parents[2]
REC = ROOT / "recordings" / "sample_runup.mcap"
MODEL = ROOT / "analysis" / "models" / "laval2dof_aniso.toml"


def _factory():
    path = ROOT / "tests" / "report" / "conftest.py"
    spec = importlib.util.spec_from_file_location("report_factory", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build_result


def _err(capsys, argv) -> str:
    """Run the CLI expecting a usage/input error; return stderr (one line, no traceback)."""
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    return err


def test_missing_files_named(capsys, tmp_path):
    rep = str(tmp_path / "rep")
    err = _err(
        capsys, ["correlate", "--recording", "nope.mcap", "--model", str(MODEL), "--report", rep]
    )
    assert "nope.mcap [--recording]: no such file or folder" in err
    err = _err(
        capsys, ["correlate", "--recording", str(REC), "--model", "nope.toml", "--report", rep]
    )
    assert "nope.toml [--model]" in err
    err = _err(
        capsys, ["correlate", "--test-log", "tl.toml", "--model", str(MODEL), "--report", rep]
    )
    assert "tl.toml [--test-log]" in err
    assert not (tmp_path / "rep").exists()  # nothing written on bad input


def test_report_parent_must_exist(capsys, tmp_path):
    rep = tmp_path / "a" / "b"
    err = _err(
        capsys, ["correlate", "--recording", str(REC), "--model", str(MODEL), "--report", str(rep)]
    )
    assert f"{rep} [--report]: parent folder {tmp_path / 'a'} does not exist" in err
    (tmp_path / "f").write_text("")
    err = _err(
        capsys,
        [
            "correlate",
            "--recording",
            str(REC),
            "--model",
            str(MODEL),
            "--report",
            str(tmp_path / "f"),
        ],
    )
    assert "[--report]: exists and is not a folder" in err


@pytest.mark.parametrize(
    "extra, expected",
    [
        (["--operating-range", "1300:1100"], "--operating-range '1300:1100': need 0 <= LO < HI"),
        (["--operating-range", "fast"], "--operating-range 'fast': expected LO:HI in rpm"),
        (["--slow-roll", "-5"], "--slow-roll '-5': the speed must be > 0 rpm"),
        (["--update", "a.b,a.b"], "--update 'a.b,a.b': key(s) given twice: a.b"),
        (["--update", ","], "--update ',': expected a comma list of model key paths"),
        (["--rrd", "view.txt"], "view.txt [--rrd]: expected a file name ending in .rrd"),
    ],
)
def test_bad_option_values(capsys, tmp_path, extra, expected):
    argv = ["correlate", "--recording", str(REC), "--model", str(MODEL)]
    err = _err(capsys, argv + ["--report", str(tmp_path / "r"), *extra])
    assert expected in err


def test_option_combinations(capsys, tmp_path):
    tl = tmp_path / "tl.toml"
    tl.write_text("")
    base = ["correlate", "--model", str(MODEL), "--report", str(tmp_path / "r")]
    err = _err(capsys, [*base, "--test-log", str(tl), "--map", str(tl)])
    assert "[--map]: --map applies to --recording only" in err
    err = _err(capsys, [*base, "--test-log", str(tl), "--slow-roll", "100"])
    assert "[--slow-roll]: --slow-roll needs a --recording" in err
    err = _err(capsys, [*base, "--test-log", str(tl), "--recording", str(REC)])
    assert "not allowed with argument" in err
    err = _err(capsys, base)
    assert "one of the arguments --recording --test-log is required" in err


def test_verdict_and_report_from_the_result(capsys, tmp_path, monkeypatch):
    """The CLI passes its options to correlate() and prints the result's verdict."""
    import rotorlab.correlate as corr_pkg

    result = _factory()()
    seen = {}

    def fake_correlate(**kw):
        seen.update(kw)
        kw["progress"]("tracking")
        return result

    monkeypatch.setattr(corr_pkg, "correlate", fake_correlate, raising=False)
    rep = tmp_path / "rep"
    rc = main(
        [
            "correlate",
            "--recording",
            str(REC),
            "--model",
            str(MODEL),
            "--report",
            str(rep),
            "--operating-range",
            "1100:1300",
            "--slow-roll",
            "100",
            "--update",
            "bearings.k_y_N_per_m,damping.external_N_s_per_m",
            "--quiet",
        ]
    )
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert seen["recording"] == str(REC) and seen["model"] == str(MODEL)
    assert seen["operating_range_rpm"] == (1100.0, 1300.0) and seen["slow_roll_rpm"] == 100.0
    assert seen["update"] == ["bearings.k_y_N_per_m", "damping.external_N_s_per_m"]
    assert err == ""  # --quiet: nothing on stderr
    lines = out.splitlines()
    assert (
        "resonance 1X disk_y: measured 621.4 rpm vs predicted 600.2 rpm, error +21.2 rpm (+3.53 %)"
        in lines
    )
    assert any(
        line.startswith("FAIL: measured peak amplitude not above predicted") for line in lines
    )
    assert f"report: {rep / 'report.html'}" in lines
    assert f"updated model: {rep / 'updated_model.toml'}" in lines
    meta = json.loads((rep / "metrics.json").read_text())
    assert meta["speed_scale"]["factor"] == result.speed_scale.factor


def test_rrd_option_calls_the_rerun_view_and_links_it(capsys, tmp_path, monkeypatch):
    import rotorlab.correlate as corr_pkg
    import rotorlab.viz as viz

    result = _factory()(with_update=False)
    calls = {}

    def fake_view(**kw):
        calls.update(kw)
        Path(kw["save"]).write_bytes(b"RRF2")
        return Path(kw["save"])

    monkeypatch.setattr(corr_pkg, "correlate", lambda **kw: result, raising=False)
    monkeypatch.setattr(viz, "rerun_view", fake_view, raising=False)
    rep, rrd = tmp_path / "rep", tmp_path / "view.rrd"
    argv = ["correlate", "--recording", str(REC), "--model", str(MODEL), "--report", str(rep)]
    rc = main([*argv, "--rrd", str(rrd), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0
    assert calls["correlation"] is result and calls["recording"] == str(REC)
    assert Path(calls["save"]) == rrd
    assert f"rerun: {rrd}" in out.splitlines()
    meta = json.loads((rep / "metrics.json").read_text())
    assert meta["files"]["rrd"] == "../view.rrd"  # relative to the report folder
    assert 'href="../view.rrd"' in (rep / "report.html").read_text()


def test_engine_input_errors_are_one_line(capsys, tmp_path):
    """Errors the correlation itself raises (update keys, test-log content) reach the user
    as one line naming the file and key, and nothing is written."""
    tl = ROOT / "analysis" / "testlogs" / "thesis_aniso.toml"
    rep = tmp_path / "rep"
    base = ["correlate", "--model", str(MODEL), "--report", str(rep), "--quiet"]
    err = _err(capsys, [*base, "--test-log", str(tl), "--update", "bearings.k_q_N_per_m"])
    assert f"{MODEL.relative_to(ROOT)}" in err or str(MODEL) in err
    assert "[bearings.k_q_N_per_m]: not a key of this model file" in err
    assert len(err.strip().splitlines()) == 1
    err = _err(capsys, [*base, "--test-log", str(tl), "--update", "name"])
    assert "[name]: the value at 'name' is not a number" in err
    bad = tmp_path / "bad.toml"
    bad.write_text("[[unstable]]\nlo_rpm = 700\nhi_rpm = 600\n")
    err = _err(capsys, [*base, "--test-log", str(bad)])
    assert f"{bad} [unstable]: unknown key 'unstable'" in err
    assert not rep.exists()
