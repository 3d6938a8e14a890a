"""Rotor models: TOML description, element library, assembly into :class:`PeriodicSystem`."""

from __future__ import annotations

from rotorlab._lazy import lazy_attributes
from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap

__all__ = [
    "LavalRotor",
    "PeriodicForce",
    "PeriodicMatrix",
    "PeriodicSystem",
    "ProbeMap",
    "Rotor",
    "load_model",
]

_LAZY = {
    "load_model": "rotorlab.model.modelfile:load_model",
    "Rotor": "rotorlab.model.rotor:Rotor",
    "LavalRotor": "rotorlab.model.laval:LavalRotor",
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
