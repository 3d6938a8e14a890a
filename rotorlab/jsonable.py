"""JSON-able conversion of result objects (NaN and inf become ``None``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rotorlab.features import json_number


def to_jsonable(v: Any) -> Any:
    """Recursively convert ``v`` to JSON-able values (NaN/inf -> ``None``)."""
    import numpy as np

    if v is None or isinstance(v, bool | str):
        return v
    if hasattr(v, "to_dict"):
        return v.to_dict()
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return json_number(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.ndarray):
        return [to_jsonable(x) for x in v.tolist()]
    if isinstance(v, dict):
        return {str(k): to_jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [to_jsonable(x) for x in v]
    if isinstance(v, Path):
        return str(v)
    return str(v)
