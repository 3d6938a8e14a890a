"""The assembled equations of motion that every solver consumes.

This module is the contract between model assembly (``rotorlab.model``) and the
solvers (``rotorlab.solve``). Nothing here knows about elements or files.

Equation of motion in one frame (fixed or rotating), N degrees of freedom::

    M(t) q'' + C(t) q' + K(t) q = f(t)

Coefficient matrices are periodic with period pi/Omega and polynomial in the
speed Omega (gyroscopic Omega*G, Coriolis, centrifugal Omega**2 terms, bearing
damping seen from the rotating frame ...)::

    A(t; Omega) = sum_{(p, k)} Omega**p * A[p, k] * exp(j * k * 2*Omega * t)

``k`` is the *harmonic index of 2*Omega* (k = -1, 0, +1 for FE models; the exact
Laval series stiffness has more). Real-valuedness requires
``A[p, -k] == conj(A[p, k])``.

Loads are periodic with period 2*pi/Omega and are written in *orders of Omega*::

    f(t; Omega) = sum_{(p, n)} Omega**p * F[p, n] * exp(j * n * Omega * t)

with ``F[p, -n] == conj(F[p, n])`` (unbalance: p = 2, n = +-1 in the fixed frame,
n = 0 in the rotating frame; gravity: p = 0, n = 0 fixed, n = +-1 rotating).

Conventions (docs/conventions.md): x along the shaft, y horizontal, z vertical;
Omega > 0 is the physical speed and ``rotation_sign`` (+1: positive about +x)
enters the matrices. The rotating frame (eta, zeta) coincides with (y, z) at
t = 0 and rotates by angle ``rotation_sign * Omega * t``; the rotor's angular
reference (unbalance phase delta = 0) lies along eta and passes the keyphasor
at t = 0. For a fixed-frame probe of direction theta::

    s(t) = cos(theta) * y(t) + sin(theta) * z(t),
    y + j z = exp(j * rotation_sign * Omega * t) * (eta + j zeta)   (rotating frame)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

Frame = Literal["fixed", "rotating"]


def _check_real_pairs(terms: Mapping[tuple[int, int], np.ndarray], what: str) -> None:
    for (p, k), a in terms.items():
        if k == 0:
            if np.iscomplexobj(a) and np.max(np.abs(a.imag), initial=0.0) > 1e-9 * max(
                1.0, float(np.max(np.abs(a), initial=0.0))
            ):
                raise ValueError(f"{what}[{p},{k}] must be real for the time signal to be real")
            continue
        partner = terms.get((p, -k))
        if partner is None or not np.allclose(
            partner, np.conj(a), rtol=1e-10, atol=1e-14 * (1 + np.max(np.abs(a)))
        ):
            raise ValueError(f"{what}[{p},{-k}] must equal conj({what}[{p},{k}])")


@dataclass(frozen=True)
class PeriodicMatrix:
    """``A(t; Omega) = sum Omega**p A[p, k] exp(j k 2 Omega t)``.

    Parameters
    ----------
    n
        Matrix dimension.
    terms
        Mapping ``(p, k) -> (n, n) array``; absent terms are zero.
    """

    n: int
    terms: Mapping[tuple[int, int], np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        clean = {}
        for key, a in self.terms.items():
            a = np.asarray(a)
            if a.shape != (self.n, self.n):
                raise ValueError(f"term {key} has shape {a.shape}, expected {(self.n, self.n)}")
            if np.any(a):
                clean[(int(key[0]), int(key[1]))] = a
        _check_real_pairs(clean, "A")
        object.__setattr__(self, "terms", clean)

    @classmethod
    def zeros(cls, n: int) -> PeriodicMatrix:
        return cls(n, {})

    @classmethod
    def constant(cls, a: np.ndarray, *, power: int = 0) -> PeriodicMatrix:
        """A constant (non-periodic) matrix times ``Omega**power``."""
        a = np.asarray(a)
        return cls(a.shape[0], {(power, 0): a})

    @property
    def harmonic_indices(self) -> list[int]:
        return sorted({k for _, k in self.terms})

    @property
    def max_harmonic(self) -> int:
        return max((abs(k) for _, k in self.terms), default=0)

    @property
    def is_constant(self) -> bool:
        return self.max_harmonic == 0

    def harmonics(self, omega: float) -> dict[int, np.ndarray]:
        """Harmonic parts ``{k: A_k(Omega)}`` at speed ``omega`` [rad/s]."""
        out: dict[int, np.ndarray] = {}
        for (p, k), a in self.terms.items():
            term = a * (omega**p)
            out[k] = (
                out[k] + term
                if k in out
                else term.astype(complex if np.iscomplexobj(a) or k else float)
            )
        if 0 not in out:
            out[0] = np.zeros((self.n, self.n))
        return out

    def evaluate(self, omega: float, t: float) -> np.ndarray:
        """Real matrix ``A(t; Omega)`` at time ``t`` [s]."""
        total = np.zeros((self.n, self.n), dtype=complex)
        for k, a in self.harmonics(omega).items():
            total += a * np.exp(1j * k * 2.0 * omega * t)
        return total.real

    def __add__(self, other: PeriodicMatrix) -> PeriodicMatrix:
        if other.n != self.n:
            raise ValueError("dimension mismatch")
        terms = dict(self.terms)
        for key, a in other.terms.items():
            terms[key] = terms[key] + a if key in terms else a
        return PeriodicMatrix(self.n, terms)


@dataclass(frozen=True)
class PeriodicForce:
    """``f(t; Omega) = sum Omega**p F[p, n] exp(j n Omega t)`` (n: order of Omega)."""

    n: int
    terms: Mapping[tuple[int, int], np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        clean = {}
        for key, f in self.terms.items():
            f = np.asarray(f)
            if f.shape != (self.n,):
                raise ValueError(f"term {key} has shape {f.shape}, expected {(self.n,)}")
            if np.any(f):
                clean[(int(key[0]), int(key[1]))] = f
        _check_real_pairs(clean, "F")
        object.__setattr__(self, "terms", clean)

    @property
    def orders(self) -> list[int]:
        return sorted({n for _, n in self.terms})

    def harmonics(self, omega: float) -> dict[int, np.ndarray]:
        """Order parts ``{n: F_n(Omega)}`` at speed ``omega`` [rad/s]."""
        out: dict[int, np.ndarray] = {}
        for (p, n), f in self.terms.items():
            term = f * (omega**p)
            out[n] = out[n] + term if n in out else term.astype(complex)
        return out

    def evaluate(self, omega: float, t: float) -> np.ndarray:
        total = np.zeros(self.n, dtype=complex)
        for n, f in self.harmonics(omega).items():
            total += f * np.exp(1j * n * omega * t)
        return total.real

    def __add__(self, other: PeriodicForce) -> PeriodicForce:
        terms = dict(self.terms)
        for key, f in other.terms.items():
            terms[key] = terms[key] + f if key in terms else f
        return PeriodicForce(self.n, terms)


@dataclass(frozen=True)
class ProbeMap:
    """How a fixed-frame probe sees the DOF vector.

    ``row_a @ q`` and ``row_b @ q`` are the displacements along the frame's two
    lateral axes at the probe's axial position: (y, z) in the fixed frame,
    (eta, zeta) of the reference section in the rotating frame.
    """

    name: str
    direction_deg: float
    axial_position_m: float
    row_a: np.ndarray
    row_b: np.ndarray


@dataclass(frozen=True)
class PeriodicSystem:
    """Assembled equations of motion in one frame; what every solver consumes.

    Attributes
    ----------
    frame
        ``"fixed"`` or ``"rotating"``.
    M, C, K
        Periodic, speed-polynomial coefficient matrices (see module docstring).
    loads
        Named loads, at least ``"unbalance"`` and ``"gravity"`` where the model has them.
    probes
        Fixed-frame probes.
    dof_labels
        One label per DOF, e.g. ``"node3:v"``; rotating-frame labels use the same
        names for the (eta, zeta) components.
    node_x
        Axial node positions [m] (for mode shapes); empty for point-mass models.
    lateral_dofs
        For each node, the indices of its two lateral translations (a, b): used to
        draw mode shapes and orbits.
    rotation_sign
        +1 when the rotor turns positively about +x, -1 otherwise.
    name
        Model name (for labels).
    """

    frame: Frame
    M: PeriodicMatrix
    C: PeriodicMatrix
    K: PeriodicMatrix
    loads: Mapping[str, PeriodicForce] = field(default_factory=dict)
    probes: tuple[ProbeMap, ...] = ()
    dof_labels: tuple[str, ...] = ()
    node_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lateral_dofs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=int))
    rotation_sign: int = 1
    name: str = ""

    def __post_init__(self) -> None:
        if self.frame not in ("fixed", "rotating"):
            raise ValueError(f"frame must be 'fixed' or 'rotating', got {self.frame!r}")
        n = self.M.n
        if self.C.n != n or self.K.n != n:
            raise ValueError("M, C, K dimensions differ")
        if self.dof_labels and len(self.dof_labels) != n:
            raise ValueError("dof_labels length differs from the matrix size")
        for name, f in self.loads.items():
            if f.n != n:
                raise ValueError(f"load {name!r} has dimension {f.n}, expected {n}")

    @property
    def ndof(self) -> int:
        return self.M.n

    @property
    def is_periodic(self) -> bool:
        """True when any coefficient matrix has a non-zero harmonic k != 0."""
        return not (self.M.is_constant and self.C.is_constant and self.K.is_constant)

    @property
    def max_harmonic(self) -> int:
        return max(self.M.max_harmonic, self.C.max_harmonic, self.K.max_harmonic)

    def matrices(
        self, omega: float
    ) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray], dict[int, np.ndarray]]:
        """Harmonic parts ``(M_k, C_k, K_k)`` at speed ``omega`` [rad/s]."""
        return self.M.harmonics(omega), self.C.harmonics(omega), self.K.harmonics(omega)

    def probe_signal_rows(self, probe: ProbeMap, omega: float, t: float) -> np.ndarray:
        """Row vector r with ``s(t) = r @ q(t)`` for a probe at time ``t``."""
        th = np.radians(probe.direction_deg)
        if self.frame == "fixed":
            return np.cos(th) * probe.row_a + np.sin(th) * probe.row_b
        phi = self.rotation_sign * omega * t
        # y = cos(phi) a - sin(phi) b ; z = sin(phi) a + cos(phi) b
        y = np.cos(phi) * probe.row_a - np.sin(phi) * probe.row_b
        z = np.sin(phi) * probe.row_a + np.cos(phi) * probe.row_b
        return np.cos(th) * y + np.sin(th) * z
