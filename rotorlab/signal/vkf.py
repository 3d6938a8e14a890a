"""Vold-Kalman order filter (second generation, one order at a time).

For order ``n`` the complex envelope ``c(t)`` of ``x(t) = Re(c(t) exp(j n theta(t))) + rest``
is estimated by penalised least squares::

    minimise  sum |2 x_i exp(-j n theta_i) - c_i|^2 + r^2 sum |c_{i+1} - 2 c_i + c_{i-1}|^2

(data equation: demodulated signal; structural equation: the envelope is smooth, its
second difference small). The normal equations ``(I + r^2 D'D) c = 2 x exp(-j n theta)``
form a pentadiagonal system, solved in O(N) with ``scipy.linalg.solveh_banded``.
``|c|`` is the 0-peak amplitude and ``-arg c`` the phase lag (docs/conventions.md) at every sample,
so the filter follows fast run-ups without a block length: its time resolution is set by
the bandwidth only. Orders are filtered independently (the uncoupled VKF), which is
accurate when they are separated by much more than the bandwidth.

Bandwidth: the filter's amplitude response to a line at offset ``f`` from the order is
``1 / (1 + r^2 16 sin^4(pi f / fs))``; ``bandwidth_hz`` is its full width at -3 dB,
``r = sqrt(sqrt(2) - 1) / (4 sin^2(pi bandwidth_hz / (2 fs)))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.ordertrack import PHASE_CONVENTION, phase_lag_deg

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd


@dataclass
class VKFOrder:
    """Envelope of one order from :func:`vold_kalman`.

    Attributes
    ----------
    order
        Order n.
    t_s
        Sample times [s].
    complex_m
        Complex amplitude ``A exp(-j phi)`` per sample [m].
    bandwidth_hz
        -3 dB full bandwidth used.
    """

    order: int
    t_s: np.ndarray
    complex_m: np.ndarray
    bandwidth_hz: float
    phase_convention: str = PHASE_CONVENTION

    @property
    def amplitude_m(self) -> np.ndarray:
        """0-peak amplitude [m]."""
        return np.abs(self.complex_m)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase lag [deg]."""
        return phase_lag_deg(self.complex_m)

    def to_dataframe(self, *, step: int = 1) -> pd.DataFrame:
        """Columns ``t_s``, ``order``, ``amplitude_m``, ``phase_deg`` (every ``step``-th sample)."""
        import pandas as pd

        s = slice(None, None, step)
        return pd.DataFrame(
            {
                "t_s": self.t_s[s],
                "order": self.order,
                "amplitude_m": self.amplitude_m[s],
                "phase_deg": self.phase_deg[s],
            }
        )


def vkf_weight(bandwidth_hz: float, sample_rate_hz: float) -> float:
    """Structural weight ``r`` of a -3 dB full bandwidth (module docstring)."""
    s = np.sin(np.pi * bandwidth_hz / (2.0 * sample_rate_hz))
    return float(np.sqrt(np.sqrt(2.0) - 1.0) / (4.0 * s * s))


def vold_kalman(
    x: np.ndarray,
    theta: np.ndarray,
    *,
    sample_rate_hz: float,
    order: int,
    bandwidth_hz: float,
    t0_s: float = 0.0,
) -> VKFOrder:
    """Vold-Kalman envelope of one order (see the module docstring).

    Parameters
    ----------
    x
        Uniform samples [m].
    theta
        Shaft angle [rad] per sample (e.g. :func:`rotorlab.signal.orders.shaft_angle`,
        or a smooth interpolation of the pulses for ramps).
    sample_rate_hz
        Sample rate [Hz].
    order
        Order n >= 1.
    bandwidth_hz
        -3 dB full bandwidth of the envelope [Hz] (smaller: smoother, slower).
    t0_s
        Time of the first sample (for the returned time axis).
    """
    from scipy.linalg import solveh_banded

    if order < 1:
        raise ValueError("vold_kalman needs an order >= 1 (use the mean for order 0)")
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < 3:
        raise ValueError("vold_kalman needs at least 3 samples")
    r2 = vkf_weight(bandwidth_hz, sample_rate_hz) ** 2
    # D'D for the second difference (rows i-1, i, i+1 for i = 1..n-2): pentadiagonal,
    # stored as upper banded matrix for solveh_banded (3 rows: diag +2, +1, 0)
    d0 = np.full(n, 6.0)
    d0[[0, -1]] = 1.0
    d0[[1, -2]] = 5.0
    d1 = np.full(n - 1, -4.0)
    d1[[0, -1]] = -2.0
    d2 = np.ones(n - 2)
    ab = np.zeros((3, n))
    ab[0, 2:] = r2 * d2
    ab[1, 1:] = r2 * d1
    ab[2, :] = 1.0 + r2 * d0
    rhs = 2.0 * x * np.exp(-1j * order * np.asarray(theta, dtype=float))
    c = solveh_banded(ab, rhs, lower=False, check_finite=False)
    t = t0_s + np.arange(n) / sample_rate_hz
    return VKFOrder(order=int(order), t_s=t, complex_m=c, bandwidth_hz=float(bandwidth_hz))
