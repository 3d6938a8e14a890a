"""rotorlab: rotordynamics test-rig correlation toolkit.

Importing :mod:`rotorlab` is cheap: it does not import matplotlib, pandas or
rerun. Subpackages mirror the data flow::

    io -> signal -> model / solve -> correlate -> viz / report

Public names listed in ``_LAZY`` are resolved on first attribute access.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# name -> "module:attribute"; resolved lazily by __getattr__ (PEP 562).
_LAZY: dict[str, str] = {
    "OrderTrack": "rotorlab.ordertrack:OrderTrack",
    "RotorlabError": "rotorlab.errors:RotorlabError",
    "load_model": "rotorlab.model:load_model",
    "read_recording": "rotorlab.io:read_recording",
}


def __getattr__(name: str) -> Any:
    try:
        target = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'rotorlab' has no attribute {name!r}") from None
    module_name, attr = target.split(":")
    value = getattr(importlib.import_module(module_name), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(list(globals()) + list(_LAZY))
