"""Test campaigns: order tracking of many recordings, one summary row per recording.

A campaign is dozens of run-ups (bearing configurations, unbalance runs, repeats).
:func:`track_many` tracks each recording on an executor of :mod:`rotorlab.parallel`
(serial, a spawn process pool or a Dask distributed cluster) and returns a
:class:`CampaignResult`: the per-recording order tracks and one summary table. A
recording that cannot be read or tracked becomes a summary row with its error; the
campaign goes on. Results do not depend on the executor (each recording is tracked
by the same deterministic code in whichever process runs it).

Which paths are recordings (:func:`expand_recordings`): a file is one recording; a
folder holding only ``.mat`` files is one stepped recording (one file per dwell,
rotorlab's ``mat-folder`` format); any other folder is a campaign folder whose
recording files and dwell folders are taken in name order.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from rotorlab.signal.track import TrackOptions

#: File suffixes taken as recordings inside a campaign folder.
RECORDING_SUFFIXES = (".mcap", ".mat")

#: Columns of :meth:`CampaignResult.summary_table`, in order (units in the names).
SUMMARY_COLUMNS = (
    "recording",
    "status",
    "error",
    "sha256",
    "speed_source",
    "n_dwells",
    "n_ramps",
    "speed_min_rpm",
    "speed_max_rpm",
    "n_rows",
    "n_flagged_unstable",
    "n_flagged_clipped",
    "n_flagged_no_data",
    "unstable_ranges_rpm",
    "resonances_rpm",
    "max_1x_amplitude_m",
)


def expand_recordings(paths: Iterable[str | Path]) -> list[Path]:
    """The recordings named by ``paths`` (files, dwell folders, campaign folders).

    Raises
    ------
    FileNotFoundError
        If a path does not exist.
    ValueError
        If a campaign folder holds no recording.
    """
    out: list[Path] = []
    for p in map(Path, paths):
        if not p.exists():
            raise FileNotFoundError(f"{p}: no such file or folder (expected a recording)")
        if p.is_file():
            out.append(p)
            continue
        entries = sorted(e for e in p.iterdir() if not e.name.startswith("."))
        files = [e for e in entries if e.is_file()]
        if (
            files
            and all(e.suffix.lower() == ".mat" for e in files)
            and not any(e.is_dir() for e in entries)
        ):
            out.append(p)  # one stepped recording: a .mat file per dwell
            continue
        found = [
            e
            for e in entries
            if (e.is_file() and e.suffix.lower() in RECORDING_SUFFIXES)
            or (e.is_dir() and any(f.suffix.lower() == ".mat" for f in e.iterdir()))
        ]
        if not found:
            raise ValueError(
                f"{p}: campaign folder holds no recording (expected {', '.join(RECORDING_SUFFIXES)} "
                "files or folders of .mat dwell files)"
            )
        out.extend(found)
    return out


@dataclass
class CampaignItem:
    """One recording of a campaign.

    Attributes
    ----------
    recording
        Path of the recording.
    error
        ``None`` when tracked, else the reason it could not be.
    sha256
        SHA-256 of the file (of the sorted files, for a dwell folder).
    summary
        :meth:`rotorlab.signal.measured.MeasuredTrack.summary` (empty on error).
    rows
        The order-track columns (:meth:`MeasuredTrack.to_dataframe` as a dict of
        arrays; empty on error).
    """

    recording: str
    error: str | None
    sha256: str
    summary: dict[str, Any] = field(default_factory=dict)
    rows: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass
class CampaignResult:
    """Result of :func:`track_many`: one :class:`CampaignItem` per recording, in input order."""

    items: list[CampaignItem]
    executor: str = "serial"

    def __repr__(self) -> str:
        n_ok = sum(i.ok for i in self.items)
        return f"CampaignResult({len(self.items)} recordings, {n_ok} tracked, executor={self.executor!r})"

    def summary_table(self) -> pd.DataFrame:
        """One row per recording (:data:`SUMMARY_COLUMNS`); ranges/resonances as text."""
        import pandas as pd

        return pd.DataFrame([_summary_row(i) for i in self.items], columns=list(SUMMARY_COLUMNS))

    def to_dataframe(self) -> pd.DataFrame:
        """All order tracks, stacked, with a leading ``recording`` column."""
        import pandas as pd

        frames = [
            pd.DataFrame(i.rows).assign(recording=i.recording)
            for i in self.items
            if i.ok and i.rows
        ]
        if not frames:
            return pd.DataFrame(columns=["recording"])
        df = pd.concat(frames, ignore_index=True)
        return df[["recording", *[c for c in df.columns if c != "recording"]]]

    def write(self, directory: str | Path, *, format: str = "csv") -> list[Path]:
        """Write ``summary.<ext>`` and ``tracks.<ext>`` into ``directory`` (atomically).

        Parameters
        ----------
        directory
            Output folder; created if its parent exists.
        format
            ``"csv"`` or ``"parquet"`` (needs pyarrow: ``pip install 'rotorlab[parquet]'``).
        """
        d = Path(directory)
        if not d.parent.exists():
            raise FileNotFoundError(f"{d}: parent folder {d.parent} does not exist")
        d.mkdir(exist_ok=True)
        return [
            write_table(self.summary_table(), d / f"summary.{_ext(format)}"),
            write_table(self.to_dataframe(), d / f"tracks.{_ext(format)}"),
        ]


def _ext(format: str) -> str:
    if format not in ("csv", "parquet"):
        raise ValueError(f"table format {format!r}: expected 'csv' or 'parquet'")
    return format


def write_table(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a table as CSV or Parquet, chosen by the suffix (``.csv``/``.parquet``), atomically.

    Raises
    ------
    ValueError
        On another suffix.
    ImportError
        For Parquet without pyarrow, naming the extra to install.
    """
    from rotorlab.fileutil import atomic_path

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise ValueError(f"{path}: table suffix {path.suffix!r}; expected .csv or .parquet")
    if suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ImportError(
                f"{path}: writing Parquet needs pyarrow: pip install 'rotorlab[parquet]'"
            ) from None
    with atomic_path(path) as tmp:
        if suffix == ".csv":
            df.to_csv(tmp, index=False)
        else:
            df.to_parquet(tmp, index=False)
    return path


def recording_sha256(path: str | Path) -> str:
    """SHA-256 of a recording file, or of a dwell folder's files in name order."""
    p = Path(path)
    h = hashlib.sha256()
    files = [p] if p.is_file() else sorted(f for f in p.iterdir() if f.is_file())
    for f in files:
        if p.is_dir():
            h.update(f.name.encode() + b"\0")
        with open(f, "rb") as fh:
            for chunk in iter(lambda fh=fh: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()


def track_one(task: tuple[str, dict[str, Any]]) -> CampaignItem:
    """Track one recording (module-level, so process and Dask workers can run it).

    ``task`` is ``(path, kwargs)`` with ``kwargs`` for :func:`rotorlab.io.read_recording`
    (``format``, ``mapping``) and :func:`rotorlab.signal.track.track` (``options``).
    A failure is returned as the item's ``error``, never raised.
    """
    from rotorlab.errors import RotorlabError
    from rotorlab.io import read_recording
    from rotorlab.signal.track import track

    path, kw = task
    try:
        digest = recording_sha256(path)
    except OSError as exc:
        return CampaignItem(str(path), f"cannot read: {exc}", "")
    try:
        with read_recording(path, format=kw.get("format"), mapping=kw.get("mapping")) as rec:
            res = track(rec, options=kw.get("options"))
    except (RotorlabError, OSError, ValueError) as exc:
        return CampaignItem(str(path), str(exc), digest)
    df = res.to_dataframe()
    rows = {c: df[c].to_numpy() for c in df.columns}
    return CampaignItem(str(path), None, digest, res.summary(), rows)


def track_many(
    paths: Sequence[str | Path],
    *,
    options: TrackOptions | None = None,
    format: str | None = None,
    mapping: str | Path | None = None,
    executor: Any = None,
) -> CampaignResult:
    """Order-track every recording of a campaign.

    Parameters
    ----------
    paths
        Recording files, dwell folders or campaign folders (:func:`expand_recordings`).
    options
        :class:`rotorlab.signal.track.TrackOptions` for every recording.
    format, mapping
        As for :func:`rotorlab.io.read_recording` (the same for every recording).
    executor
        From :func:`rotorlab.parallel.get_executor` (default: serial).

    Returns
    -------
    CampaignResult
    """
    from rotorlab.parallel import SerialExecutor

    recs = expand_recordings(paths)
    kw = {
        "options": options,
        "format": format,
        "mapping": None if mapping is None else str(mapping),
    }
    ex = executor or SerialExecutor()
    items = ex.map(track_one, [(str(p), kw) for p in recs])
    return CampaignResult(list(items), executor=getattr(ex, "kind", type(ex).__name__))


def _has_flag(flags: np.ndarray, word: str) -> np.ndarray:
    return np.array([word in str(f).split(",") for f in flags], dtype=bool)


def _summary_row(item: CampaignItem) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(SUMMARY_COLUMNS)
    row.update(recording=item.recording, sha256=item.sha256)
    if not item.ok:
        row.update(status="error", error=item.error)
        return row
    s, r = item.summary, item.rows
    flags = r.get("flags", np.array([], dtype=object))
    speed = np.asarray(r.get("speed_rpm", []), dtype=float)
    order = np.asarray(r.get("order", []))
    amp = np.asarray(r.get("amplitude_m", []), dtype=float)
    one = (order == 1) & np.isfinite(amp)
    row.update(
        status="ok",
        error="",
        speed_source=s.get("speed_source"),
        n_dwells=s.get("n_dwells"),
        n_ramps=s.get("n_ramps"),
        speed_min_rpm=float(np.nanmin(speed)) if speed.size else np.nan,
        speed_max_rpm=float(np.nanmax(speed)) if speed.size else np.nan,
        n_rows=int(speed.size),
        n_flagged_unstable=int(_has_flag(flags, "unstable").sum()),
        n_flagged_clipped=int(_has_flag(flags, "clipped").sum()),
        n_flagged_no_data=int(_has_flag(flags, "no_data").sum()),
        unstable_ranges_rpm="; ".join(
            f"{lo:.1f}-{hi:.1f}" for lo, hi in s.get("unstable_ranges_rpm", [])
        ),
        resonances_rpm="; ".join(
            f"{res['probe']} {res.get('order', 1)}X {res['speed_rpm']:.1f}"
            for res in s.get("resonances", [])
        ),
        max_1x_amplitude_m=float(amp[one].max()) if one.any() else np.nan,
    )
    return row
