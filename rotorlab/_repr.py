"""Short ``repr()`` pieces for result objects: sizes and ranges, never whole arrays."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def span(values: Any, unit: str, *, fmt: str = "g") -> str:
    """``"0 to 1500 rpm"`` (finite values only), ``"none"`` when empty."""
    a = np.asarray(values, dtype=float).ravel()
    a = a[np.isfinite(a)]
    if a.size == 0:
        return "none"
    lo, hi = float(a.min()), float(a.max())
    if lo == hi:
        return f"{lo:{fmt}} {unit}"
    return f"{lo:{fmt}} to {hi:{fmt}} {unit}"


def ranges(pairs: Iterable[tuple[float, float]], unit: str, *, limit: int = 3) -> str:
    """``"[650.44-681.5, 759.84-806.08] rpm"`` (the first ``limit``, then a count)."""
    pairs = list(pairs)
    if not pairs:
        return "none"
    parts = [f"{lo:.6g}-{hi:.6g}" for lo, hi in pairs[:limit]]
    if len(pairs) > limit:
        parts.append(f"... {len(pairs) - limit} more")
    return f"[{', '.join(parts)}] {unit}"


def names(values: Iterable[Any], *, limit: int = 6) -> str:
    """Distinct values in order of appearance: ``"disk_y, disk_z"``."""
    seen: list[Any] = []
    for v in values:
        if v not in seen:
            seen.append(v)
    shown = [str(v) for v in seen[:limit]]
    if len(seen) > limit:
        shown.append(f"... {len(seen) - limit} more")
    return ", ".join(shown)
