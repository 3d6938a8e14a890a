"""Closed-form results for the Laval (Jeffcott) rotor with a non-circular shaft.

Thesis chapters 3-4, eq. (4.1)-(4.19): a point mass ``m`` on a massless shaft of
stiffnesses ``k_eta`` and ``k_zeta`` along the principal axes of its section, in
rigid bearings (or with isotropic bearings already put in series with the shaft,
eq. 3.23), optionally with external viscous damping ``d`` at the disk.

Everything here is written in the rotating frame of the shaft, where the
equations have constant coefficients (eq. 4.16)::

    v'' + [[2 D w, 2 W], [-2 W, 2 D w]] v'
        + [[w^2 (1 + mu) - W^2, 2 D w W], [-2 D w W, w^2 (1 - mu) - W^2]] v = f / m

with ``w = omega_av``, ``W = Omega`` (rad/s) and ``D = d / (2 m omega_av)``.
The thesis' chapter 3 takes Omega positive in the opposite sense to chapter 6
(its footnote 25); the results below depend on Omega only through Omega**2 or
are given for that convention (the fixed-frame shift of eq. 4.6 is
``Lambda = lambda + j Omega``).

These functions are a cross-check of the finite-element model; they are not
used by the FE solvers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from rotorlab.model.system import PeriodicSystem


@dataclass(frozen=True)
class LavalClosedForm:
    """The Laval rotor of the closed forms: natural frequencies of the non-rotating rotor
    (thesis eq. 4.1, 4.5), non-circularity and damping ratio, with the closed-form results
    as methods. (The SI parameters of the periodic 2-DOF model of
    :func:`rotorlab.model.laval_periodic.laval_periodic_system` are
    :class:`rotorlab.model.laval_periodic.LavalParameters`.)

    Attributes
    ----------
    omega_eta, omega_zeta
        ``sqrt(k_eta / m)`` and ``sqrt(k_zeta / m)`` [rad/s].
    omega_av
        ``sqrt((omega_eta**2 + omega_zeta**2) / 2)`` [rad/s].
    mu
        Shaft non-circularity ``(k_eta - k_zeta) / (k_eta + k_zeta)`` [-].
    mass
        Disk mass [kg].
    damping_ratio
        ``D = d / (2 m omega_av)`` [-] of the external disk damping (eq. 4.16).
    """

    omega_eta: float
    omega_zeta: float
    omega_av: float
    mu: float
    mass: float
    damping_ratio: float = 0.0

    @classmethod
    def from_stiffness(
        cls, k_eta: float, k_zeta: float, mass: float, *, damping: float = 0.0
    ) -> LavalClosedForm:
        """Build from the shaft stiffnesses [N/m], mass [kg] and disk damping [N*s/m]."""
        if k_eta <= 0 or k_zeta <= 0 or mass <= 0:
            raise ValueError("k_eta, k_zeta and mass must be positive")
        w_eta = math.sqrt(k_eta / mass)
        w_zeta = math.sqrt(k_zeta / mass)
        w_av = math.sqrt(0.5 * (w_eta**2 + w_zeta**2))
        mu = (k_eta - k_zeta) / (k_eta + k_zeta)
        return cls(w_eta, w_zeta, w_av, mu, mass, damping / (2.0 * mass * w_av))

    @classmethod
    def from_beam(
        cls,
        *,
        youngs_modulus: float,
        i_eta: float,
        i_zeta: float,
        length: float,
        mass: float,
        damping: float = 0.0,
    ) -> LavalClosedForm:
        """Simply supported massless shaft with a central disk: ``k = 48 E I / L**3``.

        Bending *along* eta is resisted by the second moment about zeta, so
        ``k_eta = 48 E I_zeta / L**3`` and ``k_zeta = 48 E I_eta / L**3``
        (this reproduces Table F.3 from Table F.1).
        """
        c = 48.0 * youngs_modulus / length**3
        return cls.from_stiffness(c * i_zeta, c * i_eta, mass, damping=damping)

    # -- free vibrations --------------------------------------------------

    def characteristic_polynomial(self, omega: float) -> np.ndarray:
        """Coefficients (highest power first) of eq. (4.18) in lambda at speed ``omega``."""
        w, D, W = self.omega_av, self.damping_ratio, float(omega)
        return np.array(
            [
                1.0,
                4.0 * D * w,
                2.0 * (w**2 + 2.0 * D**2 * w**2 + W**2),
                4.0 * D * w * (w**2 + W**2),
                w**4 * (1.0 - self.mu**2) - 2.0 * w**2 * W**2 + 4.0 * D**2 * w**2 * W**2 + W**4,
            ]
        )

    def eigenvalues_rotating(self, omega: float) -> np.ndarray:
        """The four rotating-frame eigenvalues [1/s] at speed ``omega`` [rad/s].

        Undamped: eq. (4.5) ``lambda = +-sqrt(-(w^2 + W^2) +- w sqrt(4 W^2 + w^2 mu^2))``.
        Damped: the roots of eq. (4.18). Sorted by imaginary part, then real part.
        """
        W = float(omega)
        if self.damping_ratio == 0.0:
            w, mu = self.omega_av, self.mu
            root = w * math.sqrt(4.0 * W**2 + w**2 * mu**2)
            lam2 = np.array([-(w**2 + W**2) + root, -(w**2 + W**2) - root], dtype=complex)
            lam = np.sqrt(lam2)
            vals = np.concatenate([lam, -lam])
        else:
            vals = np.roots(self.characteristic_polynomial(W)).astype(complex)
        return vals[np.lexsort((vals.real, vals.imag))]

    def eigenvalues_fixed(self, omega: float) -> np.ndarray:
        """Fixed-frame eigenvalues ``Lambda = lambda + j Omega`` (eq. 4.6) [1/s]."""
        return self.eigenvalues_rotating(omega) + 1j * float(omega)

    def natural_frequencies_rotating(self, omega: float) -> np.ndarray:
        """The two rotating-frame natural frequencies ``|Im lambda|`` [rad/s], ascending."""
        lam = self.eigenvalues_rotating(omega)
        f = np.sort(np.abs(lam.imag))
        return f[::2] if f.size == 4 else f  # each frequency appears as a +- pair

    def unstable_range(self) -> tuple[float, float] | None:
        """Unstable speed range ``(Omega_lo, Omega_hi)`` [rad/s] or None.

        The constant term of eq. (4.18) negative (eq. 4.19; undamped: eq. 4.7,
        ``w sqrt(1 - mu) < Omega < w sqrt(1 + mu)``). Solving eq. (4.19) as a
        quadratic in Omega**2: ``Omega^2 = w^2 [(1 - 2D^2) +- sqrt((1 - 2D^2)^2 - (1 - mu^2))]``.
        """
        w, D, mu = self.omega_av, self.damping_ratio, self.mu
        b = 1.0 - 2.0 * D**2
        disc = b**2 - (1.0 - mu**2)
        if disc <= 0.0:
            return None
        lo2, hi2 = w**2 * (b - math.sqrt(disc)), w**2 * (b + math.sqrt(disc))
        if hi2 <= 0.0:
            return None
        return math.sqrt(max(lo2, 0.0)), math.sqrt(hi2)

    # -- forced vibrations -------------------------------------------------

    def unbalance_resonances(self) -> tuple[float, float]:
        """Undamped unbalance resonance speeds ``(omega_zeta, omega_eta)`` [rad/s] (eq. 4.9)."""
        return tuple(sorted((self.omega_zeta, self.omega_eta)))  # type: ignore[return-value]

    def gravity_resonance(self) -> float:
        """Gravity resonance speed ``w / 2 * sqrt(1 - mu^2)`` [rad/s] (eq. 4.15)."""
        return 0.5 * self.omega_av * math.sqrt(1.0 - self.mu**2)

    def _rot_stiffness(self, omega: float) -> np.ndarray:
        w, D, mu, W = self.omega_av, self.damping_ratio, self.mu, float(omega)
        return np.array(
            [
                [w**2 * (1.0 + mu) - W**2, 2.0 * D * w * W],
                [-2.0 * D * w * W, w**2 * (1.0 - mu) - W**2],
            ]
        )

    def _rot_damping(self, omega: float) -> np.ndarray:
        w, D, W = self.omega_av, self.damping_ratio, float(omega)
        return np.array([[2.0 * D * w, 2.0 * W], [-2.0 * W, 2.0 * D * w]])

    def unbalance_response_rotating(
        self, omega: float, *, eccentricity: float, beta: float = 0.0
    ) -> np.ndarray:
        """Static rotating-frame deflection ``(eta, zeta)`` [m] due to unbalance.

        Eq. (4.9)/(4.10) (undamped) and its damped extension from eq. (4.16):
        ``K_rot v = eps Omega^2 (sin beta, cos beta)``.
        """
        W = float(omega)
        rhs = eccentricity * W**2 * np.array([math.sin(beta), math.cos(beta)])
        return np.linalg.solve(self._rot_stiffness(W), rhs)

    def gravity_response_rotating(self, omega: float, *, g: float = 9.81) -> np.ndarray:
        """Complex amplitudes ``(H, Z)`` [m] of the rotating-frame gravity response.

        ``eta(t) = Re(H exp(j Omega t))``, ``zeta(t) = Re(Z exp(j Omega t))`` for the
        load ``g (-sin(Omega t), cos(Omega t))`` of eq. (4.11). Undamped this is
        eq. (4.14): ``H = -j eta_hat``, ``Z = zeta_hat`` (``v = (eta_hat sin, zeta_hat cos)``).
        """
        W = float(omega)
        dyn = -(W**2) * np.eye(2) + 1j * W * self._rot_damping(W) + self._rot_stiffness(W)
        return np.linalg.solve(dyn, g * np.array([1j, 1.0]))

    def gravity_response_amplitudes_undamped(
        self, omega: float, *, g: float = 9.81
    ) -> tuple[float, float]:
        """``(eta_hat, zeta_hat)`` [m] of eq. (4.14) (undamped closed form)."""
        w, mu, W = self.omega_av, self.mu, float(omega)
        den = w**4 * (1.0 - mu**2) - 4.0 * w**2 * W**2
        return (
            g * (4.0 * W**2 - w**2 * (1.0 - mu)) / den,
            g * (w**2 * (1.0 + mu) - 4.0 * W**2) / den,
        )


def laval_system(
    params: LavalClosedForm,
    *,
    eccentricity: float = 0.0,
    unbalance_phase: float = 0.0,
    g: float = 0.0,
    rotation_sign: int = 1,
    name: str = "laval2dof-closed",
) -> PeriodicSystem:
    """The rotating-frame equations of eq. (4.16) as a :class:`PeriodicSystem`.

    Two DOFs (eta, zeta) of the disk, constant coefficients, the rotation sense
    of :mod:`rotorlab.model.system` (``y + j z = exp(j s Omega t) (eta + j zeta)``),
    so ``rotation_sign=-1`` reproduces the thesis' chapter-3 matrices exactly.
    Loads: ``"unbalance"`` (``m eps Omega^2`` along the direction
    ``unbalance_phase`` [rad] from eta) and ``"gravity"`` (``m g`` along +z of
    the fixed frame). Probes ``disk_y`` (0 deg) and ``disk_z`` (90 deg).
    This is a cross-check model built straight from the closed-form
    parameters; rotor model files are assembled by :mod:`rotorlab.model`.
    """
    from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap

    m, s = params.mass, int(rotation_sign)
    d = 2.0 * params.mass * params.omega_av * params.damping_ratio
    J = np.array([[0.0, -1.0], [1.0, 0.0]])  # (eta, zeta) -> j * (eta + j zeta) in real form
    M = PeriodicMatrix.constant(m * np.eye(2))
    C = PeriodicMatrix(2, {(0, 0): d * np.eye(2), (1, 0): 2.0 * m * s * J})
    K = PeriodicMatrix(
        2,
        {
            (0, 0): np.diag([m * params.omega_eta**2, m * params.omega_zeta**2]),
            (1, 0): d * s * J,
            (2, 0): -m * np.eye(2),
        },
    )
    loads = {}
    if eccentricity:
        f = m * eccentricity * np.array([math.cos(unbalance_phase), math.sin(unbalance_phase)])
        loads["unbalance"] = PeriodicForce(2, {(2, 0): f})
    if g:
        # eta + j zeta of the load = j m g exp(-j s Omega t)
        loads["gravity"] = PeriodicForce(
            2,
            {
                (0, -s): np.array([0.5j * m * g, 0.5 * m * g]),
                (0, s): np.array([-0.5j * m * g, 0.5 * m * g]),
            },
        )
    probes = (
        ProbeMap("disk_y", 0.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),
        ProbeMap("disk_z", 90.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),
    )
    return PeriodicSystem(
        frame="rotating",
        M=M,
        C=C,
        K=K,
        loads=loads,
        probes=probes,
        dof_labels=("disk:eta", "disk:zeta"),
        node_x=np.zeros(1),
        lateral_dofs=np.array([[0, 1]]),
        rotation_sign=s,
        name=name,
    )
