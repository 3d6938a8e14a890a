"""Thesis chapter 4.2.2 and Table 7.2: the F.1 Laval rotor on anisotropic elastic bearings.

Model (Appendix F.1, §4.2): disk 2.125 kg at mid-span of a 0.446 m shaft, k = 48 E I / L^3 per
principal direction (I from Table F.1), two bearings of k_yb = 11.52 kN/m, k_zb = 93.3e3 kN/m
each in series with the shaft, no damping (§4.2.2 reports zero real parts outside the
unstable ranges), eccentricity 1 mm.

Like with like:
* chapter 4's ranges and resonances: linearized stiffness (eq. 3.24), U = 1, plain criterion
  (max real part over all 2N(2U+1) eigenvalues), fixed frame;
* Table 7.2's analytical column: exact stiffness (eq. 3.17), U = 2 (the smallest U >= 2).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
import scipy.signal

from rotorlab.model import load_model
from rotorlab.model.laval_periodic import LavalParameters, laval_periodic_system
from rotorlab.solve.hill import eigen_hill, response_hill
from rotorlab.units import RPM_TO_RAD_S

RPM = RPM_TO_RAD_S  # rad/s per rpm
E, L = 2.1e11, 0.446
F1 = LavalParameters(
    mass_kg=2.125,
    k_eta_s=48 * E * 1.9576e-10 / L**3,
    k_zeta_s=48 * E * 1.4082e-10 / L**3,
    k_yb=11.52e3,
    k_zb=93.3e6,
    unbalance_kg_m=2.125 * 1e-3,
    gravity_m_s2=(0.0, 9.81),
)
GROWTH_TOL = 1e-6  # 1/s; undamped: stable speeds give |Re| ~ 1e-12, zones reach ~1-10 1/s


def _ranges(system, rpm_grid, **opts) -> list[tuple[float, float]]:
    """Unstable ranges from a grid scan, edges bisected to 0.01 rpm."""

    def unstable(r: float) -> bool:
        return eigen_hill(system, r * RPM, **opts).max_growth > GROWTH_TOL

    flags = np.array([unstable(r) for r in rpm_grid])
    edges = []
    for i in np.nonzero(flags[1:] != flags[:-1])[0]:
        a, b = rpm_grid[i], rpm_grid[i + 1]
        fa = flags[i]
        while b - a > 0.01:
            c = 0.5 * (a + b)
            if unstable(c) == fa:
                a = c
            else:
                b = c
        edges.append(0.5 * (a + b))
    assert len(edges) % 2 == 0 and not flags[0]
    return list(zip(edges[::2], edges[1::2], strict=True))


def _peaks(system, load: str, rpm_grid, **opts) -> list[float]:
    """Local maxima of the disk response (sum of |Q_n|), refined by bounded Brent to 0.01 rpm."""

    def amp(r: float) -> float:
        q = response_hill(system, r * RPM, load=load, **opts).dof_harmonics
        return float(sum(np.linalg.norm(v) for v in q.values()))

    a = np.array([amp(r) for r in rpm_grid])
    out = []
    for i in scipy.signal.argrelmax(np.log(a))[0]:
        res = scipy.optimize.minimize_scalar(
            lambda r: -math.log(amp(r)),
            bounds=(rpm_grid[i - 1], rpm_grid[i + 1]),
            method="bounded",
            options={"xatol": 0.01},
        )
        out.append(float(res.x))
    return out


def _floquet_growth(system, omega: float) -> float:
    """Independent check: monodromy over pi/Omega by solve_ivp (DOP853, rtol 1e-12)."""
    T = math.pi / omega

    def rhs(t, y):
        X = y.reshape(4, 4)
        K = system.K.evaluate(omega, t) / F1.mass_kg
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, np.zeros((2, 2))]])
        return (A @ X).ravel()

    sol = scipy.integrate.solve_ivp(
        rhs, (0, T), np.eye(4).ravel(), rtol=1e-12, atol=1e-13, method="DOP853"
    )
    mult = np.linalg.eigvals(sol.y[:, -1].reshape(4, 4))
    return float(np.max(np.log(np.abs(mult))) / T)


MODEL = Path(__file__).resolve().parents[2] / "analysis" / "models" / "laval2dof_aniso.toml"


@pytest.fixture(scope="module")
def linearized():
    # the shipped model file (its matrices equal F1's: tests/model/test_laval_periodic.py)
    return load_model(MODEL).assemble(frame="fixed", stiffness="linearized")


def test_six_unstable_ranges_linearized_U1_plain_criterion(linearized):
    # Thesis §4.2.2: 326-331, 387-391, 447-450, 608-711, 748-829, 875-946 rpm. Tolerance 1 rpm
    # (the thesis prints whole rpm). The last edge computes to ~948.4 rpm; the printed 946
    # contradicts the thesis' own 948 rpm unbalance resonance at that edge, so it is checked
    # against 948.
    got = _ranges(linearized, np.arange(250.0, 1100.0, 1.0), harmonics=1, criterion="max_real")
    thesis = [(326, 331), (387, 391), (447, 450), (608, 711), (748, 829), (875, 948)]
    print(
        "linearized U=1 plain ranges [rpm]:",
        [(round(float(a), 2), round(float(b), 2)) for a, b in got],
    )
    assert len(got) == 6, got
    for (lo, hi), (tlo, thi) in zip(got, thesis, strict=True):
        assert abs(lo - tlo) <= 1.0 and abs(hi - thi) <= 1.0, (lo, hi, tlo, thi)


def test_unbalance_and_gravity_resonances_linearized_U1(linearized):
    # Thesis §4.2.2: unbalance maxima 219, 299 (3X, "redundant eigenvalues"), 609, 711, 875,
    # 948 rpm; gravity maxima 331, 450 rpm. Tolerance 1.5 rpm (whole-rpm print + grid reading).
    unb = _peaks(linearized, "unbalance", np.arange(150.0, 1050.0, 1.0), harmonics=1)
    grav = _peaks(linearized, "gravity", np.arange(150.0, 1050.0, 1.0), harmonics=1)
    print("linearized U=1 unbalance peaks [rpm]:", [round(float(x), 2) for x in unb])
    print("linearized U=1 gravity peaks [rpm]:", [round(float(x), 2) for x in grav])
    for want, got in (([219, 299, 609, 711, 875, 948], unb), ([331, 450], grav)):
        assert len(got) == len(want), got
        for w, g in zip(want, got, strict=True):
            assert abs(g - w) <= 1.5, (w, g)


def test_table_7_2_analytical_column_exact_stiffness():
    # Table 7.2 (700 rpm, analytical): 52.82, 70.04, 76.57, 93.78 rad/s = the two basic whirl
    # frequencies and their copies 2 Omega - omega. Exact stiffness, U = 2; 0.01 rad/s (print).
    sysm = laval_periodic_system(F1, frame="fixed", stiffness="exact")
    W = 700 * RPM
    for U in (2, "auto"):
        e = eigen_hill(sysm, W, harmonics=U)
        assert e.max_growth < GROWTH_TOL  # stable at 700 rpm with the exact stiffness
        lam = np.concatenate([e.eigenvalues, e.redundant])
        f = np.sort(lam.imag[(lam.imag > 0) & (lam.imag < 2 * W)])
        print(f"Table 7.2 exact, U={e.info['harmonics']}: {np.round(f[:4], 4)} rad/s")
        np.testing.assert_allclose(f[:4], [52.82, 70.04, 76.57, 93.78], atol=0.01)
        basic = np.sort(e.eigenvalues.imag[e.eigenvalues.imag > 0])
        np.testing.assert_allclose(basic, [70.04, 93.78], atol=0.01)
    assert e.info["converged"]


@pytest.mark.slow
def test_exact_converged_model_ranges_cross_checked_by_floquet():
    # What the exact, converged model says (not a thesis number): ranges from the robust
    # basic criterion with U by convergence, and an independent Floquet monodromy (solve_ivp,
    # rtol 1e-12) must agree at the midpoints (unstable) and 1 rpm outside each edge (stable).
    sysm = laval_periodic_system(F1, frame="fixed", stiffness="exact")
    got = _ranges(sysm, np.arange(250.0, 1100.0, 2.0))
    assert 3 <= len(got) <= 6
    for lo, hi in got:
        mid = 0.5 * (lo + hi) * RPM
        g_h = eigen_hill(sysm, mid).max_growth
        assert g_h > 0 and _floquet_growth(sysm, mid) == pytest.approx(g_h, abs=1e-6)
        for r in (lo - 1.0, hi + 1.0):
            assert _floquet_growth(sysm, r * RPM) < 1e-6
    # the linearized main zones are wider than the exact ones (App. D linearization overstates
    # the coupling for this rotor, k0s ~ 2 k_yb)
    main = [r for r in got if r[1] - r[0] > 10]
    assert len(main) == 3
    print(
        "exact converged unstable ranges [rpm]:",
        [(round(float(a), 2), round(float(b), 2)) for a, b in got],
    )


def test_narrow_tongues_of_the_exact_model_found_from_a_coarse_grid():
    # The undamped exact model has growth identically 0 around its narrow tongues, so a grid
    # scan cannot see them; the multiplier-gap search (rotorlab.solve.tongues.narrow_unstable_ranges)
    # finds them from a 10 rpm grid. Each must be narrower than 0.5 rpm and be confirmed by the
    # independent Floquet monodromy at its midpoint (growth > 0, agreement 1e-6 1/s).
    from rotorlab.solve.tongues import narrow_unstable_ranges

    sysm = laval_periodic_system(F1, frame="fixed", stiffness="exact")
    found = narrow_unstable_ranges(sysm, np.arange(300.0, 480.0, 10.0) * RPM, growth_tol=GROWTH_TOL)
    assert found, "no narrow tongue found"
    for lo, hi in found:
        width = (hi - lo) / RPM
        assert 0 < width < 0.5
        mid = 0.5 * (lo + hi)
        fl = _floquet_growth(sysm, mid)
        assert fl > 0 and eigen_hill(sysm, mid).max_growth == pytest.approx(fl, abs=1e-6)
    print(
        "exact-model narrow tongues [rpm]:",
        [(round(float(a / RPM), 4), round(float(b / RPM), 4)) for a, b in found],
    )


@pytest.mark.slow
def test_linearized_model_converged_vs_U1(linearized):
    # The thesis' U = 1 is a truncation of its own linearized model: with U by convergence
    # (basic criterion) the same six ranges remain, shifted by the truncation error. Stated
    # bound: every edge within 4 rpm of the U = 1 edge (measured shifts are 0.3-2.8 rpm).
    u1 = _ranges(linearized, np.arange(250.0, 1100.0, 1.0), harmonics=1, criterion="max_real")
    conv = _ranges(linearized, np.arange(250.0, 1100.0, 1.0))
    print(
        "linearized converged ranges [rpm]:",
        [(round(float(a), 2), round(float(b), 2)) for a, b in conv],
    )
    assert len(conv) == len(u1) == 6
    for (a0, b0), (a1, b1) in zip(u1, conv, strict=True):
        assert abs(a1 - a0) < 4.0 and abs(b1 - b0) < 4.0
