"""Registry of per-speed solver methods (see :mod:`rotorlab.solve.speed_results`).

Modules are imported lazily on first use so that ``import rotorlab.solve`` stays cheap.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

#: eigen method name -> "module:function"
EIGEN_METHODS: dict[str, str] = {
    "constant": "rotorlab.solve.constant:eigen_constant",
    "hill": "rotorlab.solve.hill:eigen_hill",
    "floquet": "rotorlab.solve.floquet:eigen_floquet",
}

#: forced-response method name -> "module:function"
RESPONSE_METHODS: dict[str, str] = {
    "constant": "rotorlab.solve.forced:response_constant",
    "hill": "rotorlab.solve.hill:response_hill",
    "timeint": "rotorlab.solve.timeint:response_timeint",
}


def _resolve(table: dict[str, str], name: str, kind: str) -> Callable:
    if name not in table:
        raise ValueError(f"unknown {kind} method {name!r}; expected one of {sorted(table)}")
    mod, attr = table[name].split(":")
    return getattr(importlib.import_module(mod), attr)


def eigen_method(name: str) -> Callable:
    """The eigen function registered under ``name``."""
    return _resolve(EIGEN_METHODS, name, "eigen")


def response_method(name: str) -> Callable:
    """The forced-response function registered under ``name``."""
    return _resolve(RESPONSE_METHODS, name, "response")
