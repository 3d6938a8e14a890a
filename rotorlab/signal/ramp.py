"""Ramps: computed order tracking of the speed ramps in windows of about 5 s.

Each window is read with two revolutions of padding for the anti-alias filters, resampled
to the shaft angle and transformed in blocks of whole revolutions
(:mod:`rotorlab.signal.angle`; docs/order-tracking.md, "Ramps").
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.signal.angle import AngleSignal, angle_resample, block_orders
from rotorlab.signal.flags import clip_stats, point_flags
from rotorlab.signal.keyphasor import pulses_between
from rotorlab.signal.measured import TrackRows

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Signal
    from rotorlab.signal.options import TrackOptions
    from rotorlab.signal.segment import Segment

__all__ = ["ramp_windows", "track_ramp"]


def ramp_windows(
    seg: Segment, pulses: np.ndarray, opt: TrackOptions
) -> list[tuple[np.ndarray, float, float]]:
    """Analysis windows of a ramp segment: ``(pulses, read start, read stop)``.

    Windows of about ``opt.ramp_window_s`` each (a remainder shorter than half a window
    joins the last one: at most 1.5 ``ramp_window_s``), of at least
    ``opt.revs_per_block`` revolutions, read with two revolutions of padding on either
    side for the anti-alias filters.
    """
    out = []
    t = seg.t_start_s
    R = opt.revs_per_block
    while t < seg.t_stop_s:
        t_end = min(t + opt.ramp_window_s, seg.t_stop_s)
        if seg.t_stop_s - t_end < 0.5 * opt.ramp_window_s:  # no short remainder window
            t_end = seg.t_stop_s
        pw = pulses_between(pulses, t, t_end)
        if pw.size < R + 1:
            break
        if pw.size - 1 < 2 * R and t_end < seg.t_stop_s:
            t_end = seg.t_stop_s
            pw = pulses_between(pulses, t, t_end)
        pad = 2.0 * (pw[1] - pw[0]) + 2.0 * (pw[-1] - pw[-2])
        out.append((pw, float(pw[0] - pad), float(pw[-1] + pad)))
        t = float(pw[-1])
    return out


def track_ramp(
    *,
    sigs: dict[str, Signal],
    pw: np.ndarray,
    opt: TrackOptions,
    rows: TrackRows,
    tacholess: bool,
) -> None:
    """Append the block-estimate rows of one ramp window (every probe covering it).

    Parameters
    ----------
    sigs
        The window's signals by probe (read with padding); probes with timestamps
        (windows across a gap) or not covering the pulses are not resampled.
    pw
        Pulse times of the window.
    opt
        Track options (orders, ``samples_per_rev``, ``revs_per_block``, overlap, flags).
    rows
        Output rows, appended to.
    tacholess
        The phases have no angular mark (flag ``tacholess``).
    """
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
            _probe_rows(
                p,
                Xr[j],
                dataclasses.replace(sig_all, samples=sig_all.samples[j]),
                opt,
                rows,
                tacholess,
            )


def _probe_rows(
    p: str,
    x: np.ndarray,
    sig: AngleSignal,
    opt: TrackOptions,
    rows: TrackRows,
    tacholess: bool,
) -> None:
    """Rows of one probe's angle-domain block estimates on a ramp window."""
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
