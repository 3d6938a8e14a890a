"""Sign-sensitive results: gravity direction, whirl direction vs rotation sense,
unbalance phase, probe interpolation between nodes."""

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eig

from rotorlab.model import load_model
from rotorlab.model.rotor import Bearing, Disk, Material, Probe, Rotor, ShaftSection
from rotorlab.model.sections import circle

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
STEEL = Material("steel", 2.1e11, 7850.0, 2.1e11 / 2.6)


@pytest.mark.parametrize(
    "direction, axis, sign", [(90.0, "w", 1.0), (270.0, "w", -1.0), (0.0, "v", 1.0)]
)
def test_static_sag_follows_gravity(direction, axis, sign):
    r = dataclasses.replace(
        load_model(MODELS / "laval_rigid.toml"), gravity_direction_deg=direction
    )
    s = r.assemble("fixed")
    q = np.linalg.solve(s.K.evaluate(0.0, 0.0), s.loads["gravity"].evaluate(0.0, 0.0))
    d = q[s.dof_labels.index(f"node3:{axis}")]
    other = q[s.dof_labels.index(f"node3:{'v' if axis == 'w' else 'w'}")]
    # Euler-Bernoulli cubic elements with consistent loads are nodally exact:
    # disk weight m g L^3 / (48 E I) + shaft weight 5 rho A g L^4 / (384 E I), 1e-10 relative
    sec, L, g = r.sections[0].section, 0.446, 9.81
    inertia = sec.I_eta if axis == "w" else sec.I_zeta  # at t = 0, eta = y and zeta = z
    exact = r.disks[0].mass * g * L**3 / (
        48 * 2.1e11 * inertia
    ) + 5 * 7850 * sec.area * g * L**4 / (384 * 2.1e11 * inertia)
    assert d == pytest.approx(sign * exact, rel=1e-10)
    assert abs(other) < 1e-12 * abs(d)


def _overhung(sign):
    sec = circle(diameter=0.03, nu=0.3)
    return Rotor(
        (ShaftSection(0.6, 8, sec, STEEL),),
        disks=(Disk(0.15, 8.0, 0.16, 0.09, 0.09),),
        bearings=(Bearing(0.0, rigid=True), Bearing(0.6, rigid=True)),
        beam_theory="rayleigh",
        rotation_sign=sign,
    )


@pytest.mark.parametrize("sign", [1, -1])
def test_forward_whirl_has_the_higher_frequency(sign):
    # Gyroscopic stiffening: the mode whirling with the rotation is the higher one of the
    # first pair. With Omega > 0 positive about +x (sign=+1) it whirls y -> z, i.e. the
    # eigenvector of lambda = j w (w > 0) has w_z = -j v_y: |v + j w| > |v - j w|.
    s = _overhung(sign).assemble("fixed")
    om = 600.0
    M, C, K = s.M.harmonics(om)[0], s.C.harmonics(om)[0], s.K.harmonics(om)[0]
    n = M.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    b = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam, vec = eig(a, b)
    pos = np.where(lam.imag > 1e-6)[0]
    pos = pos[np.argsort(lam.imag[pos])][:2]  # the first pair (backward, forward)
    iv, iw = s.dof_labels.index("node2:v"), s.dof_labels.index("node2:w")
    whirl = [
        np.sign(abs(vec[iv, k] + 1j * vec[iw, k]) - abs(vec[iv, k] - 1j * vec[iw, k])) for k in pos
    ]
    assert lam.imag[pos[1]] > lam.imag[pos[0]] * 1.01  # split by the gyroscopic effect
    assert whirl == [-sign, sign]


@pytest.mark.parametrize("sign", [1, -1])
def test_unbalance_force_direction(sign):
    r = dataclasses.replace(load_model(MODELS / "laval_rigid.toml"), rotation_sign=sign)
    s = r.assemble("fixed")
    om = 80.0
    iv, iw = s.dof_labels.index("node3:v"), s.dof_labels.index("node3:w")
    me = r.disks[0].unbalance
    f0 = s.loads["unbalance"].evaluate(om, 0.0)
    f1 = s.loads["unbalance"].evaluate(om, np.pi / (2 * om))  # a quarter turn later
    # phase 0: along +y (eta) at t = 0; then turns with the rotor, to +z for sign=+1
    np.testing.assert_allclose([f0[iv], f0[iw]], [me * om**2, 0.0], atol=1e-12)
    np.testing.assert_allclose([f1[iv], f1[iw]], [0.0, sign * me * om**2], atol=1e-12)
    # rotating frame: constant, along eta
    fr = r.assemble("rotating").loads["unbalance"]
    assert fr.orders == [0]
    np.testing.assert_allclose(fr.evaluate(om, 0.37)[[iv, iw]], [me * om**2, 0.0], atol=1e-12)


def test_probe_between_nodes_uses_shape_functions():
    # simply supported EB beam, central load: the deflection is cubic in each half, so the
    # Hermite interpolation at a probe between nodes is exact: P x (3L^2 - 4x^2) / (48 E I)
    sec = circle(diameter=0.05, nu=0.3)
    r = Rotor(
        (ShaftSection(1.0, 4, sec, STEEL),),
        bearings=(Bearing(0.0, rigid=True), Bearing(1.0, rigid=True)),
        probes=(Probe("p", 0.33, 90.0),),
    )
    s = r.assemble("fixed")
    f = np.zeros(s.ndof)
    f[s.dof_labels.index("node2:w")] = 1000.0
    q = np.linalg.solve(s.K.evaluate(0.0, 0.0), f)
    p = s.probes[0]
    x = 0.33
    exact = 1000.0 * x * (3 - 4 * x**2) / (48 * 2.1e11 * sec.I_eta)
    assert s.probe_signal_rows(p, 0.0, 0.0) @ q == pytest.approx(exact, rel=1e-10)
    assert p.row_a @ q == pytest.approx(0.0, abs=1e-18)


def test_fifty_element_assembly_is_fast():
    sec = circle(diameter=0.05, nu=0.3)
    r = Rotor(
        (ShaftSection(1.0, 50, sec, STEEL, 0.0),),
        disks=(Disk(0.5, 10.0, 0.1, 0.05, 0.06),),
        bearings=(Bearing(0.0, k=np.diag([1e7, 3e7])), Bearing(1.0, k=np.diag([1e7, 3e7]))),
        beam_theory="timoshenko",
        gravity=9.81,
    )
    best = min(_timed(r.assemble, "fixed") for _ in range(3))
    assert best < 0.1  # [s] required assembly time (measured ~0.02 s on a loaded 2-core machine)


def _timed(fn, *args):
    t = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t
