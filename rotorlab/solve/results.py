"""Result objects of speed sweeps: Campbell diagram, stability map, forced response.

Every result has ``.to_dataframe()`` (pandas imported inside) and ``.to_dict()``
(JSON-serialisable, unit suffixes in the keys). Speeds are rad/s inside and rpm
at the boundary.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.features import Resonance
from rotorlab.units import RAD_S_TO_RPM

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from rotorlab.ordertrack import OrderTrack


def _rpm(omega):
    """rad/s -> rpm, rounded to 1e-9 rpm so that grid values given in rpm come back exact."""
    return np.round(np.asarray(omega, dtype=float) * RAD_S_TO_RPM, 9)


def _reduction_entry(info: dict[str, Any]) -> dict[str, Any]:
    """``{"reduction": ...}`` of a reduced sweep (JSON-able summary), else nothing."""
    red = info.get("reduction")
    if not red:
        return {}
    return {"reduction": {k: v for k, v in red.items() if k != "per_speed_reduction_error"}}


def _reduction_column(info: dict[str, Any], n: int) -> np.ndarray | None:
    """Per-speed relative error of the reduced model (NaN where not measured), or None."""
    red = info.get("reduction") or {}
    vals = red.get("per_speed_reduction_error")
    if vals is None or len(vals) != n:
        return None
    return np.array([np.nan if v is None else float(v) for v in vals])


def _num(x: float) -> float | None:
    x = float(x)
    return None if not np.isfinite(x) else x


@dataclass
class CampbellResult:
    """Tracked fixed-frame eigenvalues versus speed.

    Attributes
    ----------
    speeds_rad_s
        (S,) shaft speeds [rad/s].
    eigenvalues
        (S, B) complex fixed-frame eigenvalues [1/s]; column ``b`` is one branch
        followed by continuity (mode-shape MAC and eigenvalue proximity).
    whirl
        (S, B) ``"forward"``, ``"backward"``, ``"planar"`` or ``""`` (unknown).
    mode_numbers
        (B,) branch numbers 1, 2, ... in ascending mean frequency (every branch has
        ``Im >= 0``; negative numbers only for results built from unfolded sets).
    modes
        Optional (S, ndof, B) system-frame mode shapes.
    defined
        Optional (S, B) bool: where the point is one frequency line a probe would see
        (Hill: its harmonic holds at least half of the mode's displacement energy, a
        sideband at least 1 %; see :func:`rotorlab.solve.campbell_diagram.campbell`). Plots and the
        text table show only these; the data keep every point. ``None``: all.
    method, frame, model
        Eigen method, system frame and model name.
    info
        Per-speed method info and sweep settings.
    """

    speeds_rad_s: np.ndarray
    eigenvalues: np.ndarray
    whirl: np.ndarray
    mode_numbers: np.ndarray
    modes: np.ndarray | None = None
    defined: np.ndarray | None = None
    method: str = ""
    frame: str = ""
    model: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        from rotorlab import _repr

        modes = "none" if self.modes is None else "x".join(map(str, self.modes.shape))
        return (
            f"CampbellResult(model={self.model!r}, method={self.method!r}, frame={self.frame!r}, "
            f"{self.speeds_rad_s.size} speeds {_repr.span(self.speeds_rpm, 'rpm')}, "
            f"{self.eigenvalues.shape[1]} branches, "
            f"frequencies {_repr.span(np.abs(self.eigenvalues.imag), 'rad/s', fmt='.4g')}, "
            f"modes {modes})"
        )

    @property
    def speeds_rpm(self) -> np.ndarray:
        return _rpm(self.speeds_rad_s)

    @property
    def frequencies_rad_s(self) -> np.ndarray:
        """(S, B) ``Im(Lambda)`` [rad/s]."""
        return self.eigenvalues.imag

    @property
    def growth_rates(self) -> np.ndarray:
        """(S, B) ``Re(Lambda)`` [1/s] (> 0: growing)."""
        return self.eigenvalues.real

    @property
    def damping_ratios(self) -> np.ndarray:
        """(S, B) ``-Re(Lambda) / |Lambda|`` (NaN where Lambda = 0)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return -self.eigenvalues.real / np.abs(self.eigenvalues)

    def branch(self, mode: int) -> np.ndarray:
        """(S,) eigenvalues of branch ``mode`` (a value of :attr:`mode_numbers`)."""
        idx = np.flatnonzero(self.mode_numbers == mode)
        if idx.size == 0:
            raise KeyError(f"no branch numbered {mode}; have {sorted(self.mode_numbers.tolist())}")
        return self.eigenvalues[:, idx[0]]

    def to_dataframe(self, *, all_branches: bool = False) -> pd.DataFrame:
        """One row per (speed, branch present at that speed); by default branches numbered > 0.

        Columns: ``speed_rpm, speed_rad_s, mode, frequency_rad_s, frequency_hz,
        growth_rate_1_per_s, damping_ratio, whirl``.
        """
        import pandas as pd

        cols = (
            np.flatnonzero(self.mode_numbers > 0)
            if not all_branches
            else np.arange(self.mode_numbers.size)
        )
        S = self.speeds_rad_s.size
        lam = self.eigenvalues[:, cols]
        with np.errstate(invalid="ignore", divide="ignore"):
            zeta = -lam.real / np.abs(lam)
        df = pd.DataFrame(
            {
                "speed_rpm": np.repeat(self.speeds_rpm, cols.size),
                "speed_rad_s": np.repeat(self.speeds_rad_s, cols.size),
                "mode": np.tile(self.mode_numbers[cols], S),
                "frequency_rad_s": lam.imag.ravel(),
                "frequency_hz": lam.imag.ravel() / (2.0 * np.pi),
                "growth_rate_1_per_s": lam.real.ravel(),
                "damping_ratio": zeta.ravel(),
                "whirl": self.whirl[:, cols].ravel(),
            }
        )
        err = _reduction_column(self.info, S)
        if err is not None:
            df["reduction_error_rel"] = np.repeat(err, cols.size)
        return df[np.isfinite(lam.ravel())].reset_index(drop=True)

    def below(self, max_frequency_rad_s: float) -> CampbellResult:
        """Only the points at or below ``max_frequency_rad_s`` [rad/s] (``|Im|``), for plots.

        Points above become NaN; branches left empty are dropped.
        """
        from dataclasses import replace

        # complex NaN: a real NaN would keep Im = 0 and draw strokes down to 0 rad/s
        lam = np.where(
            np.abs(self.eigenvalues.imag) <= max_frequency_rad_s,
            self.eigenvalues,
            complex(np.nan, np.nan),
        )
        cols = np.flatnonzero(np.any(np.isfinite(lam), axis=0))
        return replace(
            self,
            eigenvalues=lam[:, cols],
            whirl=self.whirl[:, cols],
            mode_numbers=self.mode_numbers[cols],
            modes=None if self.modes is None else self.modes[:, :, cols],
            defined=None if self.defined is None else (self.defined & np.isfinite(lam))[:, cols],
        )

    def shown(self) -> np.ndarray:
        """(S, B) eigenvalues with the points that are not :attr:`defined` set to NaN."""
        if self.defined is None:
            return self.eigenvalues
        return np.where(self.defined, self.eigenvalues, complex(np.nan, np.nan))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict: speeds in rpm and one entry per positive branch."""
        branches = []
        for b in np.flatnonzero(self.mode_numbers > 0):
            lam = self.eigenvalues[:, b]
            with np.errstate(invalid="ignore", divide="ignore"):
                zeta = -lam.real / np.abs(lam)
            branches.append(
                {
                    "mode": int(self.mode_numbers[b]),
                    "frequency_rad_s": [_num(v) for v in lam.imag],
                    "growth_rate_1_per_s": [_num(v) for v in lam.real],
                    "damping_ratio": [_num(v) for v in zeta],
                    "whirl": [str(w) for w in self.whirl[:, b]],
                }
            )
        return {
            "model": self.model,
            "method": self.method,
            "frame": self.frame,
            "speed_rpm": [float(v) for v in self.speeds_rpm],
            "modes": branches,
            **_reduction_entry(self.info),
        }


@dataclass
class StabilityResult:
    """Unstable speed ranges with root-refined edges.

    Attributes
    ----------
    speeds_rad_s, max_growth
        (S,) grid speeds [rad/s] and the largest eigenvalue real part [1/s] there.
    unstable_ranges_rad_s
        ``[(lo, hi), ...]`` [rad/s]; edges refined to ``rpm_tol`` except where a
        range is open at the end of the grid (``open_ends`` says which).
    rpm_tol
        Edge tolerance [rpm].
    growth_tol
        Growth rate [1/s] above which a speed counts as unstable.
    critical_speeds_rad_s
        Undamped critical speeds [rad/s] in the grid (see ``critical_speed_basis``).
    mode_ranges
        One per unstable mode (chained by mode shape; may overlap):
        ``{"range_rad_s": (lo, hi), "open_ends", "max_growth_1_per_s"}``.
    min_width_rpm
        Smallest width [rpm] of an unstable range that the search is guaranteed to find
        (the grid step, unless the multiplier-collision search ran); ``min_width_basis``
        says why.
    """

    speeds_rad_s: np.ndarray
    max_growth: np.ndarray
    unstable_ranges_rad_s: list[tuple[float, float]]
    rpm_tol: float
    growth_tol: float
    method: str = ""
    frame: str = ""
    model: str = ""
    critical_speeds_rad_s: list[float] = field(default_factory=list)
    critical_speed_basis: str = ""
    open_ends: list[tuple[bool, bool]] = field(default_factory=list)
    mode_ranges: list[dict[str, Any]] = field(default_factory=list)
    min_width_rpm: float = float("nan")
    min_width_basis: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        from rotorlab import _repr

        return (
            f"StabilityResult(model={self.model!r}, method={self.method!r}, "
            f"frame={self.frame!r}, {np.size(self.speeds_rad_s)} speeds "
            f"{_repr.span(_rpm(self.speeds_rad_s), 'rpm')}, unstable "
            f"{_repr.ranges(self.unstable_ranges_rpm, 'rpm')}, "
            f"{len(self.critical_speeds_rad_s)} critical speeds)"
        )

    @property
    def mode_ranges_rpm(self) -> list[tuple[float, float]]:
        """``[(lo_rpm, hi_rpm), ...]``, one per unstable mode (ranges may overlap)."""
        return [
            (d["range_rad_s"][0] * RAD_S_TO_RPM, d["range_rad_s"][1] * RAD_S_TO_RPM)
            for d in self.mode_ranges
        ]

    @property
    def unstable_ranges_rpm(self) -> list[tuple[float, float]]:
        return [(lo * RAD_S_TO_RPM, hi * RAD_S_TO_RPM) for lo, hi in self.unstable_ranges_rad_s]

    @property
    def critical_speeds_rpm(self) -> list[float]:
        return [w * RAD_S_TO_RPM for w in self.critical_speeds_rad_s]

    def is_unstable(self, omega: float) -> bool:
        """True when ``omega`` [rad/s] lies in one of the unstable ranges."""
        return any(lo <= omega <= hi for lo, hi in self.unstable_ranges_rad_s)

    def to_dataframe(self) -> pd.DataFrame:
        """Grid table: ``speed_rpm, speed_rad_s, max_growth_rate_1_per_s, unstable`` (and,
        from the reduced sweep, ``reduction_error_rel``: the reduced model's relative
        eigenvalue error where it was measured, NaN elsewhere)."""
        import pandas as pd

        df = pd.DataFrame(
            {
                "speed_rpm": _rpm(self.speeds_rad_s),
                "speed_rad_s": self.speeds_rad_s,
                "max_growth_rate_1_per_s": self.max_growth,
                "unstable": self.max_growth > self.growth_tol,
            }
        )
        err = _reduction_column(self.info, self.speeds_rad_s.size)
        if err is not None:
            df["reduction_error_rel"] = err
        return df

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "unstable_ranges_rpm": [
                [round(lo, 4), round(hi, 4)] for lo, hi in self.unstable_ranges_rpm
            ],
            "open_ends": [list(e) for e in self.open_ends],
            "unstable_ranges_by_mode_rpm": [
                {
                    "range_rpm": [round(lo, 4), round(hi, 4)],
                    "max_growth_1_per_s": d["max_growth_1_per_s"],
                }
                for (lo, hi), d in zip(self.mode_ranges_rpm, self.mode_ranges, strict=True)
            ],
            "rpm_tol": self.rpm_tol,
            "min_width_rpm": _num(self.min_width_rpm),
            "min_width_basis": self.min_width_basis,
            "growth_tol_1_per_s": self.growth_tol,
            "method": self.method,
            "frame": self.frame,
            "critical_speeds_rpm": [round(v, 4) for v in self.critical_speeds_rpm],
            "critical_speed_basis": self.critical_speed_basis,
            "speed_range_rpm": [
                float(_rpm(self.speeds_rad_s[0])),
                float(_rpm(self.speeds_rad_s[-1])),
            ],
            "n_speeds": int(self.speeds_rad_s.size),
            **_reduction_entry(self.info),
        }


#: Resonance peaks of a response sweep are :class:`rotorlab.features.Resonance`
#: (``source="model"``; ``unbounded`` with ``amplitude_m = inf`` for undamped models).
ResonancePeak = Resonance


@dataclass
class ResponseResult:
    """Forced response versus speed at the fixed-frame probes.

    Attributes
    ----------
    speeds_rad_s
        (S,) speeds [rad/s].
    load
        ``"unbalance"``, ``"gravity"`` or ``"both"``.
    probe_orders
        ``{probe: {order: (S,) complex X_m}}`` with ``s(t) = sum Re(X_m exp(j m Omega t))``.
    unstable
        (S,) True where the free vibrations grow (the steady state is then not
        what a rig would show: flagged ``unstable`` in the order track).
    peaks
        Resonance peaks (:class:`rotorlab.features.Resonance`, found by the rule of
        :mod:`rotorlab.features` on the stable speeds, refined with
        :func:`scipy.optimize.minimize_scalar`; ``unbounded`` when the model is undamped).
    """

    speeds_rad_s: np.ndarray
    load: str
    probe_orders: dict[str, dict[int, np.ndarray]]
    unstable: np.ndarray
    peaks: list[Resonance] = field(default_factory=list)
    method: str = ""
    frame: str = ""
    model: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        from rotorlab import _repr

        orders = sorted({m for o in self.probe_orders.values() for m in o})
        return (
            f"ResponseResult(model={self.model!r}, load={self.load!r}, method={self.method!r}, "
            f"frame={self.frame!r}, {np.size(self.speeds_rad_s)} speeds "
            f"{_repr.span(self.speeds_rpm, 'rpm')}, probes [{_repr.names(self.probe_orders)}], "
            f"orders {orders}, {len(self.peaks)} peaks, {int(np.sum(self.unstable))} unstable "
            "speeds)"
        )

    @property
    def speeds_rpm(self) -> np.ndarray:
        return _rpm(self.speeds_rad_s)

    def amplitude(self, probe: str, order: int) -> np.ndarray:
        """(S,) 0-to-peak amplitude [m] of one probe order (order 0: signed offset)."""
        x = self.probe_orders[probe][order]
        return x.real if order == 0 else np.abs(x)

    def to_ordertrack(self, *, label: str | None = None) -> OrderTrack:
        """Order track (source ``"model"``) with one row per (speed, probe, order)."""
        from rotorlab.ordertrack import OrderTrack

        speed, probe, order, amp, flags = [], [], [], [], []
        for p, orders in self.probe_orders.items():
            for m, x in sorted(orders.items()):
                speed.append(self.speeds_rpm)
                probe.append(np.full(x.size, p, dtype=object))
                order.append(np.full(x.size, m, dtype=int))
                amp.append(x)
                flags.append(np.where(self.unstable, "unstable", ""))
        if not speed:
            return OrderTrack.from_complex(
                source="model",
                label=label or self.model,
                speed_rpm=[],
                probe=[],
                order=[],
                amplitude=[],
            )
        speed_a, probe_a, order_a = (np.concatenate(v) for v in (speed, probe, order))
        idx = np.lexsort((order_a, probe_a.astype(str), speed_a))  # rows by speed, probe, order
        return OrderTrack.from_complex(
            source="model",
            label=self.model if label is None else label,
            speed_rpm=speed_a[idx],
            probe=probe_a[idx],
            order=order_a[idx],
            amplitude=np.concatenate(amp)[idx],
            flags=np.concatenate(flags).astype(object)[idx],
        )

    def to_dataframe(self) -> pd.DataFrame:
        """The order-track table (:data:`rotorlab.ordertrack.COLUMNS`)."""
        return self.to_ordertrack().to_dataframe()

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "load": self.load,
            "method": self.method,
            "frame": self.frame,
            "peaks": [p.to_dict() for p in self.peaks],
            "unstable_speeds_rpm": [float(v) for v in self.speeds_rpm[self.unstable]],
            "n_speeds": int(self.speeds_rad_s.size),
        }
