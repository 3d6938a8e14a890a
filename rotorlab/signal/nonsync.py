"""Non-synchronous content: what the fitted orders do not explain.

The residual of the synchronous fit (:func:`rotorlab.signal.orders.fit_orders`)
is characterised by its RMS and by the dominant line of its Welch power
spectral density (``scipy.signal.welch``). Bins within ``exclude_bins`` of a
fitted order frequency, and below ``f_min_hz``, are excluded from the peak
search so that residual leakage of the orders is not reported as a
non-synchronous line.
"""

from __future__ import annotations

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
    """

    rms_m: float
    freq_hz: float
    peak_rms_m: float
    resolution_hz: float
    prominence: float = float("nan")


def nonsync_content(
    residual: np.ndarray,
    sample_rate_hz: float,
    *,
    rotation_hz: float,
    orders: Sequence[int] = (1, 2),
    resolution_hz: float | None = None,
    f_min_hz: float | None = None,
    exclude_bins: int = 2,
) -> NonSync:
    """RMS and dominant non-synchronous frequency of a residual.

    Parameters
    ----------
    residual
        Residual samples [m] of one probe.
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
    """
    from scipy.signal import welch

    r = np.asarray(residual, dtype=float)
    rms = float(np.sqrt(np.mean(r * r))) if r.size else float("nan")
    res = resolution_hz if resolution_hz is not None else rotation_hz / 8.0
    nper = int(min(r.size, max(64, 2 ** int(np.ceil(np.log2(sample_rate_hz / res))))))
    f, pxx = welch(r - r.mean(), fs=sample_rate_hz, nperseg=nper, detrend=False)
    df = f[1] - f[0]
    mask = f >= (f_min_hz if f_min_hz is not None else rotation_hz / 4.0)
    for n in orders:
        if n > 0:
            mask &= np.abs(f - n * rotation_hz) > exclude_bins * df
    if not np.any(mask):
        return NonSync(
            rms_m=rms, freq_hz=float("nan"), peak_rms_m=0.0, resolution_hz=float(df), prominence=0.0
        )
    k = int(np.flatnonzero(mask)[np.argmax(pxx[mask])])
    lo, hi = max(k - 2, 0), min(k + 3, f.size)
    peak = float(np.sqrt(np.sum(pxx[lo:hi]) * df))
    med = float(np.median(pxx[mask]))
    prom = float(np.mean(pxx[lo:hi]) / med) if med > 0 else float("inf")
    return NonSync(
        rms_m=rms, freq_hz=float(f[k]), peak_rms_m=peak, resolution_hz=float(df), prominence=prom
    )
