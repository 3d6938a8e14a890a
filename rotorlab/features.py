"""Resonances and unstable speed ranges: one type each, one rule for every side.

Measured tracks, model predictions and test logs all describe their features with
:class:`Resonance` and :class:`UnstableRange` (speeds in rpm, amplitudes in metres
0-to-peak). The finders apply the same rule to measured and model order tracks:

* **Resonance** (:func:`curve_peaks`, :func:`find_resonances`): an interior local
  maximum of the amplitude-versus-speed curve of one probe and order, computed on the
  rows not flagged ``unstable``/``clipped``/``no_data`` and not at a speed where another
  probe is flagged ``unstable`` (a maximum next to a flagged
  speed is not reported: the curve rises into the flagged range), whose *log* prominence is at
  least ``min_ratio`` (the peak is ``min_ratio`` times higher than the higher of the two
  minima that separate it from higher peaks) and whose amplitude is at least
  ``min_amplitude_rel`` of the curve's largest amplitude (5 % for measured curves by
  default: noise; :func:`rotorlab.solve.response_sweep` uses 1e-3 of the probe's largest
  amplitude over all orders, since the weak higher orders of periodic systems peak at
  every resonance). Log prominence makes
  the rule scale-free: it finds the same peaks in micrometre rig data and in the
  (unbounded) response of an undamped model. The peak speed is refined by a parabola
  through the log amplitudes of the peak point and its neighbours; model predictions
  refine further with the solver (:func:`rotorlab.solve.response_sweep`).
* **Half-power band** (:func:`half_power_band`): the speeds on either side of the peak
  where the amplitude falls to ``peak / sqrt(2)`` (linear interpolation between grid
  points); API 684 amplification factor ``AF = N_c / (N_2 - N_1)``.
* **Unstable range** (:func:`find_unstable_ranges`): a run of consecutive speeds where
  some row is flagged ``unstable`` (``no_data`` speeds inside the run do not break it,
  nor do ``sustained`` speeds between two unstable ones — a rotor whirling on its
  stopper; a run needs at least one ``unstable`` speed). Each edge lies midway between the last
  stable and the first unstable speed, with half that gap as its uncertainty; a run that
  touches the end of the grid is open there (edge = the grid end, uncertainty NaN).
* **Which rows** (:func:`feature_rows`): a measured track with a ``segment`` column
  (``"dwell"``/``"setpoint"``/``"ramp"``, :func:`rotorlab.signal.track.track`) is judged on
  its settled dwells. Per probe and order, when it has at least :data:`MIN_DWELL_ROWS`
  dwell rows (set-point rows count as dwells), only those are used; ramp rows only where
  there are fewer (a ramp-only run-up). Ramp rows pass resonances and unstable ranges
  too fast to settle (the rig ramps through its unstable ranges with the rotor on the
  stopper): mixed with the dwells they fragment ranges and make spurious peaks. Tracks
  without a ``segment`` column (models, test logs) use every row.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rotorlab.ordertrack import OrderTrack
from rotorlab.units import RPM_TO_RAD_S

_NAN = float("nan")

#: Flags whose rows are excluded from the resonance search by default.
EXCLUDE_FLAGS: tuple[str, ...] = ("unstable", "clipped", "no_data", "sustained")

#: Dwell rows per probe and order from which a measured track is judged on dwells only.
MIN_DWELL_ROWS = 3

#: ``segment`` values that are settled dwells.
DWELL_SEGMENTS: tuple[str, ...] = ("dwell", "setpoint")


def feature_rows(track: OrderTrack) -> np.ndarray:
    """(N,) bool: the rows the feature finders use (see the module docstring).

    Per probe and order: the dwell rows (``segment`` in :data:`DWELL_SEGMENTS`) when there
    are at least :data:`MIN_DWELL_ROWS` of them, otherwise every row of that probe and
    order. Every row when the track has no ``segment`` column.
    """
    n = len(track)
    seg = track.extra.get("segment") if track.extra else None
    if seg is None:
        return np.ones(n, dtype=bool)
    seg = np.asarray(seg).astype(str)
    dwell = np.isin(seg, DWELL_SEGMENTS)
    out = np.zeros(n, dtype=bool)
    probe, order = np.asarray(track.probe).astype(str), np.asarray(track.order)
    for p in np.unique(probe):
        for m in np.unique(order[probe == p]):
            g = (probe == p) & (order == m)
            d = g & dwell
            out |= d if d.sum() >= MIN_DWELL_ROWS else g
    return out


def json_number(x: Any) -> float | None:
    """``float(x)``, or ``None`` when ``x`` is NaN, None or infinite (JSON has no NaN/inf)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _jsonable(v: Any) -> Any:
    if isinstance(v, bool | str) or v is None:
        return v
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return json_number(v)
    if isinstance(v, tuple | list):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    return v


@dataclass(frozen=True)
class Resonance:
    """One resonance (amplitude peak vs speed), measured, predicted or observed.

    Attributes
    ----------
    source
        ``"measured"``, ``"model"`` or ``"testlog"``.
    probe
        Probe name (``"disk_y"``) or, for test logs without a probe, a direction label.
    direction_deg
        Probe direction in the y-z plane (0 = +y, 90 = +z); NaN if unknown.
    order
        1 = 1X (unbalance), 2 = 2X (gravity on a non-circular shaft), ...
    speed_rpm
        Peak speed [rpm], refined between grid points.
    amplitude_m
        0-to-peak peak amplitude [m]; NaN if unknown, ``inf`` if unbounded.
    phase_change_deg
        Phase-lag change across the peak [deg] (NaN without phase).
    band_rpm
        Observed band (test log) or half-power band ``(N1, N2)`` [rpm].
    uncertainty_rpm
        +- on ``speed_rpm`` [rpm].
    amplification_factor
        API 684 half-power amplification factor ``N_c / (N2 - N1)`` (``inf`` if unbounded).
    unbounded
        True for the resonance of an undamped model (the amplitude grows without bound).
    """

    source: str
    probe: str
    direction_deg: float
    order: int
    speed_rpm: float
    amplitude_m: float = _NAN
    phase_change_deg: float = _NAN
    band_rpm: tuple[float, float] | None = None
    uncertainty_rpm: float = _NAN
    amplification_factor: float = _NAN
    unbounded: bool = False

    @property
    def speed_rad_s(self) -> float:
        """Peak speed [rad/s]."""
        return self.speed_rpm * RPM_TO_RAD_S

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (NaN and inf become ``None``; ``unbounded`` says which)."""
        return _jsonable(asdict(self))


@dataclass(frozen=True)
class UnstableRange:
    """A speed range of growing free vibration, measured, predicted or observed.

    Attributes
    ----------
    source
        ``"measured"``, ``"model"`` or ``"testlog"``.
    lo_rpm, hi_rpm
        Range edges [rpm].
    lo_uncertainty_rpm, hi_uncertainty_rpm
        +- on each edge [rpm] (e.g. half the dwell spacing on the measured side).
    open_lo, open_hi
        The range touches the start / end of the speed grid (edge not resolved).
    max_growth_1_per_s
        Largest growth rate in the range [1/s] (NaN if unknown).
    """

    source: str
    lo_rpm: float
    hi_rpm: float
    lo_uncertainty_rpm: float = _NAN
    hi_uncertainty_rpm: float = _NAN
    open_lo: bool = False
    open_hi: bool = False
    max_growth_1_per_s: float = _NAN

    @property
    def width_rpm(self) -> float:
        return self.hi_rpm - self.lo_rpm

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (NaN becomes ``None``)."""
        return _jsonable(asdict(self))


def has_flag(flags: np.ndarray, word: str) -> np.ndarray:
    """(N,) bool: rows whose comma-separated ``flags`` contain ``word``."""
    return np.array([word in str(f).split(",") for f in flags], dtype=bool)


def curve_peaks(
    speed_rpm: Sequence[float] | np.ndarray,
    amplitude_m: Sequence[float] | np.ndarray,
    *,
    min_ratio: float = 1.5,
    floor_m: float = 0.0,
) -> np.ndarray:
    """Indices of the resonance peaks of one amplitude curve (the module's rule).

    Parameters
    ----------
    speed_rpm, amplitude_m
        The curve, sorted by speed, finite, without flagged points.
    min_ratio
        Minimum log prominence as an amplitude ratio (> 1).
    floor_m
        Peaks below this amplitude [m] are ignored.

    Returns
    -------
    numpy.ndarray
        Indices of interior maxima, ascending.
    """
    from scipy.signal import find_peaks

    s = np.asarray(speed_rpm, dtype=float)
    a = np.asarray(amplitude_m, dtype=float)
    if s.size != a.size:
        raise ValueError(f"speed_rpm has {s.size} points, amplitude_m {a.size}")
    if a.size < 3 or not np.any(a > 0):
        return np.zeros(0, dtype=int)
    if np.any(np.diff(s) <= 0):
        raise ValueError("curve_peaks needs strictly increasing speeds")
    tiny = np.max(a) * 1e-300 if np.max(a) > 0 else 1e-300
    la = np.log10(np.maximum(a, tiny))
    idx, _ = find_peaks(la, prominence=math.log10(min_ratio))
    return idx[a[idx] >= floor_m]


def refine_peak(speed_rpm: np.ndarray, amplitude_m: np.ndarray, i: int) -> tuple[float, float]:
    """Vertex ``(speed_rpm, amplitude_m)`` of the parabola through the log amplitudes at
    ``i - 1, i, i + 1`` (kept between the neighbours)."""
    s = np.asarray(speed_rpm, dtype=float)[i - 1 : i + 2]
    la = np.log(np.maximum(np.asarray(amplitude_m, dtype=float)[i - 1 : i + 2], 1e-300))
    c = np.polyfit(s - s[1], la, 2)
    if c[0] >= 0:
        return float(s[1]), float(np.exp(la[1]))
    x = float(np.clip(-c[1] / (2 * c[0]), s[0] - s[1], s[2] - s[1]))
    return float(s[1] + x), float(np.exp(np.polyval(c, x)))


def half_power_band(
    speed_rpm: np.ndarray, amplitude_m: np.ndarray, i: int, *, peak_m: float | None = None
) -> tuple[float, float] | None:
    """Half-power speeds ``(N1, N2)`` [rpm] around peak index ``i``, or ``None`` when the
    curve does not fall to ``peak / sqrt(2)`` on both sides."""
    s = np.asarray(speed_rpm, dtype=float)
    a = np.asarray(amplitude_m, dtype=float)
    level = (a[i] if peak_m is None else peak_m) / math.sqrt(2.0)
    if not a[i] > level:
        return None
    lo = hi = None
    below = np.flatnonzero(a[:i] <= level)
    if below.size:
        j = int(below[-1])  # a[j] <= level < a[j + 1]
        lo = float(np.interp(level, [a[j], a[j + 1]], [s[j], s[j + 1]]))
    above = np.flatnonzero(a[i + 1 :] <= level)
    if above.size:
        j = i + 1 + int(above[0])  # a[j - 1] > level >= a[j]
        hi = float(np.interp(level, [a[j], a[j - 1]], [s[j], s[j - 1]]))
    if lo is None or hi is None or not hi > lo:
        return None
    return lo, hi


def amplification_factor(speed_rpm: float, band_rpm: tuple[float, float] | None) -> float:
    """API 684 half-power amplification factor ``N_c / (N_2 - N_1)`` (NaN without a band)."""
    if band_rpm is None:
        return _NAN
    return float(speed_rpm / (band_rpm[1] - band_rpm[0]))


def phase_change(phase_deg: np.ndarray, lo: int, hi: int) -> float:
    """Wrapped phase-lag change [deg] from row ``lo`` to row ``hi`` (in (-180, 180])."""
    d = float(phase_deg[hi] - phase_deg[lo])
    if not math.isfinite(d):
        return _NAN
    return (d + 180.0) % 360.0 - 180.0


def curve_resonances(
    speed_rpm: np.ndarray,
    amplitude_m: np.ndarray,
    phase_deg: np.ndarray | None,
    *,
    source: str,
    probe: str,
    order: int,
    direction_deg: float = _NAN,
    min_ratio: float = 1.5,
    floor_m: float = 0.0,
    refine: bool = True,
    phase_span: str = "half_power",
    excluded_rpm: np.ndarray | None = None,
) -> list[Resonance]:
    """The resonances of one clean curve (sorted, finite, unflagged), with half-power band,
    amplification factor and phase change.

    ``refine=False`` reports the grid point of the peak instead of the parabola vertex;
    ``phase_span="half_power"`` takes the phase change between the grid points just outside
    the half-power band (the neighbours of the peak when there is no band),
    ``"neighbours"`` always between the peak's neighbours. A maximum with an excluded
    (flagged) speed ``excluded_rpm`` between it and a neighbour is not reported: the curve
    rises into a flagged range there, its peak is not observed."""
    if phase_span not in ("half_power", "neighbours"):
        raise ValueError(f"phase_span must be 'half_power' or 'neighbours', got {phase_span!r}")
    s = np.asarray(speed_rpm, dtype=float)
    a = np.asarray(amplitude_m, dtype=float)
    ph = None if phase_deg is None else np.asarray(phase_deg, dtype=float)
    out = []
    exc = np.zeros(0) if excluded_rpm is None else np.asarray(excluded_rpm, dtype=float)
    for i in curve_peaks(s, a, min_ratio=min_ratio, floor_m=floor_m):
        if np.any((exc > s[i - 1]) & (exc < s[i + 1])):
            continue
        sp, amp = refine_peak(s, a, int(i)) if refine else (float(s[i]), float(a[i]))
        band = half_power_band(s, a, int(i), peak_m=max(amp, a[i]))
        dphi = _NAN
        if ph is not None:
            if band is not None and phase_span == "half_power":
                lo = int(np.clip(np.searchsorted(s, band[0]) - 1, 0, s.size - 1))
                hi = int(np.clip(np.searchsorted(s, band[1]), 0, s.size - 1))
            else:
                lo, hi = int(i) - 1, int(i) + 1
            dphi = phase_change(ph, lo, hi)
        spacing = 0.5 * (s[i + 1] - s[i - 1])
        out.append(
            Resonance(
                source=source,
                probe=str(probe),
                direction_deg=float(direction_deg),
                order=int(order),
                speed_rpm=sp,
                amplitude_m=amp,
                phase_change_deg=dphi,
                band_rpm=band,
                uncertainty_rpm=0.5 * spacing,
                amplification_factor=amplification_factor(sp, band),
            )
        )
    return out


def _clean_curve(track: OrderTrack, mask: np.ndarray):
    s, a, ph = track.speed_rpm[mask], track.amplitude_m[mask], track.phase_deg[mask]
    ok = np.isfinite(s) & np.isfinite(a)
    s, a, ph = s[ok], a[ok], ph[ok]
    order = np.argsort(s, kind="stable")
    s, a, ph = s[order], a[order], ph[order]
    # repeated speeds (several windows at one dwell speed): average them
    us, inv = np.unique(s, return_inverse=True)
    if us.size != s.size:
        a = np.bincount(inv, weights=a) / np.bincount(inv)
        z = np.exp(1j * np.radians(np.nan_to_num(ph)))
        zr = np.bincount(inv, weights=z.real) + 1j * np.bincount(inv, weights=z.imag)
        ph_new = np.mod(np.degrees(np.angle(zr)), 360.0)
        anynan = np.bincount(inv, weights=np.isnan(ph).astype(float)) > 0
        ph = np.where(anynan, np.nan, ph_new)
        s = us
    return s, a, ph


def find_resonances(
    track: OrderTrack,
    *,
    orders: Iterable[int] = (1, 2),
    probes: Iterable[str] | None = None,
    exclude_flags: Iterable[str] = EXCLUDE_FLAGS,
    directions_deg: dict[str, float] | None = None,
    min_ratio: float = 1.5,
    min_amplitude_rel: float = 0.05,
    refine: bool = True,
    phase_span: str = "half_power",
) -> list[Resonance]:
    """Resonances of an order track, per probe and order (see the module docstring).

    Parameters
    ----------
    track
        Measured or model order track.
    orders, probes
        What to search (default: orders 1 and 2, every probe).
    exclude_flags
        Rows carrying any of these flags are left out of the curves.
    directions_deg
        Probe name -> direction [deg] (for :attr:`Resonance.direction_deg`).
    min_ratio, min_amplitude_rel
        The peak rule's thresholds (see :func:`curve_peaks`).
    refine, phase_span
        See :func:`curve_resonances`.

    Returns
    -------
    list[Resonance]
        Sorted by speed, probe, order; ``source`` is the track's.
    """
    orders = [int(m) for m in orders]
    excl = list(exclude_flags)
    track = track.subset(feature_rows(track))
    bad = np.zeros(len(track), dtype=bool)
    for w in excl:
        bad |= has_flag(track.flags, w)
    if "unstable" in excl:
        # instability is a state of the rotor, not of one probe: a speed where any probe is
        # flagged unstable is left out of every curve
        bad |= np.isin(track.speed_rpm, track.speed_rpm[has_flag(track.flags, "unstable")])
    names = sorted({str(p) for p in track.probe}) if probes is None else list(probes)
    dirs = directions_deg or {}
    out: list[Resonance] = []
    for p in names:
        pm = (track.probe == p) & ~bad
        curves = {m: _clean_curve(track, pm & (track.order == m)) for m in orders}
        flagged = {
            m: track.speed_rpm[(track.probe == p) & (track.order == m) & bad] for m in orders
        }
        for m, (s, a, ph) in curves.items():
            out += curve_resonances(
                s,
                a,
                ph if np.any(np.isfinite(ph)) else None,
                source=track.source,
                probe=p,
                order=m,
                direction_deg=float(dirs.get(p, _NAN)),
                min_ratio=min_ratio,
                floor_m=min_amplitude_rel * (float(np.max(a)) if a.size else 0.0),
                excluded_rpm=flagged[m],
                refine=refine,
                phase_span=phase_span,
            )
    out.sort(key=lambda r: (r.speed_rpm, r.probe, r.order))
    return out


def unstable_runs(
    speed_rpm: np.ndarray,
    unstable: np.ndarray,
    *,
    no_data: np.ndarray | None = None,
    source: str = "measured",
    growth_1_per_s: np.ndarray | None = None,
    bridge: np.ndarray | None = None,
) -> list[UnstableRange]:
    """Unstable ranges from per-speed states (the module's rule).

    Parameters
    ----------
    speed_rpm
        (S,) strictly increasing speeds [rpm].
    unstable
        (S,) bool: some row at this speed is flagged unstable.
    no_data
        (S,) bool: no usable row at this speed (does not break a run).
    growth_1_per_s
        (S,) growth rates for :attr:`UnstableRange.max_growth_1_per_s`.
    bridge
        (S,) bool: speeds that do not break a run between unstable speeds but neither
        start nor end one (flag ``sustained``: a rotor whirling on its stopper).
    """
    s = np.asarray(speed_rpm, dtype=float)
    u = np.asarray(unstable, dtype=bool)
    nd = np.zeros_like(u) if no_data is None else np.asarray(no_data, dtype=bool) & ~u
    g = None if growth_1_per_s is None else np.asarray(growth_1_per_s, dtype=float)
    br = np.zeros_like(u) if bridge is None else np.asarray(bridge, dtype=bool) & ~u
    out = []
    i, n = 0, s.size
    while i < n:
        if not (u[i] or nd[i]):
            i += 1
            continue
        j = i
        while j + 1 < n and (u[j + 1] or nd[j + 1] or br[j + 1]):
            j += 1
        if np.any(u[i : j + 1]):
            a = i + int(np.argmax(u[i : j + 1]))  # first unstable
            b = j - int(np.argmax(u[i : j + 1][::-1]))  # last unstable
            open_lo, open_hi = a == 0, b == n - 1
            if open_lo:
                lo, dlo = float(s[0]), _NAN
            else:
                lo, dlo = 0.5 * (s[a - 1] + s[a]), 0.5 * (s[a] - s[a - 1])
            if open_hi:
                hi, dhi = float(s[-1]), _NAN
            else:
                hi, dhi = 0.5 * (s[b] + s[b + 1]), 0.5 * (s[b + 1] - s[b])
            gmax = _NAN
            if g is not None and np.any(np.isfinite(g[a : b + 1])):
                gmax = float(np.nanmax(g[a : b + 1]))
            out.append(
                UnstableRange(
                    source=source,
                    lo_rpm=float(lo),
                    hi_rpm=float(hi),
                    lo_uncertainty_rpm=float(dlo),
                    hi_uncertainty_rpm=float(dhi),
                    open_lo=bool(open_lo),
                    open_hi=bool(open_hi),
                    max_growth_1_per_s=gmax,
                )
            )
        i = j + 1
    return out


def find_unstable_ranges(
    track: OrderTrack, *, growth_column: str = "growth_rate_1_per_s"
) -> list[UnstableRange]:
    """Unstable speed ranges of an order track (runs of ``unstable`` speeds; see the module
    docstring; dwell rows only when the track has dwells, :func:`feature_rows`).
    ``growth_column`` names an extra column with growth rates, if present."""
    track = track.subset(feature_rows(track))
    if len(track) == 0:
        return []
    s = np.unique(track.speed_rpm[np.isfinite(track.speed_rpm)])
    inv = np.searchsorted(s, track.speed_rpm)
    ok = np.isfinite(track.speed_rpm)
    uns_row = has_flag(track.flags, "unstable") & ok
    nod_row = has_flag(track.flags, "no_data") & ok
    sus_row = has_flag(track.flags, "sustained") & ok
    u = np.bincount(inv[uns_row], minlength=s.size) > 0
    br = np.bincount(inv[sus_row], minlength=s.size) > 0
    n_rows = np.bincount(inv[ok], minlength=s.size)
    nd = np.bincount(inv[nod_row], minlength=s.size) == n_rows
    g = None
    if growth_column in track.extra:
        gv = np.asarray(track.extra[growth_column], dtype=float)
        g = np.full(s.size, np.nan)
        for k in range(s.size):
            vals = gv[(inv == k) & ok]
            vals = vals[np.isfinite(vals)]
            if vals.size:
                g[k] = vals.max()
    return unstable_runs(s, u, no_data=nd, source=track.source, growth_1_per_s=g, bridge=br)
