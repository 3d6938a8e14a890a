"""Steady-state forced response of constant-coefficient systems (method ``"constant"``).

With constant ``M, C, K`` every order ``n`` of a load
``f(t) = sum_n F_n exp(j n Omega t)`` (see :class:`~rotorlab.model.system.PeriodicForce`)
is answered by the same order of the response::

    (-(n Omega)^2 M + j n Omega C + K) Q_n = F_n

This is thesis eq. (6.68) for unbalance and eq. (6.75) for gravity in the
rotating frame (unbalance: n = 0, a static deflection of the rotating shaft;
gravity: n = +-1), and their fixed-frame counterparts for circular rotors
(unbalance n = +-1, gravity n = 0). The fixed-frame probe orders follow from
:func:`rotorlab.solve.speed_results.probe_orders_from_harmonics`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.constant import constant_matrices
from rotorlab.solve.speed_results import SpeedResponse, probe_orders_from_harmonics
from rotorlab.units import RAD_S_TO_RPM

LOADS = ("unbalance", "gravity", "both")


def load_harmonics(system: PeriodicSystem, omega: float, load: str) -> dict[int, np.ndarray]:
    """Two-sided load orders ``{n: F_n}`` [N] of ``load`` at speed ``omega`` [rad/s].

    ``load="both"`` sums unbalance and gravity.

    Raises
    ------
    SolverError
        If the load is unknown or the model does not define it.
    """
    if load not in LOADS:
        raise SolverError(f"unknown load {load!r}; expected one of {list(LOADS)}", key="load")
    names = ("unbalance", "gravity") if load == "both" else (load,)
    out: dict[int, np.ndarray] = {}
    for name in names:
        if name not in system.loads:
            raise SolverError(
                f"model {system.name or ''!s} defines no {name!r} load (has {sorted(system.loads)})",
                key="load",
            )
        for n, f in system.loads[name].harmonics(float(omega)).items():
            out[n] = out[n] + f if n in out else np.asarray(f, dtype=complex)
    return out


def dynamic_stiffness(M: np.ndarray, C: np.ndarray, K: np.ndarray, nu: float) -> np.ndarray:
    """``K + j nu C - nu^2 M`` for the excitation frequency ``nu`` [rad/s]."""
    return K + 1j * nu * C - nu**2 * M


def response_constant(
    system: PeriodicSystem, omega: float, *, load: str, **options: Any
) -> SpeedResponse:
    """Steady-state response of a constant-coefficient system to unbalance/gravity.

    Parameters
    ----------
    system
        Constant-coefficient system (fixed or rotating frame) with the named loads.
    omega
        Shaft speed [rad/s].
    load
        ``"unbalance"``, ``"gravity"`` or ``"both"``.
    **options
        ``harmonics`` is accepted for interface compatibility and ignored.

    Returns
    -------
    SpeedResponse
        ``dof_harmonics`` in the system frame and ``probe_orders`` in the fixed
        frame; ``info["condition"]`` holds the largest condition number of the
        dynamic stiffness matrices solved (large near an undamped resonance).

    Raises
    ------
    SolverError
        Periodic system, unknown load/option, or an exactly singular dynamic
        stiffness (undamped resonance hit exactly).
    """
    unknown = set(options) - {"harmonics"}
    if unknown:
        raise SolverError(f"unknown option(s) {sorted(unknown)} for response method 'constant'")
    omega = float(omega)
    M, C, K = constant_matrices(system, omega)
    forces = load_harmonics(system, omega, load)
    dof: dict[int, np.ndarray] = {}
    cond = 1.0
    for n, f in sorted(forces.items()):
        if n < 0 and -n in forces:
            continue  # filled from the conjugate below
        Z = dynamic_stiffness(M, C, K, n * omega)
        try:
            q = scipy.linalg.solve(Z, f)
        except (scipy.linalg.LinAlgError, ValueError) as exc:
            raise SolverError(
                f"dynamic stiffness singular for order {n} at Omega = {omega:g} rad/s "
                f"({omega * RAD_S_TO_RPM:.4g} rpm): undamped resonance ({exc})"
            ) from None
        cond = max(cond, float(np.linalg.cond(Z)))
        dof[n] = q
        if n != 0:
            dof[-n] = np.conj(q)
    return SpeedResponse(
        omega=omega,
        load=load,
        dof_harmonics=dict(sorted(dof.items())),
        probe_orders=probe_orders_from_harmonics(system, dof),
        method="constant",
        info={"condition": cond, "frame": system.frame},
    )
