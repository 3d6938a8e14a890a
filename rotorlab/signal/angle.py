"""Computed order tracking for ramps: angle-domain resampling and per-block order estimates.

Steps (docs/order-tracking.md explains the trade-offs):

1. The time of each angle sample comes from a monotone cubic (PCHIP)
   interpolation of pulse time vs shaft angle (``2 pi k`` at pulse ``k``),
   which follows a ramp's acceleration inside each revolution.
2. Anti-aliasing: the angle-domain rate ``samples_per_rev * f_rot`` is lowest
   at the lowest speed of the window, so the signal is first reduced with
   ``scipy.signal.resample_poly`` (its FIR anti-alias filter) when heavily
   oversampled, then low-passed with a zero-phase Butterworth filter
   (``sosfiltfilt``, no phase shift of the orders) at
   ``cutoff_fraction * samples_per_rev * f_rot_min / 2``.
3. The filtered signal is interpolated at the angle-sample times.
4. Blocks of ``revs_per_block`` whole revolutions are windowed (Hann by
   default) and transformed with ``numpy.fft.rfft``; order ``n`` is bin
   ``n * revs_per_block`` (whole revolutions: orders fall exactly on bins). The block speed is
   the speed at the block's angular middle (central two revolutions).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.ordertrack import PHASE_CONVENTION, phase_lag_deg

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

TWO_PI = 2.0 * np.pi


@dataclass
class AngleSignal:
    """A signal resampled at a fixed number of samples per revolution.

    Attributes
    ----------
    samples
        Values [m] at angles ``2 pi j / samples_per_rev`` after the first pulse used.
    t_s
        Time of each angle sample [s].
    samples_per_rev
        Angle samples per revolution.
    first_pulse
        Index of the pulse (in the pulse array given) where angle 0 is.
    rev_times_s
        Times of the revolution boundaries (the pulses used) [s].
    """

    samples: np.ndarray
    t_s: np.ndarray
    samples_per_rev: int
    first_pulse: int
    rev_times_s: np.ndarray


@dataclass
class BlockOrders:
    """Order estimates per block of whole revolutions (ramps).

    Attributes
    ----------
    speed_rpm
        Speed at the angular middle of each block (central revolutions).
    speed_span_rpm
        Speed change across the block (first to last revolution).
    t_mid_s
        Block mid-time [s].
    orders
        Orders estimated.
    complex_m
        ``(n_blocks, n_orders)`` complex amplitudes ``A exp(-j phi)`` [m].
    revs_per_block
        Revolutions per block.
    """

    speed_rpm: np.ndarray
    speed_span_rpm: np.ndarray
    t_mid_s: np.ndarray
    orders: tuple[int, ...]
    complex_m: np.ndarray
    revs_per_block: int
    phase_convention: str = PHASE_CONVENTION

    @property
    def amplitude_m(self) -> np.ndarray:
        """0-peak amplitudes [m] (order 0: signed offset)."""
        o = np.asarray(self.orders)
        return np.where(o[None, :] == 0, self.complex_m.real, np.abs(self.complex_m))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase lags [deg] (NaN for order 0)."""
        o = np.asarray(self.orders)
        return np.where(o[None, :] == 0, np.nan, phase_lag_deg(self.complex_m))

    def to_dataframe(self) -> pd.DataFrame:
        """Long table: one row per (block, order)."""
        import pandas as pd

        nb, no = self.complex_m.shape
        return pd.DataFrame(
            {
                "speed_rpm": np.repeat(self.speed_rpm, no),
                "speed_span_rpm": np.repeat(self.speed_span_rpm, no),
                "t_mid_s": np.repeat(self.t_mid_s, no),
                "order": np.tile(np.asarray(self.orders), nb),
                "amplitude_m": self.amplitude_m.ravel(),
                "phase_deg": self.phase_deg.ravel(),
                "phase_convention": PHASE_CONVENTION,
            }
        )


@functools.lru_cache(maxsize=64)
def _decimation_fir(q: int) -> np.ndarray:
    """Anti-alias FIR for decimation by q (Kaiser, beta 5, 8q + 1 taps, cutoff 1.2/q of
    Nyquist, unit DC gain).

    Decimation happens only when the low-pass cutoff fc is <= fs / (10 q) = 0.2/q of
    Nyquist: there the FIR's gain error is <= 0.06 %, and the aliases that could land
    below fc come from >= 1.8/q, where it attenuates by >= 59 dB (checked for q = 2..40).
    The 8th-order Butterworth after it makes the sharp cut; this FIR is 2.5x shorter
    than resample_poly's default (20q + 1 taps).
    """
    from scipy.signal import firwin

    return firwin(8 * q + 1, min(1.2 / q, 0.99), window=("kaiser", 5.0))


@functools.lru_cache(maxsize=256)
def _lowpass_sos(wn: float) -> np.ndarray:
    """8th-order Butterworth low-pass, normalised cutoff ``wn`` (1 = Nyquist), as SOS."""
    from scipy.signal import butter

    return butter(8, wn, output="sos")


def angle_resample(
    x: np.ndarray,
    *,
    t0_s: float,
    sample_rate_hz: float,
    pulse_times_s: np.ndarray,
    samples_per_rev: int = 64,
    cutoff_fraction: float = 0.8,
) -> AngleSignal:
    """Resample ``x`` to ``samples_per_rev`` samples per revolution (with anti-aliasing).

    Parameters
    ----------
    x
        Samples [m] starting at ``t0_s``, uniform at ``sample_rate_hz``: ``(N,)``, or
        ``(P, N)`` for several probes sharing the sampling (filtered together; the
        result then has ``(P, n)`` samples).
    pulse_times_s
        Cleaned keyphasor times [s]; only pulses inside the sample span are used.
    samples_per_rev
        Angle samples per revolution (even; the highest order that survives is
        about ``cutoff_fraction * samples_per_rev / 2`` at the lowest speed).
    cutoff_fraction
        Low-pass cutoff as a fraction of the angle-domain Nyquist rate at the
        lowest speed in the window.

    Returns
    -------
    AngleSignal
    """
    from scipy.interpolate import PchipInterpolator
    from scipy.signal import resample_poly, sosfiltfilt

    x = np.asarray(x, dtype=float)
    fs = float(sample_rate_hz)
    t_end = t0_s + (x.shape[-1] - 1) / fs
    p = np.asarray(pulse_times_s, dtype=float)
    sel = np.flatnonzero((p >= t0_s) & (p <= t_end))
    if sel.size < 3:
        raise ValueError("angle resampling needs at least 3 pulses inside the window")
    pk = p[sel]
    f_min = 1.0 / np.max(np.diff(pk))
    fc = 0.5 * cutoff_fraction * samples_per_rev * f_min
    q = int(fs // (10.0 * fc))
    if q >= 2:
        x = resample_poly(x, 1, q, window=_decimation_fir(q), axis=-1)
        fs = fs / q
    if fc < 0.45 * fs:
        # the design depends only on fc / fs: quantise it down to 1 % steps and cache it
        wn = float(np.exp(np.floor(np.log(2.0 * fc / fs) / np.log(1.01)) * np.log(1.01)))
        x = sosfiltfilt(_lowpass_sos(wn), x, axis=-1)
    t_of_theta = PchipInterpolator(TWO_PI * np.arange(pk.size), pk)
    nrev = pk.size - 1
    th = TWO_PI * np.arange(nrev * samples_per_rev) / samples_per_rev
    tj = t_of_theta(th)
    ts = t0_s + np.arange(x.shape[-1]) / fs
    out = np.interp(tj, ts, x) if x.ndim == 1 else np.stack([np.interp(tj, ts, row) for row in x])
    return AngleSignal(
        samples=out,
        t_s=tj,
        samples_per_rev=samples_per_rev,
        first_pulse=int(sel[0]),
        rev_times_s=pk,
    )


def block_orders(
    sig: AngleSignal,
    *,
    orders: Sequence[int] = (0, 1, 2),
    revs_per_block: int = 8,
    overlap: float = 0.5,
    window: str = "hann",
) -> BlockOrders:
    """Order amplitudes per block of ``revs_per_block`` whole revolutions (FFT in the angle domain).

    Parameters
    ----------
    sig
        Angle-domain signal from :func:`angle_resample`.
    orders
        Orders to report (each < ``samples_per_rev / 2``).
    revs_per_block
        Revolutions per block: order resolution ``1 / revs_per_block``; speed
        span per block ``ramp rate * block duration``.
    overlap
        Fraction of block overlap (block starts stay on whole revolutions).
    window
        ``scipy.signal.get_window`` name (periodic). ``"hann"`` (default) keeps a
        fast-changing order (a resonance passed on a ramp) from leaking into the
        neighbouring orders, which are ``revs_per_block`` bins away, and centres
        the estimate on the block middle; ``"boxcar"`` is leakage-free only for
        constant amplitudes.
    """
    from scipy.signal import get_window

    orders = tuple(int(n) for n in orders)
    spr = sig.samples_per_rev
    if max(orders) >= spr // 2:
        raise ValueError(f"order {max(orders)} needs samples_per_rev > {2 * max(orders)}")
    nrev = sig.samples.size // spr
    R = int(revs_per_block)
    if nrev < R:
        raise ValueError(f"window has {nrev} revolutions, fewer than revs_per_block={R}")
    step = max(1, int(round(R * (1.0 - overlap))))
    starts = np.arange(0, nrev - R + 1, step)
    M = R * spr
    idx = starts[:, None] * spr + np.arange(M)[None, :]
    blocks = sig.samples[idx]
    w = get_window(window, M, fftbins=True)
    F = np.fft.rfft(blocks * w[None, :], axis=1)
    bins = np.asarray(orders) * R
    cx = F[:, bins] * np.where(np.asarray(orders) == 0, 1.0, 2.0)[None, :] / w.sum()
    rt = sig.rev_times_s
    tb, te = rt[starts], rt[starts + R]
    # Speed at the block's angular midpoint (the angle-domain transform weights every
    # revolution equally, not every second): mean over the central two revolutions
    # (central one for odd R). During a ramp this differs from R / duration by
    # O(span^2 / speed), which matters at low speed where a block spans many rpm.
    h = R // 2
    if R % 2 == 0 and R >= 2:
        speed = 120.0 / (rt[starts + h + 1] - rt[starts + h - 1])
    else:
        speed = 60.0 / (rt[starts + h + 1] - rt[starts + h])
    f_first = 60.0 / (rt[starts + 1] - tb)
    f_last = 60.0 / (te - rt[starts + R - 1])
    return BlockOrders(
        speed_rpm=speed,
        speed_span_rpm=f_last - f_first,
        t_mid_s=0.5 * (tb + te),
        orders=orders,
        complex_m=cx,
        revs_per_block=R,
    )
