"""The order-tracking driver: Recording -> :class:`MeasuredTrack` (docs/order-tracking.md).

``track(recording, orders=(0, 1, 2), slow_roll_rpm=None, ...)`` runs the steps of the
document, each in its own module:

1. **Speed reference** (:mod:`rotorlab.signal.reference`): keyphasor pulses (cleaned),
   a speed channel, dwell set-points with the probe segments, or the 1X line alone;
   everything but the keyphasor has no angular mark (flag ``tacholess``).
2. **Segmentation** into settled dwells and ramps (:mod:`rotorlab.signal.segment`).
3. **Analysis windows**: whole revolutions of each dwell (:func:`~rotorlab.signal.dwell.dwell_pulses`)
   and ramp windows of about ``ramp_window_s`` (:func:`~rotorlab.signal.ramp.ramp_windows`),
   read one after the other with a read-ahead thread (:mod:`rotorlab.signal.readahead`):
   memory is bounded by two windows, not by the recording.
4. **Dwells**: synchronous least squares, non-synchronous content, growth rate, flags,
   orbits of the orthogonal probe pairs (:mod:`rotorlab.signal.dwell`,
   :mod:`rotorlab.signal.pairs`).
5. **Ramps**: computed order tracking (:mod:`rotorlab.signal.ramp`).
6. **Summary**: ``no_data`` rows for set-points without a dwell (and dwells that cannot
   be fitted, with the reason), slow-roll vector subtraction, unstable speed ranges and
   resonance speeds (:mod:`rotorlab.signal.measured`).

**Pauses of the logger** (no probe samples, e.g. between the dwells of a stepped
run-up; :meth:`Recording.sample_spans`): the keyphasor cleaner inserts no pulses
across them, the speed trace is split at the resulting gaps of the pulse train, and
an analysis window never starts or ends in a pause nor spans a gap of the pulse train.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.signal.dwell import dwell_pulses, skipped_dwell, track_dwell
from rotorlab.signal.measured import (
    EXTRA_COLUMNS,
    MeasuredTrack,
    Resonance,
    TrackRows,
    apply_slow_roll,
    resonances_of_rows,
    unstable_ranges_of_rows,
)
from rotorlab.signal.options import TrackOptions
from rotorlab.signal.orbit import OrderOrbit
from rotorlab.signal.pairs import orthogonal_pairs
from rotorlab.signal.ramp import ramp_windows, track_ramp
from rotorlab.signal.readahead import read_ahead
from rotorlab.signal.reference import speed_reference
from rotorlab.signal.segment import Segment, segment_speed

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Recording

__all__ = ["EXTRA_COLUMNS", "MeasuredTrack", "Resonance", "TrackOptions", "track"]


@dataclasses.dataclass
class _Window:
    """One analysis window: a dwell, a ramp window, or a dwell without a window."""

    kind: str  # "dwell", "ramp" or "skip"
    segment: Segment
    pulses: np.ndarray | None  # whole revolutions of the window
    reason: str = ""  # why a "skip" dwell has no window
    read_span_s: tuple[float, float] | None = None


def track(
    recording: Recording,
    *,
    orders: Sequence[int] | None = None,
    slow_roll_rpm: float | None = None,
    probes: Sequence[str] | None = None,
    options: TrackOptions | None = None,
    label: str | None = None,
) -> MeasuredTrack:
    """Measured order track of a recording (dwells and ramps), with flags and evidence.

    Parameters
    ----------
    recording
        A :class:`rotorlab.io.Recording`.
    orders
        Orders to estimate (0 = static offset); default ``options.orders``
        (``(0, 1, 2)`` without options).
    slow_roll_rpm
        Subtract the order vectors of the dwell nearest this speed (runout
        compensation, orders >= 1); the dwell used is reported.
    probes
        Probes to track (default: all).
    options
        Further :class:`TrackOptions`; ``orders``/``slow_roll_rpm``/``probes`` given
        here (not ``None``) override its fields, the others keep the options' values.
    label
        Label of the track (default: the recording's file name).

    Returns
    -------
    MeasuredTrack

    Raises
    ------
    RecordingError
        If no speed reference can be established or a probe is unknown.
    """
    opt = _merged_options(options, orders=orders, slow_roll_rpm=slow_roll_rpm, probes=probes)
    names = _probe_names(recording, opt)
    notes: list[str] = []
    spans = recording.sample_spans(names)
    # 1. speed reference
    ref = speed_reference(
        recording,
        names,
        sample_spans_s=spans,
        tacholess_rpm_range=opt.tacholess_rpm_range,
        max_window_s=opt.max_window_s,
    )
    notes.extend(ref.notes)
    # 2. segmentation (the set-point and tacho-less references are segments already)
    segments = ref.segments
    if segments is None:
        segments = segment_speed(ref.speed, breaks_s=ref.gap_times_s, **opt.segment)
    # 3. analysis windows, read one after the other
    windows = _analysis_windows(segments, ref.pulses_s, opt, spans, ref.gap_times_s)
    rows = TrackRows()
    orbits: list[OrderOrbit] = []
    spectra: list[tuple[str, float, Any]] = []
    pairs = orthogonal_pairs(recording, names)
    rot_sign = -1 if (recording.metadata.rotation_sense or "positive_x") == "negative_x" else 1
    signals = read_ahead(recording, names, [w.read_span_s for w in windows], prefetch=opt.prefetch)
    for win, sigs in zip(windows, signals, strict=True):
        seg, pw = win.segment, win.pulses
        if win.kind == "skip":
            skipped_dwell(rows, names, opt.orders, seg, win.reason, notes)
        elif win.kind == "dwell":  # 4. dwells
            mark, n_orb, n_spec = rows.checkpoint(), len(orbits), len(spectra)
            try:
                track_dwell(
                    rec=recording,
                    seg=seg,
                    pw=pw,
                    sigs=sigs,
                    opt=opt,
                    rows=rows,
                    orbits=orbits,
                    pairs=pairs,
                    rot_sign=rot_sign,
                    tacholess=ref.tacholess,
                    spectra=spectra,
                    notes=notes,
                )
            except (ValueError, np.linalg.LinAlgError) as exc:  # this dwell only
                rows.rollback(mark)
                del orbits[n_orb:], spectra[n_spec:]
                reason = f"fit failed: {exc}"
                skipped_dwell(rows, names, opt.orders, seg, reason, notes, pw=pw)
        else:  # 5. ramps
            track_ramp(sigs=sigs, pw=pw, opt=opt, rows=rows, tacholess=ref.tacholess)
    # 6. summary: set-points without a dwell, slow roll, unstable ranges, resonances
    _no_data_rows(recording, names, segments, opt, rows)
    arr = rows.arrays()
    slow = None
    if opt.slow_roll_rpm is not None:
        slow = apply_slow_roll(arr, opt.slow_roll_rpm, notes)
    arr.pop("_complex")
    return MeasuredTrack(
        label=label or (recording.sources[0].name if recording.sources else "memory"),
        rows=arr,
        segments=segments,
        speed=ref.speed,
        speed_source=ref.source,
        pulse_repair=ref.repair,
        unstable_ranges_rpm=unstable_ranges_of_rows(arr),
        resonances=resonances_of_rows(arr),
        slow_roll=slow,
        orbits=orbits,
        notes=notes,
        spectra=spectra,
    )


def _merged_options(options, *, orders, slow_roll_rpm, probes) -> TrackOptions:
    """``options`` with the keyword arguments that were given (not ``None``)."""
    given: dict[str, Any] = {}
    if orders is not None:
        given["orders"] = tuple(int(n) for n in orders)
    if slow_roll_rpm is not None:
        given["slow_roll_rpm"] = slow_roll_rpm
    if probes is not None:
        given["probes"] = tuple(probes)
    return dataclasses.replace(options or TrackOptions(), **given)


def _probe_names(rec, opt) -> list[str]:
    where = str(rec.sources[0]) if rec.sources else "<memory>"
    names = list(opt.probes) if opt.probes is not None else list(rec.probes)
    for p in names:
        if p not in rec.probes:
            raise RecordingError(
                f"no probe {p!r}; the recording has probes {sorted(rec.probes)}",
                path=where,
                key=p,
            )
    if not names:
        raise RecordingError("recording has no probes to track", path=where)
    return names


def _analysis_windows(segments, pulses, opt, spans, gap_t) -> list[_Window]:
    """The windows to read and track, in time order (dwells without a window included,
    so that their ``no_data`` rows keep the time order)."""
    out = []
    for seg in segments:
        if seg.mean_rpm < opt.min_rpm:
            continue
        if seg.kind == "dwell":
            pw, why = dwell_pulses(
                seg, pulses, max_window_s=opt.max_window_s, sample_spans_s=spans, gap_times_s=gap_t
            )
            if pw is None:
                out.append(_Window("skip", seg, None, reason=why))
            else:
                out.append(_Window("dwell", seg, pw, read_span_s=(float(pw[0]), float(pw[-1]))))
        elif opt.ramps:
            out.extend(
                _Window("ramp", seg, pw, read_span_s=(a, b))
                for pw, a, b in ramp_windows(seg, pulses, opt)
            )
    return out


def _no_data_rows(rec, names, segments, opt, rows) -> None:
    """``no_data`` rows for the metadata set-points without a dwell."""
    setp = rec.metadata.dwell_setpoints_rpm
    if not setp:
        return
    dw = np.array([s.mean_rpm for s in segments if s.kind == "dwell"])
    for sp in setp:
        tol = max(opt.setpoint_tol_rpm, 0.01 * sp)
        if dw.size and np.min(np.abs(dw - sp)) <= tol:
            continue
        rows.add_no_data(names, opt.orders, sp, segment="setpoint", n_revolutions=0)
