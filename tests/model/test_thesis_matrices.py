"""Fixed-frame harmonic matrices of non-circular parts vs the thesis' App. H.1.4 / H.2.4."""

import numpy as np
import pytest

from rotorlab.model.elements_disk import disk_matrices
from rotorlab.model.elements_shaft import shaft_matrices
from rotorlab.model.frames import clean_terms, convert_matrices

E, L, IE, IZ, RHO, A = 2.1e11, 0.1, 1.2e-7, 2.7e-7, 7850.0, 1e-3


def _fixed(mats):
    scale = float(np.max(np.abs(mats["M"])))
    floors = ({0: scale}, {1: scale}, {2: scale})
    m, c, k = convert_matrices(
        {0: mats["M"]},
        {1: mats["C1"]},
        {0: mats.get("K0", 0 * mats["M"]), 2: mats["K2"]},
        native="rotating",
        target="fixed",
        rotation_sign=1,
    )
    return tuple(
        {key: a for key, a in clean_terms(t, floor=f).items() if np.any(a)}
        for t, f in zip((m, c, k), floors, strict=True)
    )


def test_noncircular_shaft_fixed_frame_is_thesis_h14():
    el = shaft_matrices(
        length=L,
        E=E,
        G=8e10,
        rho=RHO,
        area=A,
        I_eta=IE,
        I_zeta=IZ,
        J_p=IE + IZ,
        kappa=0.9,
        beta=0.0,
        theory="euler-bernoulli",
    )
    M, C, K = _fixed({k: v[0] for k, v in el.items()})
    # eq. 6.49: K = K0 + dK_{+1} e^{j 2 Omega t} + conj, with (App. H.1.4, beta = 0)
    # k_i0 = (k_i,eta + k_i,zeta)/2, dk_i = (k_i,eta - k_i,zeta)/2; k_1 = 12EI/L^3 ... (eta plane uses I_zeta)
    k = {
        i: (c * E * IZ / L**p, c * E * IE / L**p)
        for i, (c, p) in {1: (12, 3), 2: (6, 2), 3: (4, 1), 4: (2, 1)}.items()
    }
    d = {i: 0.5 * (a - b) for i, (a, b) in k.items()}
    k0 = {i: 0.5 * (a + b) for i, (a, b) in k.items()}
    j = 1j
    row1 = 0.5 * np.array([d[1], -j * d[1], j * d[2], d[2], -d[1], j * d[1], j * d[2], d[2]])
    row3 = 0.5 * np.array([j * d[2], d[2], -d[3], j * d[3], -j * d[2], -d[2], -d[4], j * d[4]])
    row8 = 0.5 * np.array([d[2], -j * d[2], j * d[4], d[4], -d[2], j * d[2], j * d[3], d[3]])
    # exact algebra on both sides: 1e-12 relative
    for got, want in ((K[(0, 1)][0], row1), (K[(0, 1)][2], row3), (K[(0, 1)][7], row8)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * abs(d[1]))
    np.testing.assert_allclose(
        K[(0, 0)][0, [0, 3, 4, 7]], [k0[1], k0[2], -k0[1], k0[2]], rtol=1e-12
    )
    np.testing.assert_allclose(
        K[(0, 0)][2, [1, 2, 5, 6]], [-k0[2], k0[3], k0[2], k0[4]], rtol=1e-12
    )
    # Euler-Bernoulli: translation mass is isotropic -> M constant, no gyroscopic terms, and
    # the rotating-frame Coriolis/centrifugal terms cancel completely in the fixed frame
    assert set(M) == {(0, 0)} and not C and set(K) == {(0, 0), (0, 1), (0, -1)}


def test_noncircular_disk_fixed_frame_is_thesis_h24_plus_mdot():
    m, jp, je, jz = 3.0, 0.05, 0.02, 0.035
    M, C, _ = _fixed(disk_matrices(mass=m, J_p=jp, J_eta=je, J_zeta=jz))
    j0, dj = 0.5 * (je + jz), 0.5 * (je - jz)
    np.testing.assert_allclose(M[(0, 0)], np.diag([m, m, j0, j0]), rtol=1e-14)
    expect = np.zeros((4, 4), dtype=complex)
    expect[2:, 2:] = 0.5 * np.array([[dj, -1j * dj], [-1j * dj, -dj]])  # App. H.2.4, beta = 0
    np.testing.assert_allclose(M[(0, 1)], expect, atol=1e-15)
    g = np.zeros((4, 4))
    g[2, 3], g[3, 2] = jp, -jp  # App. H.2.4: G_D = Omega J_x [[0, 1], [-1, 0]] on (psi, theta)
    np.testing.assert_allclose(C[(1, 0)], g, atol=1e-15)
    # beyond the thesis: a time-varying inertia adds dM/dt to the velocity matrix
    # (d/dt (M(t) q') = M q'' + M' q'); M' = j 2 Omega dM_{+1} e^{j 2 Omega t} + conj
    np.testing.assert_allclose(C[(1, 1)], 2j * M[(0, 1)], atol=1e-15)


@pytest.mark.parametrize("beta_deg", [0.0, 30.0, 90.0])
def test_section_orientation_turns_the_harmonic(beta_deg):
    # a section turned by beta shifts the 2-Omega harmonic by e^{j 2 beta} (its principal
    # axis passes +y at t = -beta/Omega); the mean part is unchanged
    base = shaft_matrices(
        length=L,
        E=E,
        G=8e10,
        rho=RHO,
        area=A,
        I_eta=IE,
        I_zeta=IZ,
        J_p=IE + IZ,
        kappa=0.9,
        beta=0.0,
        theory="rayleigh",
    )
    turned = shaft_matrices(
        length=L,
        E=E,
        G=8e10,
        rho=RHO,
        area=A,
        I_eta=IE,
        I_zeta=IZ,
        J_p=IE + IZ,
        kappa=0.9,
        beta=np.radians(beta_deg),
        theory="rayleigh",
    )
    _, _, k0 = _fixed({k: v[0] for k, v in base.items()})
    _, _, k1 = _fixed({k: v[0] for k, v in turned.items()})
    np.testing.assert_allclose(k1[(0, 0)], k0[(0, 0)], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(
        k1[(0, 1)], k0[(0, 1)] * np.exp(2j * np.radians(beta_deg)), rtol=1e-10, atol=1e-6
    )
