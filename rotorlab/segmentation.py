"""Dwell/ramp segmentation of a speed trace, with per-segment speed statistics.

The one dwell detector of rotorlab: the recording summary (``rotorlab ingest``,
:func:`rotorlab.io.summary.summarize`) and the order tracker (``rotorlab track``,
:func:`rotorlab.signal.track`) both segment the speed with :func:`segment_rpm`, so one
file reports the same dwells through both (given the same speed samples). Base level:
it imports numpy only, and io and signal may both use it.

Criterion (stated in the docs and in every :class:`Segment`):

1. The local speed slope is the least-squares slope of rpm vs time over a
   centred window of ``window_s`` seconds, widened to +-1.5 local sample
   spacings where the speed samples are sparser (one per revolution below
   ~120 rpm for a 1 s window), so that it always holds ~3 samples. Samples with
   ``|slope| <= max_rate_rpm_per_s`` are *steady*.
2. Runs of steady samples lasting at least ``min_dwell_s`` are dwell
   candidates. Gaps in the speed trace longer than ``max_gap_s`` split runs.
3. **Settling is excluded**: the plateau speed is the median of the last
   quarter of the candidate; the dwell starts at the first sample after which
   every sample stays within ``settle_tol_rpm`` of it (and ends at the last
   such sample). The excluded head is reported as ``settle_s``.
4. Everything between dwells is a ramp segment (its own statistics).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["Segment", "SpeedSamples", "segment_rpm", "segment_speed"]


class SpeedSamples(Protocol):
    """Anything with speed sample times ``t_s`` [s] and speeds ``rpm`` (e.g. a
    :class:`rotorlab.signal.keyphasor.SpeedTrace`)."""

    @property
    def t_s(self) -> np.ndarray: ...  # pragma: no cover

    @property
    def rpm(self) -> np.ndarray: ...  # pragma: no cover


@dataclass
class Segment:
    """One dwell plateau or ramp of a speed trace.

    Attributes
    ----------
    kind
        ``"dwell"`` or ``"ramp"``.
    t_start_s, t_stop_s
        Time span used [s] (for dwells: after settling).
    mean_rpm, std_rpm, min_rpm, max_rpm
        Speed statistics over the span.
    n_revolutions
        Revolutions in the span (speed integrated over time).
    settle_s
        Seconds excluded at the start of a dwell as settling (0 for ramps).
    rate_rpm_per_s
        Mean acceleration over the span (least-squares slope).
    """

    kind: str
    t_start_s: float
    t_stop_s: float
    mean_rpm: float
    std_rpm: float
    min_rpm: float
    max_rpm: float
    n_revolutions: float
    settle_s: float
    rate_rpm_per_s: float

    @property
    def duration_s(self) -> float:
        """Length of the span [s]."""
        return self.t_stop_s - self.t_start_s


def _rolling_slope(t: np.ndarray, y: np.ndarray, half_window_s: float | np.ndarray) -> np.ndarray:
    """Least-squares slope of y(t) over [t_i - h, t_i + h] for every i (cumulative sums)."""
    lo = np.searchsorted(t, t - half_window_s, side="left")
    hi = np.searchsorted(t, t + half_window_s, side="right")
    tc = t - t[0]
    c = [np.concatenate([[0.0], np.cumsum(v)]) for v in (np.ones_like(tc), tc, y, tc * tc, tc * y)]
    n, st, sy, stt, sty = (ci[hi] - ci[lo] for ci in c)
    den = n * stt - st * st
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = (n * sty - st * sy) / den
    return np.where(den > 0, slope, np.inf)


def _stats(kind: str, t: np.ndarray, rpm: np.ndarray, settle: float) -> Segment:
    dur = float(t[-1] - t[0]) if t.size > 1 else 0.0
    rate = float(np.polyfit(t - t[0], rpm, 1)[0]) if t.size > 2 and dur > 0 else 0.0
    nrev = float(np.trapezoid(rpm, t) / 60.0) if t.size > 1 else 0.0
    return Segment(
        kind=kind,
        t_start_s=float(t[0]),
        t_stop_s=float(t[-1]),
        mean_rpm=float(np.mean(rpm)),
        std_rpm=float(np.std(rpm)),
        min_rpm=float(np.min(rpm)),
        max_rpm=float(np.max(rpm)),
        n_revolutions=nrev,
        settle_s=settle,
        rate_rpm_per_s=rate,
    )


def segment_speed(
    speed: SpeedSamples,
    *,
    max_rate_rpm_per_s: float = 2.0,
    window_s: float = 1.0,
    settle_tol_rpm: float | None = None,
    min_dwell_s: float = 1.0,
    max_gap_s: float = 1.0,
    breaks_s: np.ndarray | None = None,
) -> list[Segment]:
    """:func:`segment_rpm` of ``speed.t_s`` and ``speed.rpm`` (same options).

    Parameters
    ----------
    speed
        Speed samples (e.g. one per revolution from the keyphasor), see
        :class:`SpeedSamples`.
    max_rate_rpm_per_s, window_s, settle_tol_rpm, min_dwell_s, max_gap_s, breaks_s
        As in :func:`segment_rpm`.

    Returns
    -------
    list of Segment
        Time-ordered dwells and ramps.
    """
    return segment_rpm(
        speed.t_s,
        speed.rpm,
        max_rate_rpm_per_s=max_rate_rpm_per_s,
        window_s=window_s,
        settle_tol_rpm=settle_tol_rpm,
        min_dwell_s=min_dwell_s,
        max_gap_s=max_gap_s,
        breaks_s=breaks_s,
    )


def segment_rpm(
    t_s: np.ndarray,
    rpm: np.ndarray,
    *,
    max_rate_rpm_per_s: float = 2.0,
    window_s: float = 1.0,
    settle_tol_rpm: float | None = None,
    min_dwell_s: float = 1.0,
    max_gap_s: float = 1.0,
    breaks_s: np.ndarray | None = None,
) -> list[Segment]:
    """Split a speed trace into dwell plateaus and ramps (criterion in the module docstring).

    Parameters
    ----------
    t_s
        Increasing speed sample times [s] (e.g. one per revolution from the keyphasor).
    rpm
        Speed at ``t_s`` [rpm].
    max_rate_rpm_per_s
        Largest local |d rpm/dt| of a steady sample.
    window_s
        Width of the centred window of the local slope fit [s].
    settle_tol_rpm
        Band around the plateau speed that a settled dwell stays in; default
        ``max(1 rpm, 0.5 % of the plateau speed)``.
    min_dwell_s
        Shortest dwell kept (after settling) [s].
    max_gap_s
        Gaps between speed samples longer than this split segments [s].
    breaks_s
        Times [s] where segments must be split whatever the gap length (e.g. the
        gaps of a keyphasor pulse train, :attr:`PulseRepair.gap_after`).

    Returns
    -------
    list of Segment
        Time-ordered dwells and ramps.
    """
    t = np.asarray(t_s, dtype=float)
    rpm = np.asarray(rpm, dtype=float)
    if t.size < 3:
        return [_stats("ramp", t, rpm, 0.0)] if t.size else []
    # the window holds at least ~3 speed samples (one per revolution from a keyphasor:
    # at 100 rpm a 1 s window would hold one or two and no slope)
    dt = np.diff(t)
    local = np.maximum(np.concatenate([dt[:1], dt]), np.concatenate([dt, dt[-1:]]))
    slope = _rolling_slope(t, rpm, np.maximum(0.5 * window_s, 1.5 * local))
    steady = np.abs(slope) <= max_rate_rpm_per_s
    gap = np.diff(t) > max_gap_s
    if breaks_s is not None and len(breaks_s):
        k = np.searchsorted(t, np.asarray(breaks_s, dtype=float)) - 1  # t[k] < break <= t[k+1]
        gap[k[(k >= 0) & (k < gap.size)]] = True
    # run boundaries: change of steadiness or a gap
    brk = np.flatnonzero((steady[1:] != steady[:-1]) | gap) + 1
    starts = np.concatenate([[0], brk])
    stops = np.concatenate([brk, [t.size]])
    dwell_spans: list[tuple[int, int, float]] = []
    for a, b in zip(starts, stops, strict=True):
        if not steady[a] or t[b - 1] - t[a] < min_dwell_s:
            continue
        seg_rpm = rpm[a:b]
        plateau = float(np.median(seg_rpm[(3 * seg_rpm.size) // 4 :]))
        tol = settle_tol_rpm if settle_tol_rpm is not None else max(1.0, 0.005 * abs(plateau))
        inside = np.abs(seg_rpm - plateau) <= tol
        out = np.flatnonzero(~inside)
        # settled: after the last excursion in the first half; end before the first excursion
        # in the second half
        half = seg_rpm.size // 2
        head = out[out < half]
        tail = out[out >= half]
        a2 = a + (int(head[-1]) + 1 if head.size else 0)
        b2 = a + (int(tail[0]) if tail.size else seg_rpm.size)
        if b2 - a2 >= 3 and t[b2 - 1] - t[a2] >= min_dwell_s:
            dwell_spans.append((a2, b2, float(t[a2] - t[a])))
    segments: list[Segment] = []
    pos = 0
    for a, b, settle in dwell_spans:
        if a - pos >= 2:
            segments.extend(_ramps(t, rpm, pos, a, gap))
        segments.append(_stats("dwell", t[a:b], rpm[a:b], settle))
        pos = b
    if t.size - pos >= 2:
        segments.extend(_ramps(t, rpm, pos, t.size, gap))
    return segments


def _ramps(t, rpm, a, b, gap) -> list[Segment]:
    """Ramp segments over [a, b), split at gaps."""
    cuts = [a] + [int(i) + 1 for i in np.flatnonzero(gap[a : b - 1]) + a] + [b]
    return [
        _stats("ramp", t[p:q], rpm[p:q], 0.0)
        for p, q in zip(cuts[:-1], cuts[1:], strict=True)
        if q - p >= 2
    ]
