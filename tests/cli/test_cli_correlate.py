"""``rotorlab correlate``: every bad input is a one-line error naming the option, file and
value (exit 2, no traceback); the verdict and the report come from the CorrelationResult."""

from __future__ import annotations

import importlib.util
import json
import math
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


@pytest.mark.slow  # 7 s on a loaded 2-core machine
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


@pytest.mark.slow  # 7 s on a loaded 2-core machine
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


@pytest.mark.slow  # 31 s on a loaded 2-core machine
def test_campaign_reports_summary_and_exit_code(capsys, tmp_path, monkeypatch):
    """A campaign folder: one report folder per recording, the summary table (Parquet here),
    exit 1 because one recording is not readable; the correlation itself is the factory's
    result (the engine is tested in tests/correlate/test_campaign.py)."""
    import pandas as pd

    import rotorlab.correlate.core as core

    result = _factory()(with_update=False)
    seen = []

    def fake_correlate(**kw):
        seen.append(kw)
        if Path(kw["recording"]).read_bytes()[:4] != REC.read_bytes()[:4]:
            raise core.CorrelationInputError("not an MCAP file", path=kw["recording"])
        return result

    monkeypatch.setattr(core, "correlate", fake_correlate)
    camp = tmp_path / "camp"
    camp.mkdir()
    for name in ("run1.mcap", "run2.mcap"):
        (camp / name).write_bytes(REC.read_bytes())
    (camp / "bad.mcap").write_bytes(b"junk")
    rep, summary = tmp_path / "rep", tmp_path / "s.parquet"
    argv = ["correlate", "--recording", str(camp), "--model", str(MODEL), "--report", str(rep)]
    rc = main([*argv, "--summary", str(summary), "--slow-roll", "100", "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 1, err
    assert "2 of 3 recordings correlated (serial)" in out and "bad.mcap" in err
    assert {kw["slow_roll_rpm"] for kw in seen} == {100.0}
    table = pd.read_parquet(summary)
    assert list(table.status) == ["error", "ok", "ok"]
    e = [q.error_rpm for q in result.resonance_pairs if q.status == "paired"]
    assert e and table.resonance_rms_error_rpm[1] == pytest.approx(
        math.sqrt(sum(x * x for x in e) / len(e))
    )
    for name in ("run1", "run2"):
        assert (rep / name / "report.html").is_file() and (rep / name / "metrics.json").is_file()
    # two recordings listed after one --recording, default summary in the report folder
    rc = main(
        [
            "correlate",
            "--recording",
            str(camp / "run1.mcap"),
            str(camp / "run2.mcap"),
            "--model",
            str(MODEL),
            "--report",
            str(tmp_path / "rep2"),
            "--quiet",
        ]
    )
    assert rc == 0 and "2 of 2 recordings correlated" in capsys.readouterr().out
    assert len(pd.read_csv(tmp_path / "rep2" / "summary.csv")) == 2


def test_campaign_options_refused_where_they_do_not_apply(capsys, tmp_path):
    rep = str(tmp_path / "rep")
    one = ["correlate", "--recording", str(REC), "--model", str(MODEL), "--report", rep]
    err = _err(capsys, [*one, "--summary", str(tmp_path / "s.csv")])
    assert "[--summary]: --summary, --jobs and --scheduler apply to campaigns" in err
    err = _err(capsys, [*one, "--jobs", "2"])
    assert "[--jobs]" in err
    two = [*one, "--recording", str(REC.parent / "thesis_rig_rigid.mcap")]
    err = _err(capsys, [*two, "--rrd", str(tmp_path / "v.rrd")])
    assert "[--rrd]: --rrd writes one recording's Rerun view" in err
    err = _err(capsys, [*two, "--summary", str(tmp_path / "s.xlsx")])
    assert "s.xlsx [--summary]: expected a .csv or .parquet file name" in err
    err = _err(capsys, [*two, "--jobs", "0"])
    assert "--jobs 0: expected 1 or more" in err
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "x.txt").write_text("")
    err = _err(
        capsys, ["correlate", "--recording", str(empty), "--model", str(MODEL), "--report", rep]
    )
    assert "campaign folder holds no recording" in err
    assert not Path(rep).exists()
