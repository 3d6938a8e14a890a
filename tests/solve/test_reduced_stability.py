"""Reduced stability sweep of a conservative FE rotor: eigenvalue-only grid speeds and
tongue edges on the full-order pair discriminant."""

from __future__ import annotations

import dataclasses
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


def _dense_full_hill(system, omega, U):
    from rotorlab.solve.hill_eigenproblem import hill_eig, hill_eigenproblem

    A, B = hill_eigenproblem(system, omega, U)
    return hill_eig(A, B, U, vectors=False)[0]


@pytest.mark.parametrize(("rpm", "grows"), [(650.0, True), (635.40, False), (666.0, False)])
def test_pair_is_two_eigenvalues_of_the_dense_full_order_hill_matrix(f1, rpm, grows):
    # F.1 at U = 4 inside and just outside its first tongue (635.45-665.24 rpm, locking at
    # ~68 rad/s), from a pseudo-random start: the two eigenvalues nearest the shift are
    # eigenvalues of the dense 504 x 504 full-order Hill matrix to 1e-9 relative (a wrong
    # one is off by far more: the neighbouring copies are >= 0.05 rad/s away), and the
    # discriminant is g^2 inside (g the dense path's growth rate at U = 4, basic copies,
    # 1e-6) and -(gap / 2)^2 outside (the half distance of the two imaginary eigenvalues)
    from rotorlab.solve.hill import eigen_hill
    from rotorlab.solve.hill_pair import hill_pair

    om = rpm * RPM
    p = hill_pair(f1, om, 4, 68.0j)
    assert p.converged and p.residual <= 1e-11
    assert p.axis_offset < 1e-8  # a conservative pair: symmetric about the imaginary axis
    full = _dense_full_hill(f1, om, 4)
    for mu in p.eigenvalues:
        assert np.min(np.abs(full - mu)) <= 1e-9 * abs(mu)
    if grows:
        g = eigen_hill(f1, om, harmonics=4).max_growth
        assert g > 1.0
        assert p.discriminant == pytest.approx(g * g, rel=1e-6)
    else:
        assert np.all(np.abs(p.eigenvalues.real) < 1e-8)
        gap = abs(p.eigenvalues[0].imag - p.eigenvalues[1].imag)
        assert p.discriminant == pytest.approx(-0.25 * gap * gap, rel=1e-6)


def test_growth_only_speeds_give_the_flags_and_growth_of_the_reduced_selection(f1):
    # 30 speeds 600-700 rpm across the first tongue: the eigenvalue-only grid speeds must
    # give the same stability flag as the reduced solve with eigenvectors (basic-copy
    # selection) at every speed, the same growth rate where the speed is unstable
    # (those speeds are solved with eigenvectors), round-off where it is stable; and the
    # eigenvalue-only path must actually be used
    from rotorlab.solve.reduced_growth import GrowthOnlyHill
    from rotorlab.solve.reduced_sweep import ReducedSweep

    w = np.linspace(600.0, 700.0, 30) * RPM
    thr = 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = ReducedSweep(f1).grid(w)
        sw = ReducedSweep(f1)
        fast = GrowthOnlyHill(sw.solver, thr)
        sw.solver = fast
        got = sw.grid(w)
    assert fast.growth_only >= 10
    flags = [e.max_growth > thr for e in got]
    assert flags == [e.max_growth > thr for e in ref]
    assert 0 < sum(flags) < w.size
    for a, b in zip(got, ref, strict=True):
        assert a.info["harmonics"] == b.info["harmonics"]
        if a.info.get("growth_only"):
            assert a.max_growth <= thr and np.size(a.eigenvalues) == 0
        else:
            assert a.max_growth == pytest.approx(b.max_growth, rel=1e-9)


def test_edges_on_the_pair_discriminant_equal_those_of_the_full_evaluations(f1):
    # the first tongue on a 7.5 rpm grid: both edges by the pair discriminant (a few ms per
    # evaluation) agree with the general edge function (reduced solve and refinement of every
    # watched eigenvalue per evaluation) to 0.003 rpm (each is a root to xtol = 0.005 rpm of a function that
    # crosses zero at the same full-order collision), and no edge fell back
    from rotorlab.solve import reduced_stability as rs

    w = np.arange(600.0, 700.1, 7.5) * RPM
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = rs.stability_reduced(f1, w)
    assert st.info["pair_edge_fallbacks"] == 0
    assert 0 < st.info["pair_edge_evaluations"] <= 16
    assert st.info["growth_only_speeds"] >= 3
    edges = np.ravel(st.unstable_ranges_rpm)
    assert edges.size == 2

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = rs.stability_reduced(f1, w, conservative_shortcuts=False)
    assert ref.info["pair_edge_evaluations"] == 0 == ref.info["growth_only_speeds"]
    assert edges == pytest.approx(np.ravel(ref.unstable_ranges_rpm), abs=0.003)


def test_pair_discriminant_declines_what_it_does_not_cover(f1):
    # the general edge function must take over where the grid speed said to be inside has
    # no growing eigenvalue (nothing to lock on: PairFailed), and no root is claimed where
    # the pair fails or its signs disagree with the grid's over the bracket and neighbours
    # (the growing pair of 650 rpm offered as the inside of a bracket far outside the
    # tongue: every speed there is stable at full order)
    from rotorlab.solve.hill_pair import PairDiscriminant, PairFailed
    from rotorlab.solve.reduced_hill import ReducedHill
    from rotorlab.solve.reduced_stability import edge_root

    solver = ReducedHill.build(f1)
    w = np.arange(590.0, 615.1, 7.5) * RPM
    with pytest.raises(PairFailed):
        PairDiscriminant(f1, solver.eigen(w[2], 3, refine=False), 4, 2e-4)
    inside = solver.eigen(650.0 * RPM, 3, refine=False)
    assert np.sum(np.asarray(inside.eigenvalues).real > 2e-4) == 1
    q = PairDiscriminant(f1, dataclasses.replace(inside, omega=w[2]), 4, 2e-4)
    flags = np.array([False, False, True, True])
    try:
        root = edge_root(q, w, 1, flags, 1e-4)
    except PairFailed:  # no converged symmetric pair there: declined as well
        root = None
    assert root is None


def test_edge_search_moves_to_the_neighbouring_interval_with_the_full_order_sign_change(f1):
    # on a 0.25 rpm grid the reduced model's first tongue edge (635.51 rpm) and the full
    # one (635.451) lie on either side of 635.5 rpm: the grid's bracket 635.5-635.75 has
    # no full-order sign change (before: its midpoint 635.625 was reported, 0.17 rpm off);
    # the search moves one interval down and finds the full-order edge (bisection 635.4508
    # at auto U) to 0.005 rpm
    from rotorlab.solve import stability

    w = np.arange(634.0, 637.01, 0.25) * RPM
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = stability(f1, w)
    assert "reduction" in st.info
    lo = st.unstable_ranges_rpm[0][0]
    assert lo == pytest.approx(635.4508, abs=0.005)
