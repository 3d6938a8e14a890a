"""Hill's method: eigenvalues, basic-eigenvalue selection, truncation control, forced responses."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.optimize

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.laval_periodic import LavalParameters, laval_periodic_system
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.hill import eigen_hill, response_hill
from rotorlab.units import RPM_TO_RAD_S

RPM = RPM_TO_RAD_S  # rad/s per rpm
E, L = 2.1e11, 0.446
K_ETA = 48 * E * 1.9576e-10 / L**3
K_ZETA = 48 * E * 1.4082e-10 / L**3


def _f1(**kw) -> LavalParameters:
    base = dict(
        mass_kg=2.125,
        k_eta_s=K_ETA,
        k_zeta_s=K_ZETA,
        k_yb=11.52e3,
        k_zb=93.3e6,
        unbalance_kg_m=2.125e-3,
        gravity_m_s2=(0.0, 9.81),
    )
    base.update(kw)
    return LavalParameters(**base)


def _floquet_growth(system: PeriodicSystem, omega: float) -> float:
    """Independent check: monodromy over pi/Omega by solve_ivp (rtol 1e-12)."""
    n = system.ndof
    T = math.pi / omega

    def rhs(t, y):
        X = y.reshape(2 * n, 2 * n)
        M = system.M.evaluate(omega, t)
        C = system.C.evaluate(omega, t)
        K = system.K.evaluate(omega, t)
        A = np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]]
        )
        return (A @ X).ravel()

    sol = scipy.integrate.solve_ivp(
        rhs, (0, T), np.eye(2 * n).ravel(), rtol=1e-12, atol=1e-13, method="DOP853"
    )
    mult = np.linalg.eigvals(sol.y[:, -1].reshape(2 * n, 2 * n))
    return float(np.max(np.log(np.abs(mult))) / T)


def _mathieu(omega0=10.0, eps=0.3, zeta=0.01, mass_mod=0.0) -> PeriodicSystem:
    k = {
        (0, 0): np.array([[omega0**2]]),
        (0, 1): np.array([[0.5 * eps * omega0**2]]),
        (0, -1): np.array([[0.5 * eps * omega0**2]]),
    }
    m = {(0, 0): np.array([[1.0]])}
    if mass_mod:
        m[(0, 1)] = m[(0, -1)] = np.array([[0.5 * mass_mod]])
    return PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix(1, m),
        C=PeriodicMatrix.constant(np.array([[2 * zeta * omega0]])),
        K=PeriodicMatrix(1, k),
    )


def _first_order_eigs(system: PeriodicSystem, omega: float) -> np.ndarray:
    Mk, Ck, Kk = system.matrices(omega)
    n = system.ndof
    A = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-np.linalg.solve(Mk[0], Kk[0]), -np.linalg.solve(Mk[0], Ck[0])],
        ]
    )
    return np.linalg.eigvals(A)


def _constant_rotor() -> PeriodicSystem:
    # 2-DOF circular rotor on anisotropic damped bearings with cross coupling (fixed frame)
    K = np.array([[1.2e4, 3e3], [-2e3, 2.5e4]])
    C = np.array([[8.0, 1.0], [1.0, 12.0]])
    G = np.array([[0.0, 0.3], [-0.3, 0.0]])
    f = 0.5 * np.array([1.0, -1j]) * 1e-3
    return PeriodicSystem(
        frame="fixed",
        M=PeriodicMatrix.constant(2.0 * np.eye(2)),
        C=PeriodicMatrix(2, {(0, 0): C, (1, 0): G}),
        K=PeriodicMatrix.constant(K),
        loads={"unbalance": PeriodicForce(2, {(2, 1): f, (2, -1): np.conj(f)})},
        probes=(ProbeMap("p", 0.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),),
    )


def _same_set(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.sort_complex(np.asarray(a)), np.asarray(b)
    d = np.abs(a[:, None] - b[None, :])
    r, c = scipy.optimize.linear_sum_assignment(d)
    return float(d[r, c].max())


def test_U0_on_constant_system_is_the_first_order_eigenproblem():
    # independent reference: numpy eig of the 2N x 2N state matrix; 1e-9 relative (LAPACK rounding)
    sysm = _constant_rotor()
    for omega in (0.0, 50.0, 300.0):
        e = eigen_hill(sysm, omega, harmonics=0)
        ref = _first_order_eigs(sysm, omega)
        assert _same_set(e.eigenvalues, ref) < 1e-9 * np.abs(ref).max()
        assert e.info["harmonics"] == 0 and e.info["converged"]
        assert e.max_growth == pytest.approx(ref.real.max(), abs=1e-9 * np.abs(ref).max())


def test_constant_system_with_harmonics_keeps_basic_and_exposes_shifted_copies():
    # Hill of a constant system: the spectrum is the basic one repeated with shifts j 2 Omega u.
    # The basic selection must return exactly the U = 0 eigenvalues (1e-9 relative).
    sysm = _constant_rotor()
    omega = 60.0
    ref = _first_order_eigs(sysm, omega)
    for U in (1, 3):
        e = eigen_hill(sysm, omega, harmonics=U)
        assert _same_set(e.eigenvalues, ref) < 1e-9 * np.abs(ref).max()
        copies = np.concatenate([ref + 2j * omega * u for u in range(-U, U + 1) if u])
        assert _same_set(e.redundant, copies) < 1e-8 * np.abs(copies).max()
        assert e.modes.shape == (2, 4)


def test_mathieu_growth_matches_floquet():
    # damped Mathieu oscillator around its first (principal) tongue Omega ~ omega0 and the
    # second one Omega ~ omega0 / 2; Hill with converged U vs a solve_ivp monodromy
    # (rtol 1e-12): growth rates agree to 1e-6 1/s (the Hill convergence tolerance is 1e-6
    # relative on eigenvalues of magnitude ~10).
    sysm = _mathieu()
    for omega in (9.0, 9.8, 10.0, 10.4, 11.5, 5.0):
        e = eigen_hill(sysm, omega)
        assert e.info["converged"]
        assert e.max_growth == pytest.approx(_floquet_growth(sysm, omega), abs=1e-6)
    assert (
        eigen_hill(sysm, 10.0).max_growth > 0.3
    )  # inside the tongue: eps*omega0/4 - zeta*omega0 ~ 0.65
    assert eigen_hill(sysm, 12.0).max_growth < 0.0


def test_mathieu_tongue_edges_first_order_closed_form():
    # First-order averaging of x'' + 2 z w0 x' + w0^2 (1 + eps cos 2 W t) x = 0 near W = w0:
    # growth s = -z w0 + sqrt((eps w0^2 / (4 W))^2 - ((w0^2 - W^2) / (2 W))^2). Its edges carry
    # O(eps^2) errors: with eps = 0.05 that is ~ 0.1 % of w0, so we accept 2e-3 relative.
    w0, eps, z = 10.0, 0.05, 0.002
    sysm = _mathieu(w0, eps, z)

    def closed(W):
        return -z * w0 + math.sqrt(
            max((eps * w0**2 / (4 * W)) ** 2 - ((w0**2 - W**2) / (2 * W)) ** 2, 0.0)
        )

    lo_c = scipy.optimize.brentq(closed, 9.7, 10.0)
    hi_c = scipy.optimize.brentq(closed, 10.0, 10.3)
    g = lambda W: eigen_hill(sysm, W).max_growth  # noqa: E731
    lo = scipy.optimize.brentq(g, 9.7, 10.0, xtol=1e-8)
    hi = scipy.optimize.brentq(g, 10.0, 10.3, xtol=1e-8)
    assert lo == pytest.approx(lo_c, rel=2e-3) and hi == pytest.approx(hi_c, rel=2e-3)


def test_periodic_mass_matrix_uses_generalized_form():
    # M(t) periodic (non-circular disk type): Hill (generalized eigenproblem) vs Floquet, 1e-6 1/s
    sysm = _mathieu(mass_mod=0.2, eps=0.0, zeta=0.01)
    for omega in (8.0, 10.0, 10.3):
        assert eigen_hill(sysm, omega).max_growth == pytest.approx(
            _floquet_growth(sysm, omega), abs=1e-6
        )


def test_rigid_bearing_laval_fixed_frame_matches_closed_form_4_5():
    # Non-circular shaft on rigid bearings: periodic in the fixed frame, constant in the
    # rotating one. Hill in the fixed frame must give the closed-form eq. (4.5) growth
    # (max Re of lambda_r) and the unstable range sqrt(1 -+ mu) omega_av (1e-6 relative:
    # Hill convergence tolerance).
    p = _f1(k_yb=math.inf, k_zb=math.inf)
    fx = laval_periodic_system(p, frame="fixed")
    w_av = math.sqrt(0.5 * (K_ETA + K_ZETA) / 2.125)
    mu = (K_ETA - K_ZETA) / (K_ETA + K_ZETA)
    for W in (0.5 * w_av, 0.95 * w_av, w_av, 1.05 * w_av, 1.5 * w_av):
        disc = w_av * np.sqrt(complex(4 * W**2 + w_av**2 * mu**2))
        lam = np.array([np.sqrt(-(w_av**2 + W**2) + sgn * disc) for sgn in (1, -1)])
        lam = np.concatenate([lam, -lam])
        e = eigen_hill(fx, W)
        assert e.max_growth == pytest.approx(max(lam.real.max(), 0.0), abs=1e-6 * w_av)
        # fixed-frame eigenvalues = rotating ones + j Omega, modulo j 2 Omega
        fixed = lam + 1j * W
        d = [min(abs(x - y - 2j * W * m) for y in fixed for m in (-1, 0, 1)) for x in e.eigenvalues]
        assert max(d) < 1e-5 * w_av
    lo, hi = math.sqrt(1 - mu) * w_av, math.sqrt(1 + mu) * w_av
    assert (
        eigen_hill(fx, lo * (1 + 1e-4)).max_growth > 0
        and eigen_hill(fx, hi * (1 - 1e-4)).max_growth > 0
    )
    assert (
        eigen_hill(fx, lo * (1 - 1e-4)).max_growth < 1e-6
        and eigen_hill(fx, hi * (1 + 1e-4)).max_growth < 1e-6
    )


def test_fixed_and_rotating_frame_hill_agree_on_f1_rotor():
    # The same rotor in both frames (periodic in both): fixed-frame eigenvalues agree modulo
    # j 2 Omega and growth rates agree, both converged (tolerance 1e-5 relative: twice the
    # sum of both convergence tolerances on |lambda| ~ 100 rad/s, plus margin).
    p = _f1(damping=3.0)
    fx = laval_periodic_system(p, frame="fixed")
    rt = laval_periodic_system(p, frame="rotating")
    for rpm in (300.0, 650.0, 900.0):
        W = rpm * RPM
        a, b = eigen_hill(fx, W), eigen_hill(rt, W)
        assert a.info["converged"] and b.info["converged"]
        assert a.max_growth == pytest.approx(b.max_growth, abs=1e-5 * 100)
        d = [
            min(abs(x - y - 2j * W * m) for y in b.eigenvalues for m in (-1, 0, 1))
            for x in a.eigenvalues
        ]
        assert max(d) < 1e-5 * 100


def test_plain_criterion_is_never_below_basic_and_is_named():
    fx = laval_periodic_system(_f1(), frame="fixed", stiffness="linearized")
    for rpm in (200.0, 620.0, 1000.0):
        a = eigen_hill(fx, rpm * RPM, harmonics=1, criterion="max_real")
        b = eigen_hill(fx, rpm * RPM, harmonics=1)
        assert a.info["criterion"] == "max_real" and b.info["criterion"] == "basic"
        assert a.max_growth >= b.max_growth - 1e-12
        assert len(a.eigenvalues) == 4 and len(a.redundant) == 8
    with pytest.raises(ValueError, match="criterion"):
        eigen_hill(fx, 50.0, criterion="largest")


def test_truncation_warning_when_not_converged():
    fx = laval_periodic_system(_f1(), frame="fixed")
    with pytest.warns(ConvergenceWarning, match="not converged"):
        e = eigen_hill(fx, 700 * RPM, tol=1e-300, u_max=fx.max_harmonic + 1)
    assert not e.info["converged"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert eigen_hill(fx, 700 * RPM).info["converged"]


def test_previous_keeps_eigenvalues_continuous_across_speed():
    # Passing the previous speed's result keeps every basic eigenvalue within a small step of
    # one of the previous ones (no jumps of 2 Omega) over a sweep through two zones.
    fx = laval_periodic_system(_f1(damping=1.0), frame="fixed", stiffness="linearized")
    prev = None
    for rpm in np.arange(560.0, 760.0, 4.0):
        e = eigen_hill(fx, rpm * RPM, harmonics=2, previous=prev)
        if prev is not None:
            jump = max(np.min(np.abs(prev.eigenvalues - x)) for x in e.eigenvalues)
            assert jump < 0.25 * 2 * rpm * RPM  # far less than a 2 Omega copy jump
        prev = e


def test_response_constant_system_is_the_direct_solution():
    # U = 0 on a constant system: (K - W^2 M + j W C) Q = F for the +1 order (1e-12 relative)
    sysm = _constant_rotor()
    W = 90.0
    r = response_hill(sysm, W, load="unbalance")
    Mk, Ck, Kk = sysm.matrices(W)
    F = sysm.loads["unbalance"].harmonics(W)[1]
    Q = np.linalg.solve(Kk[0] - W**2 * Mk[0] + 1j * W * Ck[0], F)
    np.testing.assert_allclose(r.dof_harmonics[1], Q, rtol=1e-12)
    np.testing.assert_allclose(r.dof_harmonics[-1], np.conj(Q), rtol=1e-12)
    assert r.probe_orders["p"][1] == pytest.approx(2 * Q[0], rel=1e-12)


@pytest.mark.parametrize("frame", ["fixed", "rotating"])
@pytest.mark.parametrize("load", ["unbalance", "gravity"])
def test_response_satisfies_the_periodic_ode(frame, load):
    # Residual of M q'' + C q' + K q - f at random instants, from the harmonic solution
    # converged to 1e-10: below 1e-8 of |f| (truncation of the response series).
    sysm = laval_periodic_system(_f1(damping=4.0), frame=frame)
    W = 500 * RPM
    r = response_hill(sysm, W, load=load, tol=1e-10, u_max=20)
    assert r.info["converged"]
    rng = np.random.default_rng(3)
    for t in rng.uniform(0, 2 * math.pi / W, 4):
        q = sum(v * np.exp(1j * n * W * t) for n, v in r.dof_harmonics.items())
        qd = sum(1j * n * W * v * np.exp(1j * n * W * t) for n, v in r.dof_harmonics.items())
        qdd = sum(-((n * W) ** 2) * v * np.exp(1j * n * W * t) for n, v in r.dof_harmonics.items())
        res = (
            sysm.M.evaluate(W, t) @ qdd.real
            + sysm.C.evaluate(W, t) @ qd.real
            + sysm.K.evaluate(W, t) @ q.real
            - sysm.loads[load].evaluate(W, t)
        )
        f = np.linalg.norm(sysm.loads[load].evaluate(W, t))
        assert np.linalg.norm(res) < 1e-8 * f


def test_response_orders_and_frames_agree():
    # Fixed-frame unbalance carries odd orders, gravity even orders; the rotating-frame model
    # gives the same fixed-frame probe orders (1e-6 relative: both converged to 1e-10).
    p = _f1(damping=4.0)
    fx = laval_periodic_system(p, frame="fixed")
    rt = laval_periodic_system(p, frame="rotating")
    W = 420 * RPM
    for load, parity in (("unbalance", 1), ("gravity", 0)):
        a = response_hill(fx, W, load=load, tol=1e-10, u_max=20)
        b = response_hill(rt, W, load=load, tol=1e-10, u_max=20)
        for probe in ("disk_y", "disk_z"):
            oa, ob = a.probe_orders[probe], b.probe_orders[probe]
            big = max(abs(v) for v in oa.values())
            assert all(m % 2 == parity for m, v in oa.items() if abs(v) > 1e-9 * big)
            assert (
                len([m for m, v in oa.items() if abs(v) > 1e-6 * big]) >= 3
            )  # 1X, 3X, 5X / 0X, 2X, 4X
            for m in set(oa) | set(ob):
                assert abs(oa.get(m, 0) - ob.get(m, 0)) < 1e-6 * big
    both = response_hill(fx, W, load="both", tol=1e-10, u_max=20)
    u = response_hill(fx, W, load="unbalance", tol=1e-10, u_max=20)
    g = response_hill(fx, W, load="gravity", tol=1e-10, u_max=20)
    assert both.probe_orders["disk_z"][1] == pytest.approx(u.probe_orders["disk_z"][1], rel=1e-9)
    assert both.probe_orders["disk_z"][0] == pytest.approx(g.probe_orders["disk_z"][0], rel=1e-9)


def test_response_unknown_load_is_an_error():
    sysm = _constant_rotor()
    with pytest.raises(SolverError, match="gravity"):
        response_hill(sysm, 10.0, load="gravity")


def test_plain_criterion_truncation_edge_artefact_and_robust_basic():
    # F.1 rotor, exact stiffness, external damping 10 N s/m. At 775 and 875 rpm the plain
    # criterion (max Re over all eigenvalues of the truncated matrix) reports growth ~ +0.01 /
    # +0.02 1/s for U = 2, 3, 5 alike: an eigenvalue of a copy sitting at the truncation edge,
    # which no U removes. The basic criterion and an independent Floquet monodromy agree that
    # the rotor is stable there (1e-6 1/s); inside the zone (780 rpm) all three say unstable,
    # but the plain value is off by 5 %.
    sysm = laval_periodic_system(_f1(damping=10.0), frame="fixed")
    for rpm in (775.0, 875.0):
        W = rpm * RPM
        fl = _floquet_growth(sysm, W)
        assert fl < 0
        for U in (2, 3, 5):
            assert eigen_hill(sysm, W, harmonics=U, criterion="max_real").max_growth > 0.005
        assert eigen_hill(sysm, W, harmonics=3).max_growth == pytest.approx(fl, abs=1e-6)
        assert eigen_hill(sysm, W).max_growth == pytest.approx(fl, abs=1e-6)
    W = 780 * RPM
    fl = _floquet_growth(sysm, W)
    assert eigen_hill(sysm, W).max_growth == pytest.approx(fl, abs=1e-6)
    assert eigen_hill(sysm, W, harmonics=5, criterion="max_real").max_growth > 1.04 * fl


def test_basic_criterion_at_U1_reproduces_the_plain_criterion_on_chapter_4():
    # With U = 1 on the thesis' linearized model both criteria see the same zones (the
    # central-copy rule keeps the unstable exponent whose eigenvector straddles two blocks).
    fx = laval_periodic_system(_f1(), frame="fixed", stiffness="linearized")
    for rpm in (328.0, 389.0, 449.0, 620.0, 650.0, 700.0, 790.0, 900.0, 500.0, 1000.0):
        a = eigen_hill(fx, rpm * RPM, harmonics=1, criterion="max_real").max_growth
        b = eigen_hill(fx, rpm * RPM, harmonics=1).max_growth
        assert (a > 1e-6) == (b > 1e-6), rpm


def test_multiplier_gap_finds_the_undamped_higher_mathieu_tongues():
    # Undamped Mathieu, eps = 0.2: the tongues near Omega = omega0 / 3 and omega0 / 4 are
    # O(eps^3), O(eps^4) narrow (far below the 0.5 rad/s grid step) and the growth is exactly 0
    # around them, so a grid scan sees nothing. The gap search must return both, each
    # confirmed by Floquet at its midpoint (growth > 0, agreement 1e-6 1/s).
    from rotorlab.solve.tongues import multiplier_gap, narrow_unstable_ranges

    sysm = _mathieu(omega0=10.0, eps=0.2, zeta=0.0)
    grid = np.arange(2.0, 4.6, 0.5)
    assert max(eigen_hill(sysm, w).max_growth for w in grid) < 1e-8
    found = narrow_unstable_ranges(sysm, grid, growth_tol=1e-8)
    assert len(found) == 2
    for (lo, hi), centre in zip(found, (10.0 / 4, 10.0 / 3), strict=True):
        assert abs(0.5 * (lo + hi) - centre) < 0.02 * centre and 0 < hi - lo < 0.01
        mid = 0.5 * (lo + hi)
        fl = _floquet_growth(sysm, mid)
        assert fl > 1e-7 and eigen_hill(sysm, mid).max_growth == pytest.approx(fl, abs=1e-6)
    assert multiplier_gap(eigen_hill(sysm, found[1][0])) < 0.01 * multiplier_gap(
        eigen_hill(sysm, 3.0)
    )


def test_fe_rotor_keeps_its_low_modes_among_the_basic_eigenvalues():
    # FE model of the F.1 rotor (28 DOF, analysis/models/laval_aniso.toml): its high bending
    # modes (> 1e3 rad/s) have near-degenerate copies that LAPACK mixes, so a centroid-only
    # selection loses the two low modes. With the averaged-system matching they must be basic:
    # at 700 rpm, U = 2 (Table 7.2's U), 68.17 and 92.05 rad/s (Table 7.2 FEM Rayleigh column;
    # this file uses Euler-Bernoulli, within 0.01 rad/s of it here) and their copies 2 Omega - w
    # among the redundant ones (1e-3 rad/s: converged basic, so the inner copies are exact);
    # the auto truncation converges.
    from pathlib import Path

    from rotorlab.model import load_model

    path = Path(__file__).resolve().parents[2] / "analysis" / "models" / "laval_aniso.toml"
    sysm = load_model(path).assemble(frame="fixed")
    W = 700 * RPM
    e = eigen_hill(sysm, W, harmonics=2)
    pos = np.sort(e.eigenvalues.imag[e.eigenvalues.imag > 0])
    np.testing.assert_allclose(pos[:2], [68.17, 92.05], atol=0.01)
    assert np.sum(e.eigenvalues.imag > 0) == sysm.ndof
    red = e.redundant.imag
    for f in pos[:2]:
        assert np.min(np.abs(red - (2 * W - f))) < 1e-3
    a = eigen_hill(sysm, W)
    assert a.info["converged"] and abs(a.max_growth) < 1e-6


def test_standstill_is_the_frozen_system():
    # Omega = 0: the rotor rests at angle 0, so the eigenvalues are those of K(t=0) and the
    # gravity response is the static sag K(0)^-1 m g (closed form, 1e-12 relative).
    p = _f1(damping=1.0)
    fx = laval_periodic_system(p, frame="fixed")
    e = eigen_hill(fx, 0.0)
    K0 = fx.K.evaluate(0.0, 0.0)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K0 / 2.125, -np.eye(2) / 2.125]])
    assert _same_set(e.eigenvalues, np.linalg.eigvals(A)) < 1e-9 * 100
    r = response_hill(fx, 0.0, load="gravity")
    sag = np.linalg.solve(K0, [0.0, 2.125 * 9.81])
    np.testing.assert_allclose(r.dof_harmonics[0].real, sag, rtol=1e-12)
    assert r.probe_orders["disk_z"][0] == pytest.approx(sag[1], rel=1e-12)
