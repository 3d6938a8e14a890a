"""Laval closed forms (thesis ch. 3-4) against the thesis' printed numbers and
against independent evaluations of the same equations."""

import math

import numpy as np
import pytest

from rotorlab.model.laval_closed import LavalClosedForm, laval_system
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S

# Table F.1 / F.2: E, I_eta, I_zeta, L, disk mass (the closed forms use 2.125 kg)
F1 = dict(youngs_modulus=2.1e11, i_eta=1.4082e-10, i_zeta=1.9576e-10, length=0.446, mass=2.125)


@pytest.fixture
def laval():
    return LavalClosedForm.from_beam(**F1)


def test_table_f3_natural_frequencies(laval):
    # Table F.3 prints 2 decimals (rad/s) and 4 for mu: half a unit of the last digit.
    assert laval.omega_eta == pytest.approx(102.31, abs=0.005)
    assert laval.omega_zeta == pytest.approx(86.77, abs=0.005)
    assert laval.omega_av == pytest.approx(94.86, abs=0.005)
    assert laval.mu == pytest.approx(0.1632, abs=0.00005)


def test_unstable_range_and_gravity_resonance(laval):
    lo, hi = laval.unstable_range()
    # thesis: 828.6-977.0 rpm, 446.8 rpm (1 decimal printed: +-0.05 rpm)
    assert lo * RAD_S_TO_RPM == pytest.approx(828.6, abs=0.05)
    assert hi * RAD_S_TO_RPM == pytest.approx(977.0, abs=0.05)
    assert laval.gravity_resonance() * RAD_S_TO_RPM == pytest.approx(446.8, abs=0.05)
    # eq. 4.7: the undamped edges are the zero-speed natural frequencies
    assert (lo, hi) == pytest.approx((laval.omega_zeta, laval.omega_eta), rel=1e-12)
    assert laval.unbalance_resonances() == pytest.approx((lo, hi), rel=1e-12)


@pytest.mark.parametrize(
    ("rpm", "first", "second"),
    [
        # Table 7.1 "Analytical" column; rows labelled 600/1100 are the values at 590/1110 rpm
        (500, 41.21, 147.59),
        (590, 31.66, 156.94),
        (700, 19.68, 168.39),
        (800, 7.42, 178.82),
        (850, 0.0, 184.04),
        (900, 0.0, 189.27),
        (950, 0.0, 194.49),
        (1000, 6.56, 199.72),
        (1110, 20.20, 211.21),
    ],
)
def test_table_7_1_analytical(laval, rpm, first, second):
    f = laval.natural_frequencies_rotating(rpm * RPM_TO_RAD_S)
    # printed with 2 decimals; so 0.01 rad/s
    assert f == pytest.approx([first, second], abs=0.01)


def test_damped_polynomial_matches_matrix_eigenvalues():
    # eq. 4.18 is det of eq. 4.17: its roots must equal the eigenvalues of the
    # first-order form of eq. 4.16, computed independently with numpy.
    p = LavalClosedForm.from_beam(**F1, damping=3.0)
    for W in (0.0, 40.0, 90.0, 130.0):
        K = p._rot_stiffness(W)
        C = p._rot_damping(W)
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, -C]])
        ref = np.linalg.eigvals(A)
        ref = ref[np.lexsort((ref.real, ref.imag))]
        got = p.eigenvalues_rotating(W)
        # both are round-off accurate; 1e-8 relative covers np.roots on a quartic
        assert got == pytest.approx(ref, rel=1e-8, abs=1e-8)


def test_damped_unstable_range_is_where_constant_term_negative():
    p = LavalClosedForm.from_beam(**F1, damping=2.0)
    lo, hi = p.unstable_range()
    const = lambda W: p.characteristic_polynomial(W)[-1]  # noqa: E731
    # eq. 4.19: the constant term vanishes at the edges (relative to w^4) ...
    assert abs(const(lo)) < 1e-9 * p.omega_av**4
    assert abs(const(hi)) < 1e-9 * p.omega_av**4
    # ... and a real eigenvalue is positive inside, none outside
    assert max(p.eigenvalues_rotating(0.5 * (lo + hi)).real) > 0
    assert max(p.eigenvalues_rotating(0.99 * lo).real) < 0
    # damping narrows the range (fig. 4.9)
    lo0, hi0 = LavalClosedForm.from_beam(**F1).unstable_range()
    assert lo0 < lo < hi < hi0
    # enough damping removes it: (1 - 2D^2)^2 < 1 - mu^2
    D = math.sqrt((1 - math.sqrt(1 - p.mu**2)) / 2) * 1.01
    strong = LavalClosedForm.from_beam(**F1, damping=D * 2 * p.mass * p.omega_av)
    assert strong.unstable_range() is None


def test_gravity_response_closed_form_vs_damped_solution(laval):
    # eq. 4.14 (undamped closed form) against the 2x2 complex solve of eq. 4.13 form
    for W in (10.0, 30.0, 60.0):
        eta_hat, zeta_hat = laval.gravity_response_amplitudes_undamped(W)
        H, Z = laval.gravity_response_rotating(W)
        assert H == pytest.approx(-1j * eta_hat, rel=1e-12)
        assert Z == pytest.approx(zeta_hat, rel=1e-12)


def test_unbalance_response_eq_4_9(laval):
    W, eps, beta = 70.0, 1e-3, math.pi / 4
    v = laval.unbalance_response_rotating(W, eccentricity=eps, beta=beta)
    # eq. 4.9 written out
    assert v[0] == pytest.approx(
        eps * W**2 * math.sin(beta) / (laval.omega_eta**2 - W**2), rel=1e-12
    )
    assert v[1] == pytest.approx(
        eps * W**2 * math.cos(beta) / (laval.omega_zeta**2 - W**2), rel=1e-12
    )


def test_laval_system_reproduces_thesis_matrices(laval):
    # rotation_sign=-1 is the thesis' chapter-3 sense: Coriolis [[0, 2m W], [-2m W, 0]] (eq. 3.13)
    sys = laval_system(laval, rotation_sign=-1)
    W = 50.0
    M, C, K = (h[0] for h in sys.matrices(W))
    m = laval.mass
    assert np.allclose(C, [[0, 2 * m * W], [-2 * m * W, 0]])
    assert np.allclose(
        K, np.diag([m * laval.omega_eta**2 - m * W**2, m * laval.omega_zeta**2 - m * W**2])
    )
