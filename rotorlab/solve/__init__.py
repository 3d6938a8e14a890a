"""rotorlab.solve: eigen analyses, forced responses and speed sweeps.

Public names are resolved lazily (PEP 562) so ``import rotorlab.solve`` stays
cheap; per-speed methods are dispatched through :mod:`rotorlab.solve.methods`.
"""

from __future__ import annotations

from rotorlab._lazy import lazy_attributes

_LAZY: dict[str, str] = {
    "SpeedEigen": "rotorlab.solve.speed_results:SpeedEigen",
    "SpeedResponse": "rotorlab.solve.speed_results:SpeedResponse",
    "eigen_constant": "rotorlab.solve.constant:eigen_constant",
    "response_constant": "rotorlab.solve.forced:response_constant",
    "campbell": "rotorlab.solve.campbell_diagram:campbell",
    "stability": "rotorlab.solve.stability_ranges:stability",
    "response_sweep": "rotorlab.solve.response:response_sweep",
    "critical_speeds": "rotorlab.solve.critical:critical_speeds",
    "CampbellResult": "rotorlab.solve.results:CampbellResult",
    "StabilityResult": "rotorlab.solve.results:StabilityResult",
    "ResponseResult": "rotorlab.solve.results:ResponseResult",
    "ResonancePeak": "rotorlab.solve.results:ResonancePeak",
    "LavalClosedForm": "rotorlab.model.laval_closed:LavalClosedForm",
    "laval_system": "rotorlab.model.laval_closed:laval_system",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
