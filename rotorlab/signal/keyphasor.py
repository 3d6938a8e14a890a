"""Shaft speed and angle references: keyphasor pulse cleaning, speed channels,
dwell set-points, and a tacho-less 1X estimate.

The keyphasor gives one pulse per revolution. Real pulse trains miss pulses
(dropouts), carry doubled pulses (noise, edge bounce) and jitter. The cleaner
walks the train with a *local* period estimate (median of the last accepted
intervals, seeded by the global median interval, which is robust while fewer
than half of the intervals are bad):

* a candidate interval shorter than ``(1 - tol)`` local periods is a doubled
  pulse; of the competing pulses the one whose interval to the last accepted
  pulse is closest to one local period is kept;
* an interval of ``m`` local periods (``m >= 2`` after rounding, within
  ``tol`` of an integer) means ``m - 1`` missed pulses, re-inserted evenly
  spaced (integer multiples of the local period);
* an interval that is neither close to one nor to an integer number of
  periods is an outlier and the pulse is dropped;
* an interval across a pause of the probe samples (``sample_gaps_s``: the logger
  stopped, e.g. between the dwells of a stepped run-up) that is not one local
  period is a **gap** in the pulse train: no pulse is inserted or removed there
  (the speed may have changed while nothing was logged) and the local period is
  seeded again from the intervals after it.

The local period follows ramps by extrapolating the trend of the last two
intervals; the cleaner assumes the speed changes by clearly less than ``tol``
(30 %) from one revolution to the next, which any real rotor satisfies except
at a few rpm.

What was repaired is returned in a :class:`PulseRepair` report.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.errors import RecordingError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

TWO_PI = 2.0 * np.pi


@dataclass
class PulseRepair:
    """What :func:`clean_pulses` changed in a keyphasor pulse train.

    Attributes
    ----------
    n_input, n_output
        Pulses before and after cleaning.
    n_doubles_removed
        Extra pulses (doubled triggers) dropped.
    n_missed_inserted
        Pulses re-inserted where the train skipped revolutions.
    n_outliers_removed
        Pulses dropped because their interval fitted no integer number of revolutions.
    jitter_rms_s
        Robust estimate of the pulse-time jitter (third differences of the cleaned times) [s].
    inserted_times_s, removed_times_s
        Times of the inserted / removed pulses [s].
    gap_after
        Indices ``k`` into the cleaned times where the interval ``k -> k + 1`` is a
        gap in the pulse train (no whole number of revolutions); speed and angle are
        not defined across it.
    """

    n_input: int
    n_output: int
    n_doubles_removed: int
    n_missed_inserted: int
    n_outliers_removed: int
    jitter_rms_s: float
    inserted_times_s: np.ndarray
    removed_times_s: np.ndarray
    gap_after: np.ndarray

    @property
    def n_gaps(self) -> int:
        """Number of gaps (interval after pulse ``gap_after[k]`` is not a whole revolution)."""
        return int(self.gap_after.size)

    @property
    def repaired(self) -> bool:
        """True when any pulse was inserted or removed."""
        return bool(self.n_doubles_removed or self.n_missed_inserted or self.n_outliers_removed)

    def summary(self) -> str:
        """One-line human summary."""
        return (
            f"keyphasor: {self.n_input} pulses in, {self.n_output} out; "
            f"{self.n_doubles_removed} doubled removed, {self.n_missed_inserted} missed inserted, "
            f"{self.n_outliers_removed} outliers removed; jitter rms {self.jitter_rms_s * 1e6:.2f} us"
        )


@dataclass
class SpeedTrace:
    """Shaft speed samples.

    Attributes
    ----------
    t_s
        Times [s] (mid-interval for pulse-derived speed).
    omega_rad_s
        Shaft speed [rad/s].
    source
        ``"keyphasor"``, ``"speed_channel"``, ``"setpoint"`` or ``"tacholess"``.
    """

    t_s: np.ndarray
    omega_rad_s: np.ndarray
    source: str

    @property
    def rpm(self) -> np.ndarray:
        """Speed in rpm."""
        return self.omega_rad_s * (60.0 / TWO_PI)

    def to_dataframe(self) -> pd.DataFrame:
        """Columns ``t_s``, ``speed_rpm``, ``source``."""
        import pandas as pd

        return pd.DataFrame({"t_s": self.t_s, "speed_rpm": self.rpm, "source": self.source})


def clean_pulses(
    times_s: np.ndarray,
    *,
    tol: float = 0.3,
    history: int = 8,
    key: str = "/tacho",
    sample_gaps_s: np.ndarray | None = None,
) -> tuple[np.ndarray, PulseRepair]:
    """Repair a keyphasor pulse train (missed, doubled, jittered pulses).

    Parameters
    ----------
    times_s
        Pulse times [s], any order.
    tol
        Relative tolerance on the local period (0 < tol < 0.5): intervals
        within ``tol`` of ``m`` periods count as ``m`` revolutions.
    history
        Number of recent accepted intervals whose median is the local period.
    key
        Channel name used in error messages.
    sample_gaps_s
        ``(G, 2)`` pauses ``[t_stop, t_resume)`` [s] without probe samples (see
        :meth:`rotorlab.io.Recording.sample_spans`). An interval that overlaps a pause
        and is not within ``tol`` of one local period is a gap in the train.

    Returns
    -------
    times, report
        Cleaned, strictly increasing pulse times [s] and a :class:`PulseRepair`.

    Raises
    ------
    RecordingError
        Fewer than 3 pulses, or non-finite times.
    """
    t = np.asarray(times_s, dtype=float)
    if t.size < 3:
        raise RecordingError(
            f"need at least 3 keyphasor pulses to derive a speed, got {t.size}", key=key
        )
    if not np.all(np.isfinite(t)):
        bad = int(np.flatnonzero(~np.isfinite(t))[0])
        raise RecordingError(
            "non-finite keyphasor pulse time", key=key, offset=bad, offset_unit="pulse"
        )
    t = np.sort(t)
    if not 0.0 < tol < 0.5:
        raise ValueError(f"tol must be in (0, 0.5), got {tol}")
    d = np.diff(t)
    d = d[d > 0]
    if d.size == 0:
        raise RecordingError("all keyphasor pulses have the same time", key=key)
    # Fast path: a regular train (every interval within tol of the local median of 9
    # intervals) needs no repair; the walk below is only for irregular trains.
    from scipy.ndimage import median_filter

    d_all = np.diff(t)
    g = np.asarray(sample_gaps_s if sample_gaps_s is not None else np.empty((0, 2)), dtype=float)
    g = g.reshape(-1, 2)
    g = g[np.argsort(g[:, 0])]
    g_lo, g_hi = g[:, 0].tolist(), g[:, 1].tolist()
    if d_all.size >= 9 and np.all(d_all > 0):
        ref = median_filter(d_all, size=9, mode="nearest")
        if np.all(np.abs(d_all / ref - 1.0) <= 0.5 * tol):
            return t, PulseRepair(
                n_input=int(t.size),
                n_output=int(t.size),
                n_doubles_removed=0,
                n_missed_inserted=0,
                n_outliers_removed=0,
                jitter_rms_s=_jitter_rms(t, []),
                inserted_times_s=np.empty(0),
                removed_times_s=np.empty(0),
                gap_after=np.empty(0, dtype=int),
            )
    # Seed: the median of the first `history` intervals (robust while < half of them are
    # bad; short so that it is local even when the speed changes quickly).
    period = float(np.median(d[: max(history, 5)]))
    recent = [period]
    out = [t[0]]
    inserted: list[float] = []
    removed: list[float] = []
    n_double = n_out = 0
    gaps: list[int] = []
    tl = t.tolist()  # the walk is sequential: plain floats are ~20x faster than numpy scalars
    hi_tol = 1.0 + tol
    i = 1
    n = len(tl)
    gp = 0  # first pause that ends after the last accepted pulse
    while i < n:
        last = out[-1]
        while gp < len(g_hi) and g_hi[gp] <= last:
            gp += 1
        if gp < len(g_lo) and g_lo[gp] < tl[i] and abs((tl[i] - last) / period - 1.0) > tol:
            # The interval spans a pause of the samples and is not one revolution: a gap in
            # the pulse train (nothing is known about the shaft while nothing was logged).
            gaps.append(len(out) - 1)
            out.append(tl[i])
            ahead = np.diff(tl[i : i + history + 1])
            ahead = ahead[ahead > 0]
            if ahead.size:
                period = float(np.median(ahead))
                recent = [period]
            i += 1
            continue
        # All pulses up to 1 + tol periods after `last` compete for the next revolution.
        j = i
        while j + 1 < n and (tl[j + 1] - last) / period < hi_tol:
            j += 1
        if (tl[i] - last) / period < hi_tol:
            cand = tl[i : j + 1]
            k = min(range(len(cand)), key=lambda q: abs((cand[q] - last) / period - 1.0))
            if abs((cand[k] - last) / period - 1.0) > tol:  # only too-short intervals: doubles
                removed.extend(cand)
                n_double += len(cand)
                i = j + 1
                continue
            others = cand[:k] + cand[k + 1 :]
            removed.extend(others)
            n_double += len(others)
            acc, nxt, m = i + k, j + 1, 1
        else:
            rr = (tl[i] - last) / period
            m = round(rr)
            if (
                abs(rr - m) > tol
                and rr > 2.0
                and i + 1 < n
                and abs((tl[i + 1] - tl[i]) / period - 1.0) <= tol
            ):
                # Gap in the pulse train (not an integer number of revolutions, but the
                # train resumes regularly): restart the count, no pulses invented.
                gaps.append(len(out) - 1)
                out.append(tl[i])
                i += 1
                continue
            if abs(rr - m) > tol:
                removed.append(tl[i])
                n_out += 1
                i += 1
                continue
            acc, nxt = i, i + 1
        # Accept tl[acc] as m revolutions after `last`; m > 1 re-inserts missed pulses.
        interval = (tl[acc] - last) / m
        if m > 1:
            fill = [last + interval * q for q in range(1, m)]
            inserted.extend(fill)
            out.extend(fill)
        out.append(tl[acc])
        recent.append(interval)
        if len(recent) > history:
            recent.pop(0)
        # Local period: the median of the last three intervals, extrapolated by the latest
        # trend (ratio of the last two intervals, limited to +-30 %) so ramps are followed.
        trend = recent[-1] / recent[-2] if len(recent) >= 2 else 1.0
        last3 = sorted(recent[-3:])
        med = last3[len(last3) // 2] if len(last3) != 2 else 0.5 * (last3[0] + last3[1])
        period = med * min(max(trend, 0.7), 1.3)
        i = nxt
    times = np.asarray(out)
    report = PulseRepair(
        n_input=int(t.size),
        n_output=int(times.size),
        n_doubles_removed=n_double,
        n_missed_inserted=len(inserted),
        n_outliers_removed=n_out,
        jitter_rms_s=_jitter_rms(times, gaps),
        inserted_times_s=np.asarray(inserted),
        removed_times_s=np.asarray(removed),
        gap_after=np.asarray(gaps, dtype=int),
    )
    return times, report


def _jitter_rms(times: np.ndarray, gaps: list[int]) -> float:
    """Pulse-time jitter from third differences (robust MAD; var(d3) = 20 sigma^2).

    Third differences cancel a smooth speed profile up to the rate of change of
    acceleration, so ramps do not count as jitter. Differences touching a gap are left out.
    """
    if times.size < 5:
        return 0.0
    d3 = np.diff(times, 3)
    ok = np.ones(d3.size, dtype=bool)
    for g in gaps:
        ok[max(0, g - 2) : g + 1] = False
    d3 = d3[ok]
    if d3.size == 0:
        return 0.0
    mad = np.median(np.abs(d3 - np.median(d3)))
    return float(1.4826 * mad / np.sqrt(20.0))


def speed_from_pulses(times_s: np.ndarray, *, gap_after: np.ndarray | None = None) -> SpeedTrace:
    """Per-revolution speed from cleaned pulse times (one value per interval, at its middle).

    Intervals listed in ``gap_after`` (see :class:`PulseRepair`) are left out.
    """
    t = np.asarray(times_s, dtype=float)
    d = np.diff(t)
    keep = np.ones(d.size, dtype=bool)
    if gap_after is not None and len(gap_after):
        keep[np.asarray(gap_after, dtype=int)] = False
    tm = 0.5 * (t[1:] + t[:-1])
    return SpeedTrace(t_s=tm[keep], omega_rad_s=TWO_PI / d[keep], source="keyphasor")


def speed_from_channel(t_s: np.ndarray, omega_rad_s: np.ndarray) -> SpeedTrace:
    """Wrap a recorded speed channel (already converted to rad/s)."""
    return SpeedTrace(
        t_s=np.asarray(t_s, dtype=float),
        omega_rad_s=np.asarray(omega_rad_s, dtype=float),
        source="speed_channel",
    )


def pulses_from_speed(t_s: np.ndarray, omega_rad_s: np.ndarray) -> np.ndarray:
    """Synthetic once-per-revolution times from a speed trace (angle = integral of speed).

    The angle origin is the first speed sample, so phases derived from these
    pulses have no physical reference; callers must mark results ``tacholess``
    unless a real keyphasor defines the mark.
    """
    from scipy.integrate import cumulative_trapezoid

    t = np.asarray(t_s, dtype=float)
    w = np.asarray(omega_rad_s, dtype=float)
    theta = cumulative_trapezoid(w, t, initial=0.0)
    k = np.arange(0, int(np.floor(theta[-1] / TWO_PI)) + 1)
    return np.interp(k * TWO_PI, theta, t)


def tacholess_speed(
    x: np.ndarray,
    sample_rate_hz: float,
    *,
    rpm_min: float,
    rpm_max: float,
) -> float:
    """Estimate a constant shaft speed [rad/s] from the strongest line in ``[rpm_min, rpm_max]``.

    Fallback when neither keyphasor nor speed channel exists: the 1X line is
    taken as the largest spectral peak in the band (zero-padded FFT of the
    Hann-windowed signal, refined by fitting a parabola to the log magnitude
    at the peak). Results built on it carry the ``tacholess`` flag: the 1X
    assumption can be wrong when a non-synchronous line dominates.
    """
    from scipy.signal import get_window

    x = np.asarray(x, dtype=float)
    x = x - x.mean()
    nfft = 1 << int(np.ceil(np.log2(max(4 * x.size, 1024))))
    spec = np.abs(np.fft.rfft(x * get_window("hann", x.size), nfft))
    f = np.fft.rfftfreq(nfft, 1.0 / sample_rate_hz)
    band = (f >= rpm_min / 60.0) & (f <= rpm_max / 60.0)
    if not np.any(band):
        raise ValueError("tacho-less speed band contains no frequency bins")
    idx = np.flatnonzero(band)
    k = int(idx[np.argmax(spec[idx])])
    if 0 < k < spec.size - 1:
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
        delta = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    else:
        delta = 0.0
    return float((f[k] + delta * (f[1] - f[0])) * TWO_PI)


def pulses_between(pulse_times_s: np.ndarray, t_start_s: float, t_stop_s: float) -> np.ndarray:
    """The pulses with ``t_start_s <= t <= t_stop_s`` (a view of the sorted ``pulse_times_s``)."""
    i0 = int(np.searchsorted(pulse_times_s, t_start_s, side="left"))
    i1 = int(np.searchsorted(pulse_times_s, t_stop_s, side="right"))
    return pulse_times_s[i0:i1]
