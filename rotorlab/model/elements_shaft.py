"""Shaft finite elements (thesis ch. 6.1.1, App. G, H.1), in the rotating frame.

DOFs per node, in the thesis' order: ``(v, w, psi, theta)`` = translation along the
first lateral axis (y / eta), translation along the second (z / zeta), rotation
about the first axis, rotation about the second. For Euler-Bernoulli and Rayleigh
beams ``theta = v'`` and ``psi = -w'``. An element has 8 DOFs (left node, right node).

The element matrices are built by Gauss quadrature of the Timoshenko shape functions
(App. G; with ``a = 12 E I / (kappa G A L^2)`` per bending plane, ``a = 0`` for the
Euler-Bernoulli and Rayleigh theories), which reproduces the closed forms of App. H.1.1
for circular sections and stays exact when the two bending planes of a non-circular
Timoshenko element have different shear parameters.

Rotating-frame equations (the frame turning with the shaft, ``s`` = rotation sign)
follow from the Lagrangian of a rotating slice (translation ``u' + s Omega J u``,
slice angular velocity ``(s Omega, psi' - s Omega theta, theta' + s Omega psi)``)::

    M q'' + s Omega C1 q' + (K0 + Omega**2 K2) q = f

    M  = int rho A Nu^T Nu + int Nphi^T diag(rho I_eta, rho I_zeta) Nphi
    C1 = 2 int rho A Nu^T J Nu + int rho (I_eta + I_zeta - J_p) Nphi^T J Nphi
    K2 = -int rho A Nu^T Nu + int Nphi^T diag(rho (J_p - I_zeta), rho (J_p - I_eta)) Nphi

with ``J = [[0, -1], [1, 0]]``. For circular sections this is exactly the thesis'
App. H.1.2 (``c_i = -2 m_i Omega + g_i``, ``k_ii = -m_i Omega^2 + g_i Omega + k_i``).
For non-circular Rayleigh/Timoshenko sections the thesis' App. H.1.3 keeps the circular
form with per-axis values, which gives a symmetric (dissipative-looking) velocity
coupling of the rotary inertia; rotorlab uses the energy-consistent form above (the
difference is of the order of the shaft's rotary inertia anisotropy, far below the
accuracy of every thesis number). Likewise the polar (gyroscopic) coupling of a
non-circular Timoshenko element couples the rotation shape functions of the two planes;
the thesis' ``g_i,eta-zeta`` (H.1.3.1) are a symmetrised form of these integrals (exact for
``g_1`` and whenever ``a_eta = a_zeta``); rotorlab integrates them exactly.
"""

from __future__ import annotations

import numpy as np

BEAM_THEORIES = ("euler-bernoulli", "rayleigh", "timoshenko")

_J2 = np.array([[0.0, -1.0], [1.0, 0.0]])
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_XI = 0.5 * (_GAUSS_X + 1.0)
_WQ = 0.5 * _GAUSS_W


def node_rotation(beta: np.ndarray | float, ndof_nodes: int = 2) -> np.ndarray:
    """Block-diagonal rotation ``T_n(beta)`` acting on ``(v, w)`` and ``(psi, theta)`` pairs.

    Returns shape ``(..., 4*ndof_nodes, 4*ndof_nodes)`` for ``ndof_nodes`` nodes.
    """
    beta = np.asarray(beta, dtype=float)
    c, s = np.cos(beta), np.sin(beta)
    r = np.zeros(beta.shape + (2, 2))
    r[..., 0, 0], r[..., 0, 1], r[..., 1, 0], r[..., 1, 1] = c, -s, s, c
    n = 2 * ndof_nodes
    out = np.zeros(beta.shape + (2 * n, 2 * n))
    for b in range(n):
        out[..., 2 * b : 2 * b + 2, 2 * b : 2 * b + 2] = r
    return out


def _plane_functions(xi: np.ndarray, a: np.ndarray, length: np.ndarray):
    """Timoshenko shape functions of one bending plane (App. G).

    Nodal order ``(d1, r1, d2, r2)`` with displacement d and section rotation r
    (``r = d'`` when ``a = 0``). Returns ``Nd, Nr, dNd/dx, dNr/dx`` with shape
    ``(ne, nq, 4)`` for ``xi`` of shape ``(nq,)`` and ``a, length`` of shape ``(ne,)``.
    """
    x = xi[None, :]
    a = a[:, None]
    L = length[:, None]
    f = 1.0 / (1.0 + a)
    nd = np.stack(
        [
            f * (1 - 3 * x**2 + 2 * x**3 + a * (1 - x)),
            f * L * (x - 2 * x**2 + x**3 + 0.5 * a * (x - x**2)),
            f * (3 * x**2 - 2 * x**3 + a * x),
            f * L * (-(x**2) + x**3 - 0.5 * a * (x - x**2)),
        ],
        axis=-1,
    )
    dnd = np.stack(
        [
            f * (-6 * x + 6 * x**2 - a) / L,
            f * (1 - 4 * x + 3 * x**2 + 0.5 * a * (1 - 2 * x)),
            f * (6 * x - 6 * x**2 + a) / L,
            f * (-2 * x + 3 * x**2 - 0.5 * a * (1 - 2 * x)),
        ],
        axis=-1,
    )
    nr = np.stack(
        [
            f * 6 * (x**2 - x) / L,
            f * (1 - 4 * x + 3 * x**2 + a * (1 - x)),
            -f * 6 * (x**2 - x) / L,
            f * (-2 * x + 3 * x**2 + a * x),
        ],
        axis=-1,
    )
    dnr = np.stack(
        [
            f * 6 * (2 * x - 1) / L**2 + 0 * x,
            f * (-4 + 6 * x - a) / L,
            -f * 6 * (2 * x - 1) / L**2 + 0 * x,
            f * (-2 + 6 * x + a) / L,
        ],
        axis=-1,
    )
    return nd, nr, dnd, dnr


def shape_matrices(
    xi: np.ndarray, length: np.ndarray, a_eta: np.ndarray, a_zeta: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Field interpolation in the element's principal axes.

    Returns ``Nu, Nphi, Bb, Bs`` of shape ``(ne, nq, 2, 8)``: translations (eta, zeta),
    rotations (psi, theta), curvatures (psi', theta') and shear strains
    (v' - theta, w' + psi), each as rows acting on the 8 element DOFs.
    ``a_eta`` is the shear parameter of the x-eta plane (v, theta; uses I_zeta).
    """
    ne, nq = length.shape[0], xi.shape[0]
    nd_e, nr_e, dnd_e, dnr_e = _plane_functions(xi, a_eta, length)
    nd_z, nr_z, dnd_z, dnr_z = _plane_functions(xi, a_zeta, length)
    nu = np.zeros((ne, nq, 2, 8))
    nphi = np.zeros((ne, nq, 2, 8))
    bb = np.zeros((ne, nq, 2, 8))
    bs = np.zeros((ne, nq, 2, 8))
    # x-eta plane: (v, theta) at columns (0, 3, 4, 7), sign +1 on the rotation
    cols_e = [0, 3, 4, 7]
    # x-zeta plane: (w, -psi) at columns (1, 2, 5, 6)
    cols_z = [1, 2, 5, 6]
    sgn_z = np.array([1.0, -1.0, 1.0, -1.0])
    nu[:, :, 0, cols_e] = nd_e
    nphi[:, :, 1, cols_e] = nr_e  # theta
    bb[:, :, 1, cols_e] = dnr_e  # theta'
    bs[:, :, 0, cols_e] = dnd_e - nr_e  # v' - theta
    nu[:, :, 1, cols_z] = nd_z * sgn_z
    nphi[:, :, 0, cols_z] = -nr_z * sgn_z  # psi = -(rotation of the x-zeta plane)
    bb[:, :, 0, cols_z] = -dnr_z * sgn_z  # psi'
    bs[:, :, 1, cols_z] = (dnd_z - nr_z) * sgn_z  # w' + psi
    return nu, nphi, bb, bs


def shear_parameters(
    E: np.ndarray,
    G: np.ndarray,
    area: np.ndarray,
    I_eta: np.ndarray,
    I_zeta: np.ndarray,
    kappa: np.ndarray,
    length: np.ndarray,
    theory: str,
) -> tuple[np.ndarray, np.ndarray]:
    """``(a_eta, a_zeta)``: ``12 E I_zeta / (kappa G A L^2)`` and the same with ``I_eta``."""
    if theory != "timoshenko":
        z = np.zeros_like(np.asarray(length, dtype=float))
        return z, z.copy()
    den = kappa * G * area * length**2
    return 12.0 * E * I_zeta / den, 12.0 * E * I_eta / den


def shaft_matrices(
    *,
    length: np.ndarray,
    E: np.ndarray,
    G: np.ndarray,
    rho: np.ndarray,
    area: np.ndarray,
    I_eta: np.ndarray,
    I_zeta: np.ndarray,
    J_p: np.ndarray,
    kappa: np.ndarray,
    beta: np.ndarray,
    theory: str,
) -> dict[str, np.ndarray]:
    """Rotating-frame matrices of ``ne`` shaft elements (vectorised).

    All parameters are arrays of shape ``(ne,)`` in SI units; ``beta`` [rad] is the
    angle of the element's principal axes from the reference (eta, zeta) axes,
    positive about +x.

    Returns
    -------
    dict
        ``"M"``, ``"C1"``, ``"K0"``, ``"K2"`` of shape ``(ne, 8, 8)`` (see module
        docstring; ``C1`` is multiplied by ``rotation_sign * Omega``, ``K2`` by
        ``Omega**2``), expressed in the reference rotating axes.
    """
    if theory not in BEAM_THEORIES:
        raise ValueError(f"unknown beam theory {theory!r}; expected one of {BEAM_THEORIES}")
    arrs = [
        np.atleast_1d(np.asarray(v, dtype=float))
        for v in (length, E, G, rho, area, I_eta, I_zeta, J_p, kappa, beta)
    ]
    length, E, G, rho, area, I_eta, I_zeta, J_p, kappa, beta = np.broadcast_arrays(*arrs)
    a_eta, a_zeta = shear_parameters(E, G, area, I_eta, I_zeta, kappa, length, theory)
    nu, nphi, bb, bs = shape_matrices(_XI, length, a_eta, a_zeta)
    w = _WQ[None, :] * length[:, None]  # (ne, nq) quadrature weights in x

    def integ(left, d, right):
        # int left^T diag(d) right dx, d of shape (ne, 2)
        return np.einsum("eq,eqai,ea,eqaj->eij", w, left, d, right)

    rot = theory != "euler-bernoulli"
    rA = rho * area
    ones = np.ones_like(rA)
    mt = integ(nu, np.stack([rA, rA], -1), nu)
    if rot:
        mr = integ(nphi, np.stack([rho * I_eta, rho * I_zeta], -1), nphi)
        rot_c = rho * (I_eta + I_zeta - J_p)
        cr = np.einsum("eq,e,eqai,ab,eqbj->eij", w, rot_c, nphi, _J2, nphi)
        kr = integ(nphi, np.stack([rho * (J_p - I_zeta), rho * (J_p - I_eta)], -1), nphi)
    else:
        mr = cr = kr = np.zeros_like(mt)
    ct = 2.0 * np.einsum("eq,e,eqai,ab,eqbj->eij", w, rA, nu, _J2, nu)
    k0 = integ(bb, np.stack([E * I_eta, E * I_zeta], -1), bb)
    if theory == "timoshenko":
        ks = kappa * G * area
        k0 = k0 + integ(bs, np.stack([ks, ks], -1), bs)
    del ones
    out = {"M": mt + mr, "C1": ct + cr, "K0": k0, "K2": -mt + kr}
    if np.any(beta != 0.0):
        t = node_rotation(beta)
        out = {k: t @ v @ np.swapaxes(t, -1, -2) for k, v in out.items()}
    return out


def shaft_translation_load(
    *,
    length: np.ndarray,
    rho: np.ndarray,
    area: np.ndarray,
    I_eta: np.ndarray,
    I_zeta: np.ndarray,
    E: np.ndarray,
    G: np.ndarray,
    kappa: np.ndarray,
    beta: np.ndarray,
    theory: str,
) -> np.ndarray:
    """Consistent load of a unit uniform acceleration field along eta and zeta.

    Returns ``(ne, 2, 8)``: row ``c`` is the element load vector (reference rotating
    axes) for a body force ``rho A`` per unit length along reference axis ``c``
    (``int rho A Nu^T e_c dx``).
    """
    arrs = [
        np.atleast_1d(np.asarray(v, dtype=float))
        for v in (length, rho, area, I_eta, I_zeta, E, G, kappa, beta)
    ]
    length, rho, area, I_eta, I_zeta, E, G, kappa, beta = np.broadcast_arrays(*arrs)
    a_eta, a_zeta = shear_parameters(E, G, area, I_eta, I_zeta, kappa, length, theory)
    nu, _, _, _ = shape_matrices(_XI, length, a_eta, a_zeta)
    w = _WQ[None, :] * length[:, None]
    # element-axes load for a unit force per length along element axis a
    f_el = np.einsum("eq,e,eqai->eai", w, rho * area, nu)  # (ne, 2, 8)
    c, s = np.cos(beta), np.sin(beta)
    # reference axis c expressed in element axes: e_c(ref) = R(beta)^T ...
    r = np.zeros(beta.shape + (2, 2))
    r[..., 0, 0], r[..., 0, 1], r[..., 1, 0], r[..., 1, 1] = c, -s, s, c
    t = node_rotation(beta)
    # load for ref axis c: T (f_el^T R^T e_c)
    f_ref_axes = np.einsum("eai,eca->eci", f_el, r)  # element vector for ref axis c
    return np.einsum("eij,ecj->eci", t, f_ref_axes)


def interpolation_rows(
    xi: float,
    *,
    length: float,
    a_eta: float,
    a_zeta: float,
    beta: float,
) -> np.ndarray:
    """``(2, 8)`` rows giving the two lateral translations (reference axes) at ``xi``."""
    nu, _, _, _ = shape_matrices(
        np.array([xi]), np.array([length]), np.array([a_eta]), np.array([a_zeta])
    )
    nu = nu[0, 0]
    c, s = np.cos(beta), np.sin(beta)
    r = np.array([[c, -s], [s, c]])
    t = node_rotation(beta)
    return r @ nu @ t.T
