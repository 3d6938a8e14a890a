"""Unbalance fit: the rig's unbalance (and the probes' 1X runout) from the measured 1X.

The forced response is linear in the unbalance vector, also with periodic coefficients:
with ``B0_p, B90_p`` the responses to a unit unbalance (1 kg m) at 0 and 90 deg in plane
``p``, the 1X at probe ``q`` and speed ``Omega`` is

    ``X_q(Omega) = sum_p (a_p B0_p + b_p B90_p) + r_q``

with real ``a_p = U_p cos(angle_p)``, ``b_p = U_p sin(angle_p)`` and ``r_q`` the constant
complex 1X **runout** of probe ``q`` (surface and electrical runout: what a slow-roll
vector measures). ``r_q`` is fitted jointly unless slow-roll vectors were subtracted.

Rows (the rule):

* measured order-1 rows that the feature finders use (dwells when the track has dwells,
  :func:`rotorlab.features.feature_rows`), not flagged ``unstable``/``clipped``/
  ``no_data``/``transient``, not at a speed where another probe is flagged ``unstable``,
  and outside the *predicted* unstable ranges widened by ``range_margin`` (5 % of the
  edge speed by default) on both sides, at the prediction's speeds and probes. Inside a
  range the linear forced response means nothing; the critical speeds of a rotor with a
  non-circular shaft lie inside its ranges, and next to them an undamped or mistuned
  model's amplification is furthest off (on the bundled aniso rig against the nominal
  model, fitted magnitude -6.7 % without the margin, 0.0 % with 2-10 %);
* residuals are **relative**, ``(X_model - X_meas) / sqrt(|X_meas|^2 + n^2)`` with the noise
  floor ``n`` = the median ``amplitude_std_m`` of the rows (0 without that column), so that
  the micrometre slow-roll rows and the millimetre rows near a resonance count alike;
* the loss is **soft-L1** (:func:`scipy.optimize.least_squares`, ``f_scale`` =
  ``robust_scale``, default 0.05 = 5 % relative error): a few rows where the model is far
  off (an undamped model's unbounded resonances, the rotor near the stopper at an
  unstable-range edge) cannot dominate the fit. The problem stays linear; the start is the
  ordinary weighted least-squares solution (:func:`numpy.linalg.lstsq`).

Standard errors from ``s^2 (A^T A)^-1`` of the weighted problem with the residual variance
``s^2``. Rows without phase (``tacholess``) carry no angle: with only such rows the
magnitude is fitted by scaling the model's unbalance (angle kept, reported as NaN; no
runout).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.correlate.metrics import CURVE_EXCLUDE
from rotorlab.correlate.result import RunoutFit, UnbalanceFit
from rotorlab.features import feature_rows, has_flag
from rotorlab.ordertrack import OrderTrack, phase_lag_deg

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.correlate.predict import Prediction

#: Default soft-L1 scale of the relative residuals (5 % model error).
ROBUST_SCALE = 0.05

#: Default margin around the predicted unstable ranges (fraction of the edge speed).
RANGE_MARGIN = 0.05


def _rows(measured: OrderTrack, prediction: Prediction, margin: float):
    """Measured 1X rows used by the fit (see the module docstring), with their indices
    into the prediction's speeds."""
    m = measured.subset(feature_rows(measured) & (measured.order == 1))
    bad = np.zeros(len(m), dtype=bool)
    for w in CURVE_EXCLUDE:
        bad |= has_flag(m.flags, w)
    bad |= np.isin(m.speed_rpm, m.speed_rpm[has_flag(m.flags, "unstable")])
    for r in prediction.unstable_ranges:
        lo, hi = r.lo_rpm * (1.0 - margin), r.hi_rpm * (1.0 + margin)
        bad |= (m.speed_rpm >= lo) & (m.speed_rpm <= hi)
    ok = (
        ~bad & np.isfinite(m.amplitude_m) & np.isin(m.probe.astype(str), list(prediction.probe_map))
    )
    sp = np.round(prediction.speeds_rpm, 6)
    pos = {float(s): i for i, s in enumerate(sp)}
    k = [i for i in np.flatnonzero(ok) if float(np.round(m.speed_rpm[i], 6)) in pos]
    j = [pos[float(np.round(m.speed_rpm[i], 6))] for i in k]
    return m, np.array(k, dtype=int), np.array(j, dtype=int)


def fit_unbalance(
    measured: OrderTrack,
    prediction: Prediction,
    *,
    runout: bool | str = "auto",
    robust_scale: float = ROBUST_SCALE,
    range_margin: float = RANGE_MARGIN,
    runout_out: list[RunoutFit] | None = None,
) -> tuple[list[UnbalanceFit], dict[str, complex], list[str]]:
    """Fit the unbalance of every plane of ``prediction`` to the measured 1X.

    Parameters
    ----------
    measured, prediction
        The measured order track and the model prediction (with its unit-unbalance basis).
    runout
        Fit a constant complex 1X runout vector per probe jointly. ``"auto"``: unless the
        track's ``slow_roll_rpm`` column says slow-roll vectors were subtracted.
    robust_scale
        Soft-L1 scale of the relative residuals (``inf``: ordinary weighted least squares).
    range_margin
        Rows within this fraction of a predicted unstable range's edges are left out too.
    runout_out
        If given, the fitted :class:`RunoutFit` of every probe is appended to it.

    Returns
    -------
    fits, unbalance, notes
        One :class:`UnbalanceFit` per plane, the fitted ``{plane: U exp(j angle)}``
        [kg m], and notes (what was assumed, rows used).
    """
    if runout == "auto":
        sr = measured.extra.get("slow_roll_rpm") if measured.extra else None
        runout = not (sr is not None and np.any(np.isfinite(np.asarray(sr, dtype=float))))
    m, k, j = _rows(measured, prediction, range_margin)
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
    probes = sorted({str(v) for v in m.probe[k][use]}) if runout else []
    for q in probes:
        sel = (m.probe[k] == q).astype(float)
        cols += [sel + 0j, 1j * sel]
    B = np.column_stack(cols)  # (N, 2P + 2Q) complex
    xm = m.complex_amplitude()[k]
    n_par = B.shape[1]
    if use.sum() * 2 >= n_par + 1:
        floor = 0.0
        if "amplitude_std_m" in m.extra:
            sd = np.asarray(m.extra["amplitude_std_m"], dtype=float)[k][use]
            sd = sd[np.isfinite(sd)]
            floor = float(np.median(sd)) if sd.size else 0.0
        scale = np.sqrt(np.abs(xm[use]) ** 2 + floor**2)
        scale = np.where(scale > 0, scale, 1.0)
        Bw = B[use] / scale[:, None]
        A = np.vstack([Bw.real, Bw.imag])
        y = np.concatenate([(xm[use] / scale).real, (xm[use] / scale).imag])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        if math.isfinite(robust_scale):
            from scipy.optimize import least_squares

            coef = least_squares(
                lambda c: A @ c - y,
                coef,
                jac=lambda c: A,
                loss="soft_l1",
                f_scale=float(robust_scale),
            ).x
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
            u, su, sa = _polar_std(a, b, c)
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
        off = 2 * len(planes)
        txt = []
        for n, q in enumerate(probes):
            a, b = coef[off + 2 * n], coef[off + 2 * n + 1]
            c = cov[off + 2 * n : off + 2 * n + 2, off + 2 * n : off + 2 * n + 2]
            r, sr, _sa = _polar_std(a, b, c)
            ph = (-math.degrees(math.atan2(b, a))) % 360.0  # phase lag, the track's convention
            if runout_out is not None:
                runout_out.append(
                    RunoutFit(probe=q, amplitude_m=r, phase_deg=ph, amplitude_std_m=sr, order=1)
                )
            txt.append(f"{q} {r * 1e6:.2f} um at {ph:.1f} deg")
        loss = f"soft-L1 loss, scale {robust_scale:g}" if math.isfinite(robust_scale) else "plain"
        notes.append(
            f"unbalance fitted by least squares ({loss}) of the relative 1X residuals on "
            f"{int(use.sum())} measured dwell rows more than {100 * range_margin:g} % outside "
            "the predicted unstable ranges, "
            f"{len(planes)} plane(s)"
            + (f", jointly with the 1X runout per probe: {', '.join(txt)}" if txt else "")
        )
        if not runout:
            notes.append("no 1X runout fitted (slow-roll vectors subtracted)")
        if (~use).any():
            notes.append(
                f"{int((~use).sum())} 1X rows without phase (tacholess) not used in the fit"
            )
        return fits, out, notes
    # amplitude only: scale the model's unbalance
    B = B[:, : 2 * len(planes)]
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


def _polar_std(a: float, b: float, c: np.ndarray) -> tuple[float, float, float]:
    """``(|a + jb|, its std, angle std [deg])`` from the 2x2 covariance ``c`` of (a, b)."""
    u = math.hypot(a, b)
    if u > 0:
        ju = np.array([a / u, b / u])
        ja = np.array([-b / u**2, a / u**2])
        su = math.sqrt(max(float(ju @ c @ ju), 0.0))
        sa = math.degrees(math.sqrt(max(float(ja @ c @ ja), 0.0)))
        return u, su, sa
    return u, math.nan, math.nan


def add_runout(track: OrderTrack, runout: list[RunoutFit]) -> OrderTrack:
    """``track`` with the fitted runout vectors added to its rows of their probe and order
    (what the probe of a predicted track would read)."""
    x = track.complex_amplitude()
    sel = np.zeros(len(track), dtype=bool)
    for r in runout:
        rows = (track.probe == r.probe) & (track.order == r.order) & np.isfinite(x)
        x[rows] = x[rows] + r.amplitude_m * np.exp(-1j * math.radians(r.phase_deg))
        sel |= rows
    return _with_vectors(track, x, sel)


def _with_vectors(track: OrderTrack, x: np.ndarray, sel: np.ndarray) -> OrderTrack:
    """``track`` with the rows ``sel`` set to the complex amplitudes ``x[sel]`` (phase lag)."""
    amp, ph = track.amplitude_m.copy(), track.phase_deg.copy()
    amp[sel] = np.abs(x[sel])
    ph[sel] = phase_lag_deg(x[sel])
    return dataclasses.replace(track, amplitude_m=amp, phase_deg=ph, extra=dict(track.extra))


def subtract_slow_roll(track: OrderTrack, slow_roll_rpm: float) -> tuple[OrderTrack, str]:
    """Subtract, per probe and order (>= 1), the complex vector of the row nearest to
    ``slow_roll_rpm`` from every row with phase (the runout seen at slow roll)."""
    x = track.complex_amplitude()
    y = x.copy()
    done = np.zeros(len(track), dtype=bool)
    used = []
    for p in sorted({str(v) for v in track.probe}):
        for m in sorted({int(v) for v in track.order if v >= 1}):
            sel = np.flatnonzero(
                (track.probe == p) & (track.order == m) & np.isfinite(track.phase_deg)
            )
            if sel.size == 0:
                continue
            i0 = sel[np.argmin(np.abs(track.speed_rpm[sel] - slow_roll_rpm))]
            y[sel] = x[sel] - x[i0]
            done[sel] = True
            used.append(float(track.speed_rpm[i0]))
    out = _with_vectors(track, y, done)
    at = f"{min(used):g}" if used else "none"
    return out, f"slow-roll vectors at {at} rpm (nearest to {slow_roll_rpm:g} rpm) subtracted"
