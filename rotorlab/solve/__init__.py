"""rotorlab.solve: eigen analyses, forced responses and speed sweeps.

Public names are resolved lazily (PEP 562) so ``import rotorlab.solve`` stays
cheap; per-speed methods are dispatched through :mod:`rotorlab.solve.methods`.
"""

from __future__ import annotations

from rotorlab._lazy import lazy_attributes

_LAZY: dict[str, str] = {
    "SpeedEigen": "rotorlab.solve.types:SpeedEigen",
    "SpeedResponse": "rotorlab.solve.types:SpeedResponse",
    "eigen_constant": "rotorlab.solve.modal:eigen_constant",
    "response_constant": "rotorlab.solve.forced:response_constant",
    "campbell": "rotorlab.solve.sweep:campbell",
    "stability": "rotorlab.solve.ranges:stability",
    "response_sweep": "rotorlab.solve.sweep:response_sweep",
    "critical_speeds": "rotorlab.solve.ranges:critical_speeds",
    "CampbellResult": "rotorlab.solve.results:CampbellResult",
    "StabilityResult": "rotorlab.solve.results:StabilityResult",
    "ResponseResult": "rotorlab.solve.results:ResponseResult",
    "ResonancePeak": "rotorlab.solve.results:ResonancePeak",
    "LavalParameters": "rotorlab.solve.laval_closed:LavalParameters",
    "laval_system": "rotorlab.solve.laval_closed:laval_system",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
