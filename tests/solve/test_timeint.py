"""Forced periodic steady state by shooting: closed forms, harmonic balance, frame equivalence."""

import numpy as np
import pytest

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.timeint import response_timeint

G = 9.81


def _probes(n, a=0, b=1):
    e = np.eye(n)
    return (ProbeMap("disk_y", 0.0, 0.0, e[a], e[b]), ProbeMap("disk_z", 90.0, 0.0, e[a], e[b]))


def laval_fixed(k_eta=1.0e4, k_zeta=0.7e4, m=2.0, c=3.0, s=1, eps=1e-4):
    km, kd = (k_eta + k_zeta) / 2, (k_eta - k_zeta) / 2
    K1 = kd / 2 * np.array([[1, -1j * s], [-1j * s, -1]])
    K = PeriodicMatrix(2, {(0, 0): km * np.eye(2), (0, 1): K1, (0, -1): np.conj(K1)})
    ue = m * eps
    fu = np.array([ue / 2, -1j * s * ue / 2])
    loads = {
        "unbalance": PeriodicForce(2, {(2, 1): fu, (2, -1): np.conj(fu)}),
        "gravity": PeriodicForce(2, {(0, 0): np.array([0.0, -m * G])}),
    }
    return PeriodicSystem(
        "fixed",
        PeriodicMatrix.constant(m * np.eye(2)),
        PeriodicMatrix.constant(c * np.eye(2)),
        K,
        loads=loads,
        probes=_probes(2),
        rotation_sign=s,
    )


def laval_rotating(k_eta=1.0e4, k_zeta=0.7e4, m=2.0, c=3.0, s=1, eps=1e-4):
    """Same rotor in the rotating frame: gravity turns into orders +-1, unbalance into order 0."""
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    M = PeriodicMatrix.constant(m * np.eye(2))
    C = PeriodicMatrix(2, {(0, 0): c * np.eye(2), (1, 0): 2 * m * s * J})
    K = PeriodicMatrix(
        2, {(0, 0): np.diag([k_eta, k_zeta]), (2, 0): -m * np.eye(2), (1, 0): c * s * J}
    )
    # R^T [0, -m g]: eta = -m g sin(s W t), zeta = -m g cos(s W t)
    g1 = -m * G * np.array([1 / (2j) * s, 0.5])
    loads = {
        "unbalance": PeriodicForce(2, {(2, 0): np.array([m * eps, 0.0])}),
        "gravity": PeriodicForce(2, {(0, 1): g1, (0, -1): np.conj(g1)}),
    }
    return PeriodicSystem("rotating", M, C, K, loads=loads, probes=_probes(2), rotation_sign=s)


def laval4():
    """Non-circular shaft between a disk and a bearing node on anisotropic springs (fixed frame)."""
    m, mb, km, kd = 2.0, 0.05, 0.85e4, 0.15e4
    P = np.array([[1, 0, -1, 0], [0, 1, 0, -1]])
    K1 = P.T @ (kd / 2 * np.array([[1, -1j], [-1j, -1]])) @ P
    K0 = km * P.T @ P + np.diag([0, 0, 2e4, 5e4])
    K = PeriodicMatrix(4, {(0, 0): K0, (0, 1): K1, (0, -1): np.conj(K1)})
    ue = 1e-4 * m
    fu = np.array([ue / 2, -1j * ue / 2, 0, 0])
    loads = {
        "unbalance": PeriodicForce(4, {(2, 1): fu, (2, -1): np.conj(fu)}),
        "gravity": PeriodicForce(4, {(0, 0): np.array([0, -G * m, 0, -G * mb])}),
    }
    return PeriodicSystem(
        "fixed",
        PeriodicMatrix.constant(np.diag([m, m, mb, mb])),
        PeriodicMatrix.constant(np.diag([2.0, 2.0, 0.5, 0.5])),
        K,
        loads=loads,
        probes=_probes(4),
    )


def harmonic_balance(system, omega, load, U=12):
    """Independent reference: truncated harmonic balance of the fixed-frame periodic ODE.

    Order r:  sum_k [K_k - ((r-2k) W)^2 M_k + j (r-2k) W C_k] Q_{r-2k} = F_r.
    """
    Mh, Ch, Kh = system.matrices(omega)
    F = system.loads[load].harmonics(omega)
    base = min(abs(n) for n in F) % 2
    orders = [base + 2 * u for u in range(-U, U + 1)]
    n = system.ndof
    idx = {r: i for i, r in enumerate(orders)}
    A = np.zeros((n * len(orders), n * len(orders)), dtype=complex)
    b = np.zeros(n * len(orders), dtype=complex)
    for r in orders:
        i = idx[r]
        b[i * n : (i + 1) * n] = F.get(r, 0)
        for k in set(Mh) | set(Ch) | set(Kh):
            src = r - 2 * k
            if src not in idx:
                continue
            j = idx[src]
            blk = Kh.get(k, 0) - (src * omega) ** 2 * Mh.get(k, 0) + 1j * src * omega * Ch.get(k, 0)
            A[i * n : (i + 1) * n, j * n : (j + 1) * n] += blk
    Q = np.linalg.solve(A, b)
    return {r: Q[idx[r] * n : (idx[r] + 1) * n] for r in orders}


def test_constant_system_matches_closed_form():
    # circular shaft: q = (K - W^2 M + j W C)^-1 F exactly; 1e-10 = round-off of the shooting solve
    system = laval_fixed(k_eta=0.85e4, k_zeta=0.85e4)
    omega = 50.0
    r = response_timeint(system, omega, load="unbalance")
    Mh, Ch, Kh = system.matrices(omega)
    for n, f in system.loads["unbalance"].harmonics(omega).items():
        q = np.linalg.solve(Kh[0] - (n * omega) ** 2 * Mh[0] + 1j * n * omega * Ch[0], f)
        assert np.max(np.abs(r.dof_harmonics[n] - q)) < 1e-10 * np.max(np.abs(q))
    assert sorted(r.dof_harmonics) == [-1, 1]
    assert r.info["stable"]


@pytest.mark.parametrize("omega", [30.0, 50.0, 75.0])
@pytest.mark.parametrize("load", ["unbalance", "gravity"])
def test_periodic_response_matches_harmonic_balance(omega, load):
    # stable speeds of a 4-DOF periodic system: harmonic balance with U = 12 converges far
    # below 1e-9 here (harmonics fall by ~100x per order); require 1e-8 of the largest amplitude
    system = laval4()
    r = response_timeint(system, omega, load=load)
    ref = harmonic_balance(system, omega, load)
    scale = max(np.max(np.abs(v)) for v in ref.values())
    for m, q in r.dof_harmonics.items():
        assert np.max(np.abs(q - ref.get(m, 0))) < 1e-8 * scale, m
    parity = 1 if load == "unbalance" else 0
    assert all(abs(m) % 2 == parity for m in r.dof_harmonics)
    assert r.info["stable"]


def test_dop853_integrator_agrees_with_magnus():
    # two independent integrators of the same ODE (solve_ivp DOP853 rtol 1e-12 vs Magnus-6)
    system, omega = laval4(), 50.0
    a = response_timeint(system, omega, load="unbalance")
    b = response_timeint(
        system, omega, load="unbalance", integrator="DOP853", steps=256, rtol=1e-12
    )
    scale = np.max(np.abs(a.dof_harmonics[1]))
    for m in (1, 3, 5):
        assert np.max(np.abs(a.dof_harmonics[m] - b.dof_harmonics[m])) < 1e-8 * scale


@pytest.mark.parametrize("load", ["unbalance", "gravity", "both"])
@pytest.mark.parametrize("omega", [40.0, 80.0])
def test_fixed_and_rotating_frame_give_the_same_probe_orders(load, omega):
    # the same physical rotor integrated in two frames (periodic in the fixed frame, constant
    # in the rotating one) must give the same fixed-frame probe orders; 1e-8 relative
    fixed = response_timeint(laval_fixed(), omega, load=load)
    rot = response_timeint(laval_rotating(), omega, load=load)
    scale = max(abs(v) for p in fixed.probe_orders.values() for v in p.values())
    for probe, orders in fixed.probe_orders.items():
        for m, x in orders.items():
            assert abs(x - rot.probe_orders[probe].get(m, 0)) < 1e-8 * scale, (probe, m)


def test_gravity_static_sag_and_unstable_flag():
    # at low speed the gravity 0X offset tends to the static sag -m g / k_mean-ish; exact
    # static limit for this shaft: solve K0 q = F0 is not exact (periodic K), so compare the
    # constant-shaft case: circular shaft gives exactly -m g / k
    circ = laval_fixed(k_eta=0.85e4, k_zeta=0.85e4)
    r = response_timeint(circ, 10.0, load="gravity")
    assert r.probe_orders["disk_z"][0].real == pytest.approx(-2.0 * G / 0.85e4, rel=1e-10)
    # inside the unstable range sqrt(k_zeta/m) < W < sqrt(k_eta/m) of the undamped shaft the
    # periodic solution still exists but is not the physical one: flagged
    r = response_timeint(laval_fixed(c=0.0), 65.0, load="unbalance")
    assert not r.info["stable"]


def test_bad_load_names_the_available_loads():
    with pytest.raises(SolverError, match="available"):
        response_timeint(laval4(), 50.0, load="thermal")
    with pytest.raises(SolverError, match="positive speed"):
        response_timeint(laval4(), 0.0, load="gravity")
