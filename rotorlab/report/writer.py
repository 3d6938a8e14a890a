"""Write a correlation report folder: report.html, metrics.json, figures, updated model.

Every file is written atomically (temporary file in the folder, then rename), so an
interrupted run leaves the previous report intact. The HTML is self-contained: CSS
inline, figures embedded as base64 PNGs (the same PNGs are also written next to it).
"""

from __future__ import annotations

import base64
import io
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rotorlab.errors import RotorlabError

#: Identifies metrics.json files written by rotorlab (documented in docs/report.md).
METRICS_SCHEMA = "rotorlab.correlation-metrics"
#: Bumped on any incompatible change of the metrics.json layout.
METRICS_SCHEMA_VERSION = 1
#: Resolution of the figure PNGs [dots per inch].
FIGURE_DPI = 110


class ReportError(RotorlabError):
    """The report cannot be written where asked (missing parent folder, file in the way)."""


def prepare_directory(directory: str | Path) -> Path:
    """Create ``directory`` (not its parents); refuse a missing parent or a file in the way.

    Raises
    ------
    ReportError
        When the parent folder does not exist or ``directory`` is an existing file.
    """
    d = Path(directory)
    parent = d.absolute().parent
    if not parent.is_dir():
        raise ReportError(
            f"parent folder {parent} does not exist (rotorlab creates only the report "
            "folder itself, not its parents)",
            path=d,
            key="--report",
        )
    if d.exists() and not d.is_dir():
        raise ReportError("exists and is not a folder", path=d, key="--report")
    d.mkdir(exist_ok=True)
    return d


def _write_bytes(path: Path, data: bytes) -> None:
    from rotorlab.fileutil import atomic_write

    with atomic_write(path, "wb") as f:
        f.write(data)


def _write_text(path: Path, text: str) -> None:
    from rotorlab.fileutil import atomic_write

    with atomic_write(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def metrics_dict(result: Any, *, files: dict[str, Any] | None = None) -> dict[str, Any]:
    """What metrics.json holds: schema header, then ``result.to_dict()``.

    Parameters
    ----------
    result
        A :class:`rotorlab.correlate.result.CorrelationResult`.
    files
        Names of the files written next to metrics.json (``figures``, ``report``, ...).
    """
    from rotorlab import __version__
    from rotorlab.jsonable import to_jsonable

    head = {
        "schema": METRICS_SCHEMA,
        "schema_version": METRICS_SCHEMA_VERSION,
        "rotorlab_version": __version__,
        "units": {
            "speed": "rpm",
            "amplitude": "m 0-to-peak",
            "phase": "deg phase lag (keyphasor mark to positive peak)",
            "growth": "1/s",
            "unbalance": "kg m",
        },
        "files": to_jsonable(files or {}),
    }
    body = to_jsonable(result.to_dict())
    clash = set(head) & set(body)
    if clash:
        raise ValueError(f"CorrelationResult.to_dict() uses reserved metrics.json keys {clash}")
    return {**head, **body}


def _render_figures(result: Any, directory: Path, progress: Callable[[str], None] | None):
    from rotorlab.viz.correlation_plots import correlation_figures

    out = []
    for spec in correlation_figures(result):
        if progress:
            progress(f"figure {spec.name}")
        buf = io.BytesIO()
        spec.figure.savefig(buf, format="png", dpi=FIGURE_DPI)
        data = buf.getvalue()
        _write_bytes(directory / spec.name, data)
        out.append(
            {
                "name": spec.name,
                "stem": spec.name.rsplit(".", 1)[0],
                "title": spec.title,
                "caption": spec.caption,
                "b64": base64.b64encode(data).decode("ascii"),
            }
        )
    return out


def _inputs_rows(result: Any) -> list[dict[str, str]]:
    rows = []
    for role, info in (result.inputs or {}).items():
        if not isinstance(info, dict):
            continue
        detail = ", ".join(
            f"{k} {v}" for k, v in info.items() if k not in ("path", "sha256") and v is not None
        )
        rows.append(
            {
                "role": role.replace("_", " "),
                "path": str(info.get("path", "")),
                "sha256": str(info.get("sha256", "")),
                "detail": detail,
            }
        )
    return rows


def _option_rows(result: Any) -> list[tuple[str, str]]:
    rows = []
    for k, v in (result.options or {}).items():
        text = json.dumps(v, default=str) if not isinstance(v, str) else v
        rows.append((str(k), text if len(text) < 400 else text[:400] + " …"))
    return rows


def render_html(
    result: Any,
    *,
    figures: list[dict[str, Any]],
    update_file: str | None = None,
    rrd: str | None = None,
) -> str:
    """The report page as text (jinja2 template ``templates/report.html``)."""
    import jinja2

    from rotorlab import __version__
    from rotorlab.ordertrack import PHASE_CONVENTION
    from rotorlab.report import tables as tb

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("rotorlab.report", "templates"),
        autoescape=jinja2.select_autoescape(["html"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=False,
    )
    params, metrics = tb.update_tables(result)
    tables = {
        "rules": tb.rules_table(result),
        "resonances": tb.resonance_table(result),
        "ranges": tb.range_table(result),
        "margins": tb.margins_table(result),
        "curves": tb.curve_table(result),
        "unbalance": tb.unbalance_table(result),
        "speed_scale": tb.speed_scale_table(result),
        "update_parameters": params,
        "update_metrics": metrics,
    }
    verdict = []
    for line in tb.verdict_lines(result):
        css = "finding" if line.startswith("FINDING") else "fail" if line.startswith("FAIL") else ""
        verdict.append({"text": line, "css": css})
    inputs = result.inputs or {}
    model = inputs.get("model", {}) if isinstance(inputs.get("model"), dict) else {}
    meas = inputs.get("recording") or inputs.get("test_log") or {}
    mname = Path(str(meas.get("path", "?"))).name if isinstance(meas, dict) else "?"
    title = (
        f"Correlation report: {mname} vs model "
        f"{model.get('name') or Path(str(model.get('path', '?'))).stem}"
    )
    kind_text = (
        "test log of observed features (no measured curves)"
        if result.measured_kind == "testlog"
        else "recording, order-tracked"
    )
    page = env.get_template("report.html").render(
        title=title,
        version=__version__,
        generated=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        kind_text=kind_text,
        phase_convention=PHASE_CONVENTION,
        verdict=verdict,
        warnings=list(result.warnings or [])
        + list(getattr(result.update, "warnings", []) or [] if result.update else []),
        tables=tables,
        figures=figures,
        notes=list(result.notes or []),
        inputs=_inputs_rows(result),
        options=_option_rows(result),
        update_file=update_file,
        rrd=rrd,
        schema=METRICS_SCHEMA,
        schema_version=METRICS_SCHEMA_VERSION,
    )
    return page


def write_report(
    result: Any,
    directory: str | Path,
    *,
    rrd: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Write the correlation report into ``directory``; return the path of report.html.

    Writes ``report.html`` (self-contained), ``metrics.json`` (``result.to_dict()``
    under a schema header, docs/report.md), every figure as ``*.png`` and, when model
    updating ran, ``updated_model.toml``. ``directory`` is created; its parent must
    exist.

    Parameters
    ----------
    result
        A :class:`rotorlab.correlate.result.CorrelationResult`.
    directory
        Report folder.
    rrd
        Optional Rerun recording to link from the report. If the file does not exist
        yet it is written with :func:`rotorlab.viz.rerun_view` (``correlation=result``).
    progress
        Optional callable receiving one short message per step.

    Returns
    -------
    pathlib.Path
        ``directory / "report.html"``.

    Raises
    ------
    ReportError
        Missing parent folder, or a file where the folder should be.
    """
    d = prepare_directory(directory)
    figures = _render_figures(result, d, progress)
    update_file = None
    if result.update is not None and (result.update.updated_model_toml or "").strip():
        if progress:
            progress("updated_model.toml")
        _write_text(d / "updated_model.toml", result.update.updated_model_toml)
        update_file = "updated_model.toml"
    rrd_link = None
    if rrd is not None:
        rrd_path = Path(rrd)
        if not rrd_path.exists():
            if progress:
                progress(f"Rerun recording {rrd_path}")
            from rotorlab.viz import rerun_view

            rerun_view(correlation=result, save=rrd_path)
        rrd_link = os.path.relpath(rrd_path.absolute(), d.absolute())
    files = {
        "report": "report.html",
        "figures": [f["name"] for f in figures],
        "updated_model": update_file,
        "rrd": rrd_link,
    }
    if progress:
        progress("metrics.json")
    metrics = metrics_dict(result, files=files)
    _write_text(d / "metrics.json", json.dumps(metrics, indent=1, allow_nan=False) + "\n")
    if progress:
        progress("report.html")
    page = render_html(result, figures=figures, update_file=update_file, rrd=rrd_link)
    out = d / "report.html"
    _write_text(out, page)
    return out
