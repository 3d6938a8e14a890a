"""Forced periodic steady state by direct time integration (shooting).

The load ``f(t)`` has period ``T_f = 2 pi/Omega`` (orders of Omega) and the
coefficients period ``pi/Omega``, so the steady state is ``T_f``-periodic. Writing the
forcing as the output of harmonic-oscillator states ``c(t)`` appended to the first
order state (see :class:`rotorlab.solve.floquet.FirstOrder`), the augmented system is
homogeneous and one fundamental matrix ``Phi(t)`` of it gives

    x(T_f) = Phi_xx(T_f) x0 + Phi_xc(T_f) c0,

and the periodic steady state is the exact shooting solution
``(I - Phi_xx(T_f)) x0 = Phi_xc(T_f) c0`` -- no waiting for transients to decay. The
orbit over one period is then sampled at equally spaced instants and its orders of
Omega are taken by FFT. The integration is either the sixth-order Magnus scheme of
:mod:`rotorlab.solve.floquet` (default, step count doubled until the harmonics settle)
or :func:`scipy.integrate.solve_ivp` (``integrator="DOP853"``, ``"Radau"`` ...) with
tight tolerances, an implementation independent of the Magnus code.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from rotorlab.errors import ConvergenceWarning, SolverError
from rotorlab.model.system import PeriodicForce, PeriodicSystem
from rotorlab.solve.floquet import SCHEMES, choose_scheme, cumulative, first_order
from rotorlab.solve.speed_results import SpeedResponse, probe_orders_from_harmonics
from rotorlab.units import RAD_S_TO_RPM


def system_load(system: PeriodicSystem, load: str) -> PeriodicForce:
    """The named load of ``system``; ``"both"`` is unbalance + gravity."""
    if load == "both":
        parts = [system.loads[k] for k in ("unbalance", "gravity") if k in system.loads]
        if not parts:
            raise SolverError(
                "load 'both' needs an 'unbalance' or 'gravity' load", key=system.name or None
            )
        total = parts[0]
        for p in parts[1:]:
            total = total + p
        return total
    if load not in system.loads:
        raise SolverError(
            f"system has no load {load!r}; available: {sorted(system.loads)} (or 'both')",
            key=system.name or None,
        )
    return system.loads[load]


def _orders(force: PeriodicForce, coefficient_harmonics: bool) -> set[int]:
    parities = {abs(n) % 2 for n in force.orders}
    if not coefficient_harmonics:
        return set(force.orders)
    return {p for p in parities}


def _samples_ivp(fo, t_end: float, steps: int, method: str, rtol: float) -> np.ndarray:
    from scipy.integrate import solve_ivp

    ns = fo.n_state
    t_eval = np.arange(steps + 1) * (t_end / steps)
    t_eval[-1] = t_end

    def rhs(t, y):
        return (fo.matrix(t) @ y.reshape(ns, ns)).ravel()

    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        np.eye(ns).ravel(),
        method=method,
        t_eval=t_eval,
        rtol=rtol,
        atol=rtol * 1e-3,
    )
    if not sol.success:
        raise SolverError(f"time integration failed: {sol.message}")
    return sol.y.T.reshape(steps + 1, ns, ns)


def _steady_state(phi: np.ndarray, fo, n2: int) -> tuple[np.ndarray, float]:
    c0 = fo.forcing_state0()
    phi_T = phi[-1]
    a = np.eye(n2) - phi_T[:n2, :n2]
    b = phi_T[:n2, n2:] @ c0
    cond = float(np.linalg.cond(a))
    if not np.isfinite(cond) or cond > 1e14:
        raise SolverError(
            f"no unique periodic steady state at omega={fo.omega:.6g} rad/s: a Floquet "
            f"multiplier of the forcing period is 1 (condition {cond:.3g})"
        )
    x0 = np.linalg.solve(a, b)
    full0 = np.concatenate([x0, c0])
    q = phi[:-1, : n2 // 2, :] @ full0  # (steps, ndof)
    return q, cond


def response_timeint(
    system: PeriodicSystem,
    omega: float,
    *,
    load: str,
    steps: int | str = "auto",
    rtol: float = 1e-10,
    max_steps: int = 8192,
    integrator: str = "magnus",
    max_order: int | None = None,
    harmonics: Any = None,
    **_ignored: Any,
) -> SpeedResponse:
    """Periodic steady-state forced response at one speed by shooting.

    Parameters
    ----------
    system
        Periodic (or constant) system in either frame.
    omega
        Shaft speed [rad/s], > 0.
    load
        ``"unbalance"``, ``"gravity"``, ``"both"`` or any load name of the system.
    steps
        Time steps per forcing period ``2 pi/Omega`` (also the FFT length), or
        ``"auto"``: start at 64 and double until the harmonics change by less than
        ``rtol`` relative to the largest one.
    rtol
        Relative tolerance (step doubling; solve_ivp's ``rtol`` for other integrators).
    max_steps
        Upper bound of the automatic step count.
    integrator
        ``"magnus"`` (default: sixth-order Magnus, or the commutator-free CF4 scheme for
        stiff systems, see :func:`rotorlab.solve.floquet.choose_scheme`), ``"magnus6"``,
        ``"cf4"``, or a :func:`scipy.integrate.solve_ivp` method name such as
        ``"DOP853"`` or ``"Radau"``.
    max_order
        Highest order of Omega returned (default: a quarter of the step count, at most 15).
    harmonics
        Ignored (no truncation); accepted so that sweeps can pass it.

    Returns
    -------
    SpeedResponse
        ``dof_harmonics`` of the orders the solution carries (parity of the load
        orders when the coefficients are periodic), fixed-frame ``probe_orders``;
        ``info`` has ``steps``, ``change`` (last step-doubling change, relative),
        ``stable`` (all multipliers inside the unit circle: the steady state is the one
        reached physically) and ``condition``.
    """
    if not omega > 0:
        raise SolverError(f"time integration needs a positive speed, got omega = {omega!r} rad/s")
    force = system_load(system, load)
    fo = first_order(system, omega, load=force)
    n2 = 2 * system.ndof
    t_f = 2.0 * math.pi / omega
    periodic = system.is_periodic
    allowed_parity = _orders(force, periodic)

    n_start = 64 if steps == "auto" else int(steps)
    scheme = integrator
    if integrator in ("magnus", "auto"):
        scheme, n_start = choose_scheme(fo, t_f, n_start)
        if steps != "auto":
            n_start = int(steps)

    def solve(n: int):
        if scheme in SCHEMES:
            phi = cumulative(SCHEMES[scheme][0](fo, t_f, n))
        else:
            phi = _samples_ivp(fo, t_f, n, integrator, rtol)
        q, cond = _steady_state(phi, fo, n2)
        spec = np.fft.fft(q, axis=0) / n
        return spec, phi, cond

    if steps == "auto":
        n = n_start
        spec, phi, cond = solve(n)
        change = float("inf")
        while True:
            n2s = 2 * n
            if n2s > max_steps:
                warnings.warn(
                    ConvergenceWarning(
                        f"time-integration response at omega={omega:.6g} rad/s ({omega * RAD_S_TO_RPM:.3f} rpm) "
                        f"not converged to "
                        f"{rtol:g} with {n} steps (last change {change:.3g})",
                        what=f"time-integration response not converged to {rtol:g} with {n} steps",
                        speed_rad_s=omega,
                    ),
                    stacklevel=2,
                )
                break
            spec2, phi2, cond = solve(n2s)
            mo = n // 4
            idx = np.r_[0 : mo + 1, -mo:0]
            scale = float(np.max(np.abs(spec2[idx])))
            change = float(np.max(np.abs(spec2[idx] - spec[idx]))) / (scale if scale > 0 else 1.0)
            n, spec, phi = n2s, spec2, phi2
            if change <= rtol:
                break
    else:
        n = int(steps)
        spec, phi, cond = solve(n)
        change = float("nan")
    top = min(n // 4, 15) if max_order is None else int(max_order)
    dof_h: dict[int, np.ndarray] = {}
    for m in range(-top, top + 1):
        keep = (
            (abs(m) % 2 in allowed_parity)
            if periodic
            else (m in allowed_parity or -m in allowed_parity)
        )
        if keep:
            dof_h[m] = spec[m % n].astype(complex)
    # stability of the free system over one forcing period (= two coefficient periods)
    rho = np.linalg.eigvals(phi[-1][:n2, :n2])
    info = {
        "steps": n,
        "change": change,
        "integrator": scheme,
        "stable": bool(np.max(np.abs(rho)) < 1.0),
        "max_multiplier": float(np.max(np.abs(rho))),
        "condition": cond,
    }
    return SpeedResponse(
        omega=float(omega),
        load=load,
        dof_harmonics=dof_h,
        probe_orders=probe_orders_from_harmonics(system, dof_h),
        method="timeint",
        info=info,
    )
