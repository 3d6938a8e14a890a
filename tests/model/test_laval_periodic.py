"""Periodic Laval model (non-circular shaft on anisotropic bearings), thesis §3.1.4 / App. D."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorlab.model.laval_periodic import (
    LavalParameters,
    fourier_stiffness,
    laval_parameters,
    laval_periodic_system,
    linearized_stiffness,
    stiffness_at_angle,
)

E, L = 2.1e11, 0.446
K_ETA = 48 * E * 1.9576e-10 / L**3  # Table F.1 (stiff direction, omega_0 = 102.31 rad/s)
K_ZETA = 48 * E * 1.4082e-10 / L**3
F1 = LavalParameters(
    mass_kg=2.125,
    k_eta_s=K_ETA,
    k_zeta_s=K_ZETA,
    k_yb=11.52e3,
    k_zb=93.3e6,
    unbalance_kg_m=2.125e-3,
    unbalance_phase_deg=30.0,
    gravity_m_s2=(0.0, 9.81),
)


def _rot(phi: float) -> np.ndarray:
    return np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])


def test_table_f3_frequencies_from_table_f1():
    # k = 48 E I / L^3 with Table F.1 gives Table F.3's 102.31 / 86.77 rad/s (printed to 0.01)
    assert math.sqrt(K_ETA / 2.125) == pytest.approx(102.31, abs=0.005)
    assert math.sqrt(K_ZETA / 2.125) == pytest.approx(86.77, abs=0.005)


def test_exact_fixed_frame_matches_thesis_closed_form_3_17():
    # eq. (3.17) in the thesis' own convention alpha = Omega t - beta = -phi (its rotation is
    # negative about x); an independent transcription of the printed closed form. Exact
    # algebra on both sides: tolerance 1e-12 relative (rounding only).
    kyb, kzb = F1.k_yb, F1.k_zb
    k0s, dks = 0.5 * (K_ETA + K_ZETA), 0.5 * (K_ETA - K_ZETA)
    for phi in np.linspace(0, np.pi, 7):
        a2 = -2 * phi
        Kd = (
            k0s**2
            + 2 * (kyb + kzb) * k0s
            - dks**2
            + 4 * kyb * kzb
            - 2 * (kyb - kzb) * dks * math.cos(a2)
        )
        K11 = 2 * kyb * (2 * kzb * k0s + k0s**2 - dks**2 + 2 * kzb * dks * math.cos(a2))
        K12 = -4 * kyb * kzb * dks * math.sin(a2)
        K22 = 2 * kzb * (2 * kyb * k0s + k0s**2 - dks**2 - 2 * kyb * dks * math.cos(a2))
        ref = np.array([[K11, K12], [K12, K22]]) / Kd
        got = stiffness_at_angle(F1, np.array([phi]), frame="fixed")[0]
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_fourier_series_reconstructs_exact_matrix_both_frames():
    # the truncated series must reproduce the exact matrix to the promised 1e-12 relative
    rng = np.random.default_rng(1)
    omega = 50.0
    for frame in ("fixed", "rotating"):
        sysm = laval_periodic_system(F1, frame=frame)
        for t in rng.uniform(0, 1, 5):
            phi = omega * t  # rotation_sign = +1
            exact = stiffness_at_angle(F1, np.array([phi]), frame=frame)[0]
            K = sysm.K.evaluate(omega, t)
            if frame == "rotating":
                K = K + 2.125 * omega**2 * np.eye(2)  # remove the centrifugal term -m Omega^2
            assert np.max(np.abs(K - exact)) <= 1e-12 * np.max(np.abs(exact))


def test_rotating_and_fixed_stiffness_are_the_same_spring():
    # K_fixed(t) = R(phi) k_rot(t) R(phi)^T: the same series spring seen in two frames
    for phi in np.linspace(0.1, 3.0, 5):
        kf = stiffness_at_angle(F1, np.array([phi]), frame="fixed")[0]
        kr = stiffness_at_angle(F1, np.array([phi]), frame="rotating")[0]
        R = _rot(phi)
        np.testing.assert_allclose(R @ kr @ R.T, kf, rtol=1e-12, atol=1e-9)


def test_linearized_error_scales_as_appendix_d_says():
    # (d9) drops terms of relative order k0s / k_b in the harmonic part (so 10x stiffer
    # bearings -> 10x smaller error; accepted 9..11) and its mean part is exact up to
    # O(mu^2) (halving mu -> 4x smaller; accepted 3.5..4.5).
    def errs(kb: float, mu: float) -> tuple[float, float]:
        k0 = 1e4
        p = LavalParameters(
            mass_kg=1.0, k_eta_s=k0 * (1 + mu), k_zeta_s=k0 * (1 - mu), k_yb=kb, k_zb=1.6 * kb
        )
        ex = fourier_stiffness(p, frame="fixed")
        li = linearized_stiffness(p, frame="fixed")
        e1 = np.max(np.abs(ex[1] - li[1])) / np.max(np.abs(ex[1]))
        e0 = np.max(np.abs(ex[0] - li[0])) / np.max(np.abs(ex[0]))
        return e1, e0

    a1, a0 = errs(1e6, 0.1)
    b1, _ = errs(1e7, 0.1)
    _, c0 = errs(1e6, 0.05)
    assert 9.0 < a1 / b1 < 11.0
    assert 3.5 < a0 / c0 < 4.5
    assert a1 < 0.011  # k0s / k_b = 0.01


def test_rigid_bearings_give_pure_shaft_matrices():
    # k_b -> inf: fixed frame is eq. (3.14) (exactly one harmonic), rotating frame constant
    p = LavalParameters(mass_kg=2.125, k_eta_s=K_ETA, k_zeta_s=K_ZETA, k_yb=math.inf, k_zb=math.inf)
    fx = laval_periodic_system(p, frame="fixed")
    assert fx.max_harmonic == 1
    dks = 0.5 * (K_ETA - K_ZETA)
    np.testing.assert_allclose(
        fx.K.terms[(0, 1)], 0.5 * dks * np.array([[1, -1j], [-1j, -1]]), rtol=1e-12
    )
    rot = laval_periodic_system(p, frame="rotating")
    assert not rot.is_periodic
    np.testing.assert_allclose(rot.K.terms[(0, 0)], np.diag([K_ETA, K_ZETA]), rtol=1e-12)


def test_loads_are_the_physical_forces():
    omega, t = 70.0, 0.0123
    for s in (1, -1):
        p = LavalParameters(**{**F1.__dict__, "rotation_sign": s})
        fx = laval_periodic_system(p, frame="fixed")
        rt = laval_periodic_system(p, frame="rotating")
        phi = s * omega * t
        d = math.radians(30.0)
        fu = 2.125e-3 * omega**2 * np.array([math.cos(phi + d), math.sin(phi + d)])
        np.testing.assert_allclose(fx.loads["unbalance"].evaluate(omega, t), fu, rtol=1e-12)
        R = _rot(phi)
        np.testing.assert_allclose(rt.loads["unbalance"].evaluate(omega, t), R.T @ fu, rtol=1e-12)
        g = 2.125 * np.array([0.0, 9.81])
        np.testing.assert_allclose(fx.loads["gravity"].evaluate(omega, t), g, rtol=1e-12)
        np.testing.assert_allclose(
            rt.loads["gravity"].evaluate(omega, t), R.T @ g, rtol=1e-12, atol=1e-12
        )


def test_parameters_from_object_and_errors():
    class R:
        mass_kg = 2.0
        k_eta_s = 1e4
        k_zeta_s = 9e3
        k_yb = None
        gravity = 9.81
        gravity_direction_deg = 90.0

    p = laval_parameters(R())
    assert math.isinf(p.k_yb) and math.isinf(p.k_zb)
    assert p.gravity_m_s2 == pytest.approx((0.0, 9.81), abs=1e-12)
    with pytest.raises(ValueError, match="k_eta_s"):
        laval_parameters({"mass_kg": 1.0})
    with pytest.raises(ValueError, match="frame"):
        laval_periodic_system(F1, frame="lab")
    with pytest.raises(ValueError, match="stiffness"):
        laval_periodic_system(F1, stiffness="approx")


def test_model_file_laval2dof_aniso_assembles_through_this_module():
    # LavalRotor (rotorlab.model.laval) delegates the periodic case here; the shipped F.1 model file must give
    # the same matrices as the parameters typed from Appendix F.1 (1e-12 relative) and keep
    # its probes and loads.
    from pathlib import Path

    from rotorlab.model import load_model

    path = Path(__file__).resolve().parents[2] / "analysis" / "models" / "laval2dof_aniso.toml"
    rotor = load_model(path)
    for stiffness in ("exact", "linearized"):
        a = rotor.assemble(frame="fixed", stiffness=stiffness)
        b = laval_periodic_system(F1, frame="fixed", stiffness=stiffness)
        assert set(a.K.terms) == set(b.K.terms)
        for key, v in b.K.terms.items():
            np.testing.assert_allclose(
                a.K.terms[key], v, rtol=1e-12, atol=1e-12 * np.abs(b.K.terms[(0, 0)]).max()
            )
    assert [p.name for p in a.probes] == ["disk_y", "disk_z"]
    assert set(a.loads) == {"unbalance", "gravity"}
    W = 40.0
    np.testing.assert_allclose(a.loads["gravity"].evaluate(W, 0.0), [0.0, 2.125 * 9.81], atol=1e-12)
    fu = a.loads["unbalance"].evaluate(W, 0.0)
    np.testing.assert_allclose(
        fu, [2.125e-3 * W**2, 0.0], atol=1e-12
    )  # phase 0 along eta = y at t = 0
