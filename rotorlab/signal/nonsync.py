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
    """
    from scipy.signal import welch

    r = np.asarray(residual, dtype=float)
    one = r.ndim == 1
    R2 = r[None, :] if one else r
    n = R2.shape[-1]
    res = resolution_hz if resolution_hz is not None else rotation_hz / 8.0
    nper = int(min(n, max(64, 2 ** int(np.ceil(np.log2(sample_rate_hz / res))))))
    f, pxx = welch(
        R2 - R2.mean(axis=-1, keepdims=True),
        fs=sample_rate_hz,
        nperseg=nper,
        detrend=False,
        axis=-1,
    )
    df = f[1] - f[0]
    mask = f >= (f_min_hz if f_min_hz is not None else rotation_hz / 4.0)
    for m in orders:
        if m > 0:
            mask &= np.abs(f - m * rotation_hz) > exclude_bins * df
    out = []
    for j in range(R2.shape[0]):
        rms = float(np.sqrt(np.mean(R2[j] * R2[j]))) if n else float("nan")
        if not np.any(mask):
            out.append(NonSync(rms, float("nan"), 0.0, float(df), 0.0))
            continue
        pj = pxx[j]
        k = int(np.flatnonzero(mask)[np.argmax(pj[mask])])
        lo, hi = max(k - 2, 0), min(k + 3, f.size)
        peak = float(np.sqrt(np.sum(pj[lo:hi]) * df))
        med = float(np.median(pj[mask]))
        prom = float(np.mean(pj[lo:hi]) / med) if med > 0 else float("inf")
        out.append(NonSync(rms, float(f[k]), peak, float(df), prom))
    return out[0] if one else out
