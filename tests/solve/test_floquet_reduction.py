"""Modal reduction (rotorlab.solve.reduction) used by the Floquet option and the benchmark."""

from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.model.system import PeriodicMatrix, PeriodicSystem
from rotorlab.solve.floquet import eigen_floquet, match_error
from rotorlab.solve.hill import eigen_hill
from rotorlab.solve.hill_eigenproblem import hill_eigenproblem
from rotorlab.solve.reduction import eigen_reduced_hill, reduce_system

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def laval4():
    m, mb, km, kd = 2.0, 0.05, 0.85e4, 0.15e4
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


@pytest.mark.parametrize("omega", [30.0, 60.0])
def test_full_basis_reduction_is_exact(omega):
    # keeping every mode is a change of coordinates: Floquet multipliers unchanged (1e-9,
    # the integration tolerance) and the reduced Hill equals the full Hill
    system = laval4()
    full = eigen_floquet(system, omega)
    red = eigen_floquet(system, omega, reduce_modes=4)
    assert match_error(full.info["multipliers"], red.info["multipliers"]) < 1e-9
    h = eigen_hill(system, omega)
    r = eigen_reduced_hill(system, omega, n_modes=4)
    assert r.max_growth == pytest.approx(h.max_growth, abs=1e-6 * omega)
    assert red.modes.shape == (4, 8)


def test_real_form_is_similar_to_complex_hill():
    # Q^H A Q is an exact similarity: same eigenvalues as the complex Hill matrix (1e-9 rel)
    system = load_model(MODELS / "laval_aniso.toml").assemble(frame="fixed")
    om = 700 * np.pi / 30
    a = eigen_reduced_hill(system, om, n_modes=6, harmonics=2, real_form=True)
    b = eigen_reduced_hill(system, om, n_modes=6, harmonics=2, real_form=False)
    assert match_error(a.eigenvalues, b.eigenvalues) < 1e-9 * np.max(np.abs(b.eigenvalues))


def test_attachment_modes_make_a_small_basis_accurate():
    # F.2 uniform rotor on Table F.9 bearings (damping 1e6 N s/m): 8 modes alone miss the
    # bearing flexibility; with the bearings' attachment modes the low eigenvalues match
    # the full-order Hill eigenvalues (U = 2) to 0.1 % (benchmark acceptance level)
    system = load_model(MODELS / "f2_uniform_visco.toml").assemble(frame="fixed")
    om = 1000 * np.pi / 30
    A, B = hill_eigenproblem(system, om, 2)
    dense = np.linalg.eigvals(np.linalg.solve(B, A))
    red = eigen_reduced_hill(system, om, n_modes=8, harmonics=2)
    low = red.eigenvalues[np.abs(red.eigenvalues) < 1000]
    rel = [np.min(np.abs(dense - lam)) / abs(lam) for lam in low]
    assert len(low) >= 8 and max(rel) < 1e-3
    plain = reduce_system(system, 8, attachments=False).system
    e = eigen_reduced_hill(plain, om, n_modes=8, harmonics=2)
    low_p = e.eigenvalues[np.abs(e.eigenvalues) < 1000]
    rel_p = [np.min(np.abs(dense - lam)) / abs(lam) for lam in low_p]
    assert max(rel_p) > 10 * max(rel)
