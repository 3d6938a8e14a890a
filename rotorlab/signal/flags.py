"""Quality flags of order-track points and the evidence behind them.

* ``unstable``: the non-synchronous envelope grows — the least-squares slope of
  ``log`` of the per-revolution residual RMS vs time exceeds
  ``growth_threshold_1_per_s`` — or non-synchronous content dominates (its RMS
  exceeds ``dominance`` times the RMS of the fitted orders >= 1, unless its envelope
  rings down faster than ``ringdown_1_per_s``: a rotor just lifted off its stopper at the
  edge of an unstable range is ``transient``). Growth is judged only when the residual
  holds a spectral line (Welch prominence >= ``min_prominence``): a white residual
  (probe noise, quantisation; prominence ~1-2) has no envelope to judge.
* ``sustained``: not ``unstable``, but a non-synchronous line whose RMS is at least
  ``sustained_ratio`` of the synchronous RMS and whose envelope neither grows nor decays
  (|slope| <= threshold): a limit cycle, e.g. a rotor whirling on its stopper ring inside
  an unstable range. It does not make a range by itself; between unstable dwells it
  does not break one (:func:`rotorlab.features.unstable_runs`).
* ``transient``: the same envelope decays faster than the threshold (a
  response still settling), or the speed is not steady across the window.
* ``clipped``: sensor range or stopper contact — a fraction of at least
  ``clip_fraction`` of the samples sits exactly at the window maximum or
  minimum (flat tops / repeated extreme values), or samples reach a stated
  sensor range.
* ``no_data``: a speed set-point of the test without a dwell in the recording.
* ``tacholess``: speed and phase come from the 1X line, not from a keyphasor;
  phases have no physical reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FLAG_WORDS = ("unstable", "clipped", "transient", "no_data", "tacholess", "sustained")


@dataclass
class FlagOptions:
    """Thresholds of the flags (see the module docstring).

    Attributes
    ----------
    growth_threshold_1_per_s
        Envelope growth rate above which a point is ``unstable`` [1/s].
    dominance
        Non-synchronous RMS / synchronous RMS above which a point is ``unstable``.
    clip_fraction
        Fraction of samples at the extreme value above which a point is ``clipped``.
    sensor_range_m
        Optional (low, high) sensor range [m]; reaching it flags ``clipped``.
    min_nonsync_ratio
        Growth rates are judged (``unstable``/``transient``) only when the
        non-synchronous RMS is at least this fraction of the synchronous RMS;
        below it the residual is rounding or quantization noise whose
        "envelope" has no meaning.
    min_prominence
        ... and only when the residual's dominant non-synchronous line stands out of
        its Welch PSD by this factor (:attr:`rotorlab.signal.nonsync.NonSync.prominence`;
        white noise gives ~1-2). With 1 um rms noise on ~1 mm signals the noise sits at
        ``min_nonsync_ratio`` and its "envelope growth" over a dozen revolutions can
        exceed the threshold: the prominence test keeps such noise unflagged.
    sustained_ratio
        Non-synchronous RMS / synchronous RMS from which a steady line is ``sustained``.
        On the bundled virtual-rig recordings the steady dwells on the stopper inside the
        truth's unstable ranges lie at 0.10-0.97; steady dwells outside them stay below
        0.07 except within 10 rpm of a range edge.
    ringdown_1_per_s
        Decay rate [1/s] above which dominating non-synchronous content is a ring-down
        (``transient``), not ``unstable``. On the bundled recordings the dwells within
        10 rpm outside an unstable range that arrive from the stopper decay at 1.1-1.5
        1/s; bouncing on the stopper inside a range shows at most 0.7 1/s.
    """

    growth_threshold_1_per_s: float = 0.2
    dominance: float = 1.0
    clip_fraction: float = 0.01
    sensor_range_m: tuple[float, float] | None = None
    min_nonsync_ratio: float = 1e-3
    min_prominence: float = 10.0
    sustained_ratio: float = 0.1
    ringdown_1_per_s: float = 1.0


def growth_rate(t_s: np.ndarray, envelope: np.ndarray) -> float:
    """Exponential growth rate of a *measured* envelope, in 1/s.

    Fits ``envelope(t) ~ C exp(sigma t)`` by least squares on ``log(envelope)`` (the
    slope ``sigma`` of the straight line through ``(t, ln e)``), using only the finite,
    positive envelope values. ``sigma > 0``: the envelope grows (a self-excited
    vibration), ``sigma < 0``: it decays (a ring-down). This is the growth of the
    recorded signal, not a property of a model (the model's growth rate is the largest
    real part of its Floquet exponents, computed in :mod:`rotorlab.solve`).

    Parameters
    ----------
    t_s
        Times of the envelope values (s).
    envelope
        Envelope values (any positive amplitude unit: the slope does not depend on it).

    Returns
    -------
    float
        ``sigma`` in 1/s; NaN for fewer than 3 positive values or a zero time span.
    """
    t = np.asarray(t_s, dtype=float)
    e = np.asarray(envelope, dtype=float)
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < 3 or np.ptp(t[ok]) <= 0:
        return float("nan")
    tc = t[ok] - t[ok].mean()
    y = np.log(e[ok])
    # closed-form straight-line least squares (numpy.polyfit(tc, y, 1)[0] to rounding)
    return float(np.dot(tc, y - y.mean()) / np.dot(tc, tc))


def clip_fraction(x: np.ndarray) -> float:
    """Fraction of samples equal to the window maximum or minimum (the larger of the two)."""
    return clip_stats(x)[0]


#: Samples per block of :func:`clip_stats` (block extremes; cache-sized).
CLIP_BLOCK = 4096


def clip_stats(x: np.ndarray) -> tuple[float, float, float]:
    """``(clip_fraction(x), min(x), max(x))``.

    The samples within ``1e-12`` (relative) of the maximum and of the minimum are
    counted. The extremes are taken per block of :data:`CLIP_BLOCK` samples; only the
    blocks whose extreme reaches the global one are scanned again for the counts (an
    unclipped signal has one or a few such blocks), so a long window costs about two
    passes instead of four. The result equals the plain count over all samples.
    """
    x = np.asarray(x)
    if x.size == 0:
        return 0.0, float("nan"), float("nan")
    m = x.size // CLIP_BLOCK * CLIP_BLOCK
    if m < 4 * CLIP_BLOCK or x.ndim != 1:
        hi, lo = x.max(), x.min()
        tol = 1e-12 * max(abs(hi), abs(lo), 1e-300)
        frac = max(np.count_nonzero(x >= hi - tol), np.count_nonzero(x <= lo + tol)) / x.size
        return float(frac), float(lo), float(hi)
    blocks = x[:m].reshape(-1, CLIP_BLOCK)
    bhi, blo = blocks.max(axis=1), blocks.min(axis=1)
    tail = x[m:]
    hi = max(bhi.max(), tail.max()) if tail.size else bhi.max()
    lo = min(blo.min(), tail.min()) if tail.size else blo.min()
    tol = 1e-12 * max(abs(hi), abs(lo), 1e-300)
    n_hi = np.count_nonzero(blocks[bhi >= hi - tol] >= hi - tol) + np.count_nonzero(
        tail >= hi - tol
    )
    n_lo = np.count_nonzero(blocks[blo <= lo + tol] <= lo + tol) + np.count_nonzero(
        tail <= lo + tol
    )
    return float(max(n_hi, n_lo) / x.size), float(lo), float(hi)


def point_flags(
    *,
    growth_1_per_s: float,
    nonsync_rms_m: float,
    sync_rms_m: float,
    clip_frac: float,
    x_min_m: float,
    x_max_m: float,
    options: FlagOptions,
    tacholess: bool = False,
    steady: bool = True,
    nonsync_prominence: float = float("nan"),
) -> list[str]:
    """Flag words of one (window, probe) from its evidence (``nonsync_prominence`` NaN:
    unknown, the line test is skipped)."""
    words = []
    g = growth_1_per_s
    line = not nonsync_prominence < options.min_prominence  # NaN: no evidence against
    if nonsync_rms_m < options.min_nonsync_ratio * sync_rms_m or not line:
        g = float("nan")
    thr = options.growth_threshold_1_per_s
    decaying = np.isfinite(g) and g < -options.ringdown_1_per_s
    if (np.isfinite(g) and g > thr) or (
        nonsync_rms_m > options.dominance * sync_rms_m and not decaying
    ):
        words.append("unstable")
    elif np.isfinite(g) and g >= -thr and nonsync_rms_m >= options.sustained_ratio * sync_rms_m:
        words.append("sustained")
    rng = options.sensor_range_m
    if clip_frac >= options.clip_fraction or (
        rng is not None and (x_min_m <= rng[0] or x_max_m >= rng[1])
    ):
        words.append("clipped")
    if (np.isfinite(g) and g < -options.growth_threshold_1_per_s) or not steady:
        words.append("transient")
    if tacholess:
        words.append("tacholess")
    return words
