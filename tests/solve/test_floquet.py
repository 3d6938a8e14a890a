"""Floquet theory on hand-built periodic systems: closed forms and independent checks."""

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicMatrix, PeriodicSystem
from rotorlab.solve.floquet import eigen_floquet, first_order, match_error, monodromy


def mathieu(w0=1.0, eps=0.1, zeta=0.0):
    """q'' + 2 zeta w0 q' + w0^2 (1 + eps cos(2 Omega t)) q = 0."""
    k = w0**2
    K = PeriodicMatrix(
        1,
        {
            (0, 0): np.array([[k]]),
            (0, 1): np.array([[k * eps / 2]]),
            (0, -1): np.array([[k * eps / 2]]),
        },
    )
    C = PeriodicMatrix.constant(np.array([[2 * zeta * w0]]))
    return PeriodicSystem("fixed", PeriodicMatrix.constant(np.eye(1)), C, K)


def laval_fixed(k_eta=1.0e4, k_zeta=0.7e4, m=2.0, c=3.0, s=1):
    """Non-circular Laval shaft on rigid bearings, fixed frame: K(t) = R(s W t) diag(k) R^T."""
    km, kd = (k_eta + k_zeta) / 2, (k_eta - k_zeta) / 2
    K1 = kd / 2 * np.array([[1, -1j * s], [-1j * s, -1]])
    K = PeriodicMatrix(2, {(0, 0): km * np.eye(2), (0, 1): K1, (0, -1): np.conj(K1)})
    return PeriodicSystem(
        "fixed",
        PeriodicMatrix.constant(m * np.eye(2)),
        PeriodicMatrix.constant(c * np.eye(2)),
        K,
        rotation_sign=s,
    )


def laval_rotating(k_eta=1.0e4, k_zeta=0.7e4, m=2.0, c=3.0, s=1):
    """The same rotor in the rotating frame (constant coefficients, Coriolis/centrifugal)."""
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    M = PeriodicMatrix.constant(m * np.eye(2))
    C = PeriodicMatrix(2, {(0, 0): c * np.eye(2), (1, 0): 2 * m * s * J})
    K = PeriodicMatrix(
        2, {(0, 0): np.diag([k_eta, k_zeta]), (2, 0): -m * np.eye(2), (1, 0): c * s * J}
    )
    return PeriodicSystem("rotating", M, C, K, rotation_sign=s)


def laval4(m=2.0, mb=0.05):
    """Non-circular shaft between a disk and a bearing node on anisotropic springs (fixed frame)."""
    km, kd = 0.85e4, 0.15e4
    P = np.array([[1, 0, -1, 0], [0, 1, 0, -1]])
    K1 = P.T @ (kd / 2 * np.array([[1, -1j], [-1j, -1]])) @ P
    K0 = km * P.T @ P + np.diag([0, 0, 2e4, 5e4])
    K = PeriodicMatrix(4, {(0, 0): K0, (0, 1): K1, (0, -1): np.conj(K1)})
    return PeriodicSystem(
        "fixed",
        PeriodicMatrix.constant(np.diag([m, m, mb, mb])),
        PeriodicMatrix.constant(np.diag([2.0, 2.0, 0.5, 0.5])),
        K,
    )


def ivp_monodromy(system, omega):
    fo = first_order(system, omega)
    n2 = 2 * system.ndof
    sol = solve_ivp(
        lambda t, y: (fo.matrix(t) @ y.reshape(n2, n2)).ravel(),
        (0, math.pi / omega),
        np.eye(n2).ravel(),
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
    )
    return sol.y[:, -1].reshape(n2, n2)


@pytest.mark.parametrize(
    ("system", "omega"), [(mathieu(eps=0.3, zeta=0.01), 1.0), (laval4(), 60.0), (laval4(), 75.0)]
)
def test_monodromy_matches_independent_dop853(system, omega):
    # DOP853 at rtol=atol=1e-13 is an independent integrator; multipliers of these
    # well-conditioned 2..8-state problems agree to ~1e-11, so 1e-9 leaves margin
    rho = np.linalg.eigvals(monodromy(system, omega)[0])
    rho_ref = np.linalg.eigvals(ivp_monodromy(system, omega))
    assert match_error(rho, rho_ref) < 1e-9


def test_magnus_is_sixth_order():
    # error must drop by 2^6 = 64 per step doubling; >= 40 allows for the pre-asymptotic regime
    system, omega = laval4(), 60.0
    ref = np.linalg.eigvals(monodromy(system, omega, steps=1024)[0])
    errs = [
        match_error(np.linalg.eigvals(monodromy(system, omega, steps=n)[0]), ref)
        for n in (32, 64, 128)
    ]
    assert errs[0] / errs[1] > 40 and errs[1] / errs[2] > 40


def test_liouville_determinant():
    # Abel/Liouville: det Phi(T) = exp(int tr A dt) = exp(-tr(M^-1 C) T) exactly for constant M, C
    system, omega = laval4(), 60.0
    phi, _, info = monodromy(system, omega)
    exact = math.exp(
        -np.trace(np.linalg.solve(np.diag([2, 2, 0.05, 0.05]), np.diag([2, 2, 0.5, 0.5])))
        * math.pi
        / omega
    )
    assert np.linalg.det(phi) == pytest.approx(exact, rel=1e-10)
    assert info["converged"]


def test_undamped_mathieu_resonance_growth_closed_form():
    # first tongue at Omega = w0: sigma = eps w0 / 4 + O(eps^3) (two-timing; the eps^2 term
    # vanishes at exact resonance); a 0.05 eps^3 w0 band covers the O(eps^3) remainder
    for eps in (0.05, 0.1, 0.2):
        e = eigen_floquet(mathieu(eps=eps), 1.0)
        assert e.max_growth == pytest.approx(eps / 4, abs=0.05 * eps**3)
        assert not e.info["stable"]
        # Hamiltonian: multipliers are reciprocal (product 1) to integration accuracy
        assert np.prod(e.info["multipliers"]).real == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("omega", [0.6, 0.97, 1.0, 1.03, 1.8])
def test_damped_mathieu_equals_shifted_undamped(omega):
    # q = exp(-zeta w0 t) p maps the damped equation exactly onto an undamped Mathieu
    # equation with w0'^2 = w0^2 (1 - zeta^2), eps' = eps / (1 - zeta^2): the growth rates
    # differ by exactly -zeta w0 (1e-9: integration tolerance)
    w0, eps, zeta = 1.0, 0.2, 0.02
    damped = eigen_floquet(mathieu(w0, eps, zeta), omega).max_growth
    w0p = w0 * math.sqrt(1 - zeta**2)
    undamped = eigen_floquet(mathieu(w0p, eps / (1 - zeta**2), 0.0), omega).max_growth
    assert damped == pytest.approx(undamped - zeta * w0, abs=1e-9)


@pytest.mark.parametrize("omega", [20.0, 55.0, 66.0, 80.0, 300.0])
def test_fixed_frame_periodic_equals_rotating_frame_constant(omega):
    # the same rotor in two frames: Floquet on the periodic fixed-frame equations must give
    # the growth rate and the eigenvalues (mod j 2 Omega) of the constant rotating-frame
    # equations, whose exponents are plain eigenvalues (+ j Omega). Tolerance 1e-8 1/s is
    # the integration accuracy (multiplier tol 1e-10 over T = pi/Omega).
    fixed = eigen_floquet(laval_fixed(), omega)
    rot = eigen_floquet(laval_rotating(), omega)
    M, C, K = (laval_rotating().matrices(omega)[i][0] for i in range(3))
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam_rot = sla.eigvals(A) + 1j * omega
    assert fixed.max_growth == pytest.approx(rot.max_growth, abs=1e-8)
    assert rot.max_growth == pytest.approx(np.max(lam_rot.real), abs=1e-8)
    assert match_error(np.sort_complex(rot.eigenvalues), np.sort_complex(lam_rot)) < 1e-8 * omega
    # fixed-frame exponents are the rotating ones shifted by a multiple of j 2 Omega
    for lam in fixed.eigenvalues:
        d = lam - lam_rot
        k = np.round(d.imag / (2 * omega))
        assert np.min(np.abs(d - 2j * omega * k)) < 1e-8 * omega


def test_unstable_range_of_laval_shaft_matches_closed_form():
    # undamped non-circular Laval shaft: unstable between the two natural frequencies
    # sqrt(k_zeta/m) < Omega < sqrt(k_eta/m) (thesis eq. 4.10); a margin of 0.5 rad/s
    # inside/outside the closed-form edges must be stable/unstable
    lo, hi = math.sqrt(0.7e4 / 2), math.sqrt(1.0e4 / 2)
    for om, unstable in ((lo - 0.5, False), (lo + 0.5, True), (hi - 0.5, True), (hi + 0.5, False)):
        g = eigen_floquet(laval_fixed(c=0.0), om).max_growth
        assert (g > 1e-6) == unstable, (om, g)


def test_harmonic_branch_recovers_eigenvalues_beyond_principal_strip():
    # constant system at a low speed: the natural frequencies (~55 and ~1082 rad/s) lie far
    # outside the principal strip |Im| <= Omega = 5 rad/s; the harmonic-content rule must
    # give the true eigenvalues, the principal rule folds them
    system = PeriodicSystem(
        "fixed",
        PeriodicMatrix.constant(np.diag([2.0, 0.05])),
        PeriodicMatrix.constant(np.diag([1.0, 0.2])),
        PeriodicMatrix.constant(np.array([[6e3, -6e3], [-6e3, 6e4]])),
    )
    M, C, K = (m[0] for m in system.matrices(5.0))
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    exact = np.sort_complex(sla.eigvals(A))
    e = eigen_floquet(system, 5.0)
    assert match_error(np.sort_complex(e.eigenvalues), exact) < 1e-8 * np.max(np.abs(exact))
    p = eigen_floquet(system, 5.0, branch="principal")
    assert np.max(np.abs(p.eigenvalues.imag)) <= 5.0 + 1e-9
    # a hint selects the branch nearest to it
    h = eigen_floquet(system, 5.0, branch="principal", hint=exact + 0.3)
    assert match_error(np.sort_complex(h.eigenvalues), exact) < 1e-8 * np.max(np.abs(exact))


def test_zero_speed_and_bad_input():
    e = eigen_floquet(laval_fixed(), 0.0)
    assert np.allclose(
        np.sort(np.abs(e.eigenvalues.imag)), np.sort(np.sqrt([0.85e4 / 2] * 4)), rtol=0.2
    )
    with pytest.raises(SolverError, match="positive speed"):
        monodromy(laval_fixed(), -1.0)
    with pytest.raises(SolverError, match="branch"):
        eigen_floquet(laval_fixed(), 10.0, branch="nonsense")
