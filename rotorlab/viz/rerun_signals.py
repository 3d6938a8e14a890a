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


class _Float64Batch:
    """float64 values as a rerun component batch (``ComponentBatchLike``), without a copy."""

    def __init__(self, values: np.ndarray) -> None:
        import pyarrow as pa

        self._arr = pa.array(np.ascontiguousarray(values, dtype=np.float64))

    def as_arrow_array(self) -> Any:
        return self._arr


def scalar_column(rr: Any, values: np.ndarray, offsets: np.ndarray | None = None) -> Any:
    """``Scalars:scalars`` column for ``send_columns``: one row per entry of ``values``
    (shape ``(n,)``), or per row of ``values`` (shape ``(n, k)``: ``k`` scalars per row,
    i.e. ``k`` series of one entity).

    Equivalent to ``rr.Scalars.columns(scalars=values)`` (a list array of rows of
    length 1 or ``k``), built from the float64 buffer directly: ``Scalars.columns``
    validates and converts element-wise (measured 0.2 s per 12 M samples, 40 % of rerun's
    own send cost). ``offsets``: a reusable ``arange(>= n + 1, dtype=int32)`` (used for
    ``k == 1``).
    """
    v = np.asarray(values)
    n = v.shape[0]
    k = 1 if v.ndim == 1 else v.shape[1]
    if k == 1:
        off = np.arange(n + 1, dtype=np.int32) if offsets is None else offsets[: n + 1]
    else:
        off = np.arange(0, n * k + 1, k, dtype=np.int32)
    return rr.ComponentColumn(
        rr.Scalars.descriptor_scalars(), _Float64Batch(v.reshape(-1)), offsets=off
    )


class _ArrowColumn:
    """A ready arrow list array (one list per row) as a ``send_columns`` column."""

    def __init__(self, descriptor: Any, arr: Any) -> None:
        self._descriptor, self._arr = descriptor, arr

    def component_descriptor(self) -> Any:
        return self._descriptor

    def as_arrow_array(self) -> Any:
        return self._arr


def strips_column(rr: Any, paths: Sequence[np.ndarray | None]) -> Any:
    """``LineStrips2D:strips`` column, one row per entry: its (n, 2) strip, or no strip
    where ``None`` (an empty row draws nothing).

    Built from one concatenated float32 buffer; ``LineStrips2D.columns`` converts point
    by point (measured 0.1 s for 800 strips).
    """
    import pyarrow as pa

    strips = [np.asarray(p, dtype=np.float32).reshape(-1, 2) for p in paths if p is not None]
    n_pts = np.array([len(p) for p in strips], dtype=np.int64)
    xy = np.concatenate(strips).ravel() if strips else np.empty(0, np.float32)
    points = pa.FixedSizeListArray.from_arrays(pa.array(xy), 2)
    per_strip = pa.ListArray.from_arrays(
        pa.array(np.r_[0, np.cumsum(n_pts)].astype(np.int32)), points
    )
    per_row = np.r_[0, np.cumsum([0 if p is None else 1 for p in paths])].astype(np.int32)
    col = pa.ListArray.from_arrays(pa.array(per_row), per_strip)
    # rerun's exact type (non-nullable items): the viewer ignores strips of any other type
    ref = next(iter(rr.LineStrips2D.columns(strips=[np.zeros((1, 2))]))).as_arrow_array().type
    return _ArrowColumn(rr.LineStrips2D.descriptor_strips(), col.cast(ref))


def tensor_column(rr: Any, descriptor: Any, rows: Sequence[np.ndarray]) -> Any:
    """A column of 1-D float64 tensors (``TensorData``, e.g. ``BarChart:values``), one per
    row, built from one concatenated buffer in rerun's ``TensorData`` arrow layout (taken
    from a one-bar chart); ``rr.BarChart`` per row converts each (measured 10-20x slower)."""
    import pyarrow as pa

    proto = rr.BarChart(np.zeros(1)).as_component_batches()[0].as_arrow_array().type
    shape_t, names_t, buf_t = (proto.field(i).type for i in range(3))
    k = len(rows)
    n = np.array([r.size for r in rows], dtype=np.uint64)
    shape = pa.ListArray.from_arrays(pa.array(np.arange(k + 1, dtype=np.int32)), pa.array(n))
    names = [buf_t.field(i).name for i in range(buf_t.num_fields)]
    children = [pa.nulls(0, type=buf_t.field(i).type) for i in range(buf_t.num_fields)]
    f64 = names.index("F64")
    values = np.concatenate(rows).astype(np.float64) if k else np.empty(0)
    children[f64] = pa.ListArray.from_arrays(
        pa.array(np.r_[0, np.cumsum(n)].astype(np.int32)), pa.array(values)
    ).cast(buf_t.field(f64).type)
    types = pa.array(np.full(k, buf_t.type_codes[f64], dtype=np.int8))
    offs = pa.array(np.arange(k, dtype=np.int32))
    buffer = pa.Array.from_buffers(
        type=buf_t,
        length=k,
        buffers=[None, types.buffers()[1], offs.buffers()[1]],
        children=children,
    )
    col = pa.StructArray.from_arrays(
        [shape.cast(shape_t), pa.nulls(k, type=names_t), buffer], fields=list(proto)
    )
    return rr.ComponentColumn(descriptor, _ArrowBatch(col))


class _ArrowBatch:
    """A ready arrow array as a rerun component batch (``ComponentBatchLike``)."""

    def __init__(self, arr: Any) -> None:
        self._arr = arr

    def as_arrow_array(self) -> Any:
        return self._arr


def shared_clock(rec: Any, probes: Sequence[str]) -> bool:
    """Whether all ``probes`` (two or more) share one sample clock (rate, start, length,
    segments), i.e. ``rec.iter_blocks`` streams them together; then their raw traces go
    into one entity, one row per sample instant."""
    from rotorlab.io import RecordingError

    if len(probes) < 2:
        return False
    it = rec.iter_blocks(list(probes), block_s=1e-3)
    try:
        next(it, None)
    except RecordingError:
        return False
    finally:
        it.close()
    return True


def raw_entity(probes: Sequence[str], probe: str, shared: bool) -> tuple[str, int]:
    """(entity path, series index) of ``probe``'s raw trace: ``/signals`` (series
    ``probes.index(probe)``) when the probes share one clock, else ``/signals/<probe>``."""
    if shared:
        return "signals", list(probes).index(probe)
    return f"signals/{probe}", 0


def log_raw(
    rr: Any,
    rec: Any,
    probes: Sequence[str],
    *,
    stream: Any,
    shared: bool | None = None,
    tick: Callable[[float], None] | None = None,
    capture: Sequence[tuple[float, float] | None] = (),
    captured: dict[int, dict[str, list[np.ndarray]]] | None = None,
) -> dict[str, int]:
    """Send every sample of each probe on ``time`` [um]; returns samples per probe.

    Probes that share one sample clock (``shared``; :func:`shared_clock` when ``None``)
    go into one entity ``/signals``, one row per sample instant carrying one scalar per
    probe (series ``<probe> raw [um]`` in the order of ``probes``): rerun's per-row cost
    (row id, time, list offset: 28 bytes) is paid once for all probes. Otherwise each
    probe is its own entity ``/signals/<probe>``. One ``send_columns`` per entity and
    block of RAW_BLOCK_S. ``capture``: time spans ``[a, b)`` [s] whose samples [m] are
    also copied into ``captured[span index][probe]`` (pieces in time order) while the
    blocks stream by, so that short excerpts (the raw orbits) need no second read.

    The raw entity is the parent of the filtered ones (``/signals/<probe>/1X``), so the
    viewer draws it first and the filtered waveforms on top.
    """
    probes = list(probes)
    if shared is None:
        shared = shared_clock(rec, probes)
    names = [f"{p} raw [um]" for p in probes]
    colors = [PROBE_COLORS[k % 2] for k in range(len(probes))]
    style = {"widths": 1.0, "aggregation_policy": "minmax"}
    if shared:
        stream.log("signals", rr.SeriesLines(names=names, colors=colors, **style), static=True)
        groups = [probes]
    else:
        for p, name, color in zip(probes, names, colors, strict=True):
            stream.log(
                f"signals/{p}", rr.SeriesLines(names=name, colors=color, **style), static=True
            )
        groups = [[p] for p in probes]
    counts = dict.fromkeys(probes, 0)
    offsets = np.empty(0, dtype=np.int32)
    dt_ns: dict[float, np.ndarray] = {}  # per sample rate: ns offsets from a block start
    spans = [(k, s) for k, s in enumerate(capture) if s is not None]
    for group in groups:
        for blk in rec.iter_blocks(group, block_s=RAW_BLOCK_S):
            n = blk.n_samples
            if offsets.size < n + 1:
                offsets = np.arange(n + 1, dtype=np.int32)
            if blk.times_s is None:  # uniform: integer ns offsets from the block start
                fs = blk.sample_rate_hz
                d = dt_ns.get(fs)
                if d is None or d.size < n:
                    d = dt_ns[fs] = np.round(np.arange(n) * (1e9 / fs)).astype(np.int64)
                tcol = NsTimeColumn(int(round(blk.t0_s * 1e9)) + d[:n])
                t_last = blk.t0_s + (n - 1) / fs
            else:
                tcol = NsTimeColumn.from_seconds(blk.times_s)
                t_last = float(blk.times_s[-1])
            hit = [ks for ks in spans if ks[1][0] <= t_last and ks[1][1] > blk.t0_s]
            t = blk.times() if hit and captured is not None else None
            um = np.empty((n, len(group))) if shared else None
            for i, p in enumerate(group):
                x = blk.samples[p]
                if um is not None:
                    np.multiply(x, UM_PER_M, out=um[:, i])
                else:
                    stream.send_columns(
                        f"signals/{p}",
                        indexes=[tcol],
                        columns=[scalar_column(rr, x * UM_PER_M, offsets)],
                    )
                if t is not None:
                    _capture(t, x, p, hit, captured)
                counts[p] += x.size
            if um is not None:
                stream.send_columns("signals", indexes=[tcol], columns=[scalar_column(rr, um)])
            if tick is not None:
                tick(n * len(group) / 1e6)
    return counts


def _capture(t, x, probe, spans, captured) -> None:
    for k, (a, b) in spans:
        i0, i1 = np.searchsorted(t, a), np.searchsorted(t, b)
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
    *,
    rev_times: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and values [m] of ``A_n cos(n theta(t) - phi_n)`` over the tracked windows.

    ``theta`` rises by 2 pi between consecutive keyphasor marks; within a revolution the
    times of uniform angle steps come from a monotone cubic (PCHIP) through (mark number,
    mark time); each revolution inside a window takes that window's ``A_n, phi_n``.
    Ramp rows carry their window centre only (``t_start_s == t_stop_s``); they cover the
    ramp segment (of ``segments``) around that centre, and a revolution goes to the window
    whose centre is nearest. A NaN separates windows that do not touch (a gap in the line).
    ``rev_times``: :func:`revolution_times` of ``pulses`` (computed here when not given;
    pass it to share it between probes and orders).
    """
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
    if rev_times is None:
        rev_times = revolution_times(pulses)
    m = WAVE_POINTS_PER_REV
    frac = np.arange(m + 1) / m  # both ends of each revolution
    t = rev_times[rev_i]
    x = amp[j, None] * np.cos(order * 2 * np.pi * frac[None, :] - ph[j, None])
    # a revolution that continues the previous one (same window, touching) drops its
    # duplicate first point; a new run of revolutions starts after a NaN (a gap in the line)
    cont = np.r_[False, (np.abs(rev_a[1:] - rev_b[:-1]) < eps[1:]) & (j[1:] == j[:-1])]
    keep = np.ones(t.shape, dtype=bool)
    keep[:, 0] = ~cont
    tt, xx = t[keep], x[keep]
    new = np.flatnonzero(~cont)[1:]
    at = (np.cumsum(m + (~cont)) - (m + (~cont)))[new]  # index of each new run's first point
    gap_t = 0.5 * (t[new - 1, -1] + t[new, 0])
    return np.insert(tt, at, gap_t), np.insert(xx, at, np.nan)


def revolution_times(pulses: np.ndarray) -> np.ndarray:
    """``(revolutions, WAVE_POINTS_PER_REV + 1)`` times [s] of uniform shaft-angle steps
    (both ends) of each revolution between consecutive marks: shaft angle 2 pi k at mark
    k, times from a monotone cubic (PCHIP) through (k, mark time), which follows the
    acceleration within a revolution."""
    from scipy.interpolate import PchipInterpolator

    frac = np.arange(WAVE_POINTS_PER_REV + 1) / WAVE_POINTS_PER_REV
    t_of_rev = PchipInterpolator(np.arange(pulses.size, dtype=float), pulses)
    return t_of_rev(np.arange(pulses.size - 1)[:, None] + frac[None, :])


#: Entity of the 1X/2X waveforms of all probes when they share one time grid.
FILTERED_ENTITY = "signals/filtered"


def log_waveforms(
    rr: Any,
    track: Any,
    pulses: np.ndarray,
    probes: Sequence[str],
    *,
    stream: Any,
    segments: Sequence[Any] = (),
) -> dict[str, int]:
    """The 1X/2X waveforms [um] of each probe on ``time``; returns finite points per
    series ``<probe>/<n>X``.

    The waveforms of all probes and orders are evaluated at the same shaft angles of the
    same revolutions (one PCHIP), so their times normally coincide: then they are the
    series of one entity ``/signals/filtered`` (one row per time, one scalar per series,
    named ``<probe> <n>X filtered [um]``, in the order probe by probe, 1X then 2X), which
    pays rerun's per-row cost once. Where they do not (an order missing in some window
    of one probe, or everywhere), each is its own entity ``/signals/<probe>/<n>X``.
    """
    rev_times = revolution_times(pulses) if pulses.size >= 2 else None
    series = []
    for p in probes:
        for n in (1, 2):
            t, x = order_waveforms(track, pulses, p, n, segments, rev_times=rev_times)
            if t.size:
                series.append((p, n, t, x))
    counts = {f"{p}/{n}X": int(np.isfinite(x).sum()) for p, n, _, x in series}
    if not series:
        return counts
    names = [f"{p} {n}X filtered [um]" for p, n, _, _ in series]
    colors = [ORDER_COLORS[n] for _, n, _, _ in series]
    t0 = series[0][2]
    complete = len(series) == 2 * len(probes)  # the blueprint's series order
    if complete and all(np.array_equal(s[2], t0) for s in series[1:]):
        stream.log(
            FILTERED_ENTITY, rr.SeriesLines(names=names, colors=colors, widths=1.5), static=True
        )
        stream.send_columns(
            FILTERED_ENTITY,
            indexes=[NsTimeColumn.from_seconds(t0)],
            columns=[scalar_column(rr, np.column_stack([s[3] for s in series]) * UM_PER_M)],
        )
        return counts
    for (p, n, t, x), name, color in zip(series, names, colors, strict=True):
        path = f"signals/{p}/{n}X"
        stream.log(path, rr.SeriesLines(names=name, colors=color, widths=1.5), static=True)
        stream.send_columns(
            path,
            indexes=[NsTimeColumn.from_seconds(t)],
            columns=[scalar_column(rr, x * UM_PER_M)],
        )
    return counts
