"""Hill at U = 0 (and U > 0) on constant systems equals the constant-coefficient solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from rotorlab.model.laval_periodic import LavalParameters, laval_periodic_system
from rotorlab.model.system import PeriodicMatrix, PeriodicSystem
from rotorlab.solve.constant import eigen_constant
from rotorlab.solve.hill import eigen_hill

E, L = 2.1e11, 0.446
RIGID = LavalParameters(
    mass_kg=2.125,
    k_eta_s=48 * E * 1.9576e-10 / L**3,
    k_zeta_s=48 * E * 1.4082e-10 / L**3,
    k_yb=math.inf,
    k_zb=math.inf,
    damping=2.0,
)


def _fixed_rotor() -> PeriodicSystem:
    K = np.array([[1.2e4, 3e3], [-2e3, 2.5e4]])
    C = np.array([[8.0, 1.0], [1.0, 12.0]])
    G = np.array([[0.0, 0.3], [-0.3, 0.0]])
    return PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix.constant(2.0 * np.eye(2)),
        C=PeriodicMatrix(2, {(0, 0): C, (1, 0): G}),
        K=PeriodicMatrix.constant(K),
        lateral_dofs=np.array([[0, 1]]),
    )


def _dist(a: np.ndarray, b: np.ndarray) -> float:
    d = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    r, c = scipy.optimize.linear_sum_assignment(d)
    return float(d[r, c].max())


@pytest.mark.parametrize("U", [0, 2])
def test_fixed_frame_constant_system(U):
    # same first-order problem, same fixed-frame convention: 1e-9 relative (LAPACK rounding)
    sysm = _fixed_rotor()
    for W in (0.0, 80.0):
        a, b = eigen_hill(sysm, W, harmonics=U), eigen_constant(sysm, W)
        scale = np.abs(b.eigenvalues).max()
        assert _dist(a.eigenvalues, b.eigenvalues) < 1e-9 * scale
        assert a.max_growth == pytest.approx(b.max_growth, abs=1e-9 * scale)


@pytest.mark.parametrize("U", [0, 2])
def test_rotating_frame_constant_system_reports_the_same_fixed_frame_eigenvalues(U):
    # Non-circular shaft on rigid bearings, damped, in the rotating frame (constant): both
    # solvers map rotating eigenvalues to their dominant fixed-frame image; identical sets
    # (1e-9 relative) below, inside (real rotating eigenvalues: the tie rule) and above the
    # unstable range 828.6-977.0 rpm.
    sysm = laval_periodic_system(RIGID, frame="rotating")
    assert not sysm.is_periodic
    for rpm in (400.0, 900.0, 1200.0):
        W = rpm * math.pi / 30
        a, b = eigen_hill(sysm, W, harmonics=U), eigen_constant(sysm, W)
        scale = np.abs(b.eigenvalues).max()
        assert _dist(a.eigenvalues, b.eigenvalues) < 1e-9 * scale, (
            rpm,
            a.eigenvalues,
            b.eigenvalues,
        )
        assert a.max_growth == pytest.approx(b.max_growth, abs=1e-9 * scale)
    assert eigen_hill(sysm, 900 * math.pi / 30, harmonics=U).max_growth > 0
