"""Curve metrics of measured vs predicted order tracks on the common speed grid.

Per probe and order, over the measured rows the feature finders use (dwells when the
track has dwells, :func:`rotorlab.features.feature_rows`) without the flags ``unstable``,
``clipped``, ``no_data``, ``transient``, ``sustained``, not at a speed where another probe
is ``unstable``, and with a finite, positive amplitude on both sides:

* ``log_amplitude_rms``: RMS of ``log10(A_meas / A_pred)`` [decades];
* ``phase_rms_deg``: RMS of the phase-lag difference wrapped to (-180, 180] [deg]
  (NaN when the rows have no phase, e.g. ``tacholess``);
* ``frac``: ``|sum X_m conj(X_p)|^2 / (sum |X_m|^2 sum |X_p|^2)`` (frequency response
  assurance criterion, 1 = same shape up to a scale), on amplitudes only without phase.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rotorlab.correlate.result import CurveMetrics
from rotorlab.features import feature_rows, has_flag
from rotorlab.ordertrack import OrderTrack

CURVE_EXCLUDE = ("unstable", "clipped", "no_data", "transient", "sustained")


def common_rows(
    measured: OrderTrack, predicted: OrderTrack, probe: str, order: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(speeds_rpm, A_meas, X_meas, X_pred)`` of one probe and order on the common grid
    (measured rows, unflagged, matched to predicted rows at the same speed; rows without
    phase give NaN ``X_meas``)."""
    measured = measured.subset(feature_rows(measured))
    unstable_rpm = measured.speed_rpm[has_flag(measured.flags, "unstable")]
    m = measured.select(probe=probe, order=order)
    p = predicted.select(probe=probe, order=order)
    bad = np.isin(m.speed_rpm, unstable_rpm)  # the rotor is unstable there (any probe)
    for w in CURVE_EXCLUDE:
        bad |= has_flag(m.flags, w)
    ok = ~bad & np.isfinite(m.amplitude_m) & (m.amplitude_m > 0) & np.isfinite(m.speed_rpm)
    ps = np.round(p.speed_rpm, 6)
    idx = {float(s): i for i, s in enumerate(ps)}
    rows = [(k, idx.get(float(np.round(m.speed_rpm[k], 6)))) for k in np.flatnonzero(ok)]
    rows = [(k, j) for k, j in rows if j is not None and p.amplitude_m[j] > 0]
    if not rows:
        return np.zeros(0), np.zeros(0), np.zeros(0, complex), np.zeros(0, complex)
    k, j = (np.array(v) for v in zip(*rows, strict=True))
    xm = np.where(np.isfinite(m.phase_deg[k]), m.complex_amplitude()[k], np.nan)
    return m.speed_rpm[k], m.amplitude_m[k], xm, p.complex_amplitude()[j]


def curve_metrics(
    measured: OrderTrack,
    predicted: OrderTrack,
    *,
    orders: Sequence[int] = (1, 2),
    probes: Sequence[str] | None = None,
) -> list[CurveMetrics]:
    """:class:`CurveMetrics` per probe and order present on both sides."""
    names = sorted({str(p) for p in measured.probe} & {str(p) for p in predicted.probe})
    if probes is not None:
        names = [p for p in names if p in set(probes)]
    out = []
    for p in names:
        for order in orders:
            s, am, xm, xp = common_rows(measured, predicted, p, int(order))
            if s.size == 0:
                continue
            ap = np.abs(xp)
            la = float(np.sqrt(np.mean(np.log10(am / ap) ** 2)))
            has_phase = np.isfinite(xm).all()
            notes = ""
            if has_phase:
                dphi = np.degrees(np.angle(xp / xm))  # = phase lag(meas) - phase lag(pred)
                ph = float(np.sqrt(np.mean(dphi**2)))
                frac = float(
                    abs(np.sum(xm * np.conj(xp))) ** 2 / (np.sum(abs(xm) ** 2) * np.sum(ap**2))
                )
            else:
                ph = math.nan
                frac = float(np.sum(am * ap) ** 2 / (np.sum(am**2) * np.sum(ap**2)))
                notes = "no phase (tacholess or missing): amplitudes only"
            out.append(
                CurveMetrics(
                    probe=p,
                    order=int(order),
                    n_points=int(s.size),
                    speed_range_rpm=(float(s.min()), float(s.max())),
                    log_amplitude_rms=la,
                    phase_rms_deg=ph,
                    frac=frac,
                    notes=notes,
                )
            )
    return out
