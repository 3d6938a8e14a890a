"""Cross-checks between independent periodic solvers: Hill vs Floquet vs time integration.

Hill's method truncates the harmonic series; Floquet theory and the shooting time
integration do not (their error is the integration error, controlled separately).
Where they run on the same :class:`PeriodicSystem` they must agree: these functions
sweep speeds, compare, return a table, and raise :class:`rotorlab.errors.SolverError`
when a difference exceeds the stated tolerance -- a disagreement is never hidden.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from rotorlab.errors import SolverError
from rotorlab.model.system import PeriodicSystem
from rotorlab.units import RAD_S_TO_RPM


def _set_distance(a: np.ndarray, b: np.ndarray) -> float:
    if a.size != b.size:
        return float("inf")
    d = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(d)
    return float(np.max(d[r, c], initial=0.0))


@dataclass
class StabilityCrossCheck:
    """Hill vs Floquet growth rates and basic eigenvalues over a speed sweep.

    Attributes
    ----------
    speeds_rad_s
        Speeds [rad/s].
    growth_hill, growth_floquet
        ``max_growth`` of each method [1/s].
    growth_tolerance
        Allowed ``|growth_hill - growth_floquet|`` at each speed [1/s].
    eigen_difference
        Largest distance between the basic eigenvalue sets [1/s] (Floquet branches
        taken nearest to Hill's basic eigenvalues).
    harmonics
        Hill truncation U used at each speed.
    """

    speeds_rad_s: np.ndarray
    growth_hill: np.ndarray
    growth_floquet: np.ndarray
    growth_tolerance: np.ndarray
    eigen_difference: np.ndarray
    harmonics: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def growth_difference(self) -> np.ndarray:
        return self.growth_hill - self.growth_floquet

    @property
    def max_abs_growth_difference(self) -> float:
        return float(np.max(np.abs(self.growth_difference), initial=0.0))

    @property
    def ok(self) -> np.ndarray:
        return np.abs(self.growth_difference) <= self.growth_tolerance

    def to_dataframe(self):
        """One row per speed (pandas imported here)."""
        import pandas as pd

        return pd.DataFrame(
            {
                "speed_rpm": self.speeds_rad_s * RAD_S_TO_RPM,
                "growth_hill_1_per_s": self.growth_hill,
                "growth_floquet_1_per_s": self.growth_floquet,
                "growth_difference_1_per_s": self.growth_difference,
                "growth_tolerance_1_per_s": self.growth_tolerance,
                "eigen_difference_1_per_s": self.eigen_difference,
                "harmonics": self.harmonics,
                "ok": self.ok,
            }
        )


def crosscheck_stability(
    system: PeriodicSystem,
    speeds_rad_s: np.ndarray,
    *,
    rtol: float = 1e-5,
    atol: float = 1e-9,
    hill_options: dict[str, Any] | None = None,
    floquet_options: dict[str, Any] | None = None,
    raise_on_mismatch: bool = True,
) -> StabilityCrossCheck:
    """Compare Hill and Floquet growth rates over a speed sweep.

    Parameters
    ----------
    system
        Periodic system.
    speeds_rad_s
        Speeds [rad/s], all > 0.
    rtol, atol
        Tolerance on the growth rate at each speed:
        ``atol + rtol * max(|lambda_crit|, Omega)`` [1/s], ``lambda_crit`` the
        Floquet exponent that decides stability (its frequency sets the scale of a
        relative error in Hill's truncated eigenvalues).
    hill_options, floquet_options
        Passed to :func:`rotorlab.solve.hill.eigen_hill` and
        :func:`rotorlab.solve.floquet.eigen_floquet`.
    raise_on_mismatch
        Raise :class:`SolverError` naming the worst speed when any difference exceeds
        its tolerance (default). With ``False`` the result is returned with ``ok`` False
        there.

    Returns
    -------
    StabilityCrossCheck
    """
    from rotorlab.solve.floquet import eigen_floquet
    from rotorlab.solve.hill import eigen_hill

    speeds = np.atleast_1d(np.asarray(speeds_rad_s, dtype=float))
    gh, gf, tol, ed, us = [], [], [], [], []
    prev = None
    for om in speeds:
        h = eigen_hill(system, om, previous=prev, **(hill_options or {}))
        f = eigen_floquet(system, om, hint=h.eigenvalues, **(floquet_options or {}))
        prev = h
        crit = f.eigenvalues[np.argmax(f.eigenvalues.real)]
        gh.append(h.max_growth)
        gf.append(f.max_growth)
        tol.append(atol + rtol * max(abs(crit), om))
        ed.append(_set_distance(h.eigenvalues, f.eigenvalues))
        us.append(h.info.get("harmonics", -1))
    res = StabilityCrossCheck(
        speeds_rad_s=speeds,
        growth_hill=np.array(gh),
        growth_floquet=np.array(gf),
        growth_tolerance=np.array(tol),
        eigen_difference=np.array(ed),
        harmonics=np.array(us),
        info={"rtol": rtol, "atol": atol, "system": system.name},
    )
    if raise_on_mismatch and not np.all(res.ok):
        excess = np.abs(res.growth_difference) - res.growth_tolerance
        i = int(np.argmax(excess))
        raise SolverError(
            f"Hill and Floquet disagree at {speeds[i] * RAD_S_TO_RPM:.3f} rpm: growth rate "
            f"{res.growth_hill[i]:.9g} vs {res.growth_floquet[i]:.9g} 1/s (difference "
            f"{res.growth_difference[i]:.3g}, tolerance {res.growth_tolerance[i]:.3g}; "
            f"{int(np.sum(~res.ok))} of {speeds.size} speeds out of tolerance, Hill U={res.harmonics[i]})",
            key=system.name or None,
        )
    return res


@dataclass
class ResponseCrossCheck:
    """Hill vs time-integration forced responses over a speed sweep.

    ``difference`` is, per speed, the largest ``|X_hill - X_timeint|`` over every probe
    and order, divided by the largest amplitude at that speed (relative).
    """

    speeds_rad_s: np.ndarray
    load: str
    difference: np.ndarray
    rtol: float
    stable: np.ndarray
    peak_amplitude_m: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        return self.difference <= self.rtol

    def to_dataframe(self):
        """One row per speed (pandas imported here)."""
        import pandas as pd

        return pd.DataFrame(
            {
                "speed_rpm": self.speeds_rad_s * RAD_S_TO_RPM,
                "load": self.load,
                "relative_difference": self.difference,
                "rtol": self.rtol,
                "stable": self.stable,
                "peak_amplitude_m": self.peak_amplitude_m,
                "ok": self.ok,
            }
        )


def response_difference(a, b) -> tuple[float, float]:
    """Largest probe-order difference between two :class:`SpeedResponse` (absolute, scale)."""
    scale = 0.0
    diff = 0.0
    for probe, orders in a.probe_orders.items():
        other = b.probe_orders.get(probe, {})
        for m in set(orders) | set(other):
            x, y = orders.get(m, 0.0), other.get(m, 0.0)
            scale = max(scale, abs(x), abs(y))
            diff = max(diff, abs(x - y))
    return diff, scale


def crosscheck_response(
    system: PeriodicSystem,
    speeds_rad_s: np.ndarray,
    *,
    load: str,
    rtol: float = 1e-6,
    hill_options: dict[str, Any] | None = None,
    timeint_options: dict[str, Any] | None = None,
    raise_on_mismatch: bool = True,
) -> ResponseCrossCheck:
    """Compare Hill's forced response with the shooting time integration.

    Parameters
    ----------
    system
        Periodic system with probes and the named load.
    speeds_rad_s
        Speeds [rad/s], all > 0.
    load
        Load name (``"unbalance"``, ``"gravity"``, ``"both"``).
    rtol
        Allowed relative difference of the fixed-frame probe orders (relative to the
        largest amplitude at that speed). Hill's own truncation tolerance should be
        tighter (default ``hill_options={"tol": rtol / 100}``).
    hill_options, timeint_options
        Passed to :func:`rotorlab.solve.hill.response_hill` and
        :func:`rotorlab.solve.timeint.response_timeint`.
    raise_on_mismatch
        Raise :class:`SolverError` at the worst speed when any difference exceeds ``rtol``.

    Returns
    -------
    ResponseCrossCheck
    """
    from rotorlab.solve.hill import response_hill
    from rotorlab.solve.timeint import response_timeint

    if not system.probes:
        raise SolverError(
            "response cross-check needs probes on the system", key=system.name or None
        )
    speeds = np.atleast_1d(np.asarray(speeds_rad_s, dtype=float))
    hopt = {"tol": rtol / 100.0, **(hill_options or {})}
    diffs, stab, peaks = [], [], []
    for om in speeds:
        h = response_hill(system, om, load=load, **hopt)
        t = response_timeint(system, om, load=load, **(timeint_options or {}))
        d, s = response_difference(h, t)
        diffs.append(d / s if s > 0 else 0.0)
        stab.append(t.info["stable"])
        peaks.append(s)
    res = ResponseCrossCheck(
        speeds_rad_s=speeds,
        load=load,
        difference=np.array(diffs),
        rtol=rtol,
        stable=np.array(stab),
        peak_amplitude_m=np.array(peaks),
        info={"system": system.name},
    )
    if raise_on_mismatch and not np.all(res.ok):
        i = int(np.argmax(res.difference))
        raise SolverError(
            f"Hill and time-integration {load} responses disagree at {speeds[i] * RAD_S_TO_RPM:.3f} rpm: "
            f"relative difference {res.difference[i]:.3g} > {rtol:g} "
            f"({int(np.sum(~res.ok))} of {speeds.size} speeds out of tolerance)",
            key=system.name or None,
        )
    return res
