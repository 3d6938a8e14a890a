"""Non-synchronous content: what the fitted orders do not explain.

The residual of the synchronous fit (:func:`rotorlab.signal.orders.fit_orders`)
is characterised by its RMS and by the dominant line of its Welch power
spectral density (``scipy.signal.welch``). Bins within ``exclude_bins`` of a
fitted order frequency, and below ``f_min_hz``, are excluded from the peak
search so that residual leakage of the orders is not reported as a
non-synchronous line.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass
class NonSync:
    """Non-synchronous content of one probe window.

    Attributes
    ----------
    rms_m
        RMS of the residual [m].
    freq_hz
        Frequency of the dominant non-synchronous line [Hz] (NaN if none).
    peak_rms_m
        RMS of the residual within +-2 bins of that line [m] (sqrt of PSD * bandwidth).
    resolution_hz
        Welch frequency resolution [Hz].
    prominence
        Mean PSD within the line's +-2 bins over the median PSD of the searched band
        (a white residual gives ~1-2; a clear line >> 10).
    sync_orders
        Of the ``sync_candidates`` given to :func:`nonsync_content`, the synchronous
        orders whose line (largest PSD within +-1 bin of ``n rotation_hz``) exceeds
        ``sync_threshold`` times the median PSD of the bins more than 1.5 bins off every
        synchronous line: synchronous content the fit has not removed.
    """

    rms_m: float
    freq_hz: float
    peak_rms_m: float
    resolution_hz: float
    prominence: float = float("nan")
    sync_orders: tuple[int, ...] = ()


@functools.lru_cache(maxsize=32)
def _stft(nperseg: int, sample_rate_hz: float):
    """The ``scipy.signal.ShortTimeFFT`` of :func:`welch_psd` (cached: its set-up sums the
    window in Python, which cost more than the FFTs of a dwell's tail)."""
    from scipy.signal import ShortTimeFFT, get_window

    win = get_window("hann", nperseg)  # periodic, as scipy.signal.welch
    return ShortTimeFFT(
        win,
        nperseg - nperseg // 2,
        sample_rate_hz,
        fft_mode="onesided",
        scale_to="psd",
        phase_shift=None,
    )


def welch_psd(x: np.ndarray, sample_rate_hz: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.signal.welch(x, fs, nperseg=nperseg, detrend=False)`` (Hann, 50 % overlap,
    one-sided density, mean of the segments) along the last axis, through a cached
    ``ShortTimeFFT`` exactly as ``welch`` calls it (scipy's documented equivalence)."""
    SFT = _stft(int(nperseg), float(sample_rate_hz))
    n = x.shape[-1]
    pxx = SFT.spectrogram(
        x, detr=None, p0=0, p1=(n - nperseg // 2) // SFT.hop, k_offset=nperseg // 2, axis=-1
    )
    pxx = np.moveaxis(pxx, -2, -1)  # (..., segments, freq)
    pxx[..., 1 : -1 if SFT.mfft % 2 == 0 else None] *= 2.0
    return SFT.f, (pxx.mean(axis=-2) if pxx.shape[-2] > 1 else pxx[..., 0, :])


def _is_order(near: np.ndarray, order_set: np.ndarray) -> np.ndarray:
    """``numpy.isin(near, order_set)`` for integer-valued ``near`` and positive integer
    ``order_set``, by a lookup table (``isin`` hashes ``near`` on every call, which
    cost more than the Welch PSD of a dwell)."""
    if order_set.size == 0:
        return np.zeros(near.shape, dtype=bool)
    lut = np.zeros(int(order_set[-1]) + 2, dtype=bool)
    lut[order_set] = True
    k = np.clip(near, 0, lut.size - 1).astype(np.int64)
    return lut[k] & (near >= 0) & (near < lut.size - 1)


def nonsync_content(
    residual: np.ndarray,
    sample_rate_hz: float,
    *,
    rotation_hz: float,
    orders: Sequence[int] = (1, 2),
    resolution_hz: float | None = None,
    f_min_hz: float | None = None,
    exclude_bins: int = 2,
    sync_candidates: Sequence[int] = (),
    sync_threshold: float = 10.0,
) -> NonSync | list[NonSync]:
    """RMS and dominant non-synchronous frequency of a residual.

    Parameters
    ----------
    residual
        Residual samples [m] of one probe ``(n,)``, or ``(P, n)`` for several probes
        (one Welch call; a list of results is returned).
    sample_rate_hz
        Sample rate [Hz].
    rotation_hz
        Shaft rotation frequency [Hz] (to exclude the fitted order lines).
    orders
        Orders whose lines are excluded from the peak search.
    resolution_hz
        Target Welch resolution; default ``rotation_hz / 8`` (segments of 8 revolutions).
    f_min_hz
        Lowest frequency searched; default ``rotation_hz / 4``.
    exclude_bins
        Half-width (bins) of the exclusion around each order line.
    sync_candidates, sync_threshold
        Synchronous orders to test for lines standing out of the noise floor (see
        :attr:`NonSync.sync_orders`); the test reuses the same Welch PSD (no extra cost).
    """
    r = np.asarray(residual, dtype=float)
    one = r.ndim == 1
    R2 = r[None, :] if one else r
    n = R2.shape[-1]
    res = resolution_hz if resolution_hz is not None else rotation_hz / 8.0
    nper = int(min(n, max(64, 2 ** int(np.ceil(np.log2(sample_rate_hz / res))))))
    f, pxx = welch_psd(R2 - R2.mean(axis=-1, keepdims=True), sample_rate_hz, nper)
    df = f[1] - f[0]
    mask = f >= (f_min_hz if f_min_hz is not None else rotation_hz / 4.0)
    order_set = np.array(sorted({int(m) for m in orders if m > 0}), dtype=np.int64)
    if exclude_bins * df < 0.5 * rotation_hz:  # vectorised: the nearest order line only
        near = np.rint(f / rotation_hz)
        close = np.abs(f - near * rotation_hz) <= exclude_bins * df
        mask &= ~(close & _is_order(near, order_set))
    else:
        for m in order_set:
            mask &= np.abs(f - m * rotation_hz) > exclude_bins * df
    cand = [int(m) for m in sync_candidates if 0 < m * rotation_hz < f[-1]]
    cbin = np.rint(np.array(cand, dtype=float) * rotation_hz / df).astype(np.int64)
    cbin = np.clip(cbin[:, None] + np.arange(-1, 2)[None, :], 0, f.size - 1)
    # noise floor for the synchronous-line test: bins off every n*rotation_hz by more than
    # one bin (exists also for a few revolutions, where the +-exclude_bins mask is empty)
    off_sync = (f >= rotation_hz / 4.0) & (
        np.abs(f - np.rint(f / rotation_hz) * rotation_hz) > 1.5 * df
    )
    out = []
    for j in range(R2.shape[0]):
        rms = float(np.sqrt(np.mean(R2[j] * R2[j]))) if n else float("nan")
        pj = pxx[j]
        sync = ()
        if cand and np.count_nonzero(off_sync) >= 8:
            floor = float(np.median(pj[off_sync]))
            hit = pj[cbin].max(axis=1) > sync_threshold * floor
            sync = tuple(m for m, h in zip(cand, hit, strict=True) if h)
        if not np.any(mask):
            out.append(NonSync(rms, float("nan"), 0.0, float(df), 0.0, sync))
            continue
        k = int(np.flatnonzero(mask)[np.argmax(pj[mask])])
        lo, hi = max(k - 2, 0), min(k + 3, f.size)
        peak = float(np.sqrt(np.sum(pj[lo:hi]) * df))
        med = float(np.median(pj[mask]))
        prom = float(np.mean(pj[lo:hi]) / med) if med > 0 else float("inf")
        out.append(NonSync(rms, float(f[k]), peak, float(df), prom, sync))
    return out[0] if one else out
