"""rotorlab.viz: plots (matplotlib) and the Rerun view; heavy libraries load on first use."""

from __future__ import annotations

from rotorlab._lazy import lazy_attributes

_LAZY: dict[str, str] = {
    "rerun_view": "rotorlab.viz.rerun_view:rerun_view",
}

__all__ = sorted(_LAZY)

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
