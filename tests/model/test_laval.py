"""2-DOF Laval model vs the FE model with a (nearly) massless shaft: independent cross-check.

A central disk on a symmetric Euler-Bernoulli shaft: translation and tilt decouple, the
cubic elements reproduce the static stiffness 48EI/L^3 exactly, and the bearings are in
series with the shaft. With the shaft density reduced 1e7-fold the lowest FE eigenvalues
must equal the 2-DOF ones to ~1e-6 relative (the residual shaft mass).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eig

from rotorlab.model import load_model
from rotorlab.model.laval import LavalRotor, shaft_on_bearings_stiffness
from rotorlab.model.rotor import Bearing, Disk

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def _eig(system, omega):
    M, C, K = (
        system.M.harmonics(omega)[0],
        system.C.harmonics(omega)[0],
        system.K.harmonics(omega)[0],
    )
    n = M.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    b = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam = eig(a, b, right=False)
    return lam[np.isfinite(lam)]


def _massless_fe(bearings):
    fe = load_model(MODELS / "laval_rigid.toml")
    sec = fe.sections[0]
    light = dataclasses.replace(
        sec, material=dataclasses.replace(sec.material, rho=sec.material.rho * 1e-7)
    )
    disk = fe.disks[0]
    # 2-DOF mass and no tilt inertia coupling needed (decoupled by symmetry); keep J for a regular M
    disk = Disk(disk.position, 2.125, disk.J_p, disk.J_eta, disk.J_zeta)
    return dataclasses.replace(fe, sections=(light,), disks=(disk,), bearings=bearings)


def _closest(lam_fe, lam_ref):
    return np.array([lam_fe[np.argmin(np.abs(lam_fe - x))] for x in lam_ref])


@pytest.mark.parametrize("rpm", [300.0, 900.0, 1300.0])
def test_rigid_bearings_rotating_frame(rpm):
    lav = load_model(MODELS / "laval2dof_rigid.toml")
    fe = _massless_fe((Bearing(0.0, rigid=True), Bearing(0.446, rigid=True)))
    om = rpm * np.pi / 30
    ref = _eig(lav.assemble("rotating"), om)
    got = _closest(_eig(fe.assemble("rotating"), om), ref)
    # 1e-5 relative to the natural frequency scale: residual shaft mass ~1e-7 of the disk's
    np.testing.assert_allclose(got, ref, atol=1e-5 * 100.0)
    if rpm == 900.0:
        assert ref.real.max() > 1.0  # inside the unstable range of eq. 4.7 (829-976 rpm)


def test_isotropic_elastic_bearings_series_stiffness():
    kb = 5000.0
    lav = LavalRotor(
        mass=2.125,
        k_eta_s=load_model(MODELS / "laval2dof_rigid.toml").k_eta_s,
        k_zeta_s=load_model(MODELS / "laval2dof_rigid.toml").k_zeta_s,
        k_yb=kb,
        k_zb=kb,
    )
    assert lav.auto_frame() == "rotating"
    fe = _massless_fe((Bearing(0.0, k=kb * np.eye(2)), Bearing(0.446, k=kb * np.eye(2))))
    assert fe.auto_frame() == "rotating"
    om = 60.0
    ref = _eig(lav.assemble(), om)
    got = _closest(_eig(fe.assemble(), om), ref)
    np.testing.assert_allclose(got, ref, atol=1e-5 * 100.0)


def test_circular_shaft_anisotropic_bearings_fixed_frame():
    ks = 2.0e4
    lav = LavalRotor(
        mass=2.125, k_eta_s=ks, k_zeta_s=ks, k_yb=11520.0, k_zb=9.33e7, d_ext_y=2.0, d_ext_z=2.0
    )
    assert lav.auto_frame() == "fixed" and not lav.assemble().is_periodic
    k = lav.assemble().K.harmonics(0.0)[0]
    # eq. 3.10: 2 k_b k_s / (2 k_b + k_s) per direction
    np.testing.assert_allclose(
        np.diag(k),
        [shaft_on_bearings_stiffness(11520.0, ks), shaft_on_bearings_stiffness(9.33e7, ks)],
        rtol=1e-14,
    )
    # the same rotor seen rotating is periodic (eq. 3.12)
    assert lav.assemble("rotating").max_harmonic == 1


def test_internal_damping_needs_rigid_bearings():
    with pytest.raises(ValueError, match="rigid bearings only"):
        LavalRotor(mass=1.0, k_eta_s=1.0, k_zeta_s=1.0, k_yb=1.0, k_zb=1.0, d_int=0.1)


def test_internal_damping_destabilises_above_critical():
    # classic result (thesis 3.3 / Gasch): rotating damping destabilises a circular rotor
    # above its critical speed, external damping stabilises it. omega_0 = 100 rad/s.
    lav = LavalRotor(mass=1.0, k_eta_s=1e4, k_zeta_s=1e4, d_int=2.0, d_ext_y=1.0, d_ext_z=1.0)
    s = lav.assemble("fixed")
    # onset for d_i, d_e: Omega = omega_0 (1 + d_e / d_i) = 150 rad/s
    assert _eig(s, 140.0).real.max() < 0 < _eig(s, 160.0).real.max()


def _static_part(pm, phi):
    """p = 0 part of a PeriodicMatrix at shaft angle phi = s Omega t."""
    out = np.zeros((pm.n, pm.n), dtype=complex)
    for (p, k), a in pm.terms.items():
        if p == 0:
            out += a * np.exp(2j * k * phi)
    return out.real


@pytest.mark.parametrize("frame", ["fixed", "rotating"])
def test_fe_condensed_stiffness_equals_periodic_series_stiffness(frame):
    # Non-circular shaft on anisotropic bearings: the FE model (periodic via the exact frame
    # change of each element) condensed to the disk translations must equal the Laval
    # model's exact series stiffness ((2 K_b)^-1 + K_s(phi)^-1)^-1 (laval_periodic, eq. 3.16-3.21)
    # at every shaft angle. Both exact: agreement to 1e-9 relative.
    fe = load_model(MODELS / "laval_aniso.toml")
    sec, L = fe.sections[0].section, fe.length
    # same shaft as the FE file (Table F.1 rounds I to 5 digits: use the exact section)
    lav = dataclasses.replace(
        load_model(MODELS / "laval2dof_aniso.toml"),
        k_eta_s=48 * 2.1e11 * sec.I_zeta / L**3,
        k_zeta_s=48 * 2.1e11 * sec.I_eta / L**3,
    )
    s_fe = fe.assemble(frame)
    s_lav = lav.assemble(frame)
    assert s_lav.K.max_harmonic > 1  # the exact series stiffness has many harmonics
    d = [s_fe.dof_labels.index("node3:v"), s_fe.dof_labels.index("node3:w")]
    o = [i for i in range(s_fe.ndof) if i not in d]
    for phi in (0.0, 0.4, 1.1, 2.5):
        k = _static_part(s_fe.K, phi)
        cond = k[np.ix_(d, d)] - k[np.ix_(d, o)] @ np.linalg.solve(k[np.ix_(o, o)], k[np.ix_(o, d)])
        ref = _static_part(s_lav.K, phi)
        np.testing.assert_allclose(cond, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
