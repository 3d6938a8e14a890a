"""Bearing element (thesis ch. 6.1.3, eq. 6.37, App. H.3.1), native in the fixed frame.

A bearing acts on the two lateral translations of its node only::

    F = -(D q' + K q),  D = [[d_yy, d_yz], [d_zy, d_zz]],  K = [[k_yy, k_yz], [k_zy, k_zz]]

Seen from the rotating frame (eq. 6.39, App. H.3.2) an anisotropic bearing becomes
periodic with harmonics ``e^{±j 2 Omega t}``; that transform is done generically by
:func:`rotorlab.model.frames.convert_matrices`. A rigid bearing is not an element: the
node's translations are eliminated from the DOF vector.
"""

from __future__ import annotations

import numpy as np


def bearing_matrices(k: np.ndarray, d: np.ndarray) -> dict[str, np.ndarray]:
    """Fixed-frame ``C0`` and ``K0`` (4x4, node DOFs ``(v, w, psi, theta)``) of a bearing."""
    c = np.zeros((4, 4))
    kk = np.zeros((4, 4))
    c[:2, :2] = np.asarray(d, dtype=float)
    kk[:2, :2] = np.asarray(k, dtype=float)
    return {"C0": c, "K0": kk}


def is_isotropic(k: np.ndarray, d: np.ndarray, *, rtol: float = 1e-12) -> bool:
    """True when ``k_yy = k_zz, k_yz = -k_zy`` and the same for ``d``: then the bearing is
    constant in the rotating frame too (App. H.3.2)."""
    for a in (np.asarray(k, dtype=float), np.asarray(d, dtype=float)):
        scale = max(float(np.max(np.abs(a))), 1e-300)
        if abs(a[0, 0] - a[1, 1]) > rtol * scale or abs(a[0, 1] + a[1, 0]) > rtol * scale:
            return False
    return True
