"""eigen_constant: rotating-frame eigenvalues, the fixed-frame mapping, whirl labels."""

import numpy as np
import pytest

from rotorlab.errors import SolverError
from rotorlab.model.laval_closed import LavalClosedForm, laval_system
from rotorlab.model.system import PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.constant import eigen_constant
from rotorlab.units import RPM_TO_RAD_S

F1 = dict(youngs_modulus=2.1e11, i_eta=1.4082e-10, i_zeta=1.9576e-10, length=0.446, mass=2.125)


def _by_imag(x):
    x = np.asarray(x)
    return x[np.lexsort((np.round(x.real, 6), np.round(x.imag, 6)))]


def _fixed_isotropic(m, k, d, s):
    probes = (ProbeMap("disk_y", 0.0, 0.0, np.array([1.0, 0]), np.array([0, 1.0])),)
    return PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix.constant(m * np.eye(2)),
        C=PeriodicMatrix.constant(d * np.eye(2)),
        K=PeriodicMatrix.constant(k * np.eye(2)),
        probes=probes,
        lateral_dofs=np.array([[0, 1]]),
        rotation_sign=s,
    )


@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("damping", [0.0, 4.0])
def test_rotating_frame_eigenvalues_match_closed_form(s, damping):
    p = LavalClosedForm.from_beam(**F1, damping=damping)
    sys = laval_system(p, rotation_sign=s)
    for rpm in (0, 300, 700, 900, 1100, 1500):
        W = rpm * RPM_TO_RAD_S
        e = eigen_constant(sys, W)
        lam = e.info["eigenvalues_system_frame"]
        ref = p.eigenvalues_rotating(W)
        if s == -1 or damping == 0.0:
            # the thesis' sense (s=-1) or undamped (symmetric in Omega): the closed form applies as is;
            # both are round-off accurate, 1e-7 relative to omega_av is far below any printed digit
            assert _by_imag(lam) == pytest.approx(_by_imag(ref), abs=1e-7 * p.omega_av)
        else:
            # reversed sense: the damped circulatory term flips sign; the spectrum is mirrored
            assert _by_imag(lam) == pytest.approx(_by_imag(np.conj(ref)), abs=1e-7 * p.omega_av)


@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("damping", [0.0, 5.0])
def test_fixed_frame_mapping_against_fixed_frame_system(s, damping):
    # A circular Laval rotor is constant in BOTH frames: the rotating-frame
    # eigenvalues mapped to the fixed frame must equal the fixed-frame ones.
    m, k = 2.0, 2.0e4
    p = LavalClosedForm.from_stiffness(k, k, m, damping=damping)
    rot = laval_system(p, rotation_sign=s)
    fix = _fixed_isotropic(m, k, damping, s)
    for W in (0.0, 20.0, 80.0, 150.0, 300.0):
        a = eigen_constant(rot, W).eigenvalues
        b = eigen_constant(fix, W).eigenvalues
        # exact relation; 1e-8 relative to sqrt(k/m) = 100 rad/s is round-off level
        assert _by_imag(a) == pytest.approx(_by_imag(b), abs=1e-6)


def _orbit_rate(sys, e, i, W, s):
    """Mean angular rate [rad/s] of the fixed-frame orbit of basic eigenvalue i."""
    lam = e.info["eigenvalues_system_frame"][i]
    phi = e.modes[:, i]
    period = 2 * np.pi / max(abs(e.eigenvalues[i].imag), 1.0)
    t = np.linspace(0.0, 300 * period, 300 * 64 + 1)
    q = np.real(phi[:, None] * np.exp(1j * lam.imag * t)[None, :])  # drop the common growth factor
    w = q[0] + 1j * q[1]
    if sys.frame == "rotating":
        w = np.exp(1j * s * W * t) * w
    ang = np.unwrap(np.angle(w))
    return (ang[-1] - ang[0]) / (t[-1] - t[0])


@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("rpm", [300, 700, 900, 1250])
def test_fixed_frequency_and_whirl_from_the_actual_orbit(s, rpm):
    # Independent check of frequency AND whirl label: build the motion in the
    # rotating frame, rotate it into the fixed frame with the frame relation of
    # system.py, and measure its mean angular rate by unwrapping its angle.
    p = LavalClosedForm.from_beam(**F1)
    sys = laval_system(p, rotation_sign=s)
    W = rpm * RPM_TO_RAD_S
    e = eigen_constant(sys, W)
    for i, lam in enumerate(e.eigenvalues):
        if lam.imag <= 0:
            continue
        rate = _orbit_rate(sys, e, i, W, s)
        # winding-number average over 300 periods: error < 1/300 of the rate -> 1 % tolerance
        assert abs(rate) == pytest.approx(lam.imag, rel=0.01)
        expected = "forward" if rate * s > 0 else "backward"
        assert e.info["whirl"][i] == expected


@pytest.mark.parametrize("s", [1, -1])
def test_unstable_range_fixed_frame_frequency_equals_speed(s):
    # thesis fig. 4.5 right / eq. 4.6: over the unstable range the fixed-frame
    # frequency of the growing mode equals the shaft speed (shown at +Omega for
    # either rotation sense)
    p = LavalClosedForm.from_beam(**F1)
    W = 900 * RPM_TO_RAD_S
    e = eigen_constant(laval_system(p, rotation_sign=s), W)
    i = int(np.argmax(e.eigenvalues.real))
    assert e.eigenvalues[i].real > 1.0
    assert e.eigenvalues[i].imag == pytest.approx(W, rel=1e-12)
    assert e.info["whirl"][i] == "forward"
    assert e.max_growth == pytest.approx(e.eigenvalues[i].real)
    # the basic set stays closed under conjugation up to the locked pair
    assert np.sum(e.eigenvalues.imag > 0) == 2


def test_periodic_system_is_refused():
    K = PeriodicMatrix(2, {(0, 0): np.eye(2), (0, 1): 0.1 * np.eye(2), (0, -1): 0.1 * np.eye(2)})
    sys = PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix.constant(np.eye(2)),
        C=PeriodicMatrix.zeros(2),
        K=K,
        lateral_dofs=np.array([[0, 1]]),
    )
    with pytest.raises(SolverError, match="hill"):
        eigen_constant(sys, 10.0)


def test_unknown_option_is_refused():
    sys = laval_system(LavalClosedForm.from_beam(**F1))
    with pytest.raises(SolverError, match="unknown option"):
        eigen_constant(sys, 10.0, shift=3)
