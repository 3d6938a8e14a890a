"""The rig's stopper: a ring around the shaft with radial clearance and a stiff contact spring.

Thesis §4.3.1: a stopper "hinders excessive deflections of the shaft", so growth inside an
unstable speed range ends on the stopper. Model: a frictionless ring centred at ``centre_m``
(y, z) at the axial position of the disk (or ``position_m``); when the radial distance
``r = |q_yz - centre|`` exceeds ``clearance_m`` the ring pushes back with the normal force
``N = stiffness (r - clearance)`` along ``-n`` (``n`` the unit vector from the centre to
the shaft; no force inside the clearance), plus Coulomb friction ``mu N`` against the
sliding velocity of the shaft surface at the contact point: the whirl velocity's
tangential part plus the spin surface speed ``Omega * shaft_radius_m``, regularised as
``-mu N tanh(v_slide / 1 mm/s) t`` (``t`` the tangent in the rotation sense). Friction
(rub) is what lets a rotor leave the ring again above the critical speed: without it an
asymmetric shaft can keep rolling synchronously on the ring.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from rotorlab.model.system import PeriodicSystem


@dataclass(frozen=True)
class Stopper:
    """Radial clearance ``clearance_m`` [m], contact ``stiffness_N_per_m``; ``centre_m``
    (y, z) [m] or ``None`` for the mean static deflection under gravity; axial
    ``position_m`` or ``None`` for the (first) disk; Coulomb ``friction`` coefficient and
    the ``shaft_radius_m`` at the ring (spin surface speed)."""

    clearance_m: float
    stiffness_N_per_m: float
    centre_m: tuple[float, float] | None = None
    position_m: float | None = None
    friction: float = 0.0
    shaft_radius_m: float = 0.0

    def __post_init__(self) -> None:
        if not (self.clearance_m > 0 and self.stiffness_N_per_m > 0):
            raise ValueError("stopper clearance_m and stiffness_N_per_m must be > 0")
        if self.friction < 0 or self.shaft_radius_m < 0:
            raise ValueError("stopper friction and shaft_radius_m must be >= 0")

    def to_dict(self) -> dict:
        """JSON-ready description."""
        d = asdict(self)
        d["centre_m"] = None if self.centre_m is None else list(self.centre_m)
        return d


def stopper_dofs(system: PeriodicSystem, position_m: float | None) -> tuple[int, int]:
    """Indices of the (y, z) translations of the node the stopper acts on."""
    lat = np.asarray(system.lateral_dofs)
    if lat.shape[0] == 0:
        raise ValueError("the system has no lateral node DOFs for a stopper")
    nx = np.asarray(system.node_x, dtype=float)
    if nx.size == 0 or lat.shape[0] == 1:  # point-mass model: the disk
        return int(lat[0, 0]), int(lat[0, 1])
    if position_m is None:
        # the heaviest translational node: the disk (largest mean diagonal mass)
        m0 = np.real(system.M.harmonics(0.0)[0])
        ya = lat[:, 0]
        k = int(np.argmax(np.diag(m0)[ya]))
    else:
        k = int(np.argmin(np.abs(nx - position_m)))
        if abs(nx[k] - position_m) > 1e-6 * max(1.0, float(np.ptp(nx))):
            raise ValueError(f"stopper position {position_m} m is not a node of the model")
    return int(lat[k, 0]), int(lat[k, 1])


def static_centre(system: PeriodicSystem, dofs: tuple[int, int]) -> tuple[float, float]:
    """Mean static deflection (y, z) at ``dofs`` under gravity: mean stiffness, standstill."""
    g = system.loads.get("gravity")
    if g is None:
        return 0.0, 0.0
    k0 = np.real(system.K.harmonics(0.0)[0])
    f0 = np.real(g.harmonics(0.0).get(0, np.zeros(system.ndof)))
    q = np.linalg.solve(k0, f0)
    return float(q[dofs[0]]), float(q[dofs[1]])
