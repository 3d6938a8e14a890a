"""Reduced periodic FE sweeps: full-order refinement, default dispatch, range edges."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.units import RPM_TO_RAD_S as RPM

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


@pytest.fixture(scope="module")
def f1():
    return load_model(MODELS / "laval_aniso.toml").assemble()


@pytest.fixture(scope="module")
def solver(f1):
    from rotorlab.solve.reduced_hill import ReducedHill

    return ReducedHill.build(f1, n_modes=8)


def _dense_full_hill(system, omega, U):
    """Every eigenvalue of the dense full-order Hill matrix (the full path's problem)."""
    from rotorlab.solve.hill_eigenproblem import hill_eig, hill_eigenproblem

    A, B = hill_eigenproblem(system, omega, U)
    return hill_eig(A, B, U, vectors=False)[0]


def test_refined_eigenvalues_are_those_of_the_dense_full_order_hill_matrix(f1, solver):
    # 700 rpm, U = 4: the 8-mode reduction is off by ~1e-4 relative (so the comparison can
    # fail); after refinement every watched eigenvalue is an eigenvalue of the full
    # 504 x 504 Hill matrix to 1e-9 relative (round-off of the dense solve ~1e-12).
    om = 700.0 * RPM
    e = solver.eigen(om, 4)
    assert e.eigenvalues.size >= 6  # 68, 92, 260, 455, 1036, 1101 rad/s
    assert e.info["reduction_error"] > 1e-5
    full = _dense_full_hill(f1, om, 4)
    for lam in e.eigenvalues:
        assert np.min(np.abs(full - lam)) <= 1e-9 * abs(lam)
    red = np.asarray(e.info["reduced_eigenvalues"])
    # the reported reduction error is that correction (relative to the reduced value)
    assert np.max(np.abs(red - e.eigenvalues) / np.abs(red)) == pytest.approx(
        e.info["reduction_error"], rel=1e-9
    )


@pytest.mark.parametrize("rpm", [635.47, 636.0, 852.85, 900.0])
def test_refined_growth_rate_equals_full_hill_inside_and_at_a_tongue_edge(f1, solver, rpm):
    # 635.47 rpm lies between the reduced model's tongue edge (635.51) and the full one's
    # (635.45): the reduced pair is still stable there, the full one grows at 0.080 1/s; the
    # refinement must find the growing eigenvalue (moved starts), to 1e-6 relative. At
    # 852.85 rpm (full edge 852.839, reduced 852.95; a principal resonance Im = Omega) the
    # refinement lands on the decaying member -0.095 of the pair; the system is
    # conservative, so the growth rate is its mirror +0.095.
    from rotorlab.solve.hill import eigen_hill

    om = rpm * RPM
    full = eigen_hill(f1, om, harmonics=4)
    e = solver.eigen(om, 4)
    assert full.max_growth > 0.05
    assert e.max_growth == pytest.approx(full.max_growth, rel=1e-6)


def test_defaults_dispatch_and_error_report(f1):
    # periodic FE system, >= 10 speeds: the reduced path (info["reduction"]); full=True and a
    # small Laval system: the dense path. The reduced Campbell at 700 rpm shows the converged
    # Hill values of the thesis' Table 7.2 FEM lines (54.558/68.167/78.441/92.049 rad/s, as
    # test_hill_fast's full-path test, 0.01 rad/s).
    from rotorlab.solve import campbell, stability

    w = np.linspace(655.0, 700.0, 10) * RPM
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = campbell(f1, w)
        lav = stability(load_model(MODELS / "laval2dof_aniso.toml"), w)
    assert "reduction" in res.info and "reduction" not in lav.info
    red = res.info["reduction"]
    assert red["max_refine_residual"] < 1e-8 < red["max_reduction_error"] < 1e-2
    df = res.to_dataframe()
    at = df[np.isclose(df.speed_rpm, 700.0)].sort_values("frequency_rad_s")
    assert at.frequency_rad_s.to_numpy()[:4] == pytest.approx(
        [54.558, 68.167, 78.441, 92.049], abs=0.01
    )
    assert np.all(df.reduction_error_rel < 1e-2)
    assert res.to_dict()["reduction"]["full_dof"] == f1.ndof


@pytest.mark.slow
def test_range_edges_agree_with_full_order_bisection(f1):
    # the F.1 rotor's first two unstable ranges on a 5 rpm grid: every edge within 0.05 rpm
    # (the target) -- in fact within 0.005 rpm (the edge search's xtol is a tenth of
    # rpm_tol) -- of the full-order edge found by bisection on dense Hill (auto U) to 1e-4 rpm
    from rotorlab.solve import stability
    from rotorlab.solve.hill import eigen_hill

    w = np.arange(600.0, 800.1, 5.0) * RPM
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = stability(f1, w)
    assert "reduction" in st.info
    edges = np.ravel(st.unstable_ranges_rpm)
    assert edges.size == 4

    def unstable(rpm):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return eigen_hill(f1, rpm * RPM).max_growth > 1e-6

    for x in edges:
        a, b = x - 0.06, x + 0.06
        assert unstable(a) != unstable(b), x  # the true edge is within 0.06 rpm
        ua = unstable(a)
        while b - a > 1e-4:
            m = 0.5 * (a + b)
            a, b = (m, b) if unstable(m) == ua else (a, m)
        assert abs(x - 0.5 * (a + b)) <= 0.01, (x, a, b)
    # per-mode ranges: one growing mode per range here, so they equal the union's
    assert np.ravel(st.mode_ranges_rpm) == pytest.approx(np.ravel(st.unstable_ranges_rpm))


def test_cli_full_flag_and_reduction_line(capsys):
    from rotorlab.cli import main

    model = str(MODELS / "laval_aniso.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["stability", model, "--rpm", "640:700:6", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "reduced model: 8 of 28 DOF" in out
    assert main(["stability", model, "--rpm", "640:700:30", "--quiet", "--full"]) == 0
    assert "reduced model" not in capsys.readouterr().out


@pytest.mark.slow
def test_response_flags_from_the_reduced_sweep_equal_the_full_ones(f1):
    # 10 speeds across the first tongue (635.45-665.24 rpm): the default flags (reduced
    # grid growth rates) are the eigen method's at every speed, the responses identical
    from rotorlab.solve import response_sweep

    w = np.linspace(625.0, 675.0, 10) * RPM
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        red = response_sweep(f1, w, refine_peaks=False)
        full = response_sweep(f1, w, refine_peaks=False, full=True)
    assert "reduction" in red.info and "reduction" not in full.info
    assert red.unstable.tolist() == full.unstable.tolist()
    assert 0 < red.unstable.sum() < w.size
    x, y = red.probe_orders["disk_y"][1], full.probe_orders["disk_y"][1]
    np.testing.assert_allclose(x, y, rtol=1e-12)


def test_continued_sweep_selects_the_same_full_order_eigenvalues(f1):
    # 24 speeds 600-700 rpm across the first tongue (635.45-665.24 rpm: two copies share
    # the energy there, so the selected set grows by one): continuing the refined
    # eigenpairs from speed to speed (no reduced solve) must give, at every speed, the
    # same set of full-order eigenvalues as solving the reduced model there -- to 1e-9
    # relative (both are converged to 1e-10; a wrong or missing eigenvalue is off by
    # >= 1e-3) -- and must actually be used at some speeds
    from rotorlab.solve.reduced_sweep import ReducedSweep

    w = np.linspace(600.0, 700.0, 24) * RPM
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cont = ReducedSweep(f1).grid(w, refine_all=True)
        ref = ReducedSweep(f1, continuation=False).grid(w, refine_all=True)
    n_cont = sum(bool(e.info.get("continued")) for e in cont)
    assert 0 < n_cont < w.size
    for a, b in zip(cont, ref, strict=True):
        x, y = np.asarray(a.eigenvalues), np.asarray(b.eigenvalues)
        assert x.size == y.size, a.omega / RPM
        assert np.all(np.min(np.abs(x[:, None] - y[None, :]), axis=0) <= 1e-9 * np.abs(y))
        assert a.max_growth == pytest.approx(b.max_growth, rel=1e-6, abs=1e-9)
