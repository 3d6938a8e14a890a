"""Fast Hill paths: the real form of the Hill matrix, vectors-free lower rungs, warm-started sweeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from rotorlab.model import load_model
from rotorlab.model.system import PeriodicMatrix, PeriodicSystem
from rotorlab.solve.grid import eigen_grid
from rotorlab.solve.hill import eigen_hill
from rotorlab.solve.hill_eigenproblem import hill_eig, hill_eigenproblem
from rotorlab.units import RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
RPM = RPM_TO_RAD_S  # rad/s per rpm


def _f1_fe() -> PeriodicSystem:
    return load_model(MODELS / "laval_aniso.toml").assemble()


def _nearest(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a[:, None] - b[None, :]).min(axis=1)))


@pytest.mark.parametrize("U", [1, 3])
def test_real_form_has_the_complex_spectrum_and_true_eigenvectors(U):
    # F.1 FE rotor (28 DOF, non-circular shaft on anisotropic bearings) at 700 rpm.
    # The real form is a unitary similarity: same eigenvalues up to LAPACK round-off
    # (1e-12 of the spectral radius ~2.4e5 rad/s), and X = S y must satisfy A X = lambda X
    # (residual 1e-11 of |A|; an error in the block mapping gives O(1) residuals).
    s = _f1_fe()
    A, B = hill_eigenproblem(s, 700 * RPM, U)
    ref = scipy.linalg.eigvals(A)
    lam, vec = hill_eig(A, B, U)
    scale = float(np.max(np.abs(ref)))
    assert lam.size == ref.size
    assert _nearest(lam, ref) <= 1e-12 * scale and _nearest(ref, lam) <= 1e-12 * scale
    resid = np.linalg.norm(A @ vec - vec * lam, axis=0) / np.linalg.norm(vec, axis=0)
    assert float(np.max(resid)) <= 1e-11 * float(np.linalg.norm(A, 2))
    vals_only, none = hill_eig(A, B, U, vectors=False)
    assert none is None and _nearest(vals_only, ref) <= 1e-12 * scale


def test_real_form_generalized_problem_and_complex_fallback():
    # periodic mass (generalized pencil) in real form vs QZ on the complex pencil (1e-10 rel);
    # a complex-coefficient system (A_-k != conj A_k) must fall back to the complex solver.
    m = {(0, 0): np.eye(2), (0, 1): 0.1 * np.eye(2), (0, -1): 0.1 * np.eye(2)}
    k0 = np.array([[100.0, 5.0], [-5.0, 150.0]])
    k = {(0, 0): k0, (0, 1): np.array([[10.0, 2j], [2j, -10.0]])}
    k[(0, -1)] = np.conj(k[(0, 1)])
    s = PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix(2, m),
        C=PeriodicMatrix.constant(0.2 * np.eye(2)),
        K=PeriodicMatrix(2, k),
    )
    A, B = hill_eigenproblem(s, 3.0, 2)
    assert B is not None
    ref = scipy.linalg.eigvals(A, B)
    lam, _ = hill_eig(A, B, 2)
    assert _nearest(lam, ref) <= 1e-10 * np.max(np.abs(ref))
    Ac = A.copy()
    Ac[0, 1] += 0.5j  # breaks the conjugate symmetry
    refc = scipy.linalg.eigvals(Ac, B)
    lamc, _ = hill_eig(Ac, B, 2)
    assert _nearest(lamc, refc) <= 1e-10 * np.max(np.abs(refc))


def test_warm_started_sweep_equals_cold_solves():
    # a sweep starts each speed's U ladder at the previous speed's U; the result must equal
    # an independent cold solve at the same U (same matrices: 1e-9 rel) and be within the
    # convergence tolerance (1e-6 of the largest in-window |lambda|, so 1e-5 rad/s on
    # ~100 rad/s modes) of the cold auto-U result.
    s = _f1_fe()
    w = np.array([640.0, 650.0, 660.0, 670.0]) * RPM
    warm = eigen_grid("hill", s, {"harmonics": "auto"}, w, None)
    for om, e in zip(w, warm, strict=True):
        assert e.info["converged"]
        fixed = eigen_hill(s, om, harmonics=e.info["harmonics"])
        np.testing.assert_allclose(e.eigenvalues, fixed.eigenvalues, rtol=1e-9, atol=1e-9)
        cold = eigen_hill(s, om)
        low = np.abs(cold.eigenvalues) < 200.0
        assert _nearest(cold.eigenvalues[low], e.eigenvalues) <= 1e-5 * 200.0
        assert e.max_growth == pytest.approx(cold.max_growth, abs=1e-4)
    # 640-660 rpm lie inside the unstable range 635.43-665.25 rpm (dense Hill before the
    # speed-up), 670 rpm outside it: growth > 0.1 1/s vs < 1e-6 1/s (round-off ~1e-9)
    assert all(e.max_growth > 0.1 for e in warm[:3]) and warm[3].max_growth < 1e-6


class _TwoWorkers:
    """In-process executor that reports 2 workers (exercises the chunked / parallel-edge paths)."""

    workers = 2

    def __init__(self):
        self.calls = 0

    def map(self, fn, items):
        self.calls += 1
        return [fn(x) for x in items]


def test_chunked_sweep_and_parallel_edges_equal_the_serial_result():
    # Laval 2-DOF on anisotropic bearings (exact stiffness, Hill auto U): the chunked grid
    # (each chunk starts cold) and the edge searches run through the executor must give the
    # serial ranges to the edge tolerance (rpm_tol 0.05 rpm; brentq brackets are identical,
    # so in practice to ~1e-9 rpm) and the same grid growth rates (1e-9 1/s).
    from rotorlab.solve.stability_ranges import stability

    model = load_model(MODELS / "laval2dof_aniso.toml")
    w = np.arange(560.0, 1000.0, 20.0) * RPM
    serial = stability(model, w)
    ex = _TwoWorkers()
    par = stability(model, w, executor=ex)
    assert ex.calls == 2  # one map for the grid chunks, one for the edges
    assert len(serial.unstable_ranges_rpm) >= 2
    np.testing.assert_allclose(par.unstable_ranges_rpm, serial.unstable_ranges_rpm, atol=0.05)
    np.testing.assert_allclose(par.max_growth, serial.max_growth, atol=1e-9)


def test_periodic_fe_campbell_shows_table_7_2_low_modes():
    # F.1 FE rotor (non-circular shaft, anisotropic bearings, fixed frame, Hill auto U) at
    # 700 rpm: Table 7.2 FEM lists 54.47/68.17/78.42/92.05 rad/s (Rayleigh, thesis U = 1);
    # converged Hill = Floquet gives 54.558/68.167/78.441/92.049 (H3b's FE acceptance test).
    # 54.56 and 78.44 are the 2 Omega images of 92.05 and 68.17 ("sideband" rows): they must
    # sum with their parent to 2 Omega (1e-9 rad/s: the same eigenvalue shifted by j 2 Omega).
    from rotorlab.solve.campbell_diagram import campbell

    model = load_model(MODELS / "laval_aniso.toml")
    w = np.array([680.0, 690.0, 700.0]) * RPM
    df = campbell(model, w).to_dataframe()
    at = df[df.speed_rpm == 700.0].sort_values("frequency_rad_s")
    low = at.frequency_rad_s.to_numpy()[:4]
    assert low == pytest.approx([54.558, 68.167, 78.441, 92.049], abs=0.01)
    assert low == pytest.approx([54.47, 68.17, 78.42, 92.05], abs=0.1)
    assert list(at.whirl[:4]) == ["sideband", "forward", "sideband", "backward"]
    assert low[0] + low[3] == pytest.approx(2 * w[2], abs=1e-9)
    assert low[1] + low[2] == pytest.approx(2 * w[2], abs=1e-9)
    # tracked along speed, the sideband branch is 2 Omega minus its parent branch (1e-9 rad/s)
    side = df[df["mode"] == at["mode"].iloc[0]].sort_values("speed_rpm").frequency_rad_s
    parent = df[df["mode"] == at["mode"].iloc[3]].sort_values("speed_rpm").frequency_rad_s
    assert side.to_numpy() + parent.to_numpy() == pytest.approx(2 * w, abs=1e-9)
    basic = campbell(model, w, sidebands=False).to_dataframe()
    assert not (basic.whirl == "sideband").any()
