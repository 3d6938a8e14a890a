"""Fixed- and rotating-frame systems describe the same motion (thesis App. B).

Independent check: evaluate both assembled systems at time t, transform the rotating
equation with q_rot = T(t)^T q_fixed including the T' and T'' terms (built here from
cos/sin directly, not from the library's projector algebra) and compare.
"""

import numpy as np
import pytest

from rotorlab.model.laval import LavalProbe, LavalRotor
from rotorlab.model.rotor import Bearing, Disk, Material, Probe, Rotor, ShaftSection
from rotorlab.model.sections import circle, rectangle


def _tn(n, phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.kron(np.eye(n // 2), np.array([[c, -s], [s, c]]))


def _general_rotor(sign, theory):
    steel = Material("steel", 2.1e11, 7850.0, 8.1e10)
    rect = rectangle(width=0.045, height=0.035, nu=0.3)
    sections = (
        ShaftSection(0.3, 2, rect, steel, 0.0),
        ShaftSection(0.3, 3, rect, steel, 35.0),
        ShaftSection(0.2, 2, circle(diameter=0.04, nu=0.3), steel, 0.0),
    )
    disks = (
        Disk(0.3, 12.0, 0.3, 0.17, 0.21, beta_deg=20.0, unbalance=1e-3, unbalance_phase_deg=40.0),
        Disk(0.6, 5.0, 0.05, 0.03, 0.03),
    )
    bearings = (
        Bearing(
            0.0,
            k=np.array([[2.5e7, -3.0e6], [4.8e6, 1.8e7]]),
            d=np.array([[600.0, 220.0], [220.0, 780.0]]),
        ),
        Bearing(0.8, rigid=True),
    )
    probes = (Probe("p1", 0.45, 30.0), Probe("p2", 0.3, 90.0))
    return Rotor(
        sections,
        disks,
        bearings,
        probes,
        beam_theory=theory,
        rotation_sign=sign,
        gravity=9.81,
        gravity_direction_deg=80.0,
    )


@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("theory", ["euler-bernoulli", "timoshenko"])
def test_fixed_equals_transformed_rotating(sign, theory):
    rotor = _general_rotor(sign, theory)
    fx, rt = rotor.assemble("fixed"), rotor.assemble("rotating")
    assert fx.is_periodic and rt.is_periodic and fx.max_harmonic == 1
    n = fx.ndof
    om = 137.0
    for t in (0.0, 0.0031, 0.0177, 0.041):
        phi = sign * om * t
        T = _tn(n, phi)
        dT = sign * om * _tn(n, phi + np.pi / 2)  # d/dt T(phi)
        ddT = -(om**2) * T
        Mr, Cr, Kr = (rt.M.evaluate(om, t), rt.C.evaluate(om, t), rt.K.evaluate(om, t))
        # rotating eq. with q_r = T^T q_f, premultiplied by T
        M_expect = T @ Mr @ T.T
        C_expect = T @ (2 * Mr @ dT.T + Cr @ T.T)
        K_expect = T @ (Mr @ ddT.T + Cr @ dT.T + Kr @ T.T)
        for got, want in (
            (fx.M.evaluate(om, t), M_expect),
            (fx.C.evaluate(om, t), C_expect),
            (fx.K.evaluate(om, t), K_expect),
        ):
            # both sides are exact algebra: agreement to round-off (1e-10 of the matrix scale)
            assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))
        for name in ("unbalance", "gravity"):
            ff, fr = fx.loads[name].evaluate(om, t), rt.loads[name].evaluate(om, t)
            np.testing.assert_allclose(ff, T @ fr, atol=1e-10 * np.max(np.abs(ff)))
        # probes read the same displacement: r_f(t) q_f == r_r(t) T^T q_f
        q = np.random.default_rng(3).normal(size=n)
        for pf, pr in zip(fx.probes, rt.probes, strict=True):
            sf = fx.probe_signal_rows(pf, om, t) @ q
            sr = rt.probe_signal_rows(pr, om, t) @ (T.T @ q)
            if theory == "euler-bernoulli" or pf.axial_position_m == 0.3:
                assert sf == pytest.approx(sr, rel=1e-10, abs=1e-14)


def test_auto_frame_choice():
    r = _general_rotor(1, "euler-bernoulli")
    assert r.auto_frame() == "fixed" and r.assemble().is_periodic
    iso = Rotor(
        r.sections,
        r.disks,
        (Bearing(0.0, k=np.array([[1e7, 2e5], [-2e5, 1e7]])), Bearing(0.8, rigid=True)),
    )
    s = iso.assemble()
    assert s.frame == "rotating" and not s.is_periodic  # non-circular on isotropic bearings
    steel = r.sections[0].material
    circ = Rotor(
        (ShaftSection(0.8, 4, circle(diameter=0.04, nu=0.3), steel),),
        (Disk(0.4, 10.0, 0.1, 0.05, 0.05),),
        r.bearings,
    )
    s = circ.assemble()
    assert s.frame == "fixed" and not s.is_periodic  # circular rotor on anisotropic bearings
    assert circ.assemble("rotating").is_periodic  # ... is periodic when seen rotating


def test_rigid_bearing_eliminates_dofs():
    r = _general_rotor(1, "euler-bernoulli")
    s = r.assemble("fixed")
    assert s.ndof == 4 * len(r.node_x) - 2
    assert "node7:v" not in s.dof_labels and "node7:psi" in s.dof_labels
    # node 7 (rigid bearing) is left out of the mode-shape grid; all other nodes listed
    assert len(s.node_x) == len(r.node_x) - 1 and 0.8 not in s.node_x
    assert s.lateral_dofs.shape == (len(s.node_x), 2)
    assert [s.dof_labels[i] for i in s.lateral_dofs[3]] == ["node3:v", "node3:w"]


@pytest.mark.parametrize("sign", [1, -1])
def test_laval_frames_consistent(sign):
    lr = LavalRotor(
        mass=2.0,
        k_eta_s=2.2e4,
        k_zeta_s=1.6e4,
        d_ext_y=3.0,
        d_ext_z=7.0,
        unbalance=1e-3,
        unbalance_phase_deg=30.0,
        gravity=9.81,
        rotation_sign=sign,
        probes=(LavalProbe("z", 90.0),),
    )
    fx, rt = lr.assemble("fixed"), lr.assemble("rotating")
    om = 50.0
    for t in (0.0, 0.013, 0.05):
        phi = sign * om * t
        T = _tn(2, phi)
        dT = sign * om * _tn(2, phi + np.pi / 2)
        Mr, Cr, Kr = (rt.M.evaluate(om, t), rt.C.evaluate(om, t), rt.K.evaluate(om, t))
        np.testing.assert_allclose(fx.C.evaluate(om, t), T @ (2 * Mr @ dT.T + Cr @ T.T), atol=1e-10)
        np.testing.assert_allclose(
            fx.K.evaluate(om, t),
            T @ (-(om**2) * Mr @ T.T + Cr @ dT.T + Kr @ T.T),
            rtol=1e-12,
            atol=1e-8,
        )
        for load in ("unbalance", "gravity"):
            np.testing.assert_allclose(
                fx.loads[load].evaluate(om, t), T @ rt.loads[load].evaluate(om, t), atol=1e-12
            )


def test_circular_shaft_without_disk_has_no_roundoff_harmonics():
    # exact cancellations (Coriolis vs transformed inertia) must not leave round-off terms
    # that would make a circular rotor look periodic in the fixed frame
    steel = Material("steel", 2.1e11, 7850.0, 8.1e10)
    for theory in ("euler-bernoulli", "rayleigh", "timoshenko"):
        r = Rotor(
            (ShaftSection(1.0, 5, circle(diameter=0.04, nu=0.3), steel),),
            bearings=(Bearing(0.0, rigid=True), Bearing(1.0, k=np.diag([1e6, 3e6]))),
            beam_theory=theory,
        )
        s = r.assemble("fixed")
        assert not s.is_periodic
        if theory == "euler-bernoulli":
            assert not s.C.terms  # no gyroscopic, no damping
