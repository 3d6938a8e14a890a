"""Correlation campaigns: many recordings against one model, one summary row per recording,
reports in DIR/<name>/, errors kept as rows, the same table on every executor."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rotorlab
from rotorlab.correlate.campaign import (
    SUMMARY_COLUMNS,
    correlate_many,
    report_names,
)
from rotorlab.correlate.metrics import common_rows

ROOT = Path(__file__).resolve().parents[2]
REC = ROOT / "recordings" / "sample_runup.mcap"
MODEL = ROOT / "analysis" / "models" / "laval2dof_aniso.toml"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    shutil.copy(REC, d / "run_a.mcap")
    (d / "broken.mcap").write_bytes(b"not an mcap file at all")
    (d / "notes.txt").write_text("ignored: not a recording")
    return d


@pytest.fixture(scope="module")
def serial(folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("reports") / "rep"
    return correlate_many([folder], model=MODEL, report_dir=out), out


@pytest.fixture(scope="module")
def single():
    return rotorlab.correlate(recording=REC, model=MODEL)


@pytest.mark.slow  # 12 s on a loaded 2-core machine
def test_rows_errors_and_reports(serial, folder):
    res, out = serial
    table = res.to_dataframe()
    assert list(table.columns) == list(SUMMARY_COLUMNS)
    assert [Path(p).name for p in table.recording] == ["broken.mcap", "run_a.mcap"]
    bad, ok = table.iloc[0], table.iloc[1]
    # the error row names the file and what was expected; the campaign went on
    assert bad.status == "error" and "broken.mcap" in bad.error and "MCAP" in bad.error
    assert pd.isna(bad.report) and pd.isna(bad.n_resonance_pairs) and res.n_failed == 1
    assert ok.status == "ok" and ok.error == ""
    report = out / "run_a" / "report.html"
    assert ok.report == str(report) and report.is_file()
    assert not (out / "broken").exists()  # no report for a recording that failed
    meta = json.loads((out / "run_a" / "metrics.json").read_text())
    assert meta["summary"] == res.items[1].metrics["summary"]
    assert table.n_resonance_pairs.dtype == "Int64"  # counts stay integers beside errors


@pytest.mark.slow  # 5 s on a loaded 2-core machine
def test_row_is_the_single_correlation(serial, single):
    """The campaign row holds what correlating the recording alone finds, pooled over
    probes as documented (independent recomputation of the pooled curve metrics from the
    order tracks, not from the per-probe metrics)."""
    row = serial[0].to_dataframe().iloc[1]
    s = single.summary
    assert row.n_resonance_pairs == s["n_resonance_pairs"] == 2
    assert row.resonance_rms_error_rpm == s["resonance_rms_error_rpm"]
    assert row.speed_scale_factor == single.speed_scale.factor
    ranges = "; ".join(f"{r.lo_rpm:.1f}-{r.hi_rpm:.1f}" for r in single.predicted_ranges)
    assert row.predicted_unstable_ranges_rpm == ranges  # three predicted ranges
    assert row.predicted_unstable_ranges_rpm.count(";") == 2
    assert "disk_z 1X 957.9" in row.measured_resonances_rpm
    assert row.rules_failed == sum(r.passed is False for r in single.rules)
    (u,) = single.unbalance_fit
    assert (row.unbalance_kg_m, row.unbalance_angle_deg) == (u.magnitude_kg_m, u.angle_deg)
    for m in (1, 2):
        la, dphi = [], []
        for probe in ("disk_y", "disk_z"):
            _s, am, xm, xp = common_rows(single.measured, single.predicted, probe, m)
            la.append(np.log10(am / np.abs(xp)))
            dphi.append(np.degrees(np.angle(xp / xm)))
        la, dphi = np.concatenate(la), np.concatenate(dphi)
        # pooled RMS over every point of both probes: equal to rounding (1e-12 relative)
        assert row[f"log_amplitude_rms_{m}x"] == pytest.approx(np.sqrt(np.mean(la**2)), rel=1e-12)
        assert row[f"phase_rms_{m}x_deg"] == pytest.approx(np.sqrt(np.mean(dphi**2)), rel=1e-12)
        assert 0.0 < row[f"frac_{m}x"] <= 1.0
    assert row.frac_1x > 0.9  # the 1X shapes agree (fitted unbalance), 2X much less


@pytest.mark.slow
def test_pool_and_dask_give_the_serial_table(folder, serial, tmp_path):
    """A 2-process pool and a 2-worker Dask client (threads: two reports drawn at once in
    one process) give the serial table exactly, reports included."""
    import distributed

    from rotorlab.parallel import get_executor

    ref, _out = serial
    ref_t = ref.to_dataframe().drop(columns="report")
    shutil.copy(REC, folder / "run_b.mcap")  # a second good recording: both workers busy
    try:
        with get_executor(workers=2) as ex:
            pool = correlate_many([folder], model=MODEL, report_dir=tmp_path / "p", executor=ex)
        with distributed.Client(
            processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None
        ) as client:
            dask = correlate_many(
                [folder],
                model=MODEL,
                report_dir=tmp_path / "d",
                executor=get_executor(dask_client=client),
            )
    finally:
        (folder / "run_b.mcap").unlink()
    assert (pool.executor, dask.executor) == ("process", "dask")
    for res, sub in ((pool, "p"), (dask, "d")):
        t = res.to_dataframe()
        pd.testing.assert_frame_equal(t.iloc[:2].drop(columns="report"), ref_t)
        b = t.iloc[2].drop(["recording", "report"])
        a = t.iloc[1].drop(["recording", "report"])
        pd.testing.assert_series_equal(b, a, check_names=False)  # same data, same row
        assert res.items[1].metrics["summary"] == ref.items[1].metrics["summary"]
        for name in ("run_a", "run_b"):
            assert (tmp_path / sub / name / "report.html").is_file()


@pytest.mark.slow  # shares a module fixture: one real correlation of a rig recording (~4-6 s)
def test_summary_as_csv_and_parquet(serial, tmp_path):
    res = serial[0]
    table = res.to_dataframe()
    back = pd.read_parquet(res.write_summary(tmp_path / "s.parquet"))
    pd.testing.assert_frame_equal(back, table)
    csv = pd.read_csv(res.write_summary(tmp_path / "s.csv"))
    assert list(csv.status) == ["error", "ok"]
    assert csv.resonance_rms_error_rpm[1] == pytest.approx(table.resonance_rms_error_rpm[1])
    with pytest.raises(ValueError, match=r"\.csv or \.parquet"):
        res.write_summary(tmp_path / "s.xlsx")
    d = res.to_dict()
    json.dumps(d, allow_nan=False)  # NaN became null
    assert d["items"][0]["error"] and d["items"][1]["row"]["status"] == "ok"


def test_report_names_unique():
    assert report_names(["a/run.mcap", "b/run.mcap", "c/x.mat", "dwells"]) == [
        "a_run",
        "b_run",
        "x",
        "dwells",
    ]
    assert report_names(["a/run.mcap", "a/run.mat"]) == ["a_run", "a_run-2"]


def test_bad_campaign_inputs(tmp_path):
    from rotorlab.correlate import CorrelationInputError
    from rotorlab.errors import RotorlabError

    with pytest.raises(FileNotFoundError, match="no such file or folder"):
        correlate_many([tmp_path / "nope.mcap"], model=MODEL)
    with pytest.raises(CorrelationInputError, match="not \\['test_log'\\]"):
        correlate_many([REC], model=MODEL, test_log="x.toml")
    with pytest.raises(FileNotFoundError, match="parent folder"):
        correlate_many([REC], model=MODEL, report_dir=tmp_path / "a" / "b")
    # a bad update key fails once, before any recording is correlated
    with pytest.raises(RotorlabError, match="bearings.k_q_N_per_m"):
        correlate_many([REC], model=MODEL, update="bearings.k_q_N_per_m")
    bad = tmp_path / "bad.toml"
    bad.write_text("[shaft\n")
    with pytest.raises(RotorlabError, match="bad.toml"):
        correlate_many([REC], model=bad)
