"""Acceptance: FE rotors with periodic coefficients against the thesis (chapter 7, Appendix F).

Model files: analysis/models/. Numbers measured with these tests are collected in
docs/thesis-discrepancies.md.
"""

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from rotorlab.errors import ConvergenceWarning
from rotorlab.model import load_model
from rotorlab.solve.constant import eigen_constant
from rotorlab.solve.floquet import eigen_floquet
from rotorlab.solve.forced import response_constant
from rotorlab.solve.hill import eigen_hill
from rotorlab.units import RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
RPM = RPM_TO_RAD_S  # rad/s per rpm


def _model(name, **changes):
    rotor = load_model(MODELS / f"{name}.toml")
    return dataclasses.replace(rotor, **changes) if changes else rotor


# --------------------------------------------------------------------------- Table 7.2
TABLE_7_2 = {
    "rayleigh": [54.47, 68.17, 78.42, 92.05],
    "timoshenko": [54.51, 68.16, 78.43, 92.02],
}


def _first_four(system, omega):
    """The thesis' 'first four natural frequencies' at one speed, defined without Hill.

    The Laval FE rotor's two lowest basic whirl frequencies w_a, w_b (Floquet exponents,
    fixed frame, harmonic-content branch) and their j 2 Omega-shifted conjugate copies
    2 Omega - w_a, 2 Omega - w_b: Table 7.2's pairs sum to 2 Omega (52.82 + 93.78 =
    70.04 + 76.57 = 146.6 rad/s at 700 rpm). A 12-mode reduction keeps the Floquet run
    fast; its modal-truncation error here is < 0.004 rad/s (measured against Hill U = 4).
    """
    f = eigen_floquet(system, omega, reduce_modes=12)
    w = np.unique(np.round(np.abs(f.eigenvalues.imag), 9))[:2]
    return np.sort(np.r_[w, 2 * omega - w])


def _hill_nearest(system, omega, U, targets):
    # every eigenvalue of the truncated Hill matrix (basic + redundant), nearest to each target:
    # the thesis identified its values by hand among all of them
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        h = eigen_hill(system, omega, harmonics=U)
    f = np.abs(np.concatenate([h.eigenvalues, h.redundant]).imag)
    return np.array([f[np.argmin(np.abs(f - t))] for t in targets])


@pytest.mark.parametrize("beam", ["rayleigh", "timoshenko"])
@pytest.mark.slow
def test_table_7_2_fem_columns_with_hill_u1_fixed_frame(beam):
    # thesis: fixed frame, Hill U = 1 (the values it prints do not sum to exactly 2 Omega,
    # which is the U = 1 truncation signature; converged values do). Tolerance 0.01 rad/s
    # (the table's last digit); measured max deviation 0.005 rad/s.
    system = _model("laval_aniso", beam_theory=beam).assemble(frame="fixed")
    omega = 700 * RPM
    exact = _first_four(system, omega)
    u1 = _hill_nearest(system, omega, 1, exact)
    assert np.max(np.abs(u1 - TABLE_7_2[beam])) < 0.01, u1
    # converged: Hill U = 4 equals the (truncation-free) Floquet values within 0.01 rad/s
    u4 = _hill_nearest(system, omega, 4, exact)
    assert np.max(np.abs(u4 - exact)) < 0.01, (u4, exact)
    # and the converged values differ from the thesis' U = 1 values by up to 0.09 rad/s
    # (documented in docs/thesis-discrepancies.md)
    assert 0.05 < np.max(np.abs(u4 - TABLE_7_2[beam])) < 0.12


# ----------------------------------------------------------- F.2, 2 sections asymmetric
@pytest.fixture(scope="module")
def asym_rigid():
    # shaft sections at 0 and 90 deg on rigid bearings: constant in the rotating frame
    system = _model("f2_2asym_rigid").assemble(frame="auto")
    assert system.frame == "rotating" and not system.is_periodic
    return system


def _growth(system, rpm):
    # undamped: stable eigenvalues have real parts at round-off (1e-9 * max|lambda| ~ 4e-4 1/s);
    # 0.01 1/s separates them cleanly from the unstable ones (>= 8 1/s inside the ranges)
    return eigen_constant(system, rpm * RPM).max_growth - 0.01


@pytest.mark.slow
def test_f2_2asym_rigid_unstable_ranges(asym_rigid):
    # thesis 7.2.2.1: 8400-9470 rpm and 2.1e4-2.7e4 rpm. Measured (Timoshenko, 24 elements):
    # 8246, 9338, 20820, 26476 rpm: residuals -1.8 %, -1.4 %, -0.9 %, -1.9 %; tolerance 2 %
    # (an independent model reached only ~2 % under every assumption tried)
    inside = [(8800, 9.0e3), (2.3e4, 2.4e4)]
    for rpm, _ in inside:
        assert _growth(asym_rigid, rpm) > 0
    assert (
        _growth(asym_rigid, 7500) < 0
        and _growth(asym_rigid, 1.5e4) < 0
        and _growth(asym_rigid, 2.8e4) < 0
    )
    brackets = [(7600, 8800), (8800, 1.2e4), (1.5e4, 2.3e4), (2.3e4, 2.8e4)]
    edges = [brentq(lambda x: _growth(asym_rigid, x), a, b, xtol=1.0) for a, b in brackets]
    for got, want in zip(edges, [8400, 9470, 2.1e4, 2.7e4], strict=True):
        assert got == pytest.approx(want, rel=0.02)


def _gravity_peak(system, lo, hi):
    def amp(x):
        orders = response_constant(system, x * RPM, load="gravity").probe_orders
        return max(abs(v) for p in orders.values() for v in p.values())

    xs = np.linspace(lo, hi, 61)
    i = int(np.argmax([amp(x) for x in xs]))
    d = xs[1] - xs[0]
    res = minimize_scalar(
        lambda x: -np.log(amp(x)),
        bounds=(xs[i] - d, xs[i] + d),
        method="bounded",
        options={"xatol": 0.5},
    )
    return res.x


def test_f2_2asym_rigid_gravity_resonances(asym_rigid):
    # thesis: 7590 and 2.9e4 rpm. Measured (Timoshenko): 7422 rpm (-2.2 %) and 27099 rpm
    # (-6.6 %); Rayleigh gives 7458 (-1.7 %) and 27479 (-5.2 %). Tolerances 2.5 % and 7 %
    # (the independent model: ~2 % and ~7 %); the residuals are reported, not tuned away.
    assert _gravity_peak(asym_rigid, 6500, 8500) == pytest.approx(7590, rel=0.025)
    assert _gravity_peak(asym_rigid, 2.4e4, 3.1e4) == pytest.approx(2.9e4, rel=0.07)


def test_f2_2asym_rigid_floquet_agrees_with_constant_solver(asym_rigid):
    # constant rotating-frame system: Floquet (exact for constant coefficients) reproduces
    # the growth rate of the eigen-solver inside both ranges to 1e-6 relative
    for rpm in (9000.0, 2.4e4):
        c = eigen_constant(asym_rigid, rpm * RPM).max_growth
        f = eigen_floquet(asym_rigid, rpm * RPM).max_growth
        assert f == pytest.approx(c, rel=1e-6)


# ------------------------------------------------- F.2 uniform on visco-elastic bearings
@pytest.fixture(scope="module")
def visco_reduced():
    # Table F.9 bearings: periodic in both frames. Reduced to 8 modes + bearing attachment
    # modes (12 coordinates); the reduction is within 0.02 % of full-order Hill
    # (tests/solve/test_floquet_reduction.py, benchmarks/bench_periodic_sweep.py)
    from rotorlab.solve.reduction import cached_reduction

    full = _model("f2_uniform_visco").assemble(frame="fixed")
    return full, cached_reduction(full, 8).system


@pytest.mark.parametrize(
    ("rpm", "unstable"), [(1000, False), (1300, True), (1450, True), (1600, False)]
)
def test_f2_visco_stability_hill_equals_floquet(visco_reduced, rpm, unstable):
    # rotorlab finds the uniform rotor still unstable between ~1190 and ~1530 rpm on these
    # very stiff bearings (thesis: finite 41.54 mm unbalance maximum at 1380 rpm, i.e.
    # stable there). Floquet (no truncation) confirms Hill's growth rate to 1e-4 relative
    # to the critical eigenvalue's modulus (~140 rad/s): the instability is not a Hill artefact
    from rotorlab.solve.reduction import eigen_reduced_hill

    full, red = visco_reduced
    h = eigen_reduced_hill(full, rpm * RPM, n_modes=8)
    f = eigen_floquet(red, rpm * RPM, tol=1e-8)
    assert h.max_growth == pytest.approx(f.max_growth, abs=1e-4 * 140)
    assert (f.max_growth > 1.0) == unstable and (f.max_growth < -0.1) == (not unstable)


@pytest.mark.parametrize("load", ["unbalance", "gravity"])
@pytest.mark.slow
def test_f2_visco_response_hill_equals_time_integration(visco_reduced, load):
    # stable speeds 660 rpm (gravity resonance region) and 1000 rpm: Hill vs shooting time
    # integration of the same periodic ODE, 1e-6 relative (measured ~3e-10)
    from rotorlab.solve.crosscheck import crosscheck_response

    _, red = visco_reduced
    res = crosscheck_response(
        red, [660 * RPM, 1000 * RPM], load=load, rtol=1e-6, timeint_options={"rtol": 1e-8}
    )
    assert np.all(res.stable) and np.max(res.difference) < 1e-6


# ----------------------------------------------------- F.2 uniform on elastic bearings
def test_f2_elastic_bearings_hill_floquet_timeint_agree():
    # Table F.8 (no damping): unstable between the first-mode critical speeds as on rigid
    # bearings (grid 1200-1500 rpm, growth 17.2 1/s at 1350 rpm); Hill (reduced, 8 modes)
    # = Floquet growth to 1e-6 relative to |lambda_crit| ~ 140 rad/s; stable speeds have
    # zero growth (undamped) to round-off. Hill responses = time integration to 1e-6
    # (measured 3e-11).
    from rotorlab.solve.crosscheck import crosscheck_response
    from rotorlab.solve.reduction import cached_reduction, eigen_reduced_hill

    full = _model("f2_uniform_elastic").assemble(frame="fixed")
    red = cached_reduction(full, 8).system
    for rpm, unstable in ((1000, False), (1300, True), (2000, False)):
        h = eigen_reduced_hill(full, rpm * RPM, n_modes=8)
        f = eigen_floquet(red, rpm * RPM, tol=1e-8)
        assert h.max_growth == pytest.approx(f.max_growth, abs=1e-6 * 140)
        if unstable:
            assert f.max_growth > 1.0
        else:
            assert abs(f.max_growth) < 1e-6
    for load in ("unbalance", "gravity"):
        res = crosscheck_response(
            red, [660 * RPM, 1000 * RPM], load=load, rtol=1e-6, timeint_options={"rtol": 1e-8}
        )
        assert np.max(res.difference) < 1e-6
