"""Rigid disk element (thesis ch. 6.1.2, App. H.2), in the rotating frame.

Node DOFs ``(v, w, psi, theta)``. In the disk's principal axes, with transverse mass
moments ``J_eta`` (about eta), ``J_zeta`` and polar ``J_p``, the rotating-frame
equations (Lagrangian of a rigid body spinning at ``s Omega``) are::

    m (u'' + 2 s Omega J u' - Omega^2 u) = f
    J_eta psi''   + s Omega (J_p - J_eta - J_zeta) theta' + Omega^2 (J_p - J_zeta) psi   = M_psi
    J_zeta theta'' - s Omega (J_p - J_eta - J_zeta) psi'  + Omega^2 (J_p - J_eta) theta = M_theta

For a circular disk this is App. H.2.2 exactly; its fixed-frame transform is App.
H.2.1 (``G = Omega J_p [[0, 1], [-1, 0]]`` on (psi, theta)). The thesis' App. H.2.3
for non-circular disks drops ``J_p`` (symmetric velocity coupling); rotorlab keeps the
energy-consistent form above.
"""

from __future__ import annotations

import math

import numpy as np

from rotorlab.model.elements_shaft import node_rotation

_J2 = np.array([[0.0, -1.0], [1.0, 0.0]])


def disk_matrices(
    *, mass: float, J_p: float, J_eta: float, J_zeta: float, beta: float = 0.0
) -> dict[str, np.ndarray]:
    """Rotating-frame ``M, C1, K2`` (4x4) of a rigid disk, reference axes.

    ``C1`` multiplies ``rotation_sign * Omega`` and ``K2`` multiplies ``Omega**2``;
    ``beta`` [rad] is the angle of the disk's principal axes from the reference axes.
    """
    m = np.diag([mass, mass, J_eta, J_zeta])
    c = np.zeros((4, 4))
    c[0:2, 0:2] = 2.0 * mass * _J2
    c[2:4, 2:4] = (J_eta + J_zeta - J_p) * _J2
    k2 = np.diag([-mass, -mass, J_p - J_zeta, J_p - J_eta])
    out = {"M": m, "C1": c, "K2": k2}
    if beta:
        t = node_rotation(beta, 1)
        out = {k: t @ v @ t.T for k, v in out.items()}
    return out


def geometric_disk(
    *, rho: float, outer_radius: float, thickness: float, inner_radius: float = 0.0
) -> tuple[float, float, float]:
    """``(mass, J_p, J_t)`` of a homogeneous annular disk (SI units).

    ``m = rho pi (Ro^2 - Ri^2) H``, ``J_p = m (Ro^2 + Ri^2) / 2``,
    ``J_t = m (3 (Ro^2 + Ri^2) + H^2) / 12``.
    """
    r2 = outer_radius**2 + inner_radius**2
    mass = rho * math.pi * (outer_radius**2 - inner_radius**2) * thickness
    return mass, mass * r2 / 2.0, mass * (3.0 * r2 + thickness**2) / 12.0
