"""The order-tracking driver: Recording -> :class:`MeasuredTrack` (design.md §1, §3).

``track(recording, orders=(0, 1, 2), slow_roll_rpm=None, ...)``

1. **Speed reference**, in order of preference: keyphasor pulses (cleaned, see
   :mod:`rotorlab.signal.keyphasor`); a speed channel (pulses integrated from it);
   dwell set-points with the probe segments (one segment per dwell file) refined
   from the 1X line; the 1X line alone. Everything but the keyphasor has no
   angular mark, so phases are relative to an arbitrary origin and every row
   carries the ``tacholess`` flag.
2. **Segmentation** into settled dwells and ramps (:mod:`rotorlab.signal.segment`).
3. **Dwells**: the window is cut to whole revolutions (keyphasor pulse to pulse),
   at most the last ``max_window_s`` seconds of the settled dwell (bounded
   memory); the orders are fitted by least squares (:mod:`rotorlab.signal.orders`);
   the residual gives the non-synchronous RMS and dominant frequency (Welch, last
   32 revolutions) and the envelope growth rate (slope of log envelope vs time:
   per-revolution residual RMS, or the Hilbert envelope of the band-passed residual
   when a non-synchronous line stands out); flags per :mod:`rotorlab.signal.flags`.
4. **Ramps**: computed order tracking in windows of ``ramp_window_s`` (padded
   for the filters), blocks of ``revs_per_block`` revolutions
   (:mod:`rotorlab.signal.angle`).
5. ``no_data`` rows for set-points in the metadata without a dwell, and for dwells
   that cannot be fitted (too few whole revolutions between pauses of the samples,
   too few samples): the reason is in the ``reason`` column and in the notes, and the
   other dwells are tracked; slow-roll vector subtraction; unstable speed ranges and
   resonance speeds.

**Pauses of the logger** (no probe samples, e.g. between the dwells of a stepped
run-up; :meth:`Recording.sample_spans`): the keyphasor cleaner inserts no pulses
across them, the speed trace is split at the resulting gaps of the pulse train, and
an analysis window never starts or ends in a pause nor spans a gap of the pulse train.

Samples are read per window with ``Recording.read_many(t_start=, t_stop=)`` (the next
window is read ahead in a worker thread): memory is bounded by two windows, not by
the recording.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.signal.flags import FlagOptions, clip_stats, growth_rate, point_flags
from rotorlab.signal.keyphasor import (
    SpeedTrace,
    clean_pulses,
    pulses_from_speed,
    speed_from_pulses,
    tacholess_speed,
)
from rotorlab.signal.measured import (
    EXTRA_COLUMNS,
    MeasuredTrack,
    Resonance,
    _resonances,
    _Rows,
    _slow_roll,
    _unstable_ranges,
)
from rotorlab.signal.nonsync import nonsync_content
from rotorlab.signal.orbit import OrderOrbit, order_orbit, to_yz
from rotorlab.signal.orders import fit_orders, shaft_angle
from rotorlab.signal.segment import Segment, segment_speed

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Recording

__all__ = ["EXTRA_COLUMNS", "MeasuredTrack", "Resonance", "TrackOptions", "track"]

TWO_PI = 2.0 * np.pi


@dataclass
class TrackOptions:
    """Options of :func:`track` (see its docstring)."""

    orders: tuple[int, ...] = (0, 1, 2)
    slow_roll_rpm: float | None = None
    probes: tuple[str, ...] | None = None
    max_window_s: float = 60.0
    min_rpm: float = 30.0
    ramps: bool = True
    ramp_window_s: float = 5.0
    samples_per_rev: int = 32
    revs_per_block: int = 8
    ramp_overlap: float = 0.5
    nonsync_revs: int = 32
    sync_orders_max: int = 64
    prefetch: bool = True
    spectra: bool = False
    spectrum_resolution_hz: float = 0.5
    spectrum_max_s: float = 16.0
    setpoint_tol_rpm: float = 10.0
    tacholess_rpm_range: tuple[float, float] | None = None
    flags: FlagOptions = field(default_factory=FlagOptions)
    segment: dict[str, float] = field(default_factory=dict)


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
    import dataclasses

    given: dict[str, Any] = {}
    if orders is not None:
        given["orders"] = tuple(int(n) for n in orders)
    if slow_roll_rpm is not None:
        given["slow_roll_rpm"] = slow_roll_rpm
    if probes is not None:
        given["probes"] = tuple(probes)
    opt = dataclasses.replace(options or TrackOptions(), **given)
    where = str(recording.sources[0]) if recording.sources else "<memory>"
    names = list(opt.probes) if opt.probes is not None else list(recording.probes)
    for p in names:
        if p not in recording.probes:
            raise RecordingError(
                f"no probe {p!r}; the recording has probes {sorted(recording.probes)}",
                path=where,
                key=p,
            )
    if not names:
        raise RecordingError("recording has no probes to track", path=where)
    notes: list[str] = []
    spans = recording.sample_spans(names)
    pulses, repair, speed, source, segments = _speed_reference(
        recording, names, opt, where, notes, spans
    )
    gap_t = (
        np.empty(0)
        if repair is None or not repair.n_gaps
        else 0.5 * (pulses[repair.gap_after] + pulses[repair.gap_after + 1])
    )
    tacholess = source != "keyphasor"
    rows = _Rows()
    orbits: list[OrderOrbit] = []
    spectra: list[tuple[str, float, Any]] = []
    pairs = _orthogonal_pairs(recording, names)
    rot_sign = -1 if (recording.metadata.rotation_sense or "positive_x") == "negative_x" else 1
    jobs = []  # (kind, segment, window pulses or reason, read start, read stop)
    for seg in segments:
        if seg.mean_rpm < opt.min_rpm:
            continue
        if seg.kind == "dwell":
            pw, why = _dwell_pulses(seg, pulses, opt, spans, gap_t)
            if pw is None:  # reported in time order, nothing to read
                jobs.append(("skip", seg, why, None, None))
            else:
                jobs.append(("dwell", seg, pw, float(pw[0]), float(pw[-1])))
        elif opt.ramps:
            jobs.extend(("ramp", seg, *w) for w in _ramp_windows(seg, pulses, opt))
    for (kind, seg, pw, _, _), sigs in _read_ahead(recording, names, jobs, opt.prefetch):
        if kind == "skip":
            _skipped_dwell(rows, names, opt, seg, pw, notes)
        elif kind == "dwell":
            mark, n_orb, n_spec = rows.checkpoint(), len(orbits), len(spectra)
            try:
                _track_dwell(
                    spectra=spectra,
                    rec=recording,
                    seg=seg,
                    pw=pw,
                    sigs=sigs,
                    opt=opt,
                    rows=rows,
                    orbits=orbits,
                    pairs=pairs,
                    rot_sign=rot_sign,
                    tacholess=tacholess,
                    notes=notes,
                )
            except (ValueError, np.linalg.LinAlgError) as exc:  # this dwell only
                rows.rollback(mark)
                del orbits[n_orb:], spectra[n_spec:]
                _skipped_dwell(rows, names, opt, seg, f"fit failed: {exc}", notes, pw=pw)
        else:
            _track_ramp(sigs=sigs, pw=pw, opt=opt, rows=rows, tacholess=tacholess)
    _no_data_rows(recording, names, segments, opt, rows)
    arr = rows.arrays()
    slow = _slow_roll(arr, opt, notes) if opt.slow_roll_rpm is not None else None
    arr.pop("_complex")
    result = MeasuredTrack(
        label=label or (recording.sources[0].name if recording.sources else "memory"),
        rows=arr,
        segments=segments,
        speed=speed,
        speed_source=source,
        pulse_repair=repair,
        unstable_ranges_rpm=_unstable_ranges(arr),
        resonances=_resonances(arr),
        slow_roll=slow,
        orbits=orbits,
        notes=notes,
        spectra=spectra,
    )
    return result


# ----------------------------------------------------------------- speed reference


def _speed_reference(rec, names, opt, where, notes, spans):
    seg_opts = dict(opt.segment)
    if rec.has_tacho:
        raw = rec.tacho_times()
        pauses = np.column_stack([spans[:-1, 1], spans[1:, 0]])
        pulses, repair = clean_pulses(raw, key="/tacho", sample_gaps_s=pauses)
        speed = speed_from_pulses(pulses, gap_after=repair.gap_after)
        if repair.repaired:
            notes.append(repair.summary())
        breaks = 0.5 * (pulses[repair.gap_after] + pulses[repair.gap_after + 1])
        return pulses, repair, speed, "keyphasor", segment_speed(speed, breaks_s=breaks, **seg_opts)
    if rec.has_speed:
        sig = rec.speed()
        t = sig.times()
        pulses = pulses_from_speed(t, sig.samples)
        speed = speed_from_pulses(pulses)
        speed.source = "speed_channel"
        notes.append(
            "no keyphasor: angle integrated from the speed channel; phases have no mark (tacholess)"
        )
        return pulses, None, speed, "speed_channel", segment_speed(speed, **seg_opts)
    # No speed reference in the file: per-segment constant speed from the 1X line.
    ref = names[0]
    info = rec.probes[ref]
    segs = rec.segments(ref)
    setp = rec.metadata.dwell_setpoints_rpm
    use_set = setp is not None and len(setp) == len(segs)
    if not use_set and opt.tacholess_rpm_range is None:
        raise RecordingError(
            "no keyphasor, no speed channel and no dwell set-points matching the probe segments; "
            "expected /tacho or /speed, meta.dwell_setpoints_rpm, or a tacho-less rpm range "
            "(--tacholess-rpm LOW:HIGH)",
            path=where,
            key="/tacho",
        )
    fs = info.sample_rate_hz
    all_p, tt, ww, out = [], [], [], []
    for k, s in enumerate(segs):
        t0 = (s.t0_ns - rec.start_ns) / 1e9
        t1 = t0 + s.n_samples / fs
        sig = rec.read(ref, t_start=t0, t_stop=min(t1, t0 + opt.max_window_s))
        if use_set:
            lo, hi = 0.95 * setp[k], 1.05 * setp[k]
        else:
            lo, hi = opt.tacholess_rpm_range
        w = tacholess_speed(sig.samples, fs, rpm_min=lo, rpm_max=hi)
        n = int(np.floor((t1 - t0) * w / TWO_PI))
        p = t0 + np.arange(n + 1) * TWO_PI / w
        all_p.append(p)
        tt.append(0.5 * (p[1:] + p[:-1]))
        ww.append(np.full(n, w))
        nrev = float(n)
        rpm = w * 60.0 / TWO_PI
        out.append(Segment("dwell", float(p[0]), float(p[-1]), rpm, 0.0, rpm, rpm, nrev, 0.0, 0.0))
    src = "setpoint" if use_set else "tacholess"
    notes.append(
        f"no keyphasor or speed channel: constant speed per segment from the 1X line "
        f"({'within 5 % of the set-points' if use_set else 'in the given rpm range'}); "
        "phases have no mark (tacholess)"
    )
    speed = SpeedTrace(np.concatenate(tt), np.concatenate(ww), src)
    return np.concatenate(all_p), None, speed, src, out


def _orthogonal_pairs(rec, names) -> list[tuple[str, str]]:
    """Probe pairs at the same axial position with directions >= 60 deg apart."""
    pairs = []
    used = set()
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            pa, pb = rec.probes[a], rec.probes[b]
            if a in used or b in used:
                continue
            if not (np.isfinite(pa.direction_deg) and np.isfinite(pb.direction_deg)):
                continue
            same_x = (
                not np.isfinite(pa.axial_position_m) and not np.isfinite(pb.axial_position_m)
            ) or (abs(pa.axial_position_m - pb.axial_position_m) < 1e-6)
            sep = abs((pb.direction_deg - pa.direction_deg + 180.0) % 360.0 - 180.0)
            if same_x and 60.0 <= sep <= 120.0:
                pairs.append((a, b))
                used.update((a, b))
    return pairs


# ------------------------------------------------------------------------- dwells


def _window_pulses(pulses, t_a, t_b):
    i0 = int(np.searchsorted(pulses, t_a, side="left"))
    i1 = int(np.searchsorted(pulses, t_b, side="right"))
    return pulses[i0:i1]


def _read_ahead(rec, names, jobs, prefetch):
    """Yield ``(job, signals)``; with ``prefetch`` the next window is read in a worker
    thread while the current one is processed (decompression and numpy release the
    GIL), so reading and computing overlap. Two windows are held at most."""

    def read(job):
        if job[3] is None:
            return {}
        return rec.read_many(names, t_start=job[3], t_stop=job[4])

    if not prefetch or len(jobs) < 2:
        for job in jobs:
            yield job, read(job)
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="rotorlab-read") as pool:
        fut = pool.submit(read, jobs[0])
        for i, job in enumerate(jobs):
            sigs = fut.result()
            if i + 1 < len(jobs):
                fut = pool.submit(read, jobs[i + 1])
            yield job, sigs
            del sigs


def _dwell_pulses(seg, pulses, opt, spans, gap_t):
    """Pulses of the dwell's analysis window, or ``(None, reason)``.

    Whole revolutions between two pulses that lie where the probes have samples
    (``spans``), without a gap of the pulse train (``gap_t``) inside; of several such
    runs the one with the most revolutions (the last of equals); at most the last
    ``max_window_s`` seconds of it (the most settled).
    """
    pw = _window_pulses(pulses, seg.t_start_s, seg.t_stop_s)
    if spans.shape[0]:
        k = np.searchsorted(spans[:, 0], pw, side="right") - 1
        inside = (k >= 0) & (pw <= spans[np.maximum(k, 0), 1] + 1e-9)
    else:
        inside = np.zeros(pw.size, dtype=bool)
    run = np.concatenate([[0], np.cumsum(np.diff(np.searchsorted(gap_t, pw)) > 0)])
    best = None
    for r in np.unique(run):
        idx = np.flatnonzero((run == r) & inside)
        if idx.size and (best is None or idx[-1] - idx[0] >= best[1] - best[0]):
            best = (int(idx[0]), int(idx[-1]))
    n_rev = 0 if best is None else best[1] - best[0]
    if n_rev < 2:
        where = f"{seg.mean_rpm:.1f} rpm at t = {seg.t_start_s:.3f}-{seg.t_stop_s:.3f} s"
        return None, (
            f"dwell {where}: {n_rev} whole revolution(s) with probe samples and no gap of the "
            "keyphasor pulse train (need at least 2)"
        )
    pw = pw[best[0] : best[1] + 1]
    if pw[-1] - pw[0] > opt.max_window_s:  # keep the last max_window_s (most settled)
        pw = pw[pw >= pw[-1] - opt.max_window_s]
    return pw, ""


def _skipped_dwell(rows, names, opt, seg, reason, notes, *, pw=None):
    """``no_data`` rows (and a note) for a dwell that cannot be fitted."""
    t_a, t_b = (seg.t_start_s, seg.t_stop_s) if pw is None else (float(pw[0]), float(pw[-1]))
    notes.append(f"no_data: {reason}")
    for p in names:
        for n in opt.orders:
            rows.add(
                speed_rpm=float(seg.mean_rpm),
                probe=p,
                order=n,
                amplitude_m=np.nan,
                phase_deg=np.nan,
                flags="no_data",
                _complex=np.nan,
                segment="dwell",
                t_start_s=t_a,
                t_stop_s=t_b,
                speed_std_rpm=seg.std_rpm,
                n_revolutions=0 if pw is None else pw.size - 1,
                reason=reason,
            )


def _track_dwell(
    *, rec, seg, pw, sigs, opt, rows, orbits, pairs, rot_sign, tacholess, spectra, notes
):
    t_a, t_b = float(pw[0]), float(pw[-1])
    nrev = pw.size - 1
    rpm = 60.0 * nrev / (t_b - t_a)
    f_rot = rpm / 60.0
    complex_by_probe: dict[str, dict[int, complex]] = {}
    groups: dict[tuple, list[str]] = {}
    for p, s in sigs.items():
        groups.setdefault((s.t0_s, s.sample_rate_hz, s.samples.size, s.times_s is None), []).append(
            p
        )
    # The static offset is always fitted (reported only if order 0 is requested), so an
    # unrequested offset is not mistaken for non-synchronous content.
    fit_orders_ = tuple(opt.orders) if 0 in opt.orders else (0, *opt.orders)
    for members in groups.values():
        s0 = sigs[members[0]]
        if s0.samples.size < 4 * (1 + 2 * len(fit_orders_)):
            need = 4 * (1 + 2 * len(fit_orders_))
            _skipped_dwell(
                rows,
                members,
                opt,
                seg,
                f"dwell {rpm:.1f} rpm at t = {t_a:.3f}-{t_b:.3f} s: {s0.samples.size} samples "
                f"of {', '.join(members)} in the window, need {need} for orders {fit_orders_}",
                notes,
                pw=pw,
            )
            continue
        Xr = [sigs[p].samples for p in members]  # P arrays, not stacked (no copy)
        win = _DwellFit(Xr, s0, pw, fit_orders_, nrev)
        # Synchronous orders above the fitted ones (up to sync_orders_max, below 0.45 fs)
        # are not non-synchronous content: those whose lines stand out of the residual's
        # Welch PSD are added to the fit (reported orders unchanged) and the residual is
        # characterised again, so its statistics see only non-synchronous content.
        f_nyq_orders = int(0.5 * win.fs / f_rot)
        k_max = min(int(opt.sync_orders_max), int(0.45 * win.fs / f_rot))
        higher = tuple(n for n in range(1, k_max + 1) if n not in fit_orders_)
        ns_all = nonsync_content(
            win.residual_tail(opt.nonsync_revs),
            win.fs,
            rotation_hz=f_rot,
            orders=range(1, f_nyq_orders + 1),  # every synchronous line
            sync_candidates=higher,
        )
        extra = sorted({n for ns in ns_all for n in ns.sync_orders})
        if win.rev_start.size - 1 < 8 and higher:  # too few revolutions for the PSD test
            extra = list(win.significant_orders(opt.nonsync_revs, higher))
        if extra:
            win = _DwellFit(Xr, s0, pw, tuple(sorted({*fit_orders_, *extra})), nrev)
            ns_all = nonsync_content(
                win.residual_tail(opt.nonsync_revs),
                win.fs,
                rotation_hz=f_rot,
                orders=range(1, f_nyq_orders + 1),
            )
        fit = win.fit
        report = [fit.orders.index(n) for n in opt.orders]
        for j, p in enumerate(members):
            x = Xr[j]
            ns = ns_all[j]
            ns.rms_m = float(fit.residual_rms_m[j])  # over the whole window
            env_t, env = win.envelope(j, ns, f_rot)
            g = growth_rate(env_t, env)
            pos = [k for k, n in enumerate(fit.orders) if n > 0]
            sync_rms = float(np.sqrt(0.5 * np.sum(fit.amplitude_m[j, pos] ** 2))) if pos else 0.0
            cf, x_lo, x_hi = clip_stats(x)
            words = point_flags(
                growth_1_per_s=g,
                nonsync_rms_m=ns.rms_m,
                sync_rms_m=sync_rms,
                clip_frac=cf,
                x_min_m=x_lo,
                x_max_m=x_hi,
                options=opt.flags,
                tacholess=tacholess,
                steady=True,
                nonsync_prominence=ns.prominence if np.isfinite(ns.freq_hz) else np.nan,
            )
            complex_by_probe[p] = {}
            for k in report:
                n = fit.orders[k]
                complex_by_probe[p][n] = fit.complex_m[j, k]
                rows.add(
                    speed_rpm=rpm,
                    probe=p,
                    order=n,
                    amplitude_m=fit.amplitude_m[j, k],
                    phase_deg=fit.phase_deg[j, k],
                    flags=",".join(words),
                    _complex=fit.complex_m[j, k],
                    segment="dwell",
                    t_start_s=t_a,
                    t_stop_s=t_b,
                    speed_std_rpm=seg.std_rpm,
                    n_revolutions=nrev,
                    amplitude_std_m=fit.amplitude_std_m[j, k],
                    phase_std_deg=fit.phase_std_deg[j, k],
                    nonsync_rms_m=ns.rms_m,
                    nonsync_freq_hz=ns.freq_hz,
                    growth_rate_1_per_s=g,
                    clip_fraction=cf,
                )
    if opt.spectra:
        _dwell_spectra(rec, sigs, pairs, rpm, opt, rot_sign, spectra)
    for a, b in pairs:
        if a not in complex_by_probe or b not in complex_by_probe:
            continue
        pa, pb = rec.probes[a], rec.probes[b]
        for n in (n for n in opt.orders if n > 0):
            ya, yb = complex_by_probe[a][n], complex_by_probe[b][n]
            Y, Z = to_yz(
                np.array([ya]),
                np.array([yb]),
                direction1_deg=pa.direction_deg,
                direction2_deg=pb.direction_deg,
            )
            orbits.append(
                order_orbit(
                    complex(Y[0]), complex(Z[0]), order=n, speed_rpm=rpm, rotation_sign=rot_sign
                )
            )


def _dwell_spectra(rec, sigs, pairs, rpm, opt, rot_sign, spectra):
    """Per-probe amplitude spectra and per-pair full spectra of the last spectrum_max_s."""
    from rotorlab.signal.orbit import amplitude_spectrum, full_spectrum

    for p, s in sigs.items():
        if s.times_s is not None or not s.sample_rate_hz:
            continue
        fs = float(s.sample_rate_hz)
        x = s.samples[-int(opt.spectrum_max_s * fs) :]
        nper = int(min(x.size, 2 ** int(np.ceil(np.log2(fs / opt.spectrum_resolution_hz)))))
        f, a = amplitude_spectrum(x, fs, nperseg=nper)
        spectra.append((p, rpm, (f, a)))
    for a, b in pairs:
        sa, sb = sigs.get(a), sigs.get(b)
        if sa is None or sb is None or sa.times_s is not None or sa.samples.size != sb.samples.size:
            continue
        fs = float(sa.sample_rate_hz)
        n = int(opt.spectrum_max_s * fs)
        y, z = to_yz(
            sa.samples[-n:],
            sb.samples[-n:],
            direction1_deg=rec.probes[a].direction_deg,
            direction2_deg=rec.probes[b].direction_deg,
        )
        nper = int(min(y.size, 2 ** int(np.ceil(np.log2(fs / opt.spectrum_resolution_hz)))))
        spectra.append(
            (
                f"{a}+{b}",
                rpm,
                full_spectrum(y, z, fs, nperseg=nper, rotation_sign=rot_sign, speed_rpm=rpm),
            )
        )


class _DwellFit:
    """Order fit of one dwell window (fast uniform path, generic path across gaps)."""

    def __init__(self, Xr, s0, pw, orders, nrev):
        from rotorlab.signal.orders import fit_orders_uniform

        self.Xr = Xr
        self.pw = pw
        self.theta = None
        if s0.times_s is None and s0.sample_rate_hz:
            self.fs = float(s0.sample_rate_hz)
            # growth-rate statistics from at most ~32 evenly spaced revolutions (each extra
            # one costs a Python-level reduction per probe)
            self.uf = fit_orders_uniform(
                Xr,
                t0_s=s0.t0_s,
                sample_rate_hz=self.fs,
                pulse_times_s=pw,
                orders=orders,
                rev_stride=max(1, (pw.size - 1) // 32),
            )
            self.fit = self.uf.fit
            self.rev_start = self.uf.rev_start
            self.rev_t, self.rev_rms = self.uf.rev_t_mid_s, self.uf.rev_rms_m
            sk = self.rev_start
            self.rev_t_all = s0.t0_s + (sk[:-1] + 0.5 * (np.diff(sk) - 1)) / self.fs
            self.t_first = s0.t0_s + self.rev_start[0] / self.fs
            self._resid = None
        else:  # timestamps / window across a segment gap: explicit angle and residual
            from rotorlab.signal.orders import per_revolution_rms

            t = s0.times()
            th = shaft_angle(t, pw)
            self.theta = th
            self.fs = (t.size - 1) / (t[-1] - t[0])
            self.fit, r = fit_orders(
                np.vstack(Xr).T, th, orders=orders, n_revolutions=nrev, return_residual=True
            )
            self._resid = r.T
            rev = np.floor(th / TWO_PI).astype(np.int64)
            self.rev_start = np.concatenate([[0], np.flatnonzero(np.diff(rev)) + 1, [t.size]])
            self.rev_t, self.rev_rms = per_revolution_rms(th, r, t)
            self.rev_t_all = self.rev_t
            self.t_first = float(t[0])
            self.uf = None

    def residual(self, first_rev: int, j: int | None = None) -> np.ndarray:
        """Residual ``(P, n)`` (or ``(n,)`` of probe j) from revolution ``first_rev`` on."""
        if self.uf is not None:
            return self.uf.residual(first_rev, probe=j)
        r = self._resid[:, self.rev_start[first_rev] :]
        return r if j is None else r[j]

    def residual_tail(self, n_revs: int) -> np.ndarray:
        """Residual ``(P, n)`` over the last ``n_revs`` revolutions (for the Welch PSD)."""
        R = self.rev_start.size - 1
        return self.residual(max(0, R - n_revs))

    def significant_orders(
        self, n_revs: int, candidates: Sequence[int], *, z: float = 5.0
    ) -> tuple[int, ...]:
        """Candidate synchronous orders present in the residual of the last ``n_revs``
        revolutions: least-squares amplitude above ``z`` standard errors in any probe."""
        if not candidates:
            return ()
        R = self.rev_start.size - 1
        k0 = max(0, R - n_revs)
        r = self.residual(k0)
        if r.shape[1] <= 4 * (1 + 2 * len(candidates)):
            return ()
        if self.uf is not None:
            from rotorlab.signal.orders import fit_orders_uniform

            a = int(self.rev_start[k0]) - int(self.rev_start[0])
            hfit = fit_orders_uniform(
                list(r),
                t0_s=self.t_first + a / self.fs,
                sample_rate_hz=self.fs,
                pulse_times_s=self.pw[k0:],
                orders=candidates,
                rev_stride=R + 1,
            ).fit
        else:
            hfit = fit_orders(r.T, self.theta[self.rev_start[k0] :], orders=candidates)
        with np.errstate(invalid="ignore", divide="ignore"):
            snr = hfit.amplitude_m / hfit.amplitude_std_m
        keep = np.any(snr > z, axis=0)
        return tuple(int(n) for n, k in zip(hfit.orders, keep, strict=True) if k)

    def envelope(self, j, nonsync, f_rot):
        """Envelope per revolution for the growth-rate fit.

        When the dominant non-synchronous line stands out of the residual spectrum
        (prominence >= 10, see :class:`~rotorlab.signal.nonsync.NonSync`), the
        whole-window residual is band-passed (zero-phase Butterworth, +-f_rot/8
        around the line) so that the broadband noise floor does not flatten the
        envelope of a decaying or growing component, and its Hilbert envelope is
        averaged per revolution (8 revolutions of filter settling dropped at both
        ends). Otherwise the residual is broadband and its per-revolution RMS (exact,
        from the LS identity) is the envelope, first and last revolution dropped.
        """
        fs = self.fs
        narrow = (
            np.isfinite(nonsync.freq_hz)
            and nonsync.prominence >= 10.0
            and nonsync.freq_hz + f_rot / 8.0 < 0.45 * fs
        )
        if not narrow:
            return self.rev_t[1:-1], self.rev_rms[1:-1, j]
        from scipy.fft import next_fast_len
        from scipy.signal import butter, hilbert, sosfiltfilt

        lo = max(nonsync.freq_hz - f_rot / 8.0, 1e-3 * f_rot)
        hi = nonsync.freq_hz + f_rot / 8.0
        r = self.residual(0, j)
        r = sosfiltfilt(butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos"), r)
        n = r.shape[0]
        env = np.abs(hilbert(r, N=next_fast_len(n)))[:n]
        starts = self.rev_start[:-1] - self.rev_start[0]
        cnt = np.diff(self.rev_start).astype(float)
        e = np.add.reduceat(env, starts) / cnt
        tm = self.rev_t_all
        edge = 8 if e.size >= 40 else 1
        return tm[edge:-edge], e[edge:-edge]


# -------------------------------------------------------------------------- ramps


def _ramp_windows(seg, pulses, opt):
    """Ramp analysis windows: (pulses, read start, read stop) of about ramp_window_s each
    (a remainder shorter than half a window joins the last one: at most 1.5 ramp_window_s),
    read with two revolutions of padding on either side for the anti-alias filters."""
    out = []
    t = seg.t_start_s
    R = opt.revs_per_block
    while t < seg.t_stop_s:
        t_end = min(t + opt.ramp_window_s, seg.t_stop_s)
        if seg.t_stop_s - t_end < 0.5 * opt.ramp_window_s:  # no short remainder window
            t_end = seg.t_stop_s
        pw = _window_pulses(pulses, t, t_end)
        if pw.size < R + 1:
            break
        if pw.size - 1 < 2 * R and t_end < seg.t_stop_s:
            t_end = seg.t_stop_s
            pw = _window_pulses(pulses, t, t_end)
        pad = 2.0 * (pw[1] - pw[0]) + 2.0 * (pw[-1] - pw[-2])
        out.append((pw, float(pw[0] - pad), float(pw[-1] + pad)))
        t = float(pw[-1])
    return out


def _track_ramp(*, sigs, pw, opt, rows, tacholess):
    import dataclasses

    from rotorlab.signal.angle import angle_resample

    groups: dict[tuple, list[str]] = {}
    for p, s in sigs.items():
        if s.times_s is not None or s.samples.size < 16:
            continue  # windows across a gap are not resampled
        if s.t0_s > pw[0] or s.t0_s + (s.samples.size - 1) / s.sample_rate_hz < pw[-1]:
            continue
        groups.setdefault((s.t0_s, s.sample_rate_hz, s.samples.size), []).append(p)
    for members in groups.values():
        s0 = sigs[members[0]]
        Xr = np.vstack([sigs[p].samples for p in members])
        sig_all = angle_resample(
            Xr,
            t0_s=s0.t0_s,
            sample_rate_hz=s0.sample_rate_hz,
            pulse_times_s=pw,
            samples_per_rev=opt.samples_per_rev,
        )
        for j, p in enumerate(members):
            _ramp_rows(
                p,
                Xr[j],
                dataclasses.replace(sig_all, samples=sig_all.samples[j]),
                opt,
                rows,
                tacholess,
            )


def _ramp_rows(p, x, sig, opt, rows, tacholess):
    """Rows of one probe's angle-domain block estimates on a ramp window."""
    from rotorlab.signal.angle import block_orders

    R = opt.revs_per_block
    bo = block_orders(sig, orders=opt.orders, revs_per_block=R, overlap=opt.ramp_overlap)
    cf, x_lo, x_hi = clip_stats(x)
    words = point_flags(
        growth_1_per_s=np.nan,
        nonsync_rms_m=0.0,
        sync_rms_m=1.0,
        clip_frac=cf,
        x_min_m=x_lo,
        x_max_m=x_hi,
        options=opt.flags,
        tacholess=tacholess,
        steady=True,
    )
    nb, no = bo.complex_m.shape
    rows.add_many(
        nb * no,
        speed_rpm=np.repeat(bo.speed_rpm, no),
        probe=p,
        order=np.tile(np.asarray(bo.orders), nb),
        amplitude_m=bo.amplitude_m.ravel(),
        phase_deg=bo.phase_deg.ravel(),
        flags=",".join(words),
        _complex=bo.complex_m.ravel(),
        segment="ramp",
        t_start_s=np.repeat(bo.t_mid_s, no),
        t_stop_s=np.repeat(bo.t_mid_s, no),
        speed_std_rpm=np.repeat(np.abs(bo.speed_span_rpm) / np.sqrt(12.0), no),
        n_revolutions=R,
        clip_fraction=cf,
    )


# ------------------------------------------------------------ no data, slow roll


def _no_data_rows(rec, names, segments, opt, rows):
    setp = rec.metadata.dwell_setpoints_rpm
    if not setp:
        return
    dw = np.array([s.mean_rpm for s in segments if s.kind == "dwell"])
    for sp in setp:
        tol = max(opt.setpoint_tol_rpm, 0.01 * sp)
        if dw.size and np.min(np.abs(dw - sp)) <= tol:
            continue
        for p in names:
            for n in opt.orders:
                rows.add(
                    speed_rpm=float(sp),
                    probe=p,
                    order=n,
                    amplitude_m=np.nan,
                    phase_deg=np.nan,
                    flags="no_data",
                    _complex=np.nan,
                    segment="setpoint",
                    n_revolutions=0,
                )
