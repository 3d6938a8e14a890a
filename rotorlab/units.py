"""Unit conversions at the boundaries. SI inside (m, kg, s, rad/s, N/m, N*s/m)."""

from __future__ import annotations

import math

import numpy as np

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)

# Displacement units accepted in files and on the CLI -> factor to metres.
LENGTH_UNITS: dict[str, float] = {
    "m": 1.0,
    "mm": 1e-3,
    "um": 1e-6,
    "µm": 1e-6,
    "μm": 1e-6,
    "nm": 1e-9,
}

SPEED_UNITS: dict[str, float] = {
    "rad/s": 1.0,
    "rpm": RPM_TO_RAD_S,
    "hz": 2.0 * math.pi,
    "Hz": 2.0 * math.pi,
}


def rpm_to_rad_s(rpm):
    """Convert shaft speed from rpm to rad/s (works on scalars and arrays)."""
    return (
        np.asarray(rpm, dtype=float) * RPM_TO_RAD_S if np.ndim(rpm) else float(rpm) * RPM_TO_RAD_S
    )


def rad_s_to_rpm(omega):
    """Convert shaft speed from rad/s to rpm (works on scalars and arrays)."""
    return (
        np.asarray(omega, dtype=float) * RAD_S_TO_RPM
        if np.ndim(omega)
        else float(omega) * RAD_S_TO_RPM
    )


def length_factor(unit: str) -> float:
    """Factor converting a displacement in ``unit`` to metres.

    Raises
    ------
    KeyError
        If the unit is unknown; callers wrap this into an error naming the file/channel.
    """
    if unit not in LENGTH_UNITS:
        raise KeyError(f"unknown length unit {unit!r}; expected one of {sorted(LENGTH_UNITS)}")
    return LENGTH_UNITS[unit]
