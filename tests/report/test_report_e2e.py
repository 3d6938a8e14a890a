"""End to end: the README command (sample run-up vs its bundled model) through the real
correlate(); metrics.json and report.html are read back and their numbers recomputed
independently from the file's own raw values."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from rotorlab.cli import main

ROOT = Path(__file__).resolve().parents[2]
REC = ROOT / "recordings" / "sample_runup.mcap"
MODEL = ROOT / "analysis" / "models" / "laval2dof_aniso.toml"

pytestmark = pytest.mark.slow  # one real correlation + report: about 5 s idle, 12 s loaded


@pytest.fixture(scope="module")
def readme_run(tmp_path_factory, parse_html):
    rep = tmp_path_factory.mktemp("e2e") / "report"
    argv = ["correlate", "--recording", str(REC), "--model", str(MODEL), "--report", str(rep)]
    rc = main([*argv, "--quiet"])
    assert rc == 0
    meta = json.loads((rep / "metrics.json").read_text())
    return rep, meta, parse_html(rep / "report.html")


def test_pair_errors_recomputed_from_the_raw_speeds(readme_run):
    _, meta, html = readme_run
    pairs = meta["resonance_pairs"]
    assert pairs, "the sample run-up has resonances (measured 1X peaks near 600 and 1000 rpm)"
    for p in pairs:
        if p["status"] != "paired":
            assert p["error_rpm"] is None
            continue
        m, q = p["measured"]["speed_rpm"], p["predicted"]["speed_rpm"]
        assert p["error_rpm"] == pytest.approx(m - q, abs=1e-9)
        assert p["error_pct"] == pytest.approx(100.0 * (m - q) / q, rel=1e-9)
        assert p["measured"]["order"] == p["predicted"]["order"]
    # the HTML shows the same pairs, in the same order, with the same full-precision values
    rows = html.tables["resonance-pairs"]
    assert len(rows) == len(pairs)
    i = html.headers["resonance-pairs"].index("error measured − predicted [rpm]")
    for row, p in zip(rows, pairs, strict=True):
        v = row[i][1]
        assert (v is None) == (p["error_rpm"] is None)
        if v is not None:
            assert float(v) == pytest.approx(p["error_rpm"], rel=1e-12)


def test_range_pairs_jaccard_recomputed(readme_run):
    _, meta, html = readme_run
    for p in meta["range_pairs"]:
        if p["status"] != "paired":
            continue
        m, q = p["measured"], p["predicted"]
        inter = max(0.0, min(m["hi_rpm"], q["hi_rpm"]) - max(m["lo_rpm"], q["lo_rpm"]))
        union = max(m["hi_rpm"], q["hi_rpm"]) - min(m["lo_rpm"], q["lo_rpm"])
        assert p["jaccard"] == pytest.approx(inter / union, abs=1e-9)
        assert p["lo_error_rpm"] == pytest.approx(m["lo_rpm"] - q["lo_rpm"], abs=1e-9)
    assert len(html.tables.get("range-pairs", [])) == len(meta["range_pairs"])


def test_files_and_figures(readme_run):
    rep, meta, html = readme_run
    assert meta["schema"] == "rotorlab.correlation-metrics"
    assert meta["measured_kind"] == "recording"
    for name in meta["files"]["figures"]:
        assert (rep / name).stat().st_size > 10_000, name
    assert {"bode_disk_y_1X.png", "bode_disk_z_2X.png", "campbell.png"} <= set(
        meta["files"]["figures"]
    )
    assert len(html.images) == len(meta["files"]["figures"])
    sha = {r[0][0]: r[2][0] for r in html.tables["inputs"]}
    import hashlib

    assert sha["recording"] == hashlib.sha256(REC.read_bytes()).hexdigest()
    assert sha["model"] == hashlib.sha256(MODEL.read_bytes()).hexdigest()
    for r in meta["rules"]:
        assert r["passed"] in (True, False, None) and r["evidence"]
    for c in meta["curve_metrics"]:
        assert 0.0 <= c["frac"] <= 1.0 + 1e-12 or c["frac"] is None
        assert c["log_amplitude_rms"] is None or math.isfinite(c["log_amplitude_rms"])
