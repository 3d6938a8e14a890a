"""Acceptance of the solvers on the shipped model files: the thesis numbers.

Tolerances are stated per check. Timoshenko data the thesis does not print: G = E / (2 (1 + nu))
with nu = 0.3 (80.77 GPa); shear coefficient 0.82 for the F.1 shaft (the model file's value,
fitted to Table 7.1: 0.80-0.83 keep all 18 entries within 0.01 rad/s, checked below for 0.82)
and Cowper's rectangle value 10(1+nu)/(12+11nu) = 0.850 for F.2 (the F.2 critical speeds move
by < 1 % for any value in 0.5-0.85, so F.2 does not constrain it).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.model.laval_closed import LavalClosedForm
from rotorlab.solve.constant import eigen_constant
from rotorlab.solve.response import response_sweep
from rotorlab.solve.stability_ranges import stability
from rotorlab.units import RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def rpm_grid(start, stop, step):
    return np.arange(start, stop + 1e-9, step) * RPM_TO_RAD_S


def peaks_of(res, probe, order):
    return np.array([p.speed_rpm for p in res.peaks if p.probe == probe and p.order == order])


# --------------------------------------------------------------------------- Laval 2-DOF model


def test_laval2dof_rigid_model_reproduces_the_closed_forms():
    model = load_model(MODELS / "laval2dof_rigid.toml")
    # 1) eigenvalues of the assembled model = eq. 4.5 (same equations: round-off, 1e-7 omega_av)
    p = LavalClosedForm.from_stiffness(model.k_eta_s, model.k_zeta_s, model.mass)
    assert p.omega_eta == pytest.approx(102.31, abs=0.005)  # Table F.3, 2 decimals printed
    assert p.omega_zeta == pytest.approx(86.77, abs=0.005)
    assert p.omega_av == pytest.approx(94.86, abs=0.005)
    assert p.mu == pytest.approx(0.1632, abs=0.00005)
    sys = model.assemble()
    for rpm in (300, 900, 1200):
        W = rpm * RPM_TO_RAD_S
        lam = eigen_constant(sys, W).info["eigenvalues_system_frame"]
        ref = p.eigenvalues_rotating(W)
        key = lambda x: x[np.lexsort((np.round(x.real, 6), np.round(x.imag, 6)))]  # noqa: E731
        assert key(lam) == pytest.approx(key(ref), abs=1e-7 * p.omega_av)
    # 2) unstable range through the sweep API: brentq to 0.01 rpm + the print's 0.05 rpm
    st = stability(model, rpm_grid(0, 1500, 50), rpm_tol=0.01)
    assert len(st.unstable_ranges_rpm) == 1
    assert st.unstable_ranges_rpm[0] == pytest.approx((828.6, 977.0), abs=0.06)
    # 3) gravity resonance from the refined response peak (xatol 0.01 rpm + print 0.05 rpm)
    res = response_sweep(
        model, rpm_grid(100, 1500, 50), load="gravity", rpm_tol=0.01, flag_unstable=False
    )
    assert np.min(np.abs(peaks_of(res, "disk_z", 2) - 446.8)) < 0.06


# --------------------------------------------------------------------------- Table 7.1 (FEM)

# Table 7.1 FEM columns, rotating-frame natural frequencies [rad/s]: (1st, 2nd) per speed
SPEEDS_7_1 = (500, 600, 700, 800, 850, 900, 950, 1000, 1100)
TABLE_7_1 = {
    "euler-bernoulli": [
        (39.58, 145.92),
        (28.94, 156.32),
        (17.97, 166.74),
        (4.98, 177.17),
        (0, 182.39),
        (0, 187.61),
        (0, 192.84),
        (9.00, 198.06),
        (20.89, 208.52),
    ],
    "rayleigh": [
        (39.58, 145.92),
        (28.94, 156.32),
        (17.97, 166.74),
        (4.97, 177.17),
        (0, 182.39),
        (0, 187.61),
        (0, 192.84),
        (9.00, 198.06),
        (20.89, 208.52),
    ],
    "timoshenko": [
        (39.55, 145.89),
        (28.91, 156.29),
        (17.94, 166.70),
        (4.92, 177.14),
        (0, 182.36),
        (0, 187.58),
        (0, 192.80),
        (9.04, 198.03),
        (20.92, 208.48),
    ],
}


@pytest.fixture(scope="module")
def laval_fe():
    return load_model(MODELS / "laval_rigid.toml")


@pytest.mark.parametrize("theory", sorted(TABLE_7_1))
def test_table_7_1_fem(laval_fe, theory):
    model = dataclasses.replace(laval_fe, beam_theory=theory)
    sec = model.sections[0]
    assert sum(s.n_elements for s in model.sections) == 6  # Table 7.1 uses 6 elements
    if theory == "timoshenko":  # the assumptions stated in the module docstring
        assert sec.material.G == pytest.approx(2.1e11 / 2.6, rel=1e-12)
        assert sec.section.shear_coefficient == pytest.approx(0.82)
    sys = model.assemble()
    assert sys.frame == "rotating" and not sys.is_periodic
    for rpm, (f1, f2) in zip(SPEEDS_7_1, TABLE_7_1[theory], strict=True):
        lam = eigen_constant(sys, rpm * RPM_TO_RAD_S).info["eigenvalues_system_frame"]
        f = np.sort(np.abs(lam.imag))[::2]  # rotating-frame frequencies, each once
        # every FEM value within 0.01 rad/s (Table 7.1 prints 2 decimals)
        assert f[:2] == pytest.approx([f1, f2], abs=0.01), f"{theory} at {rpm} rpm"


def test_fem_unbalance_and_gravity_resonances(laval_fe):
    # thesis 7.1.1: unbalance resonances 814 (zeta) and 960 rpm (eta), gravity 439 rpm,
    # "for all three beam theories"; unbalance at 45 deg so both directions are excited
    # (fig. 4.18 uses beta = pi/4). Tolerance 0.5 rpm; peaks refined to 0.01 rpm.
    for theory in ("euler-bernoulli", "rayleigh", "timoshenko"):
        disks = tuple(dataclasses.replace(d, unbalance_phase_deg=45.0) for d in laval_fe.disks)
        model = dataclasses.replace(laval_fe, beam_theory=theory, disks=type(laval_fe.disks)(disks))
        res = response_sweep(
            model, rpm_grid(300, 1200, 50), load="both", rpm_tol=0.01, flag_unstable=False
        )
        ones = peaks_of(res, "disk_z", 1)
        for target in (814.0, 960.0):
            assert np.min(np.abs(ones - target)) < 0.5, (theory, target, ones)
        assert np.min(np.abs(peaks_of(res, "disk_z", 2) - 439.0)) < 0.5, theory
        # the unbalance resonances are the stability limits (thesis 7.1.1 / 4.1.1)
        st = stability(model, rpm_grid(300, 1200, 50), rpm_tol=0.01)
        ((lo, hi),) = st.unstable_ranges_rpm
        assert (lo, hi) == pytest.approx(sorted(ones[(ones > 700) & (ones < 1100)]), abs=0.05)


# --------------------------------------------------------------------------- F.2 uniform rigid


def within(value, printed, rel=0.01, print_half_unit=0.0):
    """|value - printed| <= max(1 % of printed, half a unit of the printed last digit)."""
    return abs(value - printed) <= max(rel * printed, print_half_unit)


F2_GRID = np.concatenate([rpm_grid(0, 2900, 100), rpm_grid(3000, 30000, 500)])


@pytest.fixture(scope="module")
def f2():
    model = load_model(MODELS / "f2_uniform_rigid.toml")
    assert model.beam_theory == "timoshenko"
    return model


@pytest.mark.slow
def test_f2_uniform_rigid_unstable_ranges(f2):
    # coarse grid, finer where the first range (350 rpm wide) lies: an undamped range
    # between two grid points cannot be seen (growth is exactly 0 around it)
    st = stability(f2, F2_GRID, rpm_tol=1.0)
    ranges = st.mode_ranges_rpm
    assert len(ranges) == 3, ranges
    (a0, a1), (b0, b1), (c0, c1) = ranges
    # section 7.2.1.1: 1190-1540, 1.9e4-2.5e4, 2.2e4-2.8e4 rpm, each within 1 %
    assert within(a0, 1190) and within(a1, 1540)
    assert within(b1, 2.5e4) and within(c0, 2.2e4) and within(c1, 2.8e4)
    # 1.9e4 is printed with 2 significant digits: the FE value (19482 rpm, +2.5 %) is within
    # the print's half unit (500 rpm) but not within 1 % -- reported to the lead
    assert within(b0, 1.9e4, print_half_unit=500.0)
    # the union of the overlapping mode ranges is what "unstable_ranges_rpm" gives
    assert len(st.unstable_ranges_rpm) == 2
    assert st.unstable_ranges_rpm[1] == pytest.approx((b0, c1))


def test_f2_uniform_rigid_resonances(f2):
    disks = tuple(dataclasses.replace(d, unbalance_phase_deg=45.0) for d in f2.disks)
    model = dataclasses.replace(f2, disks=type(f2.disks)(disks))
    res = response_sweep(model, F2_GRID[1:], load="both", rpm_tol=1.0, flag_unstable=False)
    ones = peaks_of(res, "disk_z", 1)
    # unbalance: 1190/1540 (zeta/eta, 1st mode) and 2.2e4/2.8e4 rpm (5th mode), within 1 %
    for target in (1190.0, 1540.0, 2.2e4, 2.8e4):
        assert np.min(np.abs(ones - target)) <= 0.01 * target, (target, ones)
    # gravity: 670 rpm within 1 %; 1.2e4 printed with 2 digits: the 2X peak (12163 rpm, +1.4 %)
    # is within the print's half unit (500 rpm) -- reported to the lead
    twos = peaks_of(res, "disk_z", 2)
    assert np.min(np.abs(twos - 670.0)) <= 6.7
    assert np.min(np.abs(twos - 1.2e4)) <= 500.0
    assert np.any(np.abs(twos - 1.2e4) <= 0.02 * 1.2e4)
