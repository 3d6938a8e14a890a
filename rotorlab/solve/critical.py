"""Undamped synchronous critical speeds of a rotor system inside a speed grid."""

from __future__ import annotations

import functools

import numpy as np
import scipy.optimize

from rotorlab.model.system import PeriodicSystem


def critical_speeds(system: PeriodicSystem, speeds_rad_s: np.ndarray) -> tuple[list[float], str]:
    """Undamped synchronous critical speeds [rad/s] inside the grid.

    The speeds where the synchronous dynamic stiffness (order 1 of Omega in the
    fixed frame, order 0 in the rotating frame) without its damping part
    (Hermitian part: keeps stiffness, inertia and gyroscopic terms) is singular:
    a natural frequency equals the unbalance excitation. Found by the change of
    inertia (count of negative eigenvalues) between grid points and refined with
    :func:`scipy.optimize.brentq`. Periodic systems use their time-averaged
    (k = 0) coefficients, which the returned basis text says.
    """
    n_sync = 1 if system.frame == "fixed" else 0
    basis = (
        "speeds where the undamped synchronous dynamic stiffness "
        f"(order {n_sync} in the {system.frame} frame) is singular"
    )
    if system.is_periodic:
        basis += " -- of the time-averaged (k = 0) coefficients: an approximation for this periodic system"

    def herm(om: float) -> np.ndarray:
        M, C, K = (np.real(h[0]) for h in system.matrices(om))
        nu = n_sync * om
        Z = K + 1j * nu * C - nu**2 * M
        return 0.5 * (Z + Z.conj().T)

    def eig(om: float) -> np.ndarray:
        return np.linalg.eigvalsh(herm(om))

    vals = [eig(om) for om in speeds_rad_s]
    out: list[float] = []
    for i in range(len(speeds_rad_s) - 1):
        c0 = int(np.sum(vals[i] < 0))
        c1 = int(np.sum(vals[i + 1] < 0))
        if c0 == c1:
            continue
        a, b = speeds_rad_s[i], speeds_rad_s[i + 1]
        for j in range(min(c0, c1), max(c0, c1)):
            f = functools.partial(lambda om, jj: eig(om)[jj], jj=j)
            try:
                out.append(float(scipy.optimize.brentq(f, a, b, xtol=1e-6)))
            except ValueError:
                out.append(0.5 * (a + b))
    return sorted(out), basis
