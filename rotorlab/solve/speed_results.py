"""Per-speed result types shared by every solver method, and the frame conversion
of forced responses to fixed-frame probe orders.

Every eigen method (``constant``, ``hill``, ``floquet``) has the signature::

    def eigen_<method>(system: PeriodicSystem, omega: float, **options) -> SpeedEigen

and every forced-response method::

    def response_<method>(system: PeriodicSystem, omega: float, *, load: str, **options) -> SpeedResponse

Sweeps (Campbell, stability ranges, order tracks) are built on these in
``rotorlab.solve`` and dispatch through :mod:`rotorlab.solve.methods`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotorlab.model.system import PeriodicSystem


@dataclass
class SpeedEigen:
    """Eigen-analysis at one speed.

    Attributes
    ----------
    omega
        Shaft speed [rad/s].
    eigenvalues
        The 2N *basic* eigenvalues [1/s], as seen in the **fixed frame**
        (imaginary part = whirl frequency in rad/s), sorted by |imag| then real.
    max_growth
        Largest real part [1/s] that decides stability (> 0: unstable) by the
        method's own criterion.
    modes
        Optional (ndof, 2N) complex mode shapes (system frame, u = 0 harmonic block).
    redundant
        Optional extra eigenvalues (Hill's shifted copies), fixed-frame.
    method
        Name of the method that produced it.
    info
        Method details (harmonics used, convergence, multipliers ...).
    """

    omega: float
    eigenvalues: np.ndarray
    max_growth: float
    modes: np.ndarray | None = None
    redundant: np.ndarray | None = None
    method: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def damping_ratios(self) -> np.ndarray:
        """``-Re(lambda) / |lambda|`` of the basic eigenvalues (NaN for lambda = 0)."""
        lam = self.eigenvalues
        with np.errstate(invalid="ignore", divide="ignore"):
            return -lam.real / np.abs(lam)


@dataclass
class SpeedResponse:
    """Steady-state forced response at one speed.

    Attributes
    ----------
    omega
        Shaft speed [rad/s].
    load
        ``"unbalance"``, ``"gravity"`` or ``"both"``.
    dof_harmonics
        Two-sided harmonics ``{n: (ndof,) complex}`` of the DOF vector in the
        system's frame: ``q(t) = sum_n Q_n exp(j n Omega t)``.
    probe_orders
        ``{probe: {order m >= 0: complex X_m}}`` in the fixed frame with
        ``s(t) = sum_m Re(X_m exp(j m Omega t))`` (X_0 real = static offset).
    method
        Name of the method that produced it.
    info
        Method details.
    """

    omega: float
    load: str
    dof_harmonics: dict[int, np.ndarray]
    probe_orders: dict[str, dict[int, complex]]
    method: str = ""
    info: dict[str, Any] = field(default_factory=dict)


def probe_orders_from_harmonics(
    system: PeriodicSystem, dof_harmonics: dict[int, np.ndarray]
) -> dict[str, dict[int, complex]]:
    """Fixed-frame one-sided order amplitudes at every probe.

    Parameters
    ----------
    system
        The system whose frame the harmonics are in.
    dof_harmonics
        Two-sided ``{n: Q_n}`` with ``q(t) = sum_n Q_n exp(j n Omega t)`` (real q).

    Notes
    -----
    Rotating frame: with ``W_n = a.Q_n + j b.Q_n`` (a, b the eta/zeta rows) and
    ``y + j z = exp(j s Omega t) (eta + j zeta)`` one gets the fixed-frame
    two-sided parts ``Y_m = (W_{m-s} + conj(W_{-m-s})) / 2`` and
    ``Z_m = (W_{m-s} - conj(W_{-m-s})) / (2j)``. One-sided amplitudes are
    ``X_m = 2 S_m`` (m > 0) and ``X_0 = Re S_0``.
    """
    out: dict[str, dict[int, complex]] = {}
    zero = None
    for probe in system.probes:
        th = np.radians(probe.direction_deg)
        if system.frame == "fixed":
            S = {
                n: np.cos(th) * (probe.row_a @ q) + np.sin(th) * (probe.row_b @ q)
                for n, q in dof_harmonics.items()
            }
        else:
            s = system.rotation_sign
            W = {n: probe.row_a @ q + 1j * (probe.row_b @ q) for n, q in dof_harmonics.items()}
            zero = 0.0 + 0.0j
            orders = {n + s for n in W} | {-(n + s) for n in W}
            S = {}
            for m in orders:
                w1 = W.get(m - s, zero)
                w2 = np.conj(W.get(-m - s, zero))
                Y = (w1 + w2) / 2.0
                Z = (w1 - w2) / 2j
                S[m] = np.cos(th) * Y + np.sin(th) * Z
        one: dict[int, complex] = {}
        for m, v in S.items():
            if m == 0:
                one[0] = complex(np.real(v))
            elif m > 0:
                one[m] = complex(2.0 * v)
        out[probe.name] = dict(sorted(one.items()))
    return out
