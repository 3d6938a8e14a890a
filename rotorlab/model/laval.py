"""The 2-DOF Laval (Jeffcott) rotor of thesis chapters 3-4.

A rigid disk of mass ``m`` on a massless shaft with principal stiffnesses
``k_eta_s``, ``k_zeta_s`` (constant in the rotating frame; ``48 E I / L^3`` for a
central disk on a simply supported shaft), carried by two identical bearings of
stiffness ``k_yb``, ``k_zb`` in series with the shaft (eq. 3.10, 3.16-3.17), with
velocity-proportional external damping at the disk (fixed frame, eq. 3.36) and
internal (rotating) damping (rigid bearings only). DOFs: the disk centre ``(y, z)`` in
the fixed frame or ``(eta, zeta)`` in the rotating frame.

Rotation sense, gravity direction and the unbalance angle follow
``docs/conventions.md`` (chapter 3 of the thesis uses the opposite rotation sense;
frequencies and stability ranges do not depend on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rotorlab.model import frames
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap


def shaft_on_bearings_stiffness(k_bearing: float, k_shaft: float) -> float:
    """Shaft in series with two identical bearings: ``2 k_b k_s / (2 k_b + k_s)`` (eq. 3.10)."""
    return 2.0 * k_bearing * k_shaft / (2.0 * k_bearing + k_shaft)


@dataclass(frozen=True)
class LavalProbe:
    """Fixed-frame probe at the disk, direction in the y-z plane (0 = +y, 90 = +z)."""

    name: str
    direction_deg: float


@dataclass(frozen=True)
class LavalRotor:
    """2-DOF Laval rotor (SI units).

    Parameters
    ----------
    mass
        Disk mass [kg].
    k_eta_s, k_zeta_s
        Shaft stiffness along the rotating principal axes eta and zeta [N/m]
        (``k_eta_s = 48 E I_zeta / L^3``: deflection along eta bends about zeta).
    k_yb, k_zb
        Stiffness of *each* of the two bearings along y and z [N/m]; ``None`` = rigid.
    d_ext_y, d_ext_z
        External (fixed-frame) damping at the disk [N s/m].
    d_int
        Internal (rotating-frame) damping of the shaft [N s/m]; only with rigid bearings.
    unbalance, unbalance_phase_deg
        m*eps [kg m] and its angle from eta, positive about +x [deg].
    gravity, gravity_direction_deg
        Acceleration [m/s^2] and direction in the y-z plane [deg] (90 = +z).
    rotation_sign
        +1: rotation positive about +x.
    probes
        Fixed-frame probes at the disk.
    shaft_length
        Bearing span [m] (for the probe position record; the disk sits at mid-span).
    name
        Model name.
    """

    mass: float
    k_eta_s: float
    k_zeta_s: float
    k_yb: float | None = None
    k_zb: float | None = None
    d_ext_y: float = 0.0
    d_ext_z: float = 0.0
    d_int: float = 0.0
    unbalance: float = 0.0
    unbalance_phase_deg: float = 0.0
    gravity: float = 0.0
    gravity_direction_deg: float = 90.0
    rotation_sign: int = 1
    probes: tuple[LavalProbe, ...] = ()
    shaft_length: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        if self.mass <= 0 or self.k_eta_s <= 0 or self.k_zeta_s <= 0:
            raise ValueError("mass and shaft stiffnesses must be positive")
        if (self.k_yb is None) != (self.k_zb is None):
            raise ValueError("give both bearing stiffnesses k_yb and k_zb, or neither (rigid)")
        if self.k_yb is not None and (self.k_yb <= 0 or self.k_zb <= 0):
            raise ValueError("bearing stiffnesses must be positive")
        if self.d_int and not self.rigid_bearings:
            raise ValueError("internal damping is modelled for rigid bearings only")
        if self.rotation_sign not in (1, -1):
            raise ValueError("rotation_sign must be +1 or -1")

    @property
    def rigid_bearings(self) -> bool:
        return self.k_yb is None

    @property
    def is_circular(self) -> bool:
        """Isotropic shaft (``k_eta_s == k_zeta_s``)."""
        return math.isclose(self.k_eta_s, self.k_zeta_s, rel_tol=1e-12)

    @property
    def bearings_isotropic(self) -> bool:
        return self.rigid_bearings or math.isclose(self.k_yb, self.k_zb, rel_tol=1e-12)

    @property
    def mass_kg(self) -> float:
        """Disk mass [kg] (alias read by :mod:`rotorlab.model.laval_periodic`)."""
        return self.mass

    @property
    def unbalance_kg_m(self) -> float:
        """m*eps [kg m] (alias read by :mod:`rotorlab.model.laval_periodic`)."""
        return self.unbalance

    @property
    def damping(self) -> float:
        """Isotropic external damping [N s/m]; ValueError if ``d_ext_y != d_ext_z``."""
        if not math.isclose(self.d_ext_y, self.d_ext_z, rel_tol=1e-12, abs_tol=0.0):
            raise ValueError("external damping differs in y and z; no single isotropic value")
        return self.d_ext_y

    @property
    def gravity_m_s2(self) -> tuple[float, float]:
        """Gravity vector ``(g_y, g_z)`` [m/s^2]."""
        g = math.radians(self.gravity_direction_deg)
        return (self.gravity * math.cos(g), self.gravity * math.sin(g))

    @property
    def k_mean_s(self) -> float:
        """Mean shaft stiffness ``(k_eta + k_zeta) / 2``."""
        return 0.5 * (self.k_eta_s + self.k_zeta_s)

    @property
    def mu_s(self) -> float:
        """Shaft non-circularity ``(k_eta - k_zeta) / (k_eta + k_zeta)`` (eq. 4.5)."""
        return (self.k_eta_s - self.k_zeta_s) / (self.k_eta_s + self.k_zeta_s)

    def auto_frame(self) -> str:
        """Frame with constant coefficients when there is one (else ``"fixed"``)."""
        if self.is_circular:
            return "fixed"
        if self.bearings_isotropic and math.isclose(
            self.d_ext_y, self.d_ext_z, rel_tol=1e-12, abs_tol=0.0
        ):
            return "rotating"
        return "fixed"

    def assemble(
        self, frame: str = "auto", *, stiffness: str = "exact", n_terms: int | None = None
    ) -> PeriodicSystem:
        """Equations of motion of the disk centre in ``frame``.

        Rigid bearings, circular shafts and isotropic bearings give constant
        coefficients in one frame and are assembled here. A non-circular shaft on
        anisotropic bearings (series stiffness periodic in both frames) is delegated to
        :func:`rotorlab.model.laval_periodic.laval_periodic_system` (imported lazily),
        with ``stiffness`` (``"exact"`` or ``"linearized"``) and ``n_terms``.
        """
        if frame == "auto":
            frame = self.auto_frame()
        if frame not in ("fixed", "rotating"):
            raise ValueError(f"frame must be 'fixed', 'rotating' or 'auto', got {frame!r}")
        if not self.rigid_bearings and not self.is_circular and not self.bearings_isotropic:
            from rotorlab.model.laval_periodic import laval_periodic_system

            if self.d_int or not math.isclose(
                self.d_ext_y, self.d_ext_z, rel_tol=1e-12, abs_tol=0.0
            ):
                raise ValueError("the periodic Laval model takes isotropic external damping only")

            kwargs = {} if n_terms is None else {"n_terms": n_terms}
            return laval_periodic_system(self, frame=frame, stiffness=stiffness, **kwargs)
        s = self.rotation_sign
        m_fixed = {0: self.mass * np.eye(2)}
        c_fixed = {0: np.diag([self.d_ext_y, self.d_ext_z])}
        k_fixed: dict[int, np.ndarray] = {}
        c_rot = {0: self.d_int * np.eye(2)}
        k_rot: dict[int, np.ndarray] = {}
        if self.rigid_bearings:
            k_rot[0] = np.diag([self.k_eta_s, self.k_zeta_s])
        elif self.is_circular:
            k_fixed[0] = np.diag(
                [
                    shaft_on_bearings_stiffness(self.k_yb, self.k_eta_s),
                    shaft_on_bearings_stiffness(self.k_zb, self.k_zeta_s),
                ]
            )
        else:  # isotropic bearings: series stiffness constant in the rotating frame
            k_rot[0] = np.diag(
                [
                    shaft_on_bearings_stiffness(self.k_yb, self.k_eta_s),
                    shaft_on_bearings_stiffness(self.k_yb, self.k_zeta_s),
                ]
            )
        parts = [
            frames.convert_matrices(
                m_fixed, c_fixed, k_fixed, native="fixed", target=frame, rotation_sign=s
            ),
            frames.convert_matrices(
                {}, c_rot, k_rot, native="rotating", target=frame, rotation_sign=s
            ),
        ]
        terms: list[dict] = [{}, {}, {}]
        for part in parts:
            for i in range(3):
                for key, a in part[i].items():
                    terms[i][key] = terms[i][key] + a if key in terms[i] else a
        kscale = max(self.k_eta_s, self.k_zeta_s)
        dscale = max(self.d_ext_y, self.d_ext_z, self.d_int)
        floors = ({0: self.mass}, {0: dscale, 1: self.mass}, {0: kscale, 1: dscale, 2: self.mass})
        M, C, K = (
            PeriodicMatrix(2, frames.clean_terms(t, floor=f))
            for t, f in zip(terms, floors, strict=True)
        )
        return PeriodicSystem(
            frame=frame,
            M=M,
            C=C,
            K=K,
            loads=self.loads(frame),
            probes=self.probe_maps(),
            dof_labels=("disk:v", "disk:w"),
            node_x=np.zeros(0),
            lateral_dofs=np.array([[0, 1]]),
            rotation_sign=s,
            name=self.name,
        )

    def loads(self, frame: str) -> dict[str, PeriodicForce]:
        """``"unbalance"`` and ``"gravity"`` loads (when non-zero) in ``frame``."""
        s = self.rotation_sign
        out: dict[str, PeriodicForce] = {}
        if self.unbalance:
            ph = math.radians(self.unbalance_phase_deg)
            f = self.unbalance * np.array([math.cos(ph), math.sin(ph)])
            t = frames.convert_force({(2, 0): f}, native="rotating", target=frame, rotation_sign=s)
            out["unbalance"] = PeriodicForce(2, frames.clean_force(t))
        if self.gravity:
            g = math.radians(self.gravity_direction_deg)
            f = self.mass * self.gravity * np.array([math.cos(g), math.sin(g)])
            t = frames.convert_force({(0, 0): f}, native="fixed", target=frame, rotation_sign=s)
            out["gravity"] = PeriodicForce(2, frames.clean_force(t))
        return out

    def probe_maps(self) -> tuple[ProbeMap, ...]:
        """Probe rows (the disk centre's two lateral DOFs)."""
        x = 0.5 * self.shaft_length
        return tuple(
            ProbeMap(p.name, float(p.direction_deg), x, np.array([1.0, 0.0]), np.array([0.0, 1.0]))
            for p in self.probes
        )
