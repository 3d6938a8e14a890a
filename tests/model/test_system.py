import numpy as np
import pytest

from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap


def test_periodic_matrix_evaluates_real_signal():
    a0 = np.diag([2.0, 3.0])
    a1 = np.array([[1.0, 0.5j], [0.5j, -1.0]])
    m = PeriodicMatrix(2, {(0, 0): a0, (2, 1): a1, (2, -1): np.conj(a1)})
    w, t = 7.0, 0.123
    expected = a0 + w**2 * 2 * (a1 * np.exp(2j * w * t)).real
    np.testing.assert_allclose(m.evaluate(w, t), expected, rtol=1e-13)
    assert m.max_harmonic == 1 and not m.is_constant


def test_unpaired_harmonic_rejected():
    with pytest.raises(ValueError, match="conj"):
        PeriodicMatrix(1, {(0, 1): np.array([[1.0]])})


def test_rotating_probe_rows_map_to_fixed_frame():
    m = PeriodicMatrix.constant(np.eye(2))
    probe = ProbeMap("p_z", 90.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0]))
    sys_ = PeriodicSystem("rotating", m, PeriodicMatrix.zeros(2), m, probes=(probe,))
    # eta displacement seen by a vertical probe after a quarter turn: z = eta
    w = 10.0
    t = (np.pi / 2) / w
    np.testing.assert_allclose(sys_.probe_signal_rows(probe, w, t), [1.0, 0.0], atol=1e-12)


def test_force_orders():
    f1 = np.array([1.0 + 1j, 0.0])
    f = PeriodicForce(2, {(2, 1): f1, (2, -1): np.conj(f1)})
    assert f.orders == [-1, 1]
    np.testing.assert_allclose(f.evaluate(3.0, 0.0), 9.0 * 2 * f1.real)
