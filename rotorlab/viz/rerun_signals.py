"""Content of the Rerun view on the ``time`` timeline: signals.

Raw probe traces (every sample, bulk-logged with ``send_columns``), the speed and the
keyphasor marks, and the 1X/2X waveforms reconstructed from the order track (the
per-window orbit, vectors and spectrum are in :mod:`rotorlab.viz.rerun_windows`).
Displacements are logged in micrometres (entity and series names say so); the
entity paths are documented in docs/rerun-view.md. ``rr`` (the rerun module) is
passed in by :mod:`rotorlab.viz.rerun_view`, which is the only importer of rerun.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

#: Metres -> micrometres (every displacement in the view is in um).
UM_PER_M = 1e6
#: Points per revolution at which the 1X/2X waveforms are evaluated (exact formula, not data).
WAVE_POINTS_PER_REV = 64
#: Raw samples are sent in blocks of this length (seconds of recording).
RAW_BLOCK_S = 2.5

ORDER_COLORS = {1: (70, 150, 240), 2: (60, 200, 90)}


class NsTimeColumn:
    """A ``time`` column (rerun's ``TimeColumnLike`` protocol) from int64 nanoseconds.

    ``rr.TimeColumn(duration=float_seconds)`` goes through numpy timedelta64, which pyarrow
    converts element by element (measured 20 ms per 200 000 samples, more than the rest of
    the logging); an int64 array becomes an arrow duration array without a copy.
    """

    def __init__(self, ns: np.ndarray, timeline: str = "time") -> None:
        import pyarrow as pa

        self.timeline = timeline
        self._arr = pa.array(np.ascontiguousarray(ns, dtype=np.int64), pa.duration("ns"))

    @classmethod
    def from_seconds(cls, t_s: np.ndarray, timeline: str = "time") -> NsTimeColumn:
        """From float seconds, rounded to the nearest nanosecond."""
        return cls(np.round(np.asarray(t_s, float) * 1e9).astype(np.int64), timeline)

    def timeline_name(self) -> str:
        return self.timeline

    def as_arrow_array(self) -> Any:
        return self._arr


PROBE_COLORS = ((120, 120, 120), (150, 150, 150))


def log_raw(
    rr: Any,
    rec: Any,
    probes: Sequence[str],
    *,
    stream: Any,
    tick: Callable[[float], None] | None = None,
    capture: Sequence[tuple[float, float] | None] = (),
    captured: dict[int, dict[str, list[np.ndarray]]] | None = None,
) -> dict[str, int]:
    """Send every sample of each probe on ``time`` as ``/signals/<probe>`` [um].

    ``capture``: time spans ``[a, b)`` [s] whose samples [m] are also copied into
    ``captured[span index][probe]`` (pieces in time order) while the blocks stream by, so
    that short excerpts (the raw orbits) need no second read of the file.

    The raw trace is the parent entity of the filtered ones (``/signals/<probe>/1X``), so
    the viewer draws it first and the filtered waveforms on top.
    """
    counts = {}
    for k, p in enumerate(probes):
        stream.log(
            f"signals/{p}",
            rr.SeriesLines(
                names=f"{p} raw [um]",
                colors=PROBE_COLORS[k % 2],
                widths=1.0,
                aggregation_policy="minmax",
            ),
            static=True,
        )
        n = 0
        for blk in rec.iter_blocks([p], block_s=RAW_BLOCK_S):
            x = blk.samples[p]
            if blk.times_s is None:  # uniform: integer ns offsets from the block start
                dt_ns = np.round(np.arange(x.size) * (1e9 / blk.sample_rate_hz)).astype(np.int64)
                tcol = NsTimeColumn(int(round(blk.t0_s * 1e9)) + dt_ns)
            else:
                tcol = NsTimeColumn.from_seconds(blk.times_s)
            stream.send_columns(
                f"signals/{p}",
                indexes=[tcol],
                columns=rr.Scalars.columns(scalars=x * UM_PER_M),
            )
            if captured is not None and len(capture):
                _capture(blk, x, p, capture, captured)
            n += x.size
            if tick is not None:
                tick(x.size / 1e6)
        counts[p] = n
    return counts


def _capture(blk, x, probe, spans, captured) -> None:
    t = blk.times()
    for k, span in enumerate(spans):
        if span is None or span[1] <= t[0] or span[0] > t[-1]:
            continue
        i0, i1 = np.searchsorted(t, span[0]), np.searchsorted(t, span[1])
        if i1 > i0:
            captured.setdefault(k, {}).setdefault(probe, []).append(x[i0:i1].copy())


def log_speed(rr: Any, speed: Any, pulses: np.ndarray | None, *, stream: Any) -> None:
    """``/speed/rpm`` (speed trace) and ``/speed/keyphasor`` (one point per mark) on ``time``."""
    stream.log(
        "speed/rpm",
        rr.SeriesLines(names=f"speed [rpm] ({speed.source})", colors=(200, 200, 200)),
        static=True,
    )
    stream.send_columns(
        "speed/rpm",
        indexes=[NsTimeColumn.from_seconds(speed.t_s)],
        columns=rr.Scalars.columns(scalars=np.asarray(speed.rpm, float)),
    )
    if pulses is None or pulses.size < 2:
        return
    rpm_at = np.interp(pulses, speed.t_s, speed.rpm)
    stream.log(
        "speed/keyphasor",
        rr.SeriesPoints(
            names="keyphasor mark (at speed [rpm])",
            colors=(255, 170, 0),
            markers="diamond",
            marker_sizes=1.5,
        ),
        static=True,
    )
    stream.send_columns(
        "speed/keyphasor",
        indexes=[NsTimeColumn.from_seconds(pulses)],
        columns=rr.Scalars.columns(scalars=rpm_at),
    )


def order_waveforms(
    track: Any,
    pulses: np.ndarray,
    probe: str,
    order: int,
    segments: Sequence[Any] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and values [m] of ``A_n cos(n theta(t) - phi_n)`` over the tracked windows.

    ``theta`` rises by 2 pi between consecutive keyphasor marks; within a revolution the
    times of uniform angle steps come from a monotone cubic (PCHIP) through (mark number,
    mark time); each revolution inside a window takes that window's ``A_n, phi_n``.
    Ramp rows carry their window centre only (``t_start_s == t_stop_s``); they cover the
    ramp segment (of ``segments``) around that centre, and a revolution goes to the window
    whose centre is nearest. A NaN separates windows that do not touch (a gap in the line).
    """
    from scipy.interpolate import PchipInterpolator

    r = track
    sel = (
        (r.probe == probe)
        & (r.order == order)
        & np.isfinite(r.amplitude_m)
        & np.isfinite(r.phase_deg)
    )
    t0 = r.extra["t_start_s"][sel].astype(float)
    t1 = r.extra["t_stop_s"][sel].astype(float)
    amp, ph = r.amplitude_m[sel], np.radians(r.phase_deg[sel])
    if not t0.size or pulses.size < 2:
        return np.empty(0), np.empty(0)
    point = t0 == t1  # ramp rows: window centre only
    c = np.where(point, t0, 0.5 * (t0 + t1))
    for seg in segments:
        inside = point & (t0 >= seg.t_start_s) & (t0 <= seg.t_stop_s)
        t0 = np.where(inside, seg.t_start_s, t0)
        t1 = np.where(inside, seg.t_stop_s, t1)
    rev_a, rev_b = pulses[:-1], pulses[1:]
    mid = 0.5 * (rev_a + rev_b)
    eps = 1e-6 * (rev_b - rev_a)
    j = np.full(mid.size, -1)
    # a revolution inside a dwell window takes that window; else the ramp row whose centre
    # is nearest, if that row's ramp segment covers the revolution
    for group in (np.flatnonzero(~point), np.flatnonzero(point)):
        if not group.size:
            continue
        g = group[np.argsort(c[group])]
        cand = g[np.clip(np.searchsorted(0.5 * (c[g][1:] + c[g][:-1]), mid), 0, g.size - 1)]
        cover = (rev_a >= t0[cand] - eps) & (rev_b <= t1[cand] + eps) & (j < 0)
        j[cover] = cand[cover]
    keep = j >= 0
    rev_i = np.flatnonzero(keep)  # revolution k runs from pulses[k] to pulses[k + 1]
    rev_a, rev_b, j, eps = rev_a[keep], rev_b[keep], j[keep], eps[keep]
    if not j.size:
        return np.empty(0), np.empty(0)
    m = WAVE_POINTS_PER_REV
    frac = np.arange(m + 1) / m  # both ends of each revolution
    # shaft angle 2 pi k at mark k; times at uniform angle steps from a monotone cubic
    # through (k, mark time), which follows the acceleration within a revolution
    t_of_rev = PchipInterpolator(np.arange(pulses.size, dtype=float), pulses)
    t = t_of_rev(rev_i[:, None] + frac[None, :])
    x = amp[j, None] * np.cos(order * 2 * np.pi * frac[None, :] - ph[j, None])
    # drop the duplicate first point of a revolution that continues the previous one
    cont = np.r_[False, (np.abs(rev_a[1:] - rev_b[:-1]) < eps[1:]) & (j[1:] == j[:-1])]
    t_parts, x_parts = [], []
    start = 0
    for k in range(1, j.size + 1):
        if k == j.size or not cont[k]:
            tt = np.concatenate([t[start, :1], t[start:k, 1:].ravel()])
            xx = np.concatenate([x[start, :1], x[start:k, 1:].ravel()])
            if t_parts:
                t_parts.append(np.array([0.5 * (t_parts[-1][-1] + tt[0])]))
                x_parts.append(np.array([np.nan]))
            t_parts.append(tt)
            x_parts.append(xx)
            start = k
    return np.concatenate(t_parts), np.concatenate(x_parts)


def log_waveforms(
    rr: Any,
    track: Any,
    pulses: np.ndarray,
    probes: Sequence[str],
    *,
    stream: Any,
    segments: Sequence[Any] = (),
) -> dict[str, int]:
    """``/signals/<probe>/1X`` and ``/2X`` [um] on ``time``; returns points per series."""
    counts = {}
    for p in probes:
        for n in (1, 2):
            t, x = order_waveforms(track, pulses, p, n, segments)
            if not t.size:
                continue
            path = f"signals/{p}/{n}X"
            stream.log(
                path,
                rr.SeriesLines(names=f"{p} {n}X filtered [um]", colors=ORDER_COLORS[n], widths=1.5),
                static=True,
            )
            stream.send_columns(
                path,
                indexes=[NsTimeColumn.from_seconds(t)],
                columns=rr.Scalars.columns(scalars=x * UM_PER_M),
            )
            counts[path] = int(np.isfinite(x).sum())
    return counts
