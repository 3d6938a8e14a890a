"""Sweeps: stability edges by root finding, narrow ranges, mode tracking, response peaks."""

import concurrent.futures

import numpy as np
import pytest

from rotorlab.errors import SolverError
from rotorlab.model.laval_closed import LavalClosedForm, laval_system
from rotorlab.solve.campbell_diagram import campbell
from rotorlab.solve.grid import track_branches
from rotorlab.solve.response import response_sweep
from rotorlab.solve.stability_ranges import stability
from rotorlab.units import RAD_S_TO_RPM, RPM_TO_RAD_S

F1 = dict(youngs_modulus=2.1e11, i_eta=1.4082e-10, i_zeta=1.9576e-10, length=0.446, mass=2.125)


def grid(start, stop, step):
    return np.arange(start, stop + 1e-9, step) * RPM_TO_RAD_S


@pytest.mark.parametrize("damping", [0.0, 2.0])
def test_stability_edges_refined_between_coarse_grid_points(damping):
    p = LavalClosedForm.from_beam(**F1, damping=damping)
    st = stability(laval_system(p), grid(0, 1500, 100), rpm_tol=0.05)
    lo, hi = (x * RAD_S_TO_RPM for x in p.unstable_range())
    assert len(st.unstable_ranges_rpm) == 1
    # brentq xtol is rpm_tol: the edges must be within it of the closed form (eq. 4.7 / 4.19)
    assert st.unstable_ranges_rpm[0] == pytest.approx((lo, hi), abs=0.05)
    assert st.open_ends == [(False, False)]
    # undamped critical speeds = zero-speed natural frequencies of the non-circular shaft
    assert st.critical_speeds_rpm == pytest.approx(
        [p.omega_zeta * RAD_S_TO_RPM, p.omega_eta * RAD_S_TO_RPM], abs=1e-3
    )
    d = st.to_dict()
    assert d["method"] == "constant" and d["frame"] == "rotating" and d["rpm_tol"] == 0.05


def test_narrow_range_between_grid_points_is_found():
    # damping chosen so that the unstable range is ~6 rpm wide: a 50 rpm grid has
    # no unstable point, only a local maximum of the growth rate just below zero.
    base = LavalClosedForm.from_beam(**F1)
    b = np.sqrt(1 - base.mu**2) + 2e-5  # (1 - 2D^2) slightly above the vanishing point
    D = np.sqrt((1 - b) / 2)
    p = LavalClosedForm.from_beam(**F1, damping=D * 2 * base.mass * base.omega_av)
    lo, hi = (x * RAD_S_TO_RPM for x in p.unstable_range())
    assert 1.0 < hi - lo < 20.0
    g = grid(0, 1500, 50) + 13 * RPM_TO_RAD_S
    assert not np.any((g * RAD_S_TO_RPM > lo) & (g * RAD_S_TO_RPM < hi))
    st = stability(laval_system(p), g, rpm_tol=0.05)
    assert len(st.unstable_ranges_rpm) == 1
    assert st.unstable_ranges_rpm[0] == pytest.approx((lo, hi), abs=0.05)
    assert st.info["narrow_ranges_found"] == 1


def test_range_open_at_grid_end():
    p = LavalClosedForm.from_beam(**F1)
    st = stability(laval_system(p), grid(850, 1200, 50))
    assert st.open_ends == [(True, False)]
    assert st.unstable_ranges_rpm[0][0] == pytest.approx(850.0)


def test_campbell_tracks_through_crossings_and_matches_closed_form():
    p = LavalClosedForm.from_beam(**F1)
    w = grid(0, 1500, 25)
    c = campbell(laval_system(p), w)
    df = c.to_dataframe()
    assert set(df.columns) >= {
        "speed_rpm",
        "mode",
        "frequency_rad_s",
        "frequency_hz",
        "growth_rate_1_per_s",
        "damping_ratio",
        "whirl",
    }
    # one branch per mode (conjugates folded): 2 outside the unstable range; inside it the
    # locked mode splits into a growing and a decaying branch, both at Omega (eq. 4.6)
    lo, hi = p.unstable_range()
    present = np.isfinite(c.eigenvalues).sum(axis=1)
    inside = (w > lo) & (w < hi)
    assert np.all(present[~inside] == 2) and np.all(present[inside] == 3)
    for s in np.flatnonzero(inside):
        locked = c.eigenvalues[s][np.isclose(c.eigenvalues[s].imag, w[s], rtol=1e-9)]
        assert locked.size == 2 and locked.real.max() > 0 > locked.real.min()
    # fixed-frame frequencies agree with eq. 4.6 mapped from eq. 4.5 as a set at every speed
    for s, W in enumerate(w):
        got = np.sort(np.abs(c.eigenvalues[s].imag[np.isfinite(c.eigenvalues[s])]))
        lam = p.eigenvalues_rotating(W)
        ref = np.sort(np.abs(np.concatenate([lam + 1j * W, lam - 1j * W]).imag))
        # the 4 basic values are a subset of the 8 images; 1e-6 rad/s is round-off
        for v in got:
            assert np.min(np.abs(ref - v)) < 1e-6
    # continuity: no branch jumps by more than a few grid steps' worth of frequency
    f = c.frequencies_rad_s[:, c.mode_numbers > 0]
    assert np.nanmax(np.abs(np.diff(f, axis=0))) < 0.2 * p.omega_av


def test_tracking_follows_crossing_branches_not_sorting():
    # two straight lines crossing: sorting would swap them at the crossing,
    # continuity must not (frequency proximity with linear extrapolation).
    w = np.linspace(0, 10, 21)
    a = 1j * (5 + w)
    b = 1j * (15 - w)
    eig = [np.array([min(x, y, key=abs), max(x, y, key=abs)]) for x, y in zip(a, b, strict=True)]
    idx = track_branches(w, eig, [None] * len(w))
    branch0 = np.array([eig[s][idx[s, 0]] for s in range(len(w))])
    assert branch0 == pytest.approx(a)


def test_executor_gives_same_result():
    p = LavalClosedForm.from_beam(**F1)
    sys = laval_system(p)
    w = grid(0, 1500, 100)
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        par = stability(sys, w, executor=ex)
    ser = stability(sys, w)
    assert np.ravel(par.unstable_ranges_rpm) == pytest.approx(
        np.ravel(ser.unstable_ranges_rpm), abs=1e-9
    )


def test_response_peaks_refined():
    p = LavalClosedForm.from_beam(**F1, damping=0.5)
    sys = laval_system(p, eccentricity=1e-3, unbalance_phase=np.pi / 4, g=9.81)
    r = response_sweep(sys, grid(100, 1500, 50), load="both", rpm_tol=0.01)
    by = {(pk.probe, pk.order): [] for pk in r.peaks}
    for pk in r.peaks:
        by[(pk.probe, pk.order)].append(pk.speed_rpm)
    # gravity (2X at the probe): lightly damped resonance at eq. 4.15 within 0.5 rpm
    assert min(abs(np.array(by[("disk_z", 2)]) - p.gravity_resonance() * RAD_S_TO_RPM)) < 0.5
    # unbalance (1X): damping D = 0.0012 moves the peaks by far less than 1 rpm from omega_zeta/eta
    ones = np.array(by[("disk_z", 1)])
    for wr in p.unbalance_resonances():
        assert min(abs(ones - wr * RAD_S_TO_RPM)) < 1.0
    # the unstable range is flagged in the order track
    tr = r.to_ordertrack()
    assert tr.source == "model"
    flagged = np.unique(tr.speed_rpm[tr.flags == "unstable"])
    lo, hi = (x * RAD_S_TO_RPM for x in p.unstable_range())
    assert flagged.size and np.all((flagged > lo) & (flagged < hi))
    df = r.to_dataframe()
    assert list(df.columns[:8]) == [
        "source",
        "label",
        "speed_rpm",
        "probe",
        "order",
        "amplitude_m",
        "phase_deg",
        "flags",
    ]


def test_missing_method_is_a_clear_error():
    sys = laval_system(LavalClosedForm.from_beam(**F1))
    with pytest.raises(SolverError, match="unknown eigen method"):
        stability(sys, grid(0, 100, 50), method="magic")
    with pytest.raises(SolverError, match="strictly increasing"):
        stability(sys, [3.0, 1.0])


def test_hill_tongue_between_grid_points():
    # F.1 2-DOF on anisotropic bearings (exact series stiffness): an undamped parametric
    # tongue ~0.001 rpm wide at 391.81 rpm (found by narrow_unstable_ranges; an independent
    # solve_ivp monodromy confirmed it). Invisible on a 10 rpm grid; found with tongues=True.
    from pathlib import Path

    from rotorlab.model import load_model

    model = load_model(
        Path(__file__).resolve().parents[2] / "analysis" / "models" / "laval2dof_aniso.toml"
    )
    w = grid(380, 400, 10)
    assert stability(model, w).unstable_ranges_rpm == []
    st = stability(model, w, tongues=True)
    assert st.info["tongues_found"] == 1
    ((lo, hi),) = st.unstable_ranges_rpm
    assert 391.81 < lo < hi < 391.82 and hi - lo < 0.01
    with pytest.raises(SolverError, match="hill"):
        stability(laval_system(LavalClosedForm.from_beam(**F1)), w, tongues=True)


def test_guaranteed_min_width_is_reported():
    # plain scan: a range is guaranteed only if at least one grid step wide (it then holds a
    # grid speed); with the collision search (Hill tongue of laval2dof_aniso, ~0.001 rpm
    # wide, see test_hill_tongue_between_grid_points) it is 2 x its 1e-5 rad/s step
    from pathlib import Path

    from rotorlab.model import load_model

    st = stability(laval_system(LavalClosedForm.from_beam(**F1)), grid(0, 1500, 50))
    assert st.min_width_rpm == pytest.approx(50.0) and "grid step" in st.min_width_basis
    d = st.to_dict()
    assert d["min_width_rpm"] == pytest.approx(50.0) and d["min_width_basis"]
    model = load_model(
        Path(__file__).resolve().parents[2] / "analysis" / "models" / "laval2dof_aniso.toml"
    )
    st = stability(model, grid(380, 400, 10), tongues=True)
    assert st.min_width_rpm == pytest.approx(2e-5 * RAD_S_TO_RPM)
    ((lo, hi),) = st.unstable_ranges_rpm
    assert hi - lo > st.min_width_rpm  # the 0.001 rpm tongue is above the guarantee
