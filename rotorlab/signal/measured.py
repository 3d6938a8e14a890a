"""Result of :func:`rotorlab.signal.track.track`: the measured order track and its summary.

:class:`MeasuredTrack` holds one row per (window, probe, order) with flags and evidence
columns, the segments and speed trace, the keyphasor repair report, unstable speed ranges,
resonance speeds, slow-roll information, orbits and (optionally) spectra.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.features import Resonance, find_resonances, find_unstable_ranges
from rotorlab.ordertrack import PHASE_CONVENTION, OrderTrack, phase_lag_deg
from rotorlab.signal.keyphasor import PulseRepair, SpeedTrace
from rotorlab.signal.orbit import FullSpectrum, OrderOrbit, Waterfall
from rotorlab.signal.segment import Segment

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

#: Extra (evidence) columns of every measured row, in order.
EXTRA_COLUMNS = (
    "segment",
    "t_start_s",
    "t_stop_s",
    "speed_std_rpm",
    "n_revolutions",
    "amplitude_std_m",
    "phase_std_deg",
    "nonsync_rms_m",
    "nonsync_freq_hz",
    "growth_rate_1_per_s",
    "clip_fraction",
    "slow_roll_rpm",
    "reason",
)


@dataclass
class MeasuredTrack:
    """Result of :func:`track`.

    Attributes
    ----------
    label
        Recording name.
    rows
        Column name -> array (one row per window, probe, order); see
        :meth:`to_dataframe`.
    segments
        Dwell and ramp segments of the speed trace.
    speed
        Speed trace used for segmentation.
    speed_source
        ``"keyphasor"``, ``"speed_channel"``, ``"setpoint"`` or ``"tacholess"``.
    pulse_repair
        What the keyphasor cleaner repaired (``None`` without keyphasor).
    unstable_ranges_rpm
        ``(low, high)`` speed ranges of consecutive unstable (or skipped, ``no_data``) dwells
        containing at least one unstable dwell.
    resonances
        1X amplitude peaks (:class:`rotorlab.features.Resonance`, ``source="measured"``;
        the rule of :mod:`rotorlab.features` on the stable, unclipped dwell points, ramp
        points if fewer than 3 dwells), reported at the grid point of the peak with the
        phase change between its neighbours (:func:`rotorlab.features.find_resonances`
        refines between grid points).
    slow_roll
        ``None`` or a dict with the dwell speed used (``speed_rpm``) and the
        subtracted complex amplitudes per (probe, order).
    orbits
        1X/2X filtered orbits per dwell for each orthogonal probe pair.
    notes
        Human-readable notes (what was assumed).
    """

    label: str
    rows: dict[str, np.ndarray]
    segments: list[Segment]
    speed: SpeedTrace
    speed_source: str
    pulse_repair: PulseRepair | None
    unstable_ranges_rpm: list[tuple[float, float]]
    resonances: list[Resonance]
    slow_roll: dict[str, Any] | None
    orbits: list[OrderOrbit]
    notes: list[str]
    phase_convention: str = PHASE_CONVENTION
    spectra: list[tuple[str, float, Any]] = field(default_factory=list)

    def __repr__(self) -> str:
        from rotorlab import _repr

        r = self.rows
        kinds = [s.kind for s in self.segments]
        orders = sorted(set(np.asarray(r.get("order", [])).tolist()))
        return (
            f"MeasuredTrack(label={self.label!r}, speed source {self.speed_source!r}, "
            f"{len(r.get('speed_rpm', []))} rows, "
            f"{_repr.span(r.get('speed_rpm', []), 'rpm', fmt='.6g')}, probes "
            f"[{_repr.names(r.get('probe', []))}], orders {orders}, "
            f"{kinds.count('dwell')} dwells, {kinds.count('ramp')} ramps, unstable "
            f"{_repr.ranges(self.unstable_ranges_rpm, 'rpm')}, {len(self.resonances)} resonances)"
        )

    def waterfall(self, probe: str) -> Waterfall:
        """Cascade of the per-dwell spectra of ``probe`` (0-peak amplitude spectra), or of a
        probe pair ``"a+b"`` (full spectra: negative frequencies are backward whirl).

        Needs ``TrackOptions(spectra=True)``.
        """
        rows = [(rpm, sp) for name, rpm, sp in self.spectra if name == probe]
        if not rows:
            have = sorted({name for name, _, _ in self.spectra})
            raise ValueError(
                f"no spectra for {probe!r}; have {have} (track with TrackOptions(spectra=True))"
            )
        rows.sort(key=lambda r: r[0])
        f0 = _spectrum_axis(rows[0][1])
        A = np.vstack([np.interp(f0, _spectrum_axis(sp), _spectrum_values(sp)) for _, sp in rows])
        return Waterfall(np.array([r for r, _ in rows]), f0, A, probe)

    def to_ordertrack(self) -> OrderTrack:
        """The rows as an :class:`~rotorlab.ordertrack.OrderTrack` (``source="measured"``)."""
        r = self.rows
        return OrderTrack(
            source="measured",
            label=self.label,
            speed_rpm=r["speed_rpm"],
            probe=r["probe"],
            order=r["order"],
            amplitude_m=r["amplitude_m"],
            phase_deg=r["phase_deg"],
            flags=r["flags"],
            extra={k: r[k] for k in EXTRA_COLUMNS},
        )

    def to_dataframe(self, *, um_pp: bool = False) -> pd.DataFrame:
        """Order-track table; ``um_pp=True`` adds ``amplitude_um_pp`` (pk-pk micrometres)."""
        df = self.to_ordertrack().to_dataframe()
        if um_pp:
            amp = df["amplitude_m"].to_numpy(float)
            pp = np.where(df["order"].to_numpy() == 0, amp * 1e6, 2e6 * amp)
            df.insert(df.columns.get_loc("amplitude_m") + 1, "amplitude_um_pp", pp)
        df["phase_convention"] = self.phase_convention
        return df

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary (speed source, repair, ranges, resonances, slow roll)."""
        rep = self.pulse_repair
        return {
            "label": self.label,
            "phase_convention": self.phase_convention,
            "speed_source": self.speed_source,
            "pulse_repair": None
            if rep is None
            else {
                "n_input": rep.n_input,
                "n_output": rep.n_output,
                "n_doubles_removed": rep.n_doubles_removed,
                "n_missed_inserted": rep.n_missed_inserted,
                "n_outliers_removed": rep.n_outliers_removed,
                "n_gaps": rep.n_gaps,
                "jitter_rms_s": rep.jitter_rms_s,
            },
            "n_dwells": sum(s.kind == "dwell" for s in self.segments),
            "n_ramps": sum(s.kind == "ramp" for s in self.segments),
            "unstable_ranges_rpm": [[float(a), float(b)] for a, b in self.unstable_ranges_rpm],
            "resonances": [
                {
                    "speed_rpm": r.speed_rpm,
                    "probe": r.probe,
                    "amplitude_m": r.amplitude_m,
                    "phase_change_deg": r.phase_change_deg,
                }
                for r in self.resonances
            ],
            "slow_roll_rpm": None if self.slow_roll is None else self.slow_roll["speed_rpm"],
            "notes": list(self.notes),
        }


class TrackRows:
    """Row accumulator of the tracking driver: the columns of :attr:`MeasuredTrack.rows`
    (plus ``_complex``, the complex order vectors, until :func:`apply_slow_roll`)."""

    def __init__(self) -> None:
        self.cols: dict[str, list] = {
            k: []
            for k in (
                "speed_rpm",
                "probe",
                "order",
                "amplitude_m",
                "phase_deg",
                "flags",
                "_complex",
            )
        }
        for k in EXTRA_COLUMNS:
            self.cols[k] = []

    def add(self, **kw: Any) -> None:
        """Append one row (column name -> value; missing columns are NaN or "")."""
        self.add_many(1, **kw)

    def add_no_data(
        self, probes: Sequence[str], orders: Sequence[int], speed_rpm: float, **kw: Any
    ) -> None:
        """Append a ``no_data`` row (NaN amplitude and phase) for every probe and order at
        ``speed_rpm``; ``kw`` fills further columns (``segment``, time span, ``reason``...)."""
        for p in probes:
            for n in orders:
                self.add(
                    speed_rpm=float(speed_rpm),
                    probe=p,
                    order=n,
                    amplitude_m=np.nan,
                    phase_deg=np.nan,
                    flags="no_data",
                    _complex=np.nan,
                    **kw,
                )

    def checkpoint(self) -> int:
        """Number of appended blocks (for :meth:`rollback`)."""
        return len(self.cols["speed_rpm"])

    def rollback(self, mark: int) -> None:
        """Drop the blocks appended after :meth:`checkpoint` returned ``mark``."""
        for v in self.cols.values():
            del v[mark:]

    def add_many(self, n: int, **kw: Any) -> None:
        """Append ``n`` rows; each value is a scalar (broadcast) or an array of length n.

        Scalars are kept as ``(n, value)`` and expanded once in :meth:`arrays` (a
        per-column ``broadcast_to`` per call cost more than the tracking of a window).
        """
        for k, v in self.cols.items():
            val = kw.get(k, np.nan if k not in _TEXT else "")
            if np.ndim(val) == 0:
                v.append((n, val))
            else:
                v.append(np.asarray(val, dtype=object if k in _TEXT else None))

    def arrays(self) -> dict[str, np.ndarray]:
        """The columns as arrays (text columns of dtype object)."""
        dtypes = {"order": int, "_complex": complex}
        out = {}
        for k, v in self.cols.items():
            dt = object if k in _TEXT else dtypes.get(k, float)
            parts = [np.full(a[0], a[1], dtype=dt) if isinstance(a, tuple) else a for a in v]
            out[k] = (
                np.concatenate([np.asarray(a, dtype=dt) for a in parts]) if v else np.empty(0, dt)
            )
        return out


_TEXT = ("probe", "flags", "segment", "reason")


def _spectrum_axis(sp) -> np.ndarray:
    if isinstance(sp, FullSpectrum):
        return np.concatenate([-sp.freq_hz[:0:-1], sp.freq_hz])
    return sp[0]


def _spectrum_values(sp) -> np.ndarray:
    if isinstance(sp, FullSpectrum):
        return np.concatenate([sp.backward_m[:0:-1], sp.forward_m])
    return sp[1]


def apply_slow_roll(
    arr: dict[str, np.ndarray], slow_roll_rpm: float, notes: list[str]
) -> dict[str, Any] | None:
    """Subtract the order vectors (orders >= 1) of the dwell nearest ``slow_roll_rpm``
    from every row of ``arr`` (the :meth:`TrackRows.arrays` columns, in place),
    combining the standard errors in quadrature; order 0 is left alone.

    Returns
    -------
    dict or None
        ``{"speed_rpm": dwell used, "vectors": {"probe:order": complex}}``, or ``None``
        (and a note) when there is no dwell.
    """
    dwell = (arr["segment"] == "dwell") & np.isfinite(arr["amplitude_m"])
    if not np.any(dwell):
        notes.append("slow roll requested but there are no dwells; not compensated")
        return None
    speeds = np.unique(arr["speed_rpm"][dwell])
    sr = float(speeds[np.argmin(np.abs(speeds - slow_roll_rpm))])
    ref = {}
    sel = dwell & (arr["speed_rpm"] == sr)
    for i in np.flatnonzero(sel):
        if arr["order"][i] > 0:
            ref[(arr["probe"][i], int(arr["order"][i]))] = (
                arr["_complex"][i],
                arr["amplitude_std_m"][i],
            )
    for i in range(arr["order"].size):
        key = (arr["probe"][i], int(arr["order"][i]))
        if key not in ref or not np.isfinite(arr["amplitude_m"][i]):
            continue
        c0, sd0 = ref[key]
        c = arr["_complex"][i] - c0
        arr["_complex"][i] = c
        arr["amplitude_m"][i] = abs(c)
        arr["phase_deg"][i] = float(phase_lag_deg(c)) if abs(c) > 0 else np.nan
        sd = (
            np.hypot(arr["amplitude_std_m"][i], sd0)
            if np.isfinite(arr["amplitude_std_m"][i])
            else np.nan
        )
        arr["amplitude_std_m"][i] = sd
        arr["phase_std_deg"][i] = np.degrees(sd / abs(c)) if abs(c) > 0 else np.nan
        arr["slow_roll_rpm"][i] = sr
    notes.append(
        f"slow-roll compensation: order vectors (orders >= 1) of the dwell at {sr:.1f} rpm "
        f"(nearest to the requested {slow_roll_rpm:.1f} rpm) subtracted from every row"
    )
    return {"speed_rpm": sr, "vectors": {f"{p}:{n}": complex(v[0]) for (p, n), v in ref.items()}}


# ------------------------------------------------------------ ranges, resonances


def _has(flags, word):
    return np.array([word in str(f).split(",") for f in flags], dtype=bool)


def _as_ordertrack(arr) -> OrderTrack:
    return OrderTrack(
        source="measured",
        label="",
        speed_rpm=arr["speed_rpm"],
        probe=arr["probe"],
        order=arr["order"],
        amplitude_m=arr["amplitude_m"],
        phase_deg=arr["phase_deg"],
        flags=arr["flags"],
        extra={"segment": arr["segment"]},
    )


def unstable_ranges_of_rows(arr: dict[str, np.ndarray]) -> list[tuple[float, float]]:
    """``(first, last)`` unstable speed of every unstable range found by the shared rule
    (:func:`rotorlab.features.find_unstable_ranges`; its edges lie midway to the
    neighbouring stable speeds, these are the outermost unstable speeds)."""
    out = []
    for r in find_unstable_ranges(_as_ordertrack(arr)):
        lo = r.lo_rpm + (0.0 if r.open_lo else r.lo_uncertainty_rpm)
        hi = r.hi_rpm - (0.0 if r.open_hi else r.hi_uncertainty_rpm)
        out.append((float(lo), float(hi)))
    return out


def resonances_of_rows(
    arr: dict[str, np.ndarray], directions_deg: dict[str, float] | None = None
) -> list[Resonance]:
    """1X resonances by the shared rule (:func:`rotorlab.features.find_resonances`), at the
    dwell of the peak (the correlation refines between dwells)."""
    return find_resonances(
        _as_ordertrack(arr),
        orders=(1,),
        directions_deg=directions_deg,
        refine=False,
        phase_span="neighbours",
    )
