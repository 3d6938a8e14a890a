"""Finite-element rotor description and its assembly into :class:`PeriodicSystem`.

A :class:`Rotor` is a chain of shaft sections (each split into equal elements) along
x starting at x = 0, rigid disks and bearings at nodes, fixed-frame probes, gravity and
a rotation sense. :meth:`Rotor.assemble` builds the equations of motion in the fixed or
the rotating frame (thesis ch. 6): shaft and disk matrices are constant in the rotating
frame, bearing matrices in the fixed frame, and :mod:`rotorlab.model.frames` moves each
part exactly into the requested frame, where it may become periodic (harmonics
``e^{±j 2 Omega t}``, eq. 6.47-6.49 and H.3.2).

Node DOFs are ``(v, w, psi, theta)`` (see :mod:`rotorlab.model.elements_shaft`);
labels ``"node<i>:v"`` etc. (``i`` = index in :attr:`Rotor.node_x`). The translations at
rigid bearings are eliminated (a true constraint); those nodes are left out of
``PeriodicSystem.node_x`` and ``lateral_dofs`` (their displacement is zero), so every index
in ``lateral_dofs`` is a DOF of the system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rotorlab.model import frames
from rotorlab.model.elements_bearing import bearing_matrices, is_isotropic
from rotorlab.model.elements_disk import disk_matrices
from rotorlab.model.elements_shaft import (
    BEAM_THEORIES,
    interpolation_rows,
    shaft_matrices,
    shaft_translation_load,
    shear_parameters,
)
from rotorlab.model.sections import Section
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap

_NODE_TOL = 1e-9  # [m] a disk/bearing/probe this close to a node is on it
_DOF_NAMES = ("v", "w", "psi", "theta")


@dataclass(frozen=True)
class Material:
    """Linear elastic material: ``E`` [Pa], ``rho`` [kg/m^3], shear modulus ``G`` [Pa]."""

    name: str
    E: float
    rho: float
    G: float

    @property
    def nu(self) -> float:
        """Poisson's ratio implied by ``E`` and ``G``."""
        return self.E / (2.0 * self.G) - 1.0


@dataclass(frozen=True)
class ShaftSection:
    """A uniform shaft section of ``length`` [m] split into ``n_elements`` equal elements.

    ``beta_deg`` is the angle of the section's principal axes from the reference
    (eta, zeta) axes of the rotor, positive about +x.
    """

    length: float
    n_elements: int
    section: Section
    material: Material
    beta_deg: float = 0.0

    @property
    def is_circular(self) -> bool:
        return self.section.is_circular


@dataclass(frozen=True)
class Disk:
    """Rigid disk at axial ``position`` [m] (must be a node).

    ``J_eta``/``J_zeta`` are the transverse mass moments about the disk's principal
    axes (at ``beta_deg`` from the reference axes), ``J_p`` the polar one [kg m^2].
    ``unbalance`` is m*eps [kg m] at angle ``unbalance_phase_deg`` from the reference
    eta axis, positive about +x.
    """

    position: float
    mass: float
    J_p: float
    J_eta: float
    J_zeta: float
    beta_deg: float = 0.0
    unbalance: float = 0.0
    unbalance_phase_deg: float = 0.0
    name: str = ""

    @property
    def is_circular(self) -> bool:
        return abs(self.J_eta - self.J_zeta) <= 1e-12 * max(
            abs(self.J_eta), abs(self.J_zeta), 1e-300
        )


@dataclass(frozen=True)
class Bearing:
    """Bearing at axial ``position`` [m]; ``k`` [N/m] and ``d`` [N s/m] are 2x2 (y, z)
    matrices ``[[yy, yz], [zy, zz]]``; ``rigid`` eliminates both translations."""

    position: float
    k: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    d: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    rigid: bool = False
    name: str = ""

    @property
    def is_isotropic(self) -> bool:
        return self.rigid or is_isotropic(self.k, self.d)


@dataclass(frozen=True)
class Probe:
    """Fixed-frame displacement probe at ``position`` [m], direction in the y-z plane
    (0 deg = +y, 90 deg = +z)."""

    name: str
    position: float
    direction_deg: float


@dataclass(frozen=True)
class Rotor:
    """Finite-element rotor model (see module docstring).

    Parameters
    ----------
    sections, disks, bearings, probes
        Model parts; sections are laid end to end from x = 0.
    beam_theory
        ``"euler-bernoulli"``, ``"rayleigh"`` or ``"timoshenko"``.
    rotation_sign
        +1: rotation positive about +x, -1: negative.
    gravity, gravity_direction_deg
        Acceleration magnitude [m/s^2] and its direction in the y-z plane (90 = +z).
    name
        Model name.
    """

    sections: tuple[ShaftSection, ...]
    disks: tuple[Disk, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    probes: tuple[Probe, ...] = ()
    beam_theory: str = "euler-bernoulli"
    rotation_sign: int = 1
    gravity: float = 0.0
    gravity_direction_deg: float = 90.0
    name: str = ""

    def __post_init__(self) -> None:
        if self.beam_theory not in BEAM_THEORIES:
            raise ValueError(
                f"unknown beam theory {self.beam_theory!r}; expected one of {BEAM_THEORIES}"
            )
        if self.rotation_sign not in (1, -1):
            raise ValueError("rotation_sign must be +1 or -1")
        if not self.sections:
            raise ValueError("a rotor needs at least one shaft section")
        for part in (*self.disks, *self.bearings):
            self.node_index(part.position)
        for p in self.probes:
            if not (-_NODE_TOL <= p.position <= self.length + _NODE_TOL):
                raise ValueError(
                    f"probe {p.name!r} at {p.position} m is outside the shaft [0, {self.length}] m"
                )

    # ------------------------------------------------------------------ mesh
    @property
    def length(self) -> float:
        """Total shaft length [m]."""
        return float(sum(s.length for s in self.sections))

    @property
    def node_x(self) -> np.ndarray:
        """Axial node positions [m]."""
        xs = [0.0]
        for s in self.sections:
            start = xs[-1]
            xs.extend(start + s.length * (np.arange(1, s.n_elements + 1) / s.n_elements))
        return np.asarray(xs)

    @property
    def n_elements(self) -> int:
        return int(sum(s.n_elements for s in self.sections))

    def node_index(self, x: float) -> int:
        """Index of the node at axial position ``x`` [m]; ValueError if there is none."""
        nx = self.node_x
        i = int(np.argmin(np.abs(nx - x)))
        if abs(nx[i] - x) > _NODE_TOL:
            raise ValueError(f"position {x} m is not on a node (nearest node at {nx[i]:.6g} m)")
        return i

    def _element_arrays(self) -> dict[str, np.ndarray]:
        cols: dict[str, list[float]] = {
            k: []
            for k in ("length", "E", "G", "rho", "area", "I_eta", "I_zeta", "J_p", "kappa", "beta")
        }
        for s in self.sections:
            for _ in range(s.n_elements):
                cols["length"].append(s.length / s.n_elements)
                cols["E"].append(s.material.E)
                cols["G"].append(s.material.G)
                cols["rho"].append(s.material.rho)
                cols["area"].append(s.section.area)
                cols["I_eta"].append(s.section.I_eta)
                cols["I_zeta"].append(s.section.I_zeta)
                cols["J_p"].append(s.section.J_p)
                cols["kappa"].append(s.section.shear_coefficient)
                cols["beta"].append(math.radians(s.beta_deg))
        return {k: np.asarray(v) for k, v in cols.items()}

    # ------------------------------------------------------------- properties
    @property
    def shaft_mass(self) -> float:
        """Shaft mass ``sum rho A L`` [kg]."""
        return float(sum(s.material.rho * s.section.area * s.length for s in self.sections))

    @property
    def total_mass(self) -> float:
        """Shaft plus disk mass [kg]."""
        return self.shaft_mass + float(sum(d.mass for d in self.disks))

    @property
    def is_circular(self) -> bool:
        """True when every shaft section and disk is rotationally symmetric."""
        return all(s.is_circular for s in self.sections) and all(d.is_circular for d in self.disks)

    @property
    def bearings_isotropic(self) -> bool:
        """True when every bearing is rigid or isotropic (constant in the rotating frame)."""
        return all(b.is_isotropic for b in self.bearings)

    def auto_frame(self) -> str:
        """Frame with constant coefficients if one exists, else ``"fixed"``.

        Circular rotors -> fixed; non-circular rotors on rigid/isotropic bearings ->
        rotating; non-circular rotors on anisotropic bearings -> fixed (periodic).
        """
        if self.is_circular:
            return "fixed"
        return "rotating" if self.bearings_isotropic else "fixed"

    @property
    def constrained_dofs(self) -> list[int]:
        """Global DOF indices eliminated by rigid bearings (before elimination)."""
        out: set[int] = set()
        for b in self.bearings:
            if b.rigid:
                i = self.node_index(b.position)
                out.update((4 * i, 4 * i + 1))
        return sorted(out)

    # --------------------------------------------------------------- assembly
    def assemble(self, frame: str = "auto") -> PeriodicSystem:
        """Equations of motion in ``frame`` (``"fixed"``, ``"rotating"`` or ``"auto"``).

        Returns
        -------
        PeriodicSystem
            With loads ``"unbalance"`` (if any disk has unbalance) and ``"gravity"``
            (if gravity is non-zero), probes, node positions and DOF labels.
        """
        if frame == "auto":
            frame = self.auto_frame()
        if frame not in ("fixed", "rotating"):
            raise ValueError(f"frame must be 'fixed', 'rotating' or 'auto', got {frame!r}")
        s = self.rotation_sign
        nn = len(self.node_x)
        n = 4 * nn
        el = self._element_arrays()
        mats = shaft_matrices(theory=self.beam_theory, **el)
        idx = 4 * np.arange(self.n_elements)[:, None] + np.arange(8)[None, :]
        rows, cols = idx[:, :, None], idx[:, None, :]
        m_r, c_r, k0_r, k2_r = (np.zeros((n, n)) for _ in range(4))
        np.add.at(m_r, (rows, cols), mats["M"])
        np.add.at(c_r, (rows, cols), mats["C1"])
        np.add.at(k0_r, (rows, cols), mats["K0"])
        np.add.at(k2_r, (rows, cols), mats["K2"])
        for d in self.disks:
            i = self.node_index(d.position)
            dm = disk_matrices(
                mass=d.mass,
                J_p=d.J_p,
                J_eta=d.J_eta,
                J_zeta=d.J_zeta,
                beta=math.radians(d.beta_deg),
            )
            sl = slice(4 * i, 4 * i + 4)
            m_r[sl, sl] += dm["M"]
            c_r[sl, sl] += dm["C1"]
            k2_r[sl, sl] += dm["K2"]
        c_f, k_f = np.zeros((n, n)), np.zeros((n, n))
        for b in self.bearings:
            if b.rigid:
                continue
            i = self.node_index(b.position)
            bm = bearing_matrices(b.k, b.d)
            sl = slice(4 * i, 4 * i + 4)
            c_f[sl, sl] += bm["C0"]
            k_f[sl, sl] += bm["K0"]

        terms = {"M": {}, "C": {}, "K": {}}
        rot_parts = frames.convert_matrices(
            {0: m_r},
            {1: s * c_r},
            {0: k0_r, 2: k2_r},
            native="rotating",
            target=frame,
            rotation_sign=s,
        )
        fix_parts = frames.convert_matrices(
            {}, {0: c_f}, {0: k_f}, native="fixed", target=frame, rotation_sign=s
        )
        for name, a, b in zip(("M", "C", "K"), rot_parts, fix_parts, strict=True):
            for part in (a, b):
                for key, mat in part.items():
                    terms[name][key] = terms[name][key] + mat if key in terms[name] else mat

        keep = np.setdiff1d(np.arange(n), self.constrained_dofs)
        sub = np.ix_(keep, keep)

        # physical scales per power of Omega, so that exact cancellations (Coriolis vs
        # transformed inertia, P+ X P- of isotropic parts) leave no round-off terms
        m_scale = float(np.max(np.abs(m_r)))
        floors = {
            "M": {0: m_scale},
            "C": {0: float(np.max(np.abs(c_f), initial=0.0)), 1: m_scale},
            "K": {
                0: float(np.max(np.abs(k0_r + k_f))),
                1: float(np.max(np.abs(c_f), initial=0.0)),
                2: m_scale,
            },
        }

        def pm(name: str) -> PeriodicMatrix:
            t = frames.clean_terms({k: v[sub] for k, v in terms[name].items()}, floor=floors[name])
            return PeriodicMatrix(len(keep), t)

        loads = {}
        for lname, native_terms in self._loads(n, frame).items():
            ft = frames.clean_force({k: v[keep] for k, v in native_terms.items()})
            loads[lname] = PeriodicForce(len(keep), ft)

        labels = tuple(f"node{i // 4}:{_DOF_NAMES[i % 4]}" for i in keep)
        where = {int(g): r for r, g in enumerate(keep)}
        # nodes whose translations a rigid bearing eliminated (zero displacement) are left
        # out of node_x / lateral_dofs, so that every listed index is a real DOF
        free = [i for i in range(nn) if 4 * i in where and 4 * i + 1 in where]
        lateral = np.array([[where[4 * i], where[4 * i + 1]] for i in free], dtype=int).reshape(
            -1, 2
        )
        probes = tuple(self._probe_map(p, frame, keep, el) for p in self.probes)
        return PeriodicSystem(
            frame=frame,
            M=pm("M"),
            C=pm("C"),
            K=pm("K"),
            loads=loads,
            probes=probes,
            dof_labels=labels,
            node_x=self.node_x[free],
            lateral_dofs=lateral,
            rotation_sign=s,
            name=self.name,
        )

    def _loads(self, n: int, frame: str) -> dict[str, dict[tuple[int, int], np.ndarray]]:
        s = self.rotation_sign
        out: dict[str, dict[tuple[int, int], np.ndarray]] = {}
        unb = np.zeros(n)
        for d in self.disks:
            if d.unbalance:
                i = self.node_index(d.position)
                ph = math.radians(d.unbalance_phase_deg)
                unb[4 * i] += d.unbalance * math.cos(ph)
                unb[4 * i + 1] += d.unbalance * math.sin(ph)
        if np.any(unb):
            out["unbalance"] = frames.convert_force(
                {(2, 0): unb}, native="rotating", target=frame, rotation_sign=s
            )
        if self.gravity:
            gam = math.radians(self.gravity_direction_deg)
            gvec = self.gravity * np.array([math.cos(gam), math.sin(gam)])
            g_fixed = np.zeros(n)
            for d in self.disks:
                i = self.node_index(d.position)
                g_fixed[4 * i : 4 * i + 2] += d.mass * gvec
            terms = frames.convert_force(
                {(0, 0): g_fixed}, native="fixed", target=frame, rotation_sign=s
            )
            # shaft weight: consistent load, native in the rotating frame where the
            # gravity vector reads R(-phi) g = e^{-j phi} p+ g + e^{j phi} p- g
            el = self._element_arrays()
            per_axis = shaft_translation_load(
                theory=self.beam_theory,
                **{
                    k: el[k]
                    for k in ("length", "rho", "area", "I_eta", "I_zeta", "E", "G", "kappa", "beta")
                },
            )  # (ne, 2, 8)
            p_plus = 0.5 * (np.eye(2) - 1j * np.array([[0.0, -1.0], [1.0, 0.0]]))
            coef = p_plus @ gvec  # order -s in the rotating frame
            f_minus = np.zeros(n, dtype=complex)
            idx = 4 * np.arange(self.n_elements)[:, None] + np.arange(8)[None, :]
            np.add.at(f_minus, idx, np.einsum("eci,c->ei", per_axis, coef))
            shaft_rot = {(0, -s): f_minus, (0, s): np.conj(f_minus)}
            shaft_terms = frames.convert_force(
                shaft_rot, native="rotating", target=frame, rotation_sign=s
            )
            for key, f in shaft_terms.items():
                terms[key] = terms[key] + f if key in terms else f
            out["gravity"] = terms
        return out

    def _probe_map(
        self, p: Probe, frame: str, keep: np.ndarray, el: dict[str, np.ndarray]
    ) -> ProbeMap:
        n = 4 * len(self.node_x)
        full = np.zeros((2, n))
        nx = self.node_x
        near = int(np.argmin(np.abs(nx - p.position)))
        if abs(nx[near] - p.position) <= _NODE_TOL:
            full[0, 4 * near] = 1.0
            full[1, 4 * near + 1] = 1.0
        else:
            e = int(np.searchsorted(nx, p.position) - 1)
            e = min(max(e, 0), self.n_elements - 1)
            xi = (p.position - nx[e]) / el["length"][e]
            a_eta, a_zeta = shear_parameters(
                el["E"][e : e + 1],
                el["G"][e : e + 1],
                el["area"][e : e + 1],
                el["I_eta"][e : e + 1],
                el["I_zeta"][e : e + 1],
                el["kappa"][e : e + 1],
                el["length"][e : e + 1],
                self.beam_theory,
            )
            a_eta, a_zeta, beta = float(a_eta[0]), float(a_zeta[0]), float(el["beta"][e])
            if frame == "fixed" and a_eta != a_zeta:
                # the exact interpolation of a non-circular Timoshenko element turns with
                # the shaft; a fixed-frame probe row must be constant: use the mean shear
                # parameter (error O(|a_eta - a_zeta|) between nodes, exact at nodes)
                a_eta = a_zeta = 0.5 * (a_eta + a_zeta)
                beta = 0.0
            full[:, 4 * e : 4 * e + 8] = interpolation_rows(
                xi, length=float(el["length"][e]), a_eta=a_eta, a_zeta=a_zeta, beta=beta
            )
        return ProbeMap(
            p.name, float(p.direction_deg), float(p.position), full[0, keep], full[1, keep]
        )
