"""Dwells: the synchronous least-squares fit of one settled dwell and its rows.

The window is cut to whole revolutions (keyphasor pulse to pulse), at most the last
``max_window_s`` seconds of the settled dwell (bounded memory); the orders are fitted
by least squares (:mod:`rotorlab.signal.orders`); synchronous orders above the
requested ones that stand out of the residual are added to the fit; the residual gives
the non-synchronous RMS and dominant frequency (:mod:`rotorlab.signal.nonsync`, Welch,
last 32 revolutions) and the envelope growth rate (slope of log envelope vs time:
per-revolution residual RMS, or the Hilbert envelope of the band-passed residual when
a non-synchronous line stands out); flags per :mod:`rotorlab.signal.flags`
(docs/order-tracking.md, "Dwells" and "Non-synchronous content, flags").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.signal.flags import clip_stats, growth_rate, point_flags
from rotorlab.signal.keyphasor import pulses_between
from rotorlab.signal.measured import TrackRows
from rotorlab.signal.nonsync import nonsync_content
from rotorlab.signal.orbit import OrderOrbit, order_orbit, to_yz
from rotorlab.signal.orders import fit_orders, shaft_angle

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Recording, Signal
    from rotorlab.signal.options import TrackOptions
    from rotorlab.signal.segment import Segment

__all__ = ["DwellFit", "dwell_pulses", "dwell_spectra", "skipped_dwell", "track_dwell"]

TWO_PI = 2.0 * np.pi


def dwell_pulses(
    seg: Segment,
    pulses: np.ndarray,
    *,
    max_window_s: float,
    sample_spans_s: np.ndarray,
    gap_times_s: np.ndarray,
) -> tuple[np.ndarray | None, str]:
    """Pulses of the dwell's analysis window, or ``(None, reason)``.

    Whole revolutions between two pulses that lie where the probes have samples
    (``sample_spans_s``, ``(n, 2)`` seconds), without a gap of the pulse train
    (``gap_times_s``) inside; of several such runs the one with the most revolutions
    (the last of equals); at most the last ``max_window_s`` seconds of it (the most
    settled).

    Returns
    -------
    (numpy.ndarray or None, str)
        The window's pulse times (s) and ``""``, or ``None`` and why there is no window.
    """
    spans, gap_t = sample_spans_s, gap_times_s
    pw = pulses_between(pulses, seg.t_start_s, seg.t_stop_s)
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
    if pw[-1] - pw[0] > max_window_s:  # keep the last max_window_s (most settled)
        pw = pw[pw >= pw[-1] - max_window_s]
    return pw, ""


def skipped_dwell(
    rows: TrackRows,
    probes: Sequence[str],
    orders: Sequence[int],
    seg: Segment,
    reason: str,
    notes: list[str],
    *,
    pw: np.ndarray | None = None,
) -> None:
    """Append ``no_data`` rows (every probe and order) and a note for a dwell that
    cannot be fitted; ``pw`` (the window's pulses, if known) gives its time span."""
    t_a, t_b = (seg.t_start_s, seg.t_stop_s) if pw is None else (float(pw[0]), float(pw[-1]))
    notes.append(f"no_data: {reason}")
    rows.add_no_data(
        probes,
        orders,
        seg.mean_rpm,
        segment="dwell",
        t_start_s=t_a,
        t_stop_s=t_b,
        speed_std_rpm=seg.std_rpm,
        n_revolutions=0 if pw is None else pw.size - 1,
        reason=reason,
    )


def track_dwell(
    *,
    rec: Recording,
    seg: Segment,
    pw: np.ndarray,
    sigs: dict[str, Signal],
    opt: TrackOptions,
    rows: TrackRows,
    orbits: list[OrderOrbit],
    pairs: Sequence[tuple[str, str]],
    rot_sign: int,
    tacholess: bool,
    spectra: list[tuple[str, float, Any]],
    notes: list[str],
) -> None:
    """Fit one dwell window and append its rows, orbits and (optionally) spectra.

    Parameters
    ----------
    rec
        The recording (probe directions for the orbits).
    seg
        The dwell segment.
    pw
        Pulse times of the window (whole revolutions, :func:`dwell_pulses`).
    sigs
        The window's signals by probe; probes sampled alike are fitted together.
    opt
        Track options.
    rows, orbits, spectra, notes
        Outputs, appended to.
    pairs
        Orthogonal probe pairs (:func:`~rotorlab.signal.pairs.orthogonal_pairs`).
    rot_sign
        +1 for rotation from +y to +z, -1 for the opposite sense.
    tacholess
        The phases have no angular mark (flag ``tacholess``).

    Raises
    ------
    ValueError, numpy.linalg.LinAlgError
        If the fit fails; the caller rolls this dwell's output back.
    """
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
            skipped_dwell(
                rows,
                members,
                opt.orders,
                seg,
                f"dwell {rpm:.1f} rpm at t = {t_a:.3f}-{t_b:.3f} s: {s0.samples.size} samples "
                f"of {', '.join(members)} in the window, need {need} for orders {fit_orders_}",
                notes,
                pw=pw,
            )
            continue
        Xr = [sigs[p].samples for p in members]  # P arrays, not stacked (no copy)
        win = DwellFit(Xr, s0, pw, fit_orders_, nrev)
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
            win = DwellFit(Xr, s0, pw, tuple(sorted({*fit_orders_, *extra})), nrev)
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
        dwell_spectra(rec, sigs, pairs, rpm, opt, rot_sign, spectra)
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


def dwell_spectra(
    rec: Recording,
    sigs: dict[str, Signal],
    pairs: Sequence[tuple[str, str]],
    rpm: float,
    opt: TrackOptions,
    rot_sign: int,
    spectra: list[tuple[str, float, Any]],
) -> None:
    """Append the per-probe amplitude spectra and per-pair full spectra of the last
    ``opt.spectrum_max_s`` seconds of a dwell (``(name, rpm, spectrum)``) to ``spectra``."""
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


class DwellFit:
    """Order fit of one dwell window (fast uniform path, generic path across gaps).

    Parameters
    ----------
    Xr
        One sample array per probe, all sampled alike (``s0``).
    s0
        The first probe's signal (time base: uniform rate or timestamps).
    pw
        Pulse times of the window (whole revolutions).
    orders
        Orders to fit.
    nrev
        Number of revolutions (``pw.size - 1``).
    """

    def __init__(
        self,
        Xr: Sequence[np.ndarray],
        s0: Signal,
        pw: np.ndarray,
        orders: Sequence[int],
        nrev: int,
    ) -> None:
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

    def envelope(self, j: int, nonsync: Any, f_rot: float) -> tuple[np.ndarray, np.ndarray]:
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
