"""Unbalance fit: the rig's unbalance from the measured 1X by linear least squares.

The forced response is linear in the unbalance vector, also with periodic coefficients:
with ``B0_p, B90_p`` the responses to a unit unbalance (1 kg m) at 0 and 90 deg in plane
``p``, the 1X at every probe and speed is ``X = sum_p (a_p B0_p + b_p B90_p)`` with real
``a_p = U_p cos(angle_p)``, ``b_p = U_p sin(angle_p)``. Stacking real and imaginary parts
of every unflagged measured 1X row gives a real linear least-squares problem
(:func:`numpy.linalg.lstsq`); standard errors from ``s^2 (A^T A)^-1`` with the residual
variance ``s^2``. Rows without phase (``tacholess``) carry no angle: with only such rows
the magnitude is fitted by scaling the model's unbalance (angle kept, reported as NaN).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.correlate.metrics import CURVE_EXCLUDE
from rotorlab.correlate.result import UnbalanceFit
from rotorlab.features import has_flag
from rotorlab.ordertrack import OrderTrack

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.correlate.predict import Prediction


def _rows(measured: OrderTrack, prediction: Prediction):
    """Unflagged measured 1X rows at the prediction's speeds and probes."""
    m = measured.select(order=1)
    bad = np.zeros(len(m), dtype=bool)
    for w in CURVE_EXCLUDE:
        bad |= has_flag(m.flags, w)
    ok = (
        ~bad & np.isfinite(m.amplitude_m) & np.isin(m.probe.astype(str), list(prediction.probe_map))
    )
    sp = np.round(prediction.speeds_rpm, 6)
    pos = {float(s): i for i, s in enumerate(sp)}
    k = [i for i in np.flatnonzero(ok) if float(np.round(m.speed_rpm[i], 6)) in pos]
    j = [pos[float(np.round(m.speed_rpm[i], 6))] for i in k]
    return m, np.array(k, dtype=int), np.array(j, dtype=int)


def fit_unbalance(
    measured: OrderTrack, prediction: Prediction
) -> tuple[list[UnbalanceFit], dict[str, complex], list[str]]:
    """Fit the unbalance of every plane of ``prediction`` to the measured 1X.

    Returns
    -------
    fits, unbalance, notes
        One :class:`UnbalanceFit` per plane, the fitted ``{plane: U exp(j angle)}``
        [kg m], and notes (what was assumed, rows used).
    """
    m, k, j = _rows(measured, prediction)
    notes: list[str] = []
    planes = prediction.planes
    nominal = prediction.nominal_unbalance()
    if k.size == 0:
        return [], {}, ["no unflagged measured 1X rows at the predicted probes: no unbalance fit"]
    phase_ok = np.isfinite(m.phase_deg[k])
    tacholess = has_flag(m.flags[k], "tacholess")
    use = phase_ok & ~tacholess
    cols = []
    for pl in planes:
        for ang in (0.0, 90.0):
            basis = prediction.basis[(pl.name, ang)]
            col = np.zeros(k.size, dtype=complex)
            for n, (i, jj) in enumerate(zip(k, j, strict=True)):
                arr = basis.get((prediction.probe_map[str(m.probe[i])], 1))
                if arr is not None:
                    col[n] = arr[jj]
            cols.append(col)
    B = np.column_stack(cols)  # (N, 2P) complex
    xm = m.complex_amplitude()[k]
    if use.sum() >= len(planes) * 2:
        A = np.vstack([B[use].real, B[use].imag])
        y = np.concatenate([xm[use].real, xm[use].imag])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        dof = max(A.shape[0] - A.shape[1], 1)
        s2 = float(np.sum((y - A @ coef) ** 2)) / dof
        try:
            cov = s2 * np.linalg.inv(A.T @ A)
        except np.linalg.LinAlgError:
            cov = np.full((A.shape[1], A.shape[1]), np.nan)
        fits, out = [], {}
        for n, pl in enumerate(planes):
            a, b = coef[2 * n], coef[2 * n + 1]
            c = cov[2 * n : 2 * n + 2, 2 * n : 2 * n + 2]
            u = math.hypot(a, b)
            if u > 0:
                ju = np.array([a / u, b / u])
                ja = np.array([-b / u**2, a / u**2])
                su = math.sqrt(max(float(ju @ c @ ju), 0.0))
                sa = math.degrees(math.sqrt(max(float(ja @ c @ ja), 0.0)))
            else:
                su, sa = math.nan, math.nan
            out[pl.name] = complex(a, b)
            fits.append(
                UnbalanceFit(
                    plane=pl.name,
                    magnitude_kg_m=u,
                    angle_deg=math.degrees(math.atan2(b, a)) % 360.0,
                    magnitude_std_kg_m=su,
                    angle_std_deg=sa,
                    model_magnitude_kg_m=pl.magnitude_kg_m,
                    model_angle_deg=pl.angle_deg,
                    n_points=int(use.sum()),
                    amplitude_only=False,
                )
            )
        notes.append(
            f"unbalance fitted by linear least squares on {int(use.sum())} measured 1X rows "
            f"(real and imaginary parts), {len(planes)} plane(s)"
        )
        if (~use).any():
            notes.append(
                f"{int((~use).sum())} 1X rows without phase (tacholess) not used in the fit"
            )
        return fits, out, notes
    # amplitude only: scale the model's unbalance
    xn = B @ np.concatenate([[nominal[p.name].real, nominal[p.name].imag] for p in planes])
    an, am = np.abs(xn), m.amplitude_m[k]
    good = an > 0
    if not good.any() or not any(abs(v) > 0 for v in nominal.values()):
        return [], {}, ["1X rows have no phase and the model has no unbalance to scale: no fit"]
    scale = float(np.sum(am[good] * an[good]) / np.sum(an[good] ** 2))
    resid = am[good] - scale * an[good]
    sstd = math.sqrt(
        float(np.sum(resid**2)) / max(good.sum() - 1, 1) / float(np.sum(an[good] ** 2))
    )
    fits, out = [], {}
    for pl in planes:
        out[pl.name] = scale * nominal[pl.name]
        fits.append(
            UnbalanceFit(
                plane=pl.name,
                magnitude_kg_m=scale * pl.magnitude_kg_m,
                angle_deg=math.nan,
                magnitude_std_kg_m=sstd * pl.magnitude_kg_m,
                angle_std_deg=math.nan,
                model_magnitude_kg_m=pl.magnitude_kg_m,
                model_angle_deg=pl.angle_deg,
                n_points=int(good.sum()),
                amplitude_only=True,
            )
        )
    notes.append(
        "1X rows have no phase reference (tacholess): the unbalance magnitude is fitted by "
        "scaling the model's unbalance on amplitudes only; its angle is not identifiable"
    )
    return fits, out, notes


def subtract_slow_roll(track: OrderTrack, slow_roll_rpm: float) -> tuple[OrderTrack, str]:
    """Subtract, per probe and order (>= 1), the complex vector of the row nearest to
    ``slow_roll_rpm`` from every row with phase (the runout seen at slow roll)."""
    x = track.complex_amplitude()
    amp, ph = track.amplitude_m.copy(), track.phase_deg.copy()
    used = []
    for p in sorted({str(v) for v in track.probe}):
        for m in sorted({int(v) for v in track.order if v >= 1}):
            sel = np.flatnonzero(
                (track.probe == p) & (track.order == m) & np.isfinite(track.phase_deg)
            )
            if sel.size == 0:
                continue
            i0 = sel[np.argmin(np.abs(track.speed_rpm[sel] - slow_roll_rpm))]
            y = x[sel] - x[i0]
            amp[sel] = np.abs(y)
            ph[sel] = np.mod(-np.degrees(np.angle(y)), 360.0)
            used.append(float(track.speed_rpm[i0]))
    out = OrderTrack(
        source=track.source,
        label=track.label,
        speed_rpm=track.speed_rpm,
        probe=track.probe,
        order=track.order,
        amplitude_m=amp,
        phase_deg=ph,
        flags=track.flags,
        extra=dict(track.extra),
    )
    at = f"{min(used):g}" if used else "none"
    return out, f"slow-roll vectors at {at} rpm (nearest to {slow_roll_rpm:g} rpm) subtracted"
