"""The order-track schema shared by measured and predicted data (docs/conventions.md).

One row per (speed, probe, order). Amplitudes are 0-to-peak in metres; phases
are *phase lags* in degrees in [0, 360): the angle of rotation from the
keyphasor mark to the positive peak of the n-th order component, i.e. for a
model complex amplitude ``X_n`` with ``x(t) = Re(X_n exp(j n Omega t))``,
``A_n = |X_n|`` and ``phi_n = -arg(X_n) mod 360``. Order 0 is the static offset
(signed, in metres) and has NaN phase.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

PHASE_CONVENTION = (
    "phase lag, deg in [0, 360): rotation angle from keyphasor mark to positive peak "
    "of the order component"
)

#: Columns every order track has, in this order.
COLUMNS: tuple[str, ...] = (
    "source",
    "label",
    "speed_rpm",
    "probe",
    "order",
    "amplitude_m",
    "phase_deg",
    "flags",
)


def phase_lag_deg(x: np.ndarray | complex) -> np.ndarray:
    """Phase lag in degrees [0, 360) of complex amplitude(s) ``x`` (docs/conventions.md)."""
    p = np.mod(-np.degrees(np.angle(x)), 360.0)
    return np.where(p >= 360.0, 0.0, p)[()]  # mod of a tiny negative angle rounds to 360.0


@dataclass
class OrderTrack:
    """Order track: amplitude and phase lag of orders vs speed at probes.

    Parameters
    ----------
    source
        ``"measured"`` or ``"model"``.
    label
        Free label, e.g. the model or recording name.
    speed_rpm, probe, order, amplitude_m, phase_deg, flags
        Equal-length columns. ``flags`` holds comma-separated flag words
        (``unstable``, ``clipped``, ``no_data``, ``transient``) or ``""``.
    extra
        Further per-row quality columns (e.g. ``n_revolutions``,
        ``nonsync_rms_m``, ``amplitude_std_m``), each of the same length.
    """

    source: str
    label: str
    speed_rpm: np.ndarray
    probe: np.ndarray
    order: np.ndarray
    amplitude_m: np.ndarray
    phase_deg: np.ndarray
    flags: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    phase_convention: str = PHASE_CONVENTION

    def __repr__(self) -> str:
        from rotorlab import _repr

        return (
            f"OrderTrack(source={self.source!r}, label={self.label!r}, {len(self.speed_rpm)} rows, "
            f"{_repr.span(self.speed_rpm, 'rpm', fmt='.6g')}, probes [{_repr.names(self.probe)}], "
            f"orders {sorted(set(np.asarray(self.order).tolist()))}, "
            f"amplitude {_repr.span(self.amplitude_m, 'm', fmt='.3g')}, "
            f"extra columns [{_repr.names(self.extra, limit=20)}])"
        )

    def __post_init__(self) -> None:
        if self.source not in ("measured", "model"):
            raise ValueError(
                f"OrderTrack.source must be 'measured' or 'model', got {self.source!r}"
            )
        self.speed_rpm = np.asarray(self.speed_rpm, dtype=float)
        n = self.speed_rpm.shape[0]
        self.probe = np.asarray(self.probe, dtype=object)
        self.order = np.asarray(self.order, dtype=int)
        self.amplitude_m = np.asarray(self.amplitude_m, dtype=float)
        self.phase_deg = np.asarray(self.phase_deg, dtype=float)
        self.flags = (
            np.asarray(self.flags, dtype=object)
            if len(self.flags)
            else np.full(n, "", dtype=object)
        )
        self.extra = {k: np.asarray(v) for k, v in self.extra.items()}
        for name in ("probe", "order", "amplitude_m", "phase_deg", "flags"):
            if getattr(self, name).shape != (n,):
                raise ValueError(
                    f"OrderTrack column {name!r} has shape {getattr(self, name).shape}, expected ({n},)"
                )
        for k, v in self.extra.items():
            if v.shape[:1] != (n,):
                raise ValueError(
                    f"OrderTrack extra column {k!r} has length {v.shape[:1]}, expected {n}"
                )

    def __len__(self) -> int:
        return int(self.speed_rpm.shape[0])

    @classmethod
    def from_complex(
        cls,
        *,
        source: str,
        label: str,
        speed_rpm: Sequence[float] | np.ndarray,
        probe: Sequence[str] | np.ndarray,
        order: Sequence[int] | np.ndarray,
        amplitude: Sequence[complex] | np.ndarray,
        flags: Sequence[str] | np.ndarray | None = None,
        extra: Mapping[str, Any] | None = None,
    ) -> OrderTrack:
        """Build a track from complex harmonic amplitudes ``X_n`` (model convention).

        Order-0 rows take the real part as the signed static offset and NaN phase.
        """
        x = np.asarray(amplitude, dtype=complex)
        order = np.asarray(order, dtype=int)
        amp = np.where(order == 0, x.real, np.abs(x))
        ph = np.where(order == 0, np.nan, phase_lag_deg(x))
        n = x.shape[0]
        return cls(
            source=source,
            label=label,
            speed_rpm=np.asarray(speed_rpm, dtype=float),
            probe=np.asarray(probe, dtype=object),
            order=order,
            amplitude_m=amp,
            phase_deg=ph,
            flags=np.full(n, "", dtype=object)
            if flags is None
            else np.asarray(flags, dtype=object),
            extra=dict(extra or {}),
        )

    def complex_amplitude(self) -> np.ndarray:
        """Complex amplitudes ``X_n = A exp(-j phi)`` (order 0: the signed offset)."""
        ph = np.where(np.isnan(self.phase_deg), 0.0, np.radians(self.phase_deg))
        return self.amplitude_m * np.exp(-1j * ph)

    def select(self, *, probe: str | None = None, order: int | None = None) -> OrderTrack:
        """Rows of one probe and/or one order."""
        mask = np.ones(len(self), dtype=bool)
        if probe is not None:
            mask &= self.probe == probe
        if order is not None:
            mask &= self.order == order
        return self.take(mask)

    def subset(self, mask: np.ndarray) -> OrderTrack:
        """The rows where the (N,) bool ``mask`` is true (extra columns included)."""
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (len(self),):
            raise ValueError(f"mask has shape {mask.shape}, expected ({len(self)},)")
        return self.take(mask)

    def take(self, index: np.ndarray) -> OrderTrack:
        """The rows picked by ``index``: a bool mask or integer row numbers (in their
        order, e.g. a sort order); extra columns included. No shape check (see
        :meth:`subset` for a checked mask)."""
        return OrderTrack(
            source=self.source,
            label=self.label,
            speed_rpm=self.speed_rpm[index],
            probe=self.probe[index],
            order=self.order[index],
            amplitude_m=self.amplitude_m[index],
            phase_deg=self.phase_deg[index],
            flags=self.flags[index],
            extra={k: v[index] for k, v in self.extra.items()},
            phase_convention=self.phase_convention,
        )

    @staticmethod
    def concat(tracks: Sequence[OrderTrack]) -> OrderTrack:
        """Concatenate tracks of the same source (extra columns: union, NaN-filled)."""
        if not tracks:
            raise ValueError("OrderTrack.concat needs at least one track")
        keys = sorted({k for t in tracks for k in t.extra})
        extra = {}
        for k in keys:
            parts = [t.extra[k] if k in t.extra else np.full(len(t), np.nan) for t in tracks]
            extra[k] = np.concatenate(parts)
        first = tracks[0]
        return OrderTrack(
            source=first.source,
            label=first.label,
            speed_rpm=np.concatenate([t.speed_rpm for t in tracks]),
            probe=np.concatenate([t.probe for t in tracks]),
            order=np.concatenate([t.order for t in tracks]),
            amplitude_m=np.concatenate([t.amplitude_m for t in tracks]),
            phase_deg=np.concatenate([t.phase_deg for t in tracks]),
            flags=np.concatenate([t.flags for t in tracks]),
            extra=extra,
        )

    def to_dataframe(self) -> pd.DataFrame:
        """One row per (speed, probe, order); columns :data:`COLUMNS` then ``extra``."""
        import pandas as pd

        data = {
            "source": np.full(len(self), self.source, dtype=object),
            "label": np.full(len(self), self.label, dtype=object),
            "speed_rpm": self.speed_rpm,
            "probe": self.probe,
            "order": self.order,
            "amplitude_m": self.amplitude_m,
            "phase_deg": self.phase_deg,
            "flags": self.flags,
        }
        data.update(self.extra)
        return pd.DataFrame(data)

    @classmethod
    def from_dataframe(cls, df: pd.DataFrame) -> OrderTrack:
        """Inverse of :meth:`to_dataframe` (one source and label per frame)."""
        missing = [c for c in COLUMNS if c not in df.columns]
        if missing:
            raise ValueError(f"order-track table lacks columns {missing}; has {list(df.columns)}")
        sources = set(df["source"])
        if len(sources) > 1:
            raise ValueError(f"order-track table mixes sources {sorted(sources)}")
        conv = PHASE_CONVENTION
        if "phase_convention" in df.columns and len(df):
            vals = set(df["phase_convention"].dropna())
            if len(vals) > 1:
                raise ValueError(f"order-track table mixes phase conventions {sorted(vals)}")
            conv = str(vals.pop()) if vals else conv
        extra = {
            c: df[c].to_numpy() for c in df.columns if c not in COLUMNS and c != "phase_convention"
        }
        return cls(
            source=str(df["source"].iloc[0]) if len(df) else "model",
            label=str(df["label"].iloc[0]) if len(df) else "",
            speed_rpm=df["speed_rpm"].to_numpy(float),
            probe=df["probe"].to_numpy(object),
            order=df["order"].to_numpy(int),
            amplitude_m=df["amplitude_m"].to_numpy(float),
            phase_deg=df["phase_deg"].to_numpy(float),
            flags=df["flags"].fillna("").to_numpy(object),
            extra=extra,
            phase_convention=conv,
        )

    def to_csv(self, path) -> None:
        """Write the track as CSV atomically.

        The first line is the header (unit suffixes in the column names); the phase
        convention is the last column, ``phase_convention`` (the same text on every row),
        so ``pandas.read_csv(path)`` and spreadsheet imports read the file as is and
        :meth:`read_csv` restores the track.
        """
        from rotorlab.fileutil import atomic_write

        df = self.to_dataframe()
        df["phase_convention"] = self.phase_convention
        with atomic_write(path, "w", newline="") as f:
            df.to_csv(f, index=False)

    @classmethod
    def read_csv(cls, path) -> OrderTrack:
        """Read a track written by :meth:`to_csv` (or by ``rotorlab track/response --csv``).

        Files of earlier versions, whose first line was ``# <phase convention>``, are
        read too (the comment line gives the convention).
        """
        import pandas as pd

        with open(path, encoding="utf-8") as f:
            first = f.readline()
        if first.startswith("#"):
            df = pd.read_csv(path, skiprows=1)
            if "phase_convention" not in df.columns:
                df["phase_convention"] = first[1:].strip()
        else:
            df = pd.read_csv(path)
        return cls.from_dataframe(df)
