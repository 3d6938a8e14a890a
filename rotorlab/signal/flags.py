"""Quality flags of order-track points and the evidence behind them.

* ``unstable``: the non-synchronous envelope grows — the least-squares slope of
  ``log`` of the per-revolution residual RMS vs time exceeds
  ``growth_threshold_1_per_s`` — or non-synchronous content dominates (its RMS
  exceeds ``dominance`` times the RMS of the fitted orders >= 1).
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

FLAG_WORDS = ("unstable", "clipped", "transient", "no_data", "tacholess")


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
    """

    growth_threshold_1_per_s: float = 0.2
    dominance: float = 1.0
    clip_fraction: float = 0.01
    sensor_range_m: tuple[float, float] | None = None
    min_nonsync_ratio: float = 1e-3


def growth_rate(t_s: np.ndarray, envelope: np.ndarray) -> float:
    """Least-squares slope of ``log(envelope)`` vs time [1/s] (NaN for < 3 positive points)."""
    t = np.asarray(t_s, dtype=float)
    e = np.asarray(envelope, dtype=float)
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < 3 or np.ptp(t[ok]) <= 0:
        return float("nan")
    return float(np.polyfit(t[ok] - t[ok].mean(), np.log(e[ok]), 1)[0])


def clip_fraction(x: np.ndarray) -> float:
    """Fraction of samples equal to the window maximum or minimum (the larger of the two)."""
    return clip_stats(x)[0]


def clip_stats(x: np.ndarray) -> tuple[float, float, float]:
    """``(clip_fraction(x), min(x), max(x))`` with one pass for each extreme."""
    x = np.asarray(x)
    if x.size == 0:
        return 0.0, float("nan"), float("nan")
    hi, lo = x.max(), x.min()
    tol = 1e-12 * max(abs(hi), abs(lo), 1e-300)
    frac = max(np.count_nonzero(x >= hi - tol), np.count_nonzero(x <= lo + tol)) / x.size
    return float(frac), float(lo), float(hi)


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
) -> list[str]:
    """Flag words of one (window, probe) from its evidence."""
    words = []
    g = growth_1_per_s
    if nonsync_rms_m < options.min_nonsync_ratio * sync_rms_m:
        g = float("nan")
    if (np.isfinite(g) and g > options.growth_threshold_1_per_s) or (
        nonsync_rms_m > options.dominance * sync_rms_m
    ):
        words.append("unstable")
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
