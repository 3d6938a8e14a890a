"""write_report on a hand-built CorrelationResult: the HTML tables, embedded figures and
metrics.json carry the result's numbers (read back with html.parser and json)."""

from __future__ import annotations

import base64
import json
import math

import pytest

from rotorlab import __version__
from rotorlab.report import METRICS_SCHEMA, METRICS_SCHEMA_VERSION, ReportError, write_report


@pytest.fixture(scope="module")
def written(tmp_path_factory, make_result, parse_html):
    result = make_result()
    d = tmp_path_factory.mktemp("rep") / "report"
    path = write_report(result, d)
    return result, d, path, parse_html(path)


def _col(parser, table, header):
    i = parser.headers[table].index(header)
    return [row[i] for row in parser.tables[table]]


@pytest.mark.slow  # 7 s on a loaded 2-core machine
def test_files_written_and_no_temporaries(written):
    result, d, path, _ = written
    assert path == d / "report.html"
    names = sorted(p.name for p in d.iterdir())
    assert not [n for n in names if n.startswith(".")], names  # atomic writes left nothing
    for n in ("report.html", "metrics.json", "updated_model.toml", "ranges.png", "update.png"):
        assert n in names
    assert (d / "updated_model.toml").read_text() == result.update.updated_model_toml


@pytest.mark.slow  # 4 s on a loaded 2-core machine
def test_figures_embedded_equal_the_png_files(written):
    _, d, _, html = written
    meta = json.loads((d / "metrics.json").read_text())
    assert meta["files"]["figures"], "no figures listed"
    assert len(html.images) == len(meta["files"]["figures"])
    for src, name in zip(html.images, meta["files"]["figures"], strict=True):
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]) == (d / name).read_bytes()
    # self-contained: no external resource anywhere in the page
    page = (d / "report.html").read_text()
    assert "http://" not in page and "https://" not in page
    # one Bode figure per probe and order (2 probes x 1X/2X) and a polar per probe
    figs = meta["files"]["figures"]
    for name in ("bode_disk_y_1X.png", "bode_disk_z_2X.png", "polar_disk_z_1X.png", "campbell.png"):
        assert name in figs


def test_resonance_table_numbers(written):
    result, _, _, html = written
    rows = html.tables["resonance-pairs"]
    assert len(rows) == len(result.resonance_pairs)
    errs = _col(html, "resonance-pairs", "error measured − predicted [rpm]")
    pcts = _col(html, "resonance-pairs", "error [%]")
    peaks = _col(html, "resonance-pairs", "measured peak [µm pk-pk]")
    for pair, (etext, evalue), (_, pvalue), (_, avalue) in zip(
        result.resonance_pairs, errs, pcts, peaks, strict=True
    ):
        if pair.status == "paired":
            assert float(evalue) == pytest.approx(pair.error_rpm, rel=1e-12)
            assert float(pvalue) == pytest.approx(pair.error_pct, rel=1e-12)
            # shown rounded to 0.1 rpm with its sign
            assert etext == f"{pair.error_rpm:+.1f}"
        else:
            assert evalue is None and etext == "—"
        if pair.measured is not None:  # µm pk-pk = 2 x 0-pk metres x 1e6
            assert float(avalue) == pytest.approx(2e6 * pair.measured.amplitude_m, rel=1e-12)
    status = [r[0][0] for r in rows]
    assert status == ["paired", "measured only", "predicted only"]
    # the undamped model peak is shown as unbounded, not as a number
    pred_peak = _col(html, "resonance-pairs", "predicted peak [µm pk-pk]")
    assert pred_peak[2] == ("∞ (undamped)", None)


def test_range_table_and_verdict(written):
    result, _, _, html = written
    jac = _col(html, "range-pairs", "Jaccard [-]")
    dlo = _col(html, "range-pairs", "Δ lo [rpm]")
    assert float(jac[0][1]) == pytest.approx(result.range_pairs[0].jaccard)
    assert float(dlo[0][1]) == pytest.approx(result.range_pairs[0].lo_error_rpm)
    assert jac[1] == ("—", None)
    assert "(grid end)" in html.tables["range-pairs"][1][1][0]
    verdict = html.lists["verdict"] if "verdict" in html.lists else html.lists[""]
    text = "\n".join(verdict)
    assert "FINDING: measured unstable range 1400.0-1500.0 rpm has no predicted counterpart" in text
    assert "error +21.2 rpm (+3.53 %)" in text


def test_other_tables(written):
    result, _, _, html = written
    frac = _col(html, "curve-metrics", "FRAC [-]")
    assert [float(v) for _, v in frac] == [c.frac for c in result.curve_metrics]
    assert _col(html, "curve-metrics", "phase RMS [deg]")[1] == ("—", None)
    u = result.unbalance_fit[0]
    (mag,) = _col(html, "unbalance-fit", "fitted [kg m]")
    (ratio,) = _col(html, "unbalance-fit", "fitted / model [-]")
    assert float(mag[1]) == u.magnitude_kg_m
    assert float(ratio[1]) == pytest.approx(u.magnitude_kg_m / u.model_magnitude_kg_m)
    (fac,) = _col(html, "speed-scale", "factor [-]")
    assert float(fac[1]) == result.speed_scale.factor
    res = [r[1][0] for r in html.tables["rules"]]
    assert res == ["PASS", "FAIL", "n/a (no evidence)"]
    fin = _col(html, "update-parameters", "final")
    assert [float(v) for _, v in fin] == [p.final for p in result.update.parameters]
    after = _col(html, "update-metrics", "after")
    assert [float(v) for _, v in after] == list(result.update.after.values())
    assert [t for t, _ in _col(html, "update-parameters", "at bound")] == ["no", "YES"]
    warnings = html.lists["warnings"]
    assert warnings == result.warnings + result.update.warnings


def test_inputs_hashes_and_version(written):
    result, _, _, html = written
    rows = html.tables["inputs"]
    shas = {r[0][0]: r[2][0] for r in rows}
    assert shas["recording"] == result.inputs["recording"]["sha256"]
    assert shas["model"] == result.inputs["model"]["sha256"]
    assert f"rotorlab {__version__}" in written[2].read_text(encoding="utf-8")
    assert "rig.mcap" in html.title and "laval" in html.title


def test_metrics_json_is_result_to_dict_with_schema(written):
    result, d, _, _ = written
    meta = json.loads((d / "metrics.json").read_text())
    assert meta["schema"] == METRICS_SCHEMA and meta["schema_version"] == METRICS_SCHEMA_VERSION
    assert meta["rotorlab_version"] == __version__
    body = {
        k: v
        for k, v in meta.items()
        if k not in ("schema", "schema_version", "rotorlab_version", "units", "files")
    }
    assert body == json.loads(json.dumps(result.to_dict()))
    p0 = meta["resonance_pairs"][0]
    # the error is measured - predicted, in rpm and relative to predicted
    m, q = p0["measured"]["speed_rpm"], p0["predicted"]["speed_rpm"]
    assert p0["error_rpm"] == pytest.approx(result.resonance_pairs[0].error_rpm)
    assert math.isclose(m - q, 21.2, abs_tol=1e-9)
    assert meta["resonance_pairs"][1]["error_rpm"] is None  # NaN -> null, strict JSON


@pytest.mark.slow  # 3 s on a loaded 2-core machine
def test_missing_parent_is_refused_and_dir_is_created(tmp_path, make_result, parse_html):
    result = make_result(with_update=False)
    with pytest.raises(ReportError, match="parent folder .*does not exist"):
        write_report(result, tmp_path / "no" / "such" / "report")
    assert not (tmp_path / "no").exists()
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ReportError, match="not a folder"):
        write_report(result, tmp_path / "afile")
    out = write_report(result, tmp_path / "new")
    assert out.is_file()
    assert not (tmp_path / "new" / "updated_model.toml").exists()
    html = parse_html(out)
    assert html.ids["update-parameters"] == "p"  # the empty section says why
    assert (
        "update.png"
        not in json.loads((tmp_path / "new" / "metrics.json").read_text())["files"]["figures"]
    )


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_test_log_report_has_no_measured_curves(tmp_path, make_result, parse_html):
    result = make_result(kind="testlog", with_update=False)
    out = write_report(result, tmp_path / "tl")
    html = parse_html(out)
    page = out.read_text()
    assert "test log speed [rpm]" in html.headers["resonance-pairs"]
    # curve metrics of a test log: stated empty, never silently missing
    assert html.ids["curve-metrics"] == "p" or html.tables["curve-metrics"]
    assert "test log of observed features" in page
    meta = json.loads((tmp_path / "tl" / "metrics.json").read_text())
    assert meta["measured_kind"] == "testlog" and meta["n_rows"]["measured"] == 0
    assert "bode_disk_y_1X.png" in meta["files"]["figures"]  # the prediction is still drawn
