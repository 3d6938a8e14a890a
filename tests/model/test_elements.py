"""Element-level physics checks (thesis App. G, H; beam formulas)."""

import numpy as np
import pytest

from rotorlab.model.elements_disk import disk_matrices, geometric_disk
from rotorlab.model.elements_shaft import shaft_matrices
from rotorlab.model.frames import pair_rotation_generator
from rotorlab.model.rotor import Bearing, Material, Rotor, ShaftSection
from rotorlab.model.sections import Section, circle, circle_two_flats, rectangle

E, G, RHO = 2.1e11, 8.0e10, 7850.0
L, A, I, KAPPA = 0.1, 1e-3, 2e-7, 0.9


def _thesis_h11(theory):
    """Closed forms of thesis App. H.1.1.1-3 (circular element, fixed frame)."""
    a = 12 * E * I / (KAPPA * G * A * L**2) if theory == "timoshenko" else 0.0
    mu2 = I / (A * L**2) if theory != "euler-bernoulli" else 0.0
    f = 1 / (1 + a) ** 2
    m = {
        "m1": RHO * A * L * f * (13 / 35 + 7 / 10 * a + a * a / 3 + 6 / 5 * mu2),
        "m2": RHO * A * L**2 * f * (11 / 210 + 11 / 120 * a + a * a / 24 + mu2 * (1 / 10 - a / 2)),
        "m3": RHO * A * L * f * (9 / 70 + 3 / 10 * a + a * a / 6 - 6 / 5 * mu2),
        "m4": RHO * A * L**2 * f * (13 / 420 + 3 / 40 * a + a * a / 24 - mu2 * (1 / 10 - a / 2)),
        "m5": RHO
        * A
        * L**3
        * f
        * (1 / 105 + a / 60 + a * a / 120 + mu2 * (2 / 15 + a / 6 + a * a / 3)),
        "m6": RHO
        * A
        * L**3
        * f
        * (1 / 140 + a / 60 + a * a / 120 + mu2 * (1 / 30 + a / 6 - a * a / 6)),
        "k1": 12 * E * I / (L**3 * (1 + a)),
        "k2": 6 * E * I / (L**2 * (1 + a)),
        "k3": E * I * (4 + a) / (L * (1 + a)),
        "k4": E * I * (2 - a) / (L * (1 + a)),
    }
    ip = 2 * I if theory != "euler-bernoulli" else 0.0
    m["g1"] = RHO * ip / L * f * 6 / 5
    m["g2"] = RHO * ip * f * (1 / 10 - a / 2)
    m["g3"] = RHO * L * ip * f * (1 / 30 + a / 6 - a * a / 6)
    m["g4"] = RHO * L * ip * f * (2 / 15 + a / 6 + a * a / 3)
    return m


def _element(theory, *, I_eta=I, I_zeta=I, beta=0.0, G_=G):
    return shaft_matrices(
        length=L,
        E=E,
        G=G_,
        rho=RHO,
        area=A,
        I_eta=I_eta,
        I_zeta=I_zeta,
        J_p=I_eta + I_zeta,
        kappa=KAPPA,
        beta=beta,
        theory=theory,
    )


@pytest.mark.parametrize("theory", ["euler-bernoulli", "rayleigh", "timoshenko"])
def test_circular_element_matches_thesis_appendix_h(theory):
    # Quadrature of the App. G shape functions vs the printed closed forms: both exact,
    # so they must agree to round-off (1e-12 relative).
    c = _thesis_h11(theory)
    mats = _element(theory)
    M, K = mats["M"][0], mats["K0"][0]
    # fixed-frame gyroscopic matrix of a circular element: C1 - 2 M Jn (frames.py)
    Gf = mats["C1"][0] - 2 * M @ pair_rotation_generator(8)
    # App. H.1.1 layout (first row block and a few more entries)
    pairs = [
        (M[0, 0], c["m1"]),
        (M[0, 3], c["m2"]),
        (M[0, 4], c["m3"]),
        (M[0, 7], -c["m4"]),
        (M[3, 3], c["m5"]),
        (M[3, 7], -c["m6"]),
        (M[1, 2], -c["m2"]),
        (M[2, 2], c["m5"]),
        (K[0, 0], c["k1"]),
        (K[0, 3], c["k2"]),
        (K[0, 4], -c["k1"]),
        (K[3, 3], c["k3"]),
        (K[3, 7], c["k4"]),
        (K[1, 2], -c["k2"]),
    ]
    if theory != "euler-bernoulli":
        pairs += [
            (Gf[0, 1], c["g1"]),
            (Gf[0, 2], -c["g2"]),
            (Gf[2, 3], c["g4"]),
            (Gf[2, 7], -c["g3"]),
            (Gf[0, 5], -c["g1"]),
        ]
    else:
        assert np.max(np.abs(Gf)) < 1e-14 * np.max(np.abs(M))  # footnote 50: no gyroscopic terms
    for got, want in pairs:
        assert got == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("theory", ["euler-bernoulli", "rayleigh", "timoshenko"])
def test_symmetry_of_noncircular_rotated_element(theory):
    # M, K0, K2 symmetric, C1 (Coriolis + gyroscopic in the rotating frame) skew:
    # the rotating-frame Lagrangian is energy-consistent. 1e-12 relative = round-off.
    mats = _element(theory, I_eta=1.2e-7, I_zeta=2.7e-7, beta=0.37)
    for k in ("M", "K0", "K2"):
        a = mats[k][0]
        assert np.max(np.abs(a - a.T)) <= 1e-12 * np.max(np.abs(a))
    c1 = mats["C1"][0]
    assert np.max(np.abs(c1 + c1.T)) <= 1e-12 * np.max(np.abs(c1))
    assert np.all(np.linalg.eigvalsh(mats["M"][0]) > 0)


def test_timoshenko_tends_to_rayleigh():
    # the shear parameter a ~ 1/G: once a << 1 the difference must shrink like 1/G
    # (factor 1e-3 per 1000x stiffer shear, to 5 %), towards 0.
    ray = _element("rayleigh", I_eta=1.2e-7, I_zeta=2.7e-7)
    diffs = []
    for g in (8e10, 8e13, 8e16):
        tim = _element("timoshenko", I_eta=1.2e-7, I_zeta=2.7e-7, G_=g)
        diffs.append(
            max(
                np.max(np.abs(tim[k] - ray[k])) / np.max(np.abs(ray[k]))
                for k in ("M", "K0", "C1", "K2")
            )
        )
    assert diffs[0] > 1e-2
    assert diffs[2] / diffs[1] == pytest.approx(1e-3, rel=0.05)
    assert diffs[2] < 1e-6


def test_disk_fixed_frame_is_thesis_h21():
    # circular disk: the rotating-frame matrices transformed to the fixed frame (C - 2 M Jn
    # for a circular part) give App. H.2.1: G = Omega J_p [[0, 1], [-1, 0]] on (psi, theta).
    m, jp, jt = geometric_disk(rho=7850.0, outer_radius=0.1, thickness=0.00861)
    assert m == pytest.approx(2.12336, abs=5e-6)  # Appendix F.1 FE disk mass
    d = disk_matrices(mass=m, J_p=jp, J_eta=jt, J_zeta=jt)
    g = d["C1"] - 2 * d["M"] @ pair_rotation_generator(4)
    expect = np.zeros((4, 4))
    expect[2, 3], expect[3, 2] = jp, -jp
    np.testing.assert_allclose(g, expect, atol=1e-15)
    # fixed-frame Omega^2 stiffness of a circular disk, K2 - M - C1 Jn (frames.py), vanishes:
    # centrifugal and Coriolis terms of the rotating frame cancel exactly
    k_fixed = d["K2"] - d["M"] - d["C1"] @ pair_rotation_generator(4)
    np.testing.assert_allclose(k_fixed, 0.0, atol=1e-15)


def test_section_f1_reproduces_table_f1():
    s = circle_two_flats(diameter=0.008, flat_distance=0.0065, nu=0.3)
    # Table F.1 prints 5 significant digits -> 5e-5 relative
    assert s.area == pytest.approx(4.5507e-5, rel=5e-5)
    assert s.I_eta == pytest.approx(1.4082e-10, rel=5e-5)
    assert s.I_zeta == pytest.approx(1.9576e-10, rel=5e-5)
    r = rectangle(width=0.045, height=0.035, nu=0.3)  # Table F.5
    assert r.I_eta == pytest.approx(1.6078e-7, rel=5e-5) and r.I_zeta == pytest.approx(
        2.6578e-7, rel=5e-5
    )
    f3 = circle_two_flats(diameter=0.0062, flat_distance=0.0058, nu=0.3)  # Table F.11
    assert f3.I_eta == pytest.approx(6.7308e-11, rel=5e-5) and f3.I_zeta == pytest.approx(
        7.2391e-11, rel=5e-5
    )


def test_flat_section_integrals_against_quadrature():
    from scipy.integrate import dblquad

    R, c = 0.004, 0.00325
    s = circle_two_flats(diameter=2 * R, flat_distance=2 * c, nu=0.3)
    lim = (lambda z: -np.sqrt(R * R - z * z), lambda z: np.sqrt(R * R - z * z))
    area = dblquad(lambda y, z: 1.0, -c, c, *lim, epsabs=1e-16)[0]
    i_eta = dblquad(lambda y, z: z * z, -c, c, *lim, epsabs=1e-22)[0]
    i_zeta = dblquad(lambda y, z: y * y, -c, c, *lim, epsabs=1e-22)[0]
    # closed form vs adaptive quadrature: 1e-9 relative (quadrature tolerance)
    assert s.area == pytest.approx(area, rel=1e-9)
    assert s.I_eta == pytest.approx(i_eta, rel=1e-9)
    assert s.I_zeta == pytest.approx(i_zeta, rel=1e-9)


def _beam(theory, n_el, *, bearings, section=None, length=1.0):
    sec = section or circle(diameter=0.05, nu=0.3)
    mat = Material("steel", E, RHO, G)
    return (
        Rotor((ShaftSection(length, n_el, sec, mat),), bearings=bearings, beam_theory=theory),
        sec,
        mat,
    )


def test_static_deflection_simply_supported_and_cantilever():
    P = 1000.0
    for theory in ("euler-bernoulli", "timoshenko"):
        rot, sec, mat = _beam(
            theory, 4, bearings=(Bearing(0.0, rigid=True), Bearing(1.0, rigid=True))
        )
        sysm = rot.assemble("fixed")
        K = sysm.K.harmonics(0.0)[0]
        f = np.zeros(sysm.ndof)
        iz = sysm.dof_labels.index("node2:w")
        f[iz] = P
        w = np.linalg.solve(K, f)[iz]
        exact = P / (48 * E * sec.I_eta)
        if theory == "timoshenko":
            exact += P / (4 * sec.shear_coefficient * mat.G * sec.area)
        # cubic (Timoshenko: exact static shape functions) elements are exact for nodal loads
        assert w == pytest.approx(exact, rel=1e-10)
    # cantilever: clamp node 0 (all four DOFs) of a free-free beam, tip load
    rot, sec, mat = _beam("euler-bernoulli", 3, bearings=())
    sysm = rot.assemble("fixed")
    K = sysm.K.harmonics(0.0)[0]
    keep = [i for i, lab in enumerate(sysm.dof_labels) if not lab.startswith("node0:")]
    Kc = K[np.ix_(keep, keep)]
    labels = [sysm.dof_labels[i] for i in keep]
    f = np.zeros(len(keep))
    f[labels.index("node3:v")] = P
    u = np.linalg.solve(Kc, f)
    assert u[labels.index("node3:v")] == pytest.approx(P / (3 * E * sec.I_zeta), rel=1e-10)
    # tip slope theta = v' = P L^2 / (2 E I)
    assert u[labels.index("node3:theta")] == pytest.approx(P / (2 * E * sec.I_zeta), rel=1e-10)


def test_pinned_pinned_frequency_converges():
    exact = (np.pi / 1.0) ** 2 * np.sqrt(
        E * circle(diameter=0.05, nu=0.3).I_eta / (RHO * circle(diameter=0.05, nu=0.3).area)
    )
    errs = []
    for n in (2, 4, 8, 16):
        rot, _, _ = _beam(
            "euler-bernoulli", n, bearings=(Bearing(0.0, rigid=True), Bearing(1.0, rigid=True))
        )
        s = rot.assemble("fixed")
        from scipy.linalg import eigh

        w2 = eigh(s.K.harmonics(0.0)[0], s.M.harmonics(0.0)[0], eigvals_only=True)
        errs.append(np.sqrt(w2[0]) / exact - 1.0)
    # consistent-mass cubic elements converge from above, monotonically, O(h^4)
    assert all(e > 0 for e in errs)
    assert all(b < a for a, b in zip(errs, errs[1:], strict=False))
    assert errs[2] < 1e-3  # < 0.1 % at 8 elements
    assert errs[2] / errs[3] > 10  # h^4 convergence: factor ~16 per halving


def test_explicit_section_equals_named():
    c = circle(diameter=0.05, nu=0.3)
    e = Section(c.area, c.I_eta, c.I_zeta, c.J_p, c.shear_coefficient)
    mats_c = shaft_matrices(
        length=0.2,
        E=E,
        G=G,
        rho=RHO,
        area=c.area,
        I_eta=c.I_eta,
        I_zeta=c.I_zeta,
        J_p=c.J_p,
        kappa=c.shear_coefficient,
        beta=0.0,
        theory="timoshenko",
    )
    mats_e = shaft_matrices(
        length=0.2,
        E=E,
        G=G,
        rho=RHO,
        area=e.area,
        I_eta=e.I_eta,
        I_zeta=e.I_zeta,
        J_p=e.J_p,
        kappa=e.shear_coefficient,
        beta=1.0,
        theory="timoshenko",
    )
    # a circular element is invariant under a rotation beta of its axes (1e-12 relative)
    for k in mats_c:
        assert np.max(np.abs(mats_c[k] - mats_e[k])) <= 1e-12 * np.max(np.abs(mats_c[k]))
