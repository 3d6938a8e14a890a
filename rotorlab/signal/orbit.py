"""Orbits, full (forward/backward) spectra and waterfall data from probe pairs.

A probe pair at directions ``d1``, ``d2`` (degrees in the y-z plane, 0 = +y,
90 = +z) measures ``p_i = y cos d_i + z sin d_i``; :func:`to_yz` solves this
2x2 system, so the pair need not be exactly 0/90 degrees (only not parallel).

Full spectrum: the complex signal ``r = y + j z`` is transformed with
``scipy.signal.welch`` (two-sided, ``scaling="spectrum"``). A circular whirl
``r = R e^{j w t}`` puts ``|R|^2`` at ``+w``: with ``rotation_sign = +1``
(rotation from +y towards +z, positive about +x) positive frequencies are
**forward** whirl, negative ones **backward**; ``rotation_sign = -1`` swaps them.
Amplitudes are reported as ``sqrt(power)``: the radius [m] of each circular
component.

Order orbits: for order ``n`` with complex amplitudes ``Y_n, Z_n`` (model
convention ``y = Re(Y e^{j n theta})``) the forward and backward circle radii
are ``|Y + j Z| / 2`` and ``|conj(Y) + j conj(Z)| / 2`` (for rotation_sign +1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd


def to_yz(
    p1: np.ndarray, p2: np.ndarray, *, direction1_deg: float, direction2_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Lab-frame ``(y, z)`` from two probes at the given directions.

    Raises
    ------
    ValueError
        If the probes are (nearly) parallel (less than 10 degrees apart).
    """
    d1, d2 = np.radians(direction1_deg), np.radians(direction2_deg)
    M = np.array([[np.cos(d1), np.sin(d1)], [np.cos(d2), np.sin(d2)]])
    if abs(np.linalg.det(M)) < np.sin(np.radians(10.0)):
        raise ValueError(
            f"probes at {direction1_deg} and {direction2_deg} deg are too close to parallel "
            "for an orbit (need >= 10 deg apart)"
        )
    Minv = np.linalg.inv(M)
    p1, p2 = np.asarray(p1), np.asarray(p2)
    return Minv[0, 0] * p1 + Minv[0, 1] * p2, Minv[1, 0] * p1 + Minv[1, 1] * p2


@dataclass
class OrderOrbit:
    """Filtered orbit of one order at one dwell.

    Attributes
    ----------
    order
        Order n.
    speed_rpm
        Dwell speed.
    y_m, z_m
        Complex amplitudes of y and z (``y = Re(Y e^{j n theta})``) [m].
    forward_m, backward_m
        Radii of the forward and backward circular components [m].
    rotation_sign
        +1: rotation from +y to +z; -1 the opposite.
    """

    order: int
    speed_rpm: float
    y_m: complex
    z_m: complex
    forward_m: float
    backward_m: float
    rotation_sign: int = 1

    @property
    def semi_major_m(self) -> float:
        """Semi-major axis of the orbit ellipse [m]."""
        return self.forward_m + self.backward_m

    @property
    def semi_minor_m(self) -> float:
        """Semi-minor axis [m] (>= 0)."""
        return abs(self.forward_m - self.backward_m)

    @property
    def whirl(self) -> str:
        """``"forward"``, ``"backward"`` or ``"linear"`` (equal components)."""
        if np.isclose(self.forward_m, self.backward_m, rtol=1e-6, atol=0.0):
            return "linear"
        return "forward" if self.forward_m > self.backward_m else "backward"

    def path(self, n_points: int = 360) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(theta_deg, y_m, z_m)`` of the filtered orbit over one revolution."""
        th = np.linspace(0.0, 2 * np.pi, n_points, endpoint=False)
        e = np.exp(1j * self.order * th)
        return np.degrees(th), (self.y_m * e).real, (self.z_m * e).real

    def to_dataframe(self) -> pd.DataFrame:
        """Orbit path: columns ``theta_deg``, ``y_m``, ``z_m``."""
        import pandas as pd

        th, y, z = self.path()
        return pd.DataFrame({"theta_deg": th, "y_m": y, "z_m": z})


def order_orbit(
    y_m: complex, z_m: complex, *, order: int, speed_rpm: float, rotation_sign: int = 1
) -> OrderOrbit:
    """Forward/backward decomposition of an order's y, z complex amplitudes."""
    fwd = abs(y_m + 1j * z_m) / 2.0
    bwd = abs(np.conj(y_m) + 1j * np.conj(z_m)) / 2.0
    if rotation_sign < 0:
        fwd, bwd = bwd, fwd
    return OrderOrbit(
        order, float(speed_rpm), complex(y_m), complex(z_m), fwd, bwd, int(rotation_sign)
    )


@dataclass
class FullSpectrum:
    """Full spectrum of a probe pair.

    Attributes
    ----------
    freq_hz
        Non-negative frequencies [Hz].
    forward_m, backward_m
        Radius of the forward / backward circular component at each frequency [m].
    speed_rpm
        Shaft speed of the window (NaN if unknown).
    """

    freq_hz: np.ndarray
    forward_m: np.ndarray
    backward_m: np.ndarray
    speed_rpm: float = float("nan")

    def to_dataframe(self) -> pd.DataFrame:
        """Columns ``freq_hz``, ``forward_m``, ``backward_m``, ``speed_rpm``."""
        import pandas as pd

        return pd.DataFrame(
            {
                "freq_hz": self.freq_hz,
                "forward_m": self.forward_m,
                "backward_m": self.backward_m,
                "speed_rpm": self.speed_rpm,
            }
        )


def full_spectrum(
    y: np.ndarray,
    z: np.ndarray,
    sample_rate_hz: float,
    *,
    nperseg: int | None = None,
    rotation_sign: int = 1,
    speed_rpm: float = float("nan"),
    window: str = "flattop",
) -> FullSpectrum:
    """Forward/backward spectrum of ``y + j z`` (see module docstring).

    ``window="flattop"`` keeps the amplitude of a line between bins within ~0.1 %
    (at the cost of resolution); use ``"hann"`` for resolution.
    """
    from scipy.signal import welch

    r = np.asarray(y, dtype=float) + 1j * np.asarray(z, dtype=float)
    n = nperseg or min(r.size, 1 << 14)
    f, p = welch(
        r,
        fs=sample_rate_hz,
        window=window,
        nperseg=n,
        return_onesided=False,
        scaling="spectrum",
        detrend="constant",
    )
    f = np.fft.fftshift(f)
    p = np.fft.fftshift(p)
    pos = f >= 0
    fp = f[pos]
    # negative side, mirrored onto the positive frequencies
    neg_f = -f[~pos][::-1]
    neg_p = p[~pos][::-1]
    negative = np.interp(fp, neg_f, neg_p, left=0.0, right=0.0)
    positive = p[pos]
    fwd, bwd = (positive, negative) if rotation_sign >= 0 else (negative, positive)
    return FullSpectrum(fp, np.sqrt(fwd), np.sqrt(bwd), float(speed_rpm))


@dataclass
class Waterfall:
    """Amplitude spectra vs speed (cascade).

    Attributes
    ----------
    speed_rpm
        Speed of each row.
    freq_hz
        Frequencies [Hz] (shared by all rows).
    amplitude_m
        ``(n_rows, n_freq)`` 0-peak amplitude spectra [m] (real signals), or
        forward (positive freq) / backward radii for full-spectrum rows.
    probe
        Probe name, or ``"y+jz"`` pair label for full spectra.
    """

    speed_rpm: np.ndarray
    freq_hz: np.ndarray
    amplitude_m: np.ndarray
    probe: str

    def to_dataframe(self) -> pd.DataFrame:
        """Long table: ``speed_rpm``, ``freq_hz``, ``amplitude_m``, ``probe``."""
        import pandas as pd

        nr, nf = self.amplitude_m.shape
        return pd.DataFrame(
            {
                "speed_rpm": np.repeat(self.speed_rpm, nf),
                "freq_hz": np.tile(self.freq_hz, nr),
                "amplitude_m": self.amplitude_m.ravel(),
                "probe": self.probe,
            }
        )


def amplitude_spectrum(
    x: np.ndarray, sample_rate_hz: float, *, nperseg: int, window: str = "flattop"
) -> tuple[np.ndarray, np.ndarray]:
    """0-peak amplitude spectrum of a real signal: ``sqrt(2 * welch(scaling='spectrum'))``."""
    from scipy.signal import welch

    f, p = welch(
        np.asarray(x, dtype=float),
        fs=sample_rate_hz,
        window=window,
        nperseg=min(nperseg, len(x)),
        scaling="spectrum",
        detrend="constant",
    )
    return f, np.sqrt(2.0 * p)


def waterfall(
    windows: Sequence[tuple[float, np.ndarray]],
    sample_rate_hz: float,
    *,
    probe: str,
    nperseg: int = 8192,
    f_max_hz: float | None = None,
) -> Waterfall:
    """Cascade of amplitude spectra from ``(speed_rpm, samples)`` windows (one row each)."""
    rows = []
    speeds = []
    f = None
    for rpm, x in windows:
        fi, a = amplitude_spectrum(x, sample_rate_hz, nperseg=nperseg)
        if f is None:
            f = fi
        elif fi.size != f.size:
            a = np.interp(f, fi, a)
        rows.append(a)
        speeds.append(rpm)
    if f is None:
        raise ValueError("waterfall needs at least one window")
    A = np.vstack(rows)
    if f_max_hz is not None:
        keep = f <= f_max_hz
        f, A = f[keep], A[:, keep]
    return Waterfall(np.asarray(speeds, dtype=float), f, A, probe)
