"""response_constant: unbalance (eq. 6.68) and gravity (eq. 6.75) in the rotating
frame against the Laval closed forms, probe orders against direct time evaluation."""

import math

import numpy as np
import pytest

from rotorlab.errors import SolverError
from rotorlab.model.laval_closed import LavalClosedForm, laval_system
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.forced import response_constant

F1 = dict(youngs_modulus=2.1e11, i_eta=1.4082e-10, i_zeta=1.9576e-10, length=0.446, mass=2.125)
EPS, G = 1e-3, 9.81


def _probe_time_series(sys, resp, probe, W, t):
    rows = np.array([sys.probe_signal_rows(probe, W, ti) for ti in t])
    q = np.zeros((len(t), sys.ndof))
    for n, Q in resp.dof_harmonics.items():
        q += np.real(np.exp(1j * n * W * t)[:, None] * Q[None, :])
    return np.sum(rows * q, axis=1)


def _orders_by_dft(x, n_per_rev, max_order):
    X = np.fft.rfft(x) / len(x)
    return {m: (X[m].real if m == 0 else 2 * X[m]) for m in range(max_order + 1)}


@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("damping", [0.0, 3.0])
def test_unbalance_matches_eq_4_9_and_time_signal(s, damping):
    p = LavalClosedForm.from_beam(**F1, damping=damping)
    delta = 0.3  # unbalance direction from eta [rad]; the thesis' beta = pi/2 - delta
    sys = laval_system(p, eccentricity=EPS, unbalance_phase=delta, rotation_sign=s)
    for W in (40.0, 80.0, 95.0, 120.0):
        r = response_constant(sys, W, load="unbalance")
        ref = p.unbalance_response_rotating(W, eccentricity=EPS, beta=math.pi / 2 - delta)
        if s == 1:
            ref = np.linalg.solve(  # eq. 4.16 with the circulatory term of the opposite sense
                p._rot_stiffness(W) * np.array([[1, -1], [-1, 1]]),
                EPS * W**2 * np.array([math.cos(delta), math.sin(delta)]),
            )
        # a linear 2x2 solve against a closed form: round-off only, 1e-10 relative
        assert r.dof_harmonics[0].real == pytest.approx(ref, rel=1e-10)
        # fixed-frame 1X at the probes against a DFT of the probe signal built
        # from the frame relation (independent of probe_orders_from_harmonics)
        t = np.arange(64) * (2 * np.pi / W) / 64
        for probe in sys.probes:
            x = _probe_time_series(sys, r, probe, W, t)
            X = _orders_by_dft(x, 64, 3)
            assert r.probe_orders[probe.name][1] == pytest.approx(X[1], rel=1e-9)
            assert abs(X[0]) < 1e-12 and abs(X[2]) < 1e-12


@pytest.mark.parametrize("s", [1, -1])
def test_gravity_matches_eq_4_14_and_gives_0x_and_2x(s):
    p = LavalClosedForm.from_beam(**F1)
    sys = laval_system(p, g=G, rotation_sign=s)
    for W in (20.0, 40.0, 60.0):
        r = response_constant(sys, W, load="gravity")
        if s == -1:
            # thesis sense: eta = Re(H e^{jWt}) with H = -j eta_hat (eq. 4.12-4.14)
            eta_hat, zeta_hat = p.gravity_response_amplitudes_undamped(W, g=G)
            assert 2 * r.dof_harmonics[1] == pytest.approx([-1j * eta_hat, zeta_hat], rel=1e-10)
        t = np.arange(64) * (2 * np.pi / W) / 64
        for probe in sys.probes:
            X = _orders_by_dft(_probe_time_series(sys, r, probe, W, t), 64, 4)
            got = r.probe_orders[probe.name]
            assert set(got) == {0, 2}
            assert got[0] == pytest.approx(X[0], rel=1e-9, abs=1e-15)
            assert got[2] == pytest.approx(X[2], rel=1e-9, abs=1e-15)
            assert abs(X[1]) < 1e-12
    # the static sag seen by the vertical probe is downward along +z (gravity along +z): positive,
    # and at zero speed equals m g / k_zeta averaged with k_eta (the shaft turns: eq. 4.14 at W -> 0)
    r = response_constant(sys, 1e-3, load="gravity")
    k_eta, k_zeta = p.mass * p.omega_eta**2, p.mass * p.omega_zeta**2
    sag = r.probe_orders["disk_z"][0].real
    assert sag > 0
    # at W -> 0 the rotating solution averages the two compliances over a revolution
    assert sag == pytest.approx(0.5 * p.mass * G * (1 / k_eta + 1 / k_zeta), rel=1e-6)


def test_fixed_frame_circular_rotor_unbalance():
    # Circular rotor on anisotropic bearings in the fixed frame: unbalance is order +-1.
    m, ky, kz, W, eps = 2.0, 1.0e4, 3.0e4, 90.0, 1e-3
    f = m * eps * np.array([1.0, 1j]) / 2  # F_{-1}; F_{+1} = conj: m eps W^2 (cos Wt, sin Wt)
    load = PeriodicForce(2, {(2, 1): np.conj(f), (2, -1): f})
    sys = PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix.constant(m * np.eye(2)),
        C=PeriodicMatrix.zeros(2),
        K=PeriodicMatrix.constant(np.diag([ky, kz])),
        loads={"unbalance": load},
        probes=(
            ProbeMap("y", 0.0, 0.0, np.array([1.0, 0]), np.array([0, 1.0])),
            ProbeMap("z", 90.0, 0.0, np.array([1.0, 0]), np.array([0, 1.0])),
        ),
        lateral_dofs=np.array([[0, 1]]),
    )
    r = response_constant(sys, W, load="unbalance")
    # force y = m eps W^2 cos(Wt), z = m eps W^2 sin(Wt): single-DOF closed forms
    Fy = m * eps * W**2
    assert r.probe_orders["y"][1] == pytest.approx(Fy / (ky - m * W**2), rel=1e-12)
    assert r.probe_orders["z"][1] == pytest.approx(-1j * Fy / (kz - m * W**2), rel=1e-12)


def test_bad_load_names():
    sys = laval_system(LavalClosedForm.from_beam(**F1), eccentricity=EPS)
    with pytest.raises(SolverError, match="no 'gravity' load"):
        response_constant(sys, 10.0, load="gravity")
    with pytest.raises(SolverError, match="unknown load"):
        response_constant(sys, 10.0, load="wind")


def test_both_is_the_sum():
    sys = laval_system(LavalClosedForm.from_beam(**F1), eccentricity=EPS, g=G)
    a = response_constant(sys, 50.0, load="unbalance").probe_orders["disk_z"]
    b = response_constant(sys, 50.0, load="gravity").probe_orders["disk_z"]
    c = response_constant(sys, 50.0, load="both").probe_orders["disk_z"]
    for m in c:
        assert c[m] == pytest.approx(a.get(m, 0) + b.get(m, 0), rel=1e-12, abs=1e-18)
