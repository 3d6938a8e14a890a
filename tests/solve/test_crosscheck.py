"""Hill vs Floquet vs time integration on a hand-built periodic 4-DOF rotor."""

import numpy as np
import pytest

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.crosscheck import crosscheck_response, crosscheck_stability


def laval4(c_disk=2.0):
    """Non-circular shaft (k 1e4 / 0.7e4 N/m) between a 2 kg disk and a bearing node on
    anisotropic springs (2e4 / 5e4 N/m), fixed frame: periodic coefficients (2 Omega)."""
    m, mb, km, kd = 2.0, 0.05, 0.85e4, 0.15e4
    P = np.array([[1, 0, -1, 0], [0, 1, 0, -1]])
    K1 = P.T @ (kd / 2 * np.array([[1, -1j], [-1j, -1]])) @ P
    K0 = km * P.T @ P + np.diag([0, 0, 2e4, 5e4])
    K = PeriodicMatrix(4, {(0, 0): K0, (0, 1): K1, (0, -1): np.conj(K1)})
    fu = np.array([1e-4, -1e-4j, 0, 0])
    loads = {
        "unbalance": PeriodicForce(4, {(2, 1): fu, (2, -1): np.conj(fu)}),
        "gravity": PeriodicForce(4, {(0, 0): np.array([0, -9.81 * m, 0, -9.81 * mb])}),
    }
    e = np.eye(4)
    probes = (ProbeMap("disk_y", 0.0, 0.0, e[0], e[1]), ProbeMap("disk_z", 90.0, 0.0, e[0], e[1]))
    return PeriodicSystem(
        "fixed",
        PeriodicMatrix.constant(np.diag([m, m, mb, mb])),
        PeriodicMatrix.constant(np.diag([c_disk, c_disk, 0.5, 0.5])),
        K,
        loads=loads,
        probes=probes,
        name="laval4",
    )


def test_hill_and_floquet_agree_over_a_full_sweep():
    # 10..200 rad/s through the unstable zone (~55-62 rad/s, between the disk-bearing
    # natural frequencies). Tolerance 1e-5 * max(|lambda_crit|, Omega) (<= 2e-3 1/s here):
    # Hill's default truncation tolerance is 1e-6 relative on the basic eigenvalues
    speeds = np.r_[np.linspace(10, 200, 24), np.linspace(54, 63, 10)]
    res = crosscheck_stability(laval4(), speeds)
    assert np.all(res.ok)
    assert res.max_abs_growth_difference < 1e-4
    assert np.any(res.growth_floquet > 0.5) and np.any(res.growth_floquet < 0)
    # basic eigenvalue sets agree too (Floquet branches picked nearest to Hill's): Hill's
    # truncation tolerance is 1e-6 * max|lambda| (~1082 rad/s here) estimated from U -> U+1;
    # allow 10x that
    assert np.max(res.eigen_difference) < 1e-5 * 1082
    df = res.to_dataframe()
    assert list(df.columns)[:3] == ["speed_rpm", "growth_hill_1_per_s", "growth_floquet_1_per_s"]


def test_disagreement_is_reported_not_hidden():
    # Hill truncated at U = 0 ignores the periodic stiffness, so it misses the
    # parametric instability near 58 rad/s: the cross-check must raise
    with pytest.raises(SolverError, match="disagree at"):
        crosscheck_stability(laval4(), [40.0, 58.0, 60.0], hill_options={"harmonics": 0})
    res = crosscheck_stability(
        laval4(), [40.0, 58.0], hill_options={"harmonics": 0}, raise_on_mismatch=False
    )
    assert res.ok.tolist() == [True, False]


@pytest.mark.parametrize("load", ["unbalance", "gravity", "both"])
def test_hill_forced_response_equals_time_integration(load):
    # stable speeds below, between-ish and above the resonances; 1e-6 relative with Hill's truncation tolerance at 1e-8
    speeds = [25.0, 45.0, 70.0, 120.0]
    res = crosscheck_response(laval4(), speeds, load=load, rtol=1e-6)
    assert np.all(res.stable)
    assert np.max(res.difference) < 1e-6


def test_response_disagreement_raises():
    # Hill at U = 0 drops the 3X, 5X ... content and the coupling: beyond 1e-6
    with pytest.raises(SolverError, match="disagree"):
        crosscheck_response(laval4(), [45.0], load="unbalance", hill_options={"harmonics": 0})
