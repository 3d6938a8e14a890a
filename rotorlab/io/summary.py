"""Summary of a :class:`~rotorlab.io.recording.Recording` (what ``rotorlab ingest`` prints).

The summary reads no probe samples unless ``scan=True``: probe layout comes from
the backend's index, speed range and dwell steps from the per-revolution speed of the
keyphasor pulse times (one int64 per revolution) or, without a keyphasor, from the
speed channel. Dwells are found by :func:`rotorlab.segmentation.segment_rpm`, the detector
the order tracker uses: on a clean pulse train both report the same dwells. (The
tracker repairs missed or doubled pulses first; the summary leaves dropout intervals
out of the speed instead, and splits the speed at pauses of the probe samples as the
tracker does.) Problems (keyphasor dropouts, gaps, mismatched rates, NaN runs when
scanned) are reported as warnings with times and sample offsets.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.segmentation import Segment, segment_rpm

if TYPE_CHECKING:
    from rotorlab.io.recording import Recording

#: A pulse interval longer than this factor times the local median interval is a dropout.
DROPOUT_FACTOR = 1.5


@dataclass
class DwellStep:
    """A settled constant-speed interval found in the speed reference.

    Attributes
    ----------
    speed_rpm
        Mean speed over the settled span [rpm].
    t_start_s, t_stop_s
        Settled span [s], relative to the recording start.
    n_revolutions
        Revolutions in the span (speed integrated over time).
    """

    speed_rpm: float
    t_start_s: float
    t_stop_s: float
    n_revolutions: float

    @classmethod
    def from_segment(cls, seg: Segment) -> DwellStep:
        """The summary's view of a dwell :class:`rotorlab.segmentation.Segment`."""
        return cls(seg.mean_rpm, seg.t_start_s, seg.t_stop_s, seg.n_revolutions)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return {
            "speed_rpm": self.speed_rpm,
            "t_start_s": self.t_start_s,
            "t_stop_s": self.t_stop_s,
            "n_revolutions": self.n_revolutions,
        }


@dataclass
class RecordingSummary:
    """What is in a recording, and what is wrong with it.

    Attributes
    ----------
    sources
        File path(s).
    format
        Registry format name.
    probes
        One dict per probe: name, unit, direction_deg, axial_position_m,
        sample_rate_hz, n_samples, t0_s, duration_s, sensor, n_segments.
    duration_s
        Total duration, seconds.
    start_ns
        File-clock time stamp of t = 0, ns.
    tacho
        ``{"n_pulses", "t_first_s", "t_last_s"}`` or ``None``.
    speed_channel
        Speed channel description or ``None``.
    speed_range_rpm
        ``(min, max)`` of the speed reference estimate, or ``None``.
    dwell_steps
        Constant-speed intervals.
    gaps
        ``{"probe", "sample", "t_s", "gap_s"}`` for each break between segments
        (segments that join end to end, within half a sample period, are no gap).
    nan_runs
        ``{"probe", "start_sample", "n_samples", "t_s"}`` (only when scanned).
    scanned
        Whether every sample was read.
    warnings
        Human-readable problems.
    metadata
        The recording's metadata dict.
    """

    sources: list[str]
    format: str
    probes: list[dict[str, Any]]
    duration_s: float
    start_ns: int
    tacho: dict[str, Any] | None
    speed_channel: dict[str, Any] | None
    speed_range_rpm: tuple[float, float] | None
    dwell_steps: list[DwellStep]
    gaps: list[dict[str, Any]]
    nan_runs: list[dict[str, Any]]
    scanned: bool
    warnings: list[str] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dictionary (NaN -> None)."""
        return _clean(
            {
                "sources": self.sources,
                "format": self.format,
                "probes": self.probes,
                "duration_s": self.duration_s,
                "start_ns": self.start_ns,
                "tacho": self.tacho,
                "speed_channel": self.speed_channel,
                "speed_range_rpm": None
                if self.speed_range_rpm is None
                else list(self.speed_range_rpm),
                "dwell_steps": [d.to_dict() for d in self.dwell_steps],
                "gaps": self.gaps,
                "nan_runs": self.nan_runs,
                "scanned": self.scanned,
                "warnings": self.warnings,
                "metadata": self.metadata,
            }
        )

    def to_text(self) -> str:
        """Multi-line human-readable summary."""
        lines = [f"recording: {', '.join(self.sources) or '<memory>'} ({self.format})"]
        lines.append(f"duration: {self.duration_s:.3f} s")
        for p in self.probes:
            fs = "timestamped" if p["sample_rate_hz"] is None else f"{p['sample_rate_hz']:g} Hz"
            lines.append(
                f"  probe {p['name']}: unit {p['unit']}, {fs}, {p['n_samples']} samples, "
                f"t0 {p['t0_s']:.6f} s, direction {p['direction_deg']:g} deg, "
                f"axial {p['axial_position_m']:g} m, segments {p['n_segments']}"
            )
        if self.tacho:
            lines.append(
                f"keyphasor: {self.tacho['n_pulses']} pulses, "
                f"{self.tacho['t_first_s']:.3f}-{self.tacho['t_last_s']:.3f} s"
            )
        else:
            lines.append("keyphasor: none")
        if self.speed_channel:
            fs = self.speed_channel["sample_rate_hz"]
            lines.append(
                f"speed channel: {self.speed_channel['name']} ({self.speed_channel['unit']}, "
                f"{'timestamped' if fs is None else f'{fs:g} Hz'})"
            )
        if self.speed_range_rpm:
            lines.append(
                f"speed range: {self.speed_range_rpm[0]:.1f}-{self.speed_range_rpm[1]:.1f} rpm"
            )
        if self.dwell_steps:
            lines.append(f"dwell steps ({len(self.dwell_steps)}):")
            for d in self.dwell_steps:
                lines.append(
                    f"  {d.speed_rpm:8.1f} rpm  {d.t_start_s:9.3f}-{d.t_stop_s:9.3f} s  "
                    f"{d.n_revolutions:.0f} rev"
                )
        lines.append(f"gaps: {len(self.gaps)}")
        if self.scanned:
            lines.append(f"NaN runs: {len(self.nan_runs)}")
        else:
            lines.append("samples not scanned for NaN runs (use --scan)")
        for w in self.warnings:
            lines.append(f"warning: {w}")
        return "\n".join(lines)


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, float | np.floating):
        return None if not np.isfinite(obj) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def per_rev_speed_rpm(times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-revolution speed (rpm) at interval mid-times from sorted pulse times (s).

    One value per pulse interval, ``60 / dt``, with no repair of dropouts; returns
    ``(mid_times_s, rpm)``. (:func:`rotorlab.signal.keyphasor.speed_from_pulses` is the
    order tracker's speed reference, built from repaired pulses.)
    """
    dt = np.diff(times_s)
    return 0.5 * (times_s[1:] + times_s[:-1]), 60.0 / dt


def per_rev_speed_samples(
    times_s: np.ndarray,
    dropouts: list[tuple[float, float, float]],
    paused: np.ndarray | None = None,
    *,
    tol: float = 0.3,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-revolution speed for dwell detection, bridging missed pulses as the tracker does.

    Parameters
    ----------
    times_s
        Sorted keyphasor pulse times [s].
    dropouts
        ``(t_s, interval_s, expected_s)`` of :func:`find_dropouts`.
    paused
        Mask over the pulse intervals that overlap a pause of the samples
        (:func:`pulse_intervals_in_pauses`), or ``None``.
    tol
        A dropout within ``tol`` of ``m >= 2`` expected intervals is ``m`` revolutions
        with ``m - 1`` missed pulses: it becomes ``m`` equal intervals (the tracker's
        :func:`rotorlab.signal.keyphasor.clean_pulses` inserts the missed pulses evenly).

    Returns
    -------
    t_s, rpm, breaks_s
        Speed samples (mid-interval times [s], rpm) and the times [s] where the speed is
        split: intervals across a pause, and dropouts that are not a whole number of
        revolutions (left out of the samples).
    """
    tm, rpm = per_rev_speed_rpm(times_s)
    drop = np.zeros(rpm.size, bool) if paused is None else paused.copy()
    breaks = [tm[drop]]
    add_t, add_rpm = [], []
    for t, dt, expected in dropouts:
        i = int(np.searchsorted(times_s, t))
        if drop[i]:
            continue
        drop[i] = True
        m = round(dt / expected)
        if m >= 2 and abs(dt / expected - m) <= tol:
            add_t.append(t + (np.arange(m) + 0.5) * (dt / m))
            add_rpm.append(np.full(m, 60.0 * m / dt))
        else:
            breaks.append(tm[i : i + 1])
    t_out = np.concatenate([tm[~drop], *add_t])
    rpm_out = np.concatenate([rpm[~drop], *add_rpm])
    order = np.argsort(t_out, kind="stable")
    return t_out[order], rpm_out[order], np.sort(np.concatenate(breaks))


def find_dropouts(times_s: np.ndarray) -> list[tuple[float, float, float]]:
    """Pulse intervals longer than :data:`DROPOUT_FACTOR` x the local median.

    Returns ``(t_s, interval_s, expected_s)`` per dropout (``t_s`` = the pulse before).
    """
    dt = np.diff(times_s)
    if dt.size < 3:
        return []
    half = min(4, (dt.size - 1) // 2)
    padded = np.pad(dt, half, mode="edge")  # running median over 2*half+1 intervals
    local = np.empty_like(dt)
    for a in range(0, dt.size, 8192):  # in blocks: temporaries stay small for long runs
        b = min(a + 8192, dt.size)
        win = np.lib.stride_tricks.sliding_window_view(padded[a : b + 2 * half], 2 * half + 1)
        local[a:b] = np.median(win, axis=1)
    bad = np.flatnonzero(dt > DROPOUT_FACTOR * local)
    return [(float(times_s[i]), float(dt[i]), float(local[i])) for i in bad]


def pulse_intervals_in_pauses(times_s: np.ndarray, spans_s: np.ndarray) -> np.ndarray:
    """Mask over the pulse intervals ``k -> k + 1`` that overlap a pause of the samples.

    ``spans_s`` are the ``(S, 2)`` sample spans of :meth:`Recording.sample_spans`; a pause
    is the time between two spans.
    """
    t = np.asarray(times_s, dtype=float)
    out = np.zeros(max(t.size - 1, 0), dtype=bool)
    for lo, hi in zip(spans_s[:-1, 1], spans_s[1:, 0], strict=True):
        # intervals (t_k, t_k+1) with t_k < hi and t_k+1 > lo
        a = max(int(np.searchsorted(t, lo, side="right")) - 1, 0)
        b = int(np.searchsorted(t, hi, side="left"))
        out[a : min(b, out.size)] = True
    return out


def dwell_steps(
    t_s: np.ndarray, rpm: np.ndarray, *, breaks_s: np.ndarray | None = None
) -> list[DwellStep]:
    """The dwells :func:`rotorlab.segmentation.segment_rpm` finds in a speed trace (default options).

    Parameters
    ----------
    t_s, rpm
        Speed samples: times [s] and speeds [rpm].
    breaks_s
        Times [s] where the trace must be split (pauses of the samples).
    """
    if t_s.size == 0:
        return []
    segs = segment_rpm(t_s, rpm, breaks_s=breaks_s)
    return [DwellStep.from_segment(g) for g in segs if g.kind == "dwell"]


def nan_runs(mask: np.ndarray, offset: int = 0) -> list[tuple[int, int]]:
    """``(start, length)`` of runs of True in ``mask`` (start + offset)."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    stops = np.flatnonzero(d == -1)
    return [(int(a) + offset, int(b - a)) for a, b in zip(starts, stops, strict=True)]


def summarize(rec: Recording, *, scan: bool = False) -> RecordingSummary:
    """Build the :class:`RecordingSummary` of ``rec`` (see module docstring)."""
    warnings = list(rec.backend.warnings())
    probes = []
    gaps = []
    rates = {}
    for name, info in rec.probes.items():
        segs = rec.segments(name) if info.sample_rate_hz else []
        probes.append(
            {
                "name": name,
                "unit": info.unit,
                "direction_deg": info.direction_deg,
                "axial_position_m": info.axial_position_m,
                "sample_rate_hz": info.sample_rate_hz,
                "n_samples": info.n_samples,
                "t0_s": info.t0_s,
                "duration_s": info.duration_s,
                "sensor": info.sensor,
                "n_segments": max(1, len(segs)),
            }
        )
        rates[name] = info.sample_rate_hz
        fs = info.sample_rate_hz
        for prev, seg in zip(segs, segs[1:], strict=False):
            end_ns = prev.t0_ns + prev.n_samples * 1e9 / fs
            gap = (seg.t0_ns - end_ns) / 1e9
            if abs(gap) < 0.5 / fs:  # end to end (e.g. one file per dwell): no gap
                continue
            gaps.append(
                {
                    "probe": name,
                    "sample": seg.start,
                    "t_s": (seg.t0_ns - rec.start_ns) / 1e9,
                    "gap_s": gap,
                }
            )
    if len(set(rates.values())) > 1:
        warnings.append(
            "probes have different sample rates ("
            + ", ".join(f"{k}: {v} Hz" for k, v in rates.items())
            + "); they are not resampled"
        )
    tacho = None
    speed_range = None
    dwells: list[DwellStep] = []
    pulses = rec.tacho_times()
    if pulses is not None and pulses.size:
        tacho = {
            "n_pulses": int(pulses.size),
            "t_first_s": float(pulses[0]),
            "t_last_s": float(pulses[-1]),
        }
        bad = np.flatnonzero(np.diff(pulses) <= 0)
        if bad.size:
            warnings.append(
                f"keyphasor pulse times not increasing at pulse index {int(bad[0]) + 1} "
                f"(t = {pulses[bad[0] + 1]:.6f} s)"
            )
        # A pulse interval across a pause of the probe samples (the logger stopped) is a
        # gap in the pulse train explained by the samples' gap, not a dropout.
        paused = pulse_intervals_in_pauses(pulses, rec.sample_spans()) if gaps else None
        dropouts = [
            d
            for d in find_dropouts(pulses)
            if paused is None or not paused[np.searchsorted(pulses, d[0])]
        ]
        for t, dt, exp in dropouts:
            warnings.append(
                f"keyphasor dropout after t = {t:.6f} s: interval {dt:.6f} s, "
                f"expected about {exp:.6f} s"
            )
        if pulses.size >= 2:
            tm, rpm, breaks = per_rev_speed_samples(pulses, dropouts, paused)
            if rpm.size:
                speed_range = (float(rpm.min()), float(rpm.max()))
                dwells = dwell_steps(tm, rpm, breaks_s=breaks)
    else:
        warnings.append("no keyphasor (/tacho): phase cannot be referenced to the shaft mark")
    speed_channel = None
    sinfo = rec.speed_info
    if sinfo is not None:
        speed_channel = {
            "name": sinfo.name,
            "unit": sinfo.unit,
            "sample_rate_hz": sinfo.sample_rate_hz,
            "n_samples": sinfo.n_samples,
            "t0_s": sinfo.t0_s,
        }
        if speed_range is None and sinfo.n_samples and sinfo.n_samples <= 2_000_000:
            sig = rec.speed()
            from rotorlab.units import RAD_S_TO_RPM

            rpm = sig.samples * RAD_S_TO_RPM
            speed_range = (float(np.nanmin(rpm)), float(np.nanmax(rpm)))
            ok = np.isfinite(rpm)
            dwells = dwell_steps(sig.times()[ok], rpm[ok])
    if tacho is None and speed_channel is None:
        warnings.append("no speed reference: neither keyphasor nor speed channel")
    for g in gaps:
        warnings.append(
            f"gap in probe {g['probe']} before sample {g['sample']} (t = {g['t_s']:.6f} s): "
            f"{g['gap_s']:.6f} s without samples"
        )
    runs: list[dict[str, Any]] = []
    if scan:
        runs = _scan_nans(rec)
        for r in runs:
            warnings.append(
                f"NaN run in probe {r['probe']}: samples {r['start_sample']}-"
                f"{r['start_sample'] + r['n_samples'] - 1} ({r['n_samples']} samples, "
                f"t = {r['t_s']:.6f} s); kept as NaN"
            )
    return RecordingSummary(
        sources=[str(s) for s in rec.sources],
        format=rec.format_name,
        probes=probes,
        duration_s=rec.duration_s,
        start_ns=rec.start_ns,
        tacho=tacho,
        speed_channel=speed_channel,
        speed_range_rpm=speed_range,
        dwell_steps=dwells,
        gaps=gaps,
        nan_runs=runs,
        scanned=scan,
        warnings=warnings,
        metadata=rec.metadata.to_dict(),
    )


def _scan_nans(rec: Recording) -> list[dict[str, Any]]:
    out = []
    for name, info in rec.probes.items():
        fs = info.sample_rate_hz
        block = int(fs) if fs else 100_000
        pos = 0
        open_run: list[int] | None = None
        for arr in rec.backend.iter_samples(name, 0, info.n_samples, max(block, 1)):
            for a, n in nan_runs(np.isnan(arr), pos):
                if open_run is not None and a == open_run[0] + open_run[1]:
                    open_run[1] += n
                else:
                    if open_run is not None:
                        out.append(_run(rec, name, *open_run))
                    open_run = [a, n]
            pos += arr.size
        if open_run is not None:
            out.append(_run(rec, name, *open_run))
    return out


def _run(rec: Recording, name: str, start: int, n: int) -> dict[str, Any]:
    return {
        "probe": name,
        "start_sample": start,
        "n_samples": n,
        "t_s": rec.sample_time(name, start),
    }
