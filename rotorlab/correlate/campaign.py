"""Correlation campaigns: many recordings against one model, one summary row per recording.

:func:`correlate_many` correlates every recording of a campaign (files, dwell folders or
campaign folders, :func:`rotorlab.signal.campaign.expand_recordings`) with the same model,
on an executor of :mod:`rotorlab.parallel` (serial, a spawn process pool or a Dask
distributed cluster), optionally writes each recording's report into
``report_dir/<name>/`` (written by the worker that correlated it: with a remote Dask
cluster ``report_dir`` must be a path the workers can write), and returns a
:class:`CorrelationCampaign`: one :class:`CampaignCorrelation` per recording, in input
order, and :meth:`CorrelationCampaign.to_dataframe`, the summary table
(:data:`SUMMARY_COLUMNS`). A recording that cannot be read, tracked or correlated becomes
a row with its error; the campaign goes on. Every recording is correlated by the same
deterministic code in whichever process runs it, so the table does not depend on the
executor.

Summary columns pool the probes of each order: ``log_amplitude_rms_<m>x`` and
``phase_rms_<m>x_deg`` are the RMS over every common point of every probe (each probe's
RMS weighted by its number of points), ``frac_<m>x`` the point-weighted mean of the probes'
FRAC; per-probe values are in each report's metrics.json.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

#: Columns of :meth:`CorrelationCampaign.to_dataframe`, in order (units in the names).
SUMMARY_COLUMNS = (
    "recording",
    "status",
    "error",
    "sha256",
    "report",
    "speed_min_rpm",
    "speed_max_rpm",
    "measured_unstable_ranges_rpm",
    "predicted_unstable_ranges_rpm",
    "measured_resonances_rpm",
    "predicted_resonances_rpm",
    "n_resonance_pairs",
    "resonance_rms_error_rpm",
    "resonance_max_abs_error_pct",
    "n_range_pairs",
    "edge_rms_error_rpm",
    "mean_jaccard",
    "log_amplitude_rms_1x",
    "phase_rms_1x_deg",
    "frac_1x",
    "log_amplitude_rms_2x",
    "phase_rms_2x_deg",
    "frac_2x",
    "speed_scale_factor",
    "unbalance_kg_m",
    "unbalance_angle_deg",
    "rules_passed",
    "rules_failed",
    "updated_parameters",
    "n_warnings",
)

_COUNT_COLUMNS = (
    "n_resonance_pairs",
    "n_range_pairs",
    "rules_passed",
    "rules_failed",
    "n_warnings",
)


@dataclass
class CampaignCorrelation:
    """One recording of a correlation campaign.

    Attributes
    ----------
    recording
        Path of the recording.
    error
        ``None`` when correlated, else the reason it could not be.
    sha256
        SHA-256 of the recording (of the sorted files, for a dwell folder).
    report
        Path of its report.html, or ``None`` (no report folder given, or an error).
    row
        Its summary row (:data:`SUMMARY_COLUMNS`).
    metrics
        :meth:`rotorlab.correlate.result.CorrelationResult.to_dict` (what metrics.json
        holds; empty on error).
    """

    recording: str
    error: str | None
    sha256: str
    report: str | None = None
    row: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass
class CorrelationCampaign:
    """Result of :func:`correlate_many`: one :class:`CampaignCorrelation` per recording."""

    items: list[CampaignCorrelation]
    model: str
    executor: str = "serial"

    def __repr__(self) -> str:
        n_ok = sum(i.ok for i in self.items)
        return (
            f"CorrelationCampaign({len(self.items)} recordings, {n_ok} correlated, "
            f"model={self.model!r}, executor={self.executor!r})"
        )

    @property
    def n_failed(self) -> int:
        """Recordings that could not be correlated."""
        return sum(not i.ok for i in self.items)

    def to_dataframe(self) -> pd.DataFrame:
        """The summary table: one row per recording (:data:`SUMMARY_COLUMNS`).

        Ranges and resonances are text (``"650.4-681.5; 759.8-806.1"``,
        ``"disk_y 2X 337.5; ..."``, rpm), so that CSV and Parquet hold the same table.
        """
        import pandas as pd

        rows = [{**dict.fromkeys(SUMMARY_COLUMNS), **i.row} for i in self.items]
        df = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
        # counts stay integers next to the error rows (pandas' nullable integer)
        return df.astype(dict.fromkeys(_COUNT_COLUMNS, "Int64"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: model, executor and every item's metrics (NaN -> ``None``)."""
        from rotorlab.correlate.result import to_jsonable

        return {
            "model": self.model,
            "executor": self.executor,
            "items": [
                {
                    "recording": i.recording,
                    "error": i.error,
                    "sha256": i.sha256,
                    "report": i.report,
                    "row": to_jsonable(i.row),
                    "metrics": i.metrics,
                }
                for i in self.items
            ],
        }

    def write_summary(self, path: str | Path) -> Path:
        """Write the summary table as ``.csv`` or ``.parquet`` (by suffix), atomically."""
        from rotorlab.signal.campaign import write_table

        return write_table(self.to_dataframe(), path)


def report_names(paths: Sequence[str | Path]) -> list[str]:
    """Report folder names of the recordings: the stem, made unique.

    A recording's folder is its stem (``run01.mcap`` -> ``run01``, a dwell folder its
    name); stems used twice get their parent folder's name in front
    (``day1_run01``), and any name still taken a ``-2``, ``-3``... suffix.
    """
    stems = [Path(p).stem if Path(p).suffix else Path(p).name for p in paths]
    names = []
    for p, s in zip(paths, stems, strict=True):
        names.append(f"{Path(p).absolute().parent.name}_{s}" if stems.count(s) > 1 else s)
    seen: dict[str, int] = {}
    out = []
    for n in names:
        k = seen.get(n, 0) + 1
        seen[n] = k
        out.append(n if k == 1 else f"{n}-{k}")
    return out


def correlate_one(task: tuple[str, str | None, dict[str, Any]]) -> CampaignCorrelation:
    """Correlate one recording and write its report (module level: process and Dask
    workers run it).

    ``task`` is ``(recording, report folder or None, kwargs of
    :func:`rotorlab.correlate.correlate`)``. A failure is returned as the item's
    ``error`` (with the exception type for an unexpected one), never raised; set
    ``ROTORLAB_DEBUG=1`` to raise it instead.
    """
    from rotorlab.correlate.core import correlate
    from rotorlab.errors import RotorlabError
    from rotorlab.signal.campaign import recording_sha256

    path, report_dir, kw = task
    try:
        digest = recording_sha256(path)
    except OSError as exc:
        return _failed(path, "", f"cannot read: {exc}")
    try:
        result = correlate(recording=path, **kw)
        report = None
        if report_dir is not None:
            report = str(result.write_report(report_dir))
        row = summary_row(result)
    except (RotorlabError, OSError, ValueError) as exc:
        if os.environ.get("ROTORLAB_DEBUG"):
            raise
        return _failed(path, digest, str(exc))
    except Exception as exc:  # one recording's bug must not stop a campaign of dozens
        if os.environ.get("ROTORLAB_DEBUG"):
            raise
        return _failed(path, digest, f"internal error: {type(exc).__name__}: {exc}")
    row.update(recording=str(path), sha256=digest, report=report)
    return CampaignCorrelation(str(path), None, digest, report, row, result.to_dict())


def _failed(path: str, digest: str, message: str) -> CampaignCorrelation:
    row = {"recording": str(path), "status": "error", "error": message, "sha256": digest}
    return CampaignCorrelation(str(path), message, digest, None, row, {})


def correlate_many(
    recordings: Sequence[str | Path],
    *,
    model: str | Path,
    report_dir: str | Path | None = None,
    executor: Any = None,
    progress: Callable[[int], None] | None = None,
    mapping: str | Path | None = None,
    **options: Any,
) -> CorrelationCampaign:
    """Correlate every recording of a campaign with one model.

    Parameters
    ----------
    recordings
        Recording files, dwell folders or campaign folders
        (:func:`rotorlab.signal.campaign.expand_recordings`).
    model
        The model file (each worker loads it; checked here first).
    report_dir
        If given, each recording's report goes to ``report_dir/<name>/``
        (:func:`report_names`); ``report_dir`` is created, its parent must exist.
    executor
        From :func:`rotorlab.parallel.get_executor` (default: serial).
    progress
        Called with the number of recordings finished as they finish.
    mapping
        Layout mapping of foreign recordings (the same for every recording).
    **options
        Keyword options of :func:`rotorlab.correlate.correlate` (``slow_roll_rpm``,
        ``operating_range_rpm``, ``update``, ``stiffness``, ``thresholds``,
        ``track_options``...), the same for every recording; not ``recording``,
        ``test_log``, ``track`` or ``progress``.

    Returns
    -------
    CorrelationCampaign

    Raises
    ------
    CorrelationInputError
        On an option that names the measured side, or an unreadable model or update key
        (checked before any recording is correlated).
    FileNotFoundError, ValueError
        From :func:`~rotorlab.signal.campaign.expand_recordings`, or a report folder whose
        parent does not exist.
    """
    from rotorlab.correlate import CorrelationInputError
    from rotorlab.model import load_model
    from rotorlab.parallel import map_items
    from rotorlab.signal.campaign import expand_recordings

    bad = sorted({"recording", "test_log", "track", "progress", "model"} & set(options))
    if bad:
        raise CorrelationInputError(
            f"correlate_many takes the recordings as its first argument; not {bad}", key=bad[0]
        )
    paths = expand_recordings(recordings)
    model_path = Path(model)
    load_model(model_path)  # a broken model is one error now, not one per recording
    if options.get("update"):
        from rotorlab.correlate.update import check_update_keys

        check_update_keys(model_path, options["update"])
    dirs: list[str | None] = [None] * len(paths)
    if report_dir is not None:
        root = Path(report_dir)
        if not root.absolute().parent.is_dir():
            raise FileNotFoundError(
                f"{root}: parent folder {root.absolute().parent} does not exist"
            )
        root.mkdir(exist_ok=True)
        dirs = [str(root / n) for n in report_names(paths)]
    kw = {**options, "model": str(model_path), "mapping": None if mapping is None else str(mapping)}
    tasks = [(str(p), d, kw) for p, d in zip(paths, dirs, strict=True)]
    items = map_items(executor, correlate_one, tasks, progress=progress)
    kind = "serial" if executor is None else getattr(executor, "kind", type(executor).__name__)
    return CorrelationCampaign(list(items), model=str(model_path), executor=kind)


def _ranges_text(ranges: Sequence[Any]) -> str:
    return "; ".join(
        f"{'<' if r.open_lo else ''}{r.lo_rpm:.1f}-{r.hi_rpm:.1f}{'>' if r.open_hi else ''}"
        for r in sorted(ranges, key=lambda r: r.lo_rpm)
    )


def _resonances_text(res: Sequence[Any]) -> str:
    return "; ".join(
        f"{r.probe} {r.order}X {r.speed_rpm:.1f}"
        for r in sorted(res, key=lambda r: (r.order, r.speed_rpm, r.probe))
    )


def _pooled(curves: Sequence[Any], order: int) -> tuple[float, float, float]:
    """(log-amplitude RMS, phase RMS [deg], FRAC) of one order, pooled over probes."""
    cs = [c for c in curves if c.order == order and c.n_points > 0]

    def rms_of(attr: str) -> float:
        v = [(c.n_points, getattr(c, attr)) for c in cs if math.isfinite(getattr(c, attr))]
        n = sum(k for k, _ in v)
        return math.sqrt(sum(k * x * x for k, x in v) / n) if n else math.nan

    v = [(c.n_points, c.frac) for c in cs if math.isfinite(c.frac)]
    n = sum(k for k, _ in v)
    frac = sum(k * x for k, x in v) / n if n else math.nan
    return rms_of("log_amplitude_rms"), rms_of("phase_rms_deg"), frac


def summary_row(result: Any) -> dict[str, Any]:
    """The campaign summary row of one :class:`~rotorlab.correlate.result.CorrelationResult`
    (without ``recording``, ``sha256`` and ``report``, which the caller knows)."""
    import numpy as np

    from rotorlab.correlate.core import summarize

    s = result.summary or summarize(result.resonance_pairs, result.range_pairs)
    speed = np.array([] if result.measured is None else result.measured.speed_rpm, dtype=float)
    speed = speed[np.isfinite(speed)]
    row: dict[str, Any] = {
        "status": "ok",
        "error": "",
        "speed_min_rpm": float(speed.min()) if speed.size else math.nan,
        "speed_max_rpm": float(speed.max()) if speed.size else math.nan,
        "measured_unstable_ranges_rpm": _ranges_text(result.measured_ranges),
        "predicted_unstable_ranges_rpm": _ranges_text(result.predicted_ranges),
        "measured_resonances_rpm": _resonances_text(result.measured_resonances),
        "predicted_resonances_rpm": _resonances_text(result.predicted_resonances),
        "n_resonance_pairs": int(s["n_resonance_pairs"]),
        "resonance_rms_error_rpm": float(s["resonance_rms_error_rpm"]),
        "resonance_max_abs_error_pct": float(s["resonance_max_abs_error_pct"]),
        "n_range_pairs": int(s["n_range_pairs"]),
        "edge_rms_error_rpm": float(s["edge_rms_error_rpm"]),
        "mean_jaccard": float(s["mean_jaccard"]),
        "speed_scale_factor": math.nan
        if result.speed_scale is None
        else float(result.speed_scale.factor),
        "rules_passed": sum(r.passed is True for r in result.rules),
        "rules_failed": sum(r.passed is False for r in result.rules),
        "n_warnings": len(result.warnings),
    }
    for m in (1, 2):
        la, ph, fr = _pooled(result.curve_metrics, m)
        row[f"log_amplitude_rms_{m}x"], row[f"phase_rms_{m}x_deg"], row[f"frac_{m}x"] = la, ph, fr
    fits = result.unbalance_fit  # several planes: NaN here, each plane in metrics.json
    row["unbalance_kg_m"] = float(fits[0].magnitude_kg_m) if len(fits) == 1 else math.nan
    row["unbalance_angle_deg"] = float(fits[0].angle_deg) if len(fits) == 1 else math.nan
    row["updated_parameters"] = (
        ""
        if result.update is None
        else "; ".join(f"{p.key}={p.final:.6g} {p.unit}".strip() for p in result.update.parameters)
    )
    return row
