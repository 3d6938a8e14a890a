"""Stability flags of response sweeps: the energy proof, the eigen fallback, a shared result.

``response_sweep`` flags speeds whose free vibrations grow. Where mass and stiffness are
symmetric positive definite and the damping positive semi-definite, every growth rate is
``<= 0`` (energy argument) and no eigen solve is needed; elsewhere the eigen method runs.
Each test compares the flags with the eigen solve at every speed (the previous rule).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from rotorlab.errors import SolverError
from rotorlab.model import load_model
from rotorlab.model.laval_closed import LavalClosedForm, laval_system
from rotorlab.solve.constant import energy_stable, energy_stable_speeds
from rotorlab.solve.grid import eigen_grid
from rotorlab.solve.response import response_sweep
from rotorlab.solve.stability_ranges import stability
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
F1 = dict(youngs_modulus=2.1e11, i_eta=1.4082e-10, i_zeta=1.9576e-10, length=0.446, mass=2.125)


def _eigen_flags(system, w, method="constant", harmonics="auto"):
    """The previous rule: eigen solve at every speed, growth above 1e-9 max |Lambda|."""
    eigs = eigen_grid(method, system, {"harmonics": harmonics}, w, None)
    tol = 1e-9 * max(max(float(np.max(np.abs(e.eigenvalues))) for e in eigs), 1.0)
    return np.array([e.max_growth > tol for e in eigs]), np.array([e.max_growth for e in eigs])


def _state_growth(M, C, K):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return float(np.max(scipy.linalg.eigvals(A).real))


def test_energy_stable_agrees_with_eigenvalues_on_random_matrices():
    # True must imply max Re(lambda) <= 0 (up to round-off, 1e-9 of |lambda|); each False
    # case below is a real instability that the eigenvalues show (growth > 0).
    rng = np.random.default_rng(7)
    n = 6
    for _ in range(20):
        a = rng.standard_normal((n, n))
        M = a @ a.T + n * np.eye(n)
        b = rng.standard_normal((n, n))
        K = 1e3 * (b @ b.T + 0.1 * np.eye(n))
        g = rng.standard_normal((n, n))
        d = rng.standard_normal((n, 2))
        C = 50.0 * (g - g.T) + d @ d.T  # gyroscopic (any size) + rank-2 damping
        assert energy_stable(M, C, K)
        lam_max = np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(M, K)).real)) + 50 * n
        assert _state_growth(M, C, K) <= 1e-9 * lam_max
    M, K = np.eye(2), np.diag([100.0, 100.0])
    circ = np.array([[0.0, 30.0], [-30.0, 0.0]])  # follower force: skew stiffness
    assert not energy_stable(M, 0.1 * np.eye(2), K + circ)
    assert _state_growth(M, 0.1 * np.eye(2), K + circ) > 0.1
    assert not energy_stable(M, -0.1 * np.eye(2), K)  # negative damping
    assert _state_growth(M, -0.1 * np.eye(2), K) > 0
    assert not energy_stable(M, np.zeros((2, 2)), np.diag([100.0, -1.0]))  # indefinite K
    assert _state_growth(M, np.zeros((2, 2)), np.diag([100.0, -1.0])) > 0.9


def _circular_damped(tmp_path: Path) -> Path:
    text = (MODELS / "laval_aniso.toml").read_text()
    text = text.replace(
        'section = { shape = "circle_two_flats", diameter_m = 0.008, flat_distance_m = 0.0065, '
        "shear_coefficient = 0.82 }",
        'section = { shape = "circle", diameter_m = 0.008 }',
    )
    text = text.replace(
        "k_zz_N_per_m = 9.33e7",
        "k_zz_N_per_m = 9.33e7\nd_yy_N_s_per_m = 5.0\nd_zz_N_s_per_m = 50.0",
    )
    assert text.count("d_zz_N_s_per_m") == 2
    out = tmp_path / "f1_circular_damped.toml"
    out.write_text(text)
    return out


def test_fixed_frame_damped_rotor_is_proved_stable_without_eigen_solves(tmp_path):
    # circular shaft on damped anisotropic bearings: constant coefficients in the fixed
    # frame, gyroscopic (skew) velocity terms, symmetric stiffness: stable at every speed
    system = load_model(_circular_damped(tmp_path)).assemble()
    assert system.frame == "fixed" and not system.is_periodic
    w = np.linspace(10.0, 1500.0, 40) * RPM_TO_RAD_S
    res = response_sweep(system, w)
    assert res.info["eigen_speeds"] == 0
    flags, growth = _eigen_flags(system, w)
    assert np.array_equal(res.unstable, flags) and not flags.any()
    assert np.all(growth < 0)  # damped: every mode decays
    assert energy_stable_speeds(system, w).all()
    # the peaks do not depend on how the flags were found
    off = response_sweep(system, w, flag_unstable=False)
    assert [p.speed_rpm for p in res.peaks] == [p.speed_rpm for p in off.peaks]


def test_rotating_frame_unstable_range_flags_equal_the_eigen_rule():
    # undamped Laval rotor, rotating frame: K = K_shaft - Omega^2 M-like terms is indefinite
    # between the critical speeds and above, so those speeds get eigen solves; below the
    # first critical speed the energy proof holds. Closed-form range (eq. 4.7): 828.6-977.0 rpm.
    p = LavalClosedForm.from_beam(**F1)
    system = laval_system(p, eccentricity=1e-3)
    w = np.arange(100.0, 1500.0 + 1e-9, 20.0) * RPM_TO_RAD_S
    res = response_sweep(system, w)
    flags, _ = _eigen_flags(system, w)
    assert np.array_equal(res.unstable, flags)
    assert 0 < res.info["eigen_speeds"] < w.size
    lo, hi = (x * RAD_S_TO_RPM for x in p.unstable_range())
    rpm = w * RAD_S_TO_RPM
    inside = (rpm > lo) & (rpm < hi)
    assert np.array_equal(res.unstable, inside)


def test_stability_result_is_shared_without_eigen_solves():
    # periodic 2-DOF Laval rotor on anisotropic bearings (Hill): the flags of a stability
    # result on the same speeds equal the flags of the sweep's own eigen solves
    system = load_model(MODELS / "laval2dof_aniso.toml").assemble()
    assert system.is_periodic
    w = np.arange(560.0, 1000.0 + 1e-9, 40.0) * RPM_TO_RAD_S
    st = stability(system, w, by_mode_ranges=False)
    own = response_sweep(system, w, refine_peaks=False)
    shared = response_sweep(system, w, refine_peaks=False, stability_result=st)
    assert own.info["eigen_speeds"] == w.size and shared.info["eigen_speeds"] == 0
    assert own.unstable.any() and np.array_equal(shared.unstable, own.unstable)
    with pytest.raises(SolverError, match="other speeds"):
        response_sweep(system, w[1:], refine_peaks=False, stability_result=st)
