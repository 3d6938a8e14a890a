"""Rotor models: TOML description, element library, assembly into :class:`PeriodicSystem`."""

from __future__ import annotations

import importlib
from typing import Any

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
    "load_model": "rotorlab.model.toml_io:load_model",
    "Rotor": "rotorlab.model.rotor:Rotor",
    "LavalRotor": "rotorlab.model.laval:LavalRotor",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        mod, attr = _LAZY[name].split(":")
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'rotorlab.model' has no attribute {name!r}")
