"""Key validation for rig description files (TOML): unit suffixes, types, file + key in errors.

Every dimensional value carries its unit in the key name (``settle_s``, ``noise_rms_um``,
``rate_rpm_per_s`` ...); an unknown key is an error that suggests the closest valid one.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

from rotorlab.errors import RotorlabError


class ScheduleError(RotorlabError):
    """A speed schedule / rig description file is malformed or inconsistent."""


#: unit suffix -> factor to SI, per dimension
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
    "speed": {"rpm": 1.0},
    "rate": {"rpm_per_s": 1.0},
    "frequency": {"hz": 1.0},
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6},
    "stiffness": {"N_per_m": 1.0, "kN_per_m": 1e3, "MN_per_m": 1e6},
    "angle": {"deg": 1.0},
}


class Table:
    """One TOML table being validated.

    Parameters
    ----------
    data
        The table (a dict).
    key
        Its dotted key in the file, e.g. ``"steps[3]"``.
    path
        The file (for messages).
    quantities
        ``{base name: dimension}`` of the dimensional keys (written ``base_<unit>``).
    plain
        ``{name: type or tuple of types}`` of the other keys.
    """

    def __init__(
        self,
        data: Any,
        key: str,
        path: Path | str,
        *,
        quantities: dict[str, str] | None = None,
        plain: dict[str, Any] | None = None,
    ) -> None:
        self.path, self.key = path, key
        self.quantities = quantities or {}
        self.plain = plain or {}
        if not isinstance(data, dict):
            raise ScheduleError(f"expected a table, got {type(data).__name__}", path=path, key=key)
        self.data = data
        self.values: dict[str, Any] = {}
        self.raw: dict[str, str] = {}
        for k, v in data.items():
            if k in self.plain:
                continue
            base = self._match(k)
            if base is None:
                if k in self.quantities:
                    units = ", ".join(f"{k}_{u}" for u in UNITS[self.quantities[k]])
                    raise ScheduleError(
                        f"missing unit: write the value with a unit suffix, e.g. {units}",
                        path=path,
                        key=self.sub(k),
                    )
                self._unknown(k)
            if base in self.values:
                raise ScheduleError(
                    f"{base!r} given twice (as {self.raw[base]!r} and {k!r})",
                    path=path,
                    key=self.sub(k),
                )
            factor = UNITS[self.quantities[base]][k[len(base) + 1 :]]
            self.values[base] = self._number_or_list(v, k, factor)
            self.raw[base] = k

    def _number_or_list(self, v: Any, k: str, factor: float) -> Any:
        if isinstance(v, list):
            return [self._number(x, f"{k}[{i}]") * factor for i, x in enumerate(v)]
        return self._number(v, k) * factor

    def _number(self, v: Any, k: str) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ScheduleError(
                f"expected a number, got {type(v).__name__} {v!r}", path=self.path, key=self.sub(k)
            )
        if not math.isfinite(v):
            raise ScheduleError(
                f"expected a finite number, got {v!r}", path=self.path, key=self.sub(k)
            )
        return float(v)

    def sub(self, k: str) -> str:
        """Dotted key of ``k`` in this table."""
        return f"{self.key}.{k}" if self.key else k

    def _match(self, k: str) -> str | None:
        for base, dim in self.quantities.items():
            if k.startswith(base + "_") and k[len(base) + 1 :] in UNITS[dim]:
                return base
        return None

    def _valid(self) -> list[str]:
        keys = list(self.plain)
        for base, dim in self.quantities.items():
            keys.extend(f"{base}_{u}" for u in UNITS[dim])
        return keys

    def _unknown(self, k: str) -> None:
        close = difflib.get_close_matches(k, self._valid(), n=1, cutoff=0.5)
        hint = (
            f"; did you mean {close[0]!r}?" if close else f"; valid keys: {sorted(self._valid())}"
        )
        raise ScheduleError(f"unknown key {k!r}{hint}", path=self.path, key=self.sub(k))

    def err(self, message: str, base: str | None = None) -> ScheduleError:
        """Error naming the file and the (unit-suffixed) key of ``base``."""
        k = self.raw.get(base, base) if base else None
        return ScheduleError(message, path=self.path, key=self.sub(k) if k else self.key)

    def has(self, base: str) -> bool:
        """True when ``base`` (quantity or plain key) is given."""
        return base in self.values or base in self.data

    def q(
        self,
        base: str,
        default: float | None = None,
        *,
        positive: bool = False,
        nonneg: bool = False,
        required: bool = False,
    ) -> float | None:
        """Scalar quantity in SI (angles in degrees, speeds in rpm)."""
        if base not in self.values:
            if required:
                units = " or ".join(f"{base}_{u}" for u in list(UNITS[self.quantities[base]])[:2])
                raise ScheduleError(
                    f"missing required value {units}", path=self.path, key=self.sub(base)
                )
            return default
        v = self.values[base]
        if isinstance(v, list):
            raise self.err(f"expected a number, got a list {self.data[self.raw[base]]!r}", base)
        if positive and not v > 0:
            raise self.err(f"must be > 0, got {self.data[self.raw[base]]!r}", base)
        if nonneg and v < 0:
            raise self.err(f"must be >= 0, got {self.data[self.raw[base]]!r}", base)
        return v

    def qlist(self, base: str, length: int | None = None) -> list[float] | None:
        """List quantity in SI (``None`` if absent)."""
        if base not in self.values:
            return None
        v = self.values[base]
        if not isinstance(v, list) or (length is not None and len(v) != length):
            want = f"a list of {length} numbers" if length else "a list of numbers"
            raise self.err(f"expected {want}, got {self.data[self.raw[base]]!r}", base)
        return v

    def p(self, name: str, default: Any = None, *, required: bool = False) -> Any:
        """Plain value with a type check."""
        if name not in self.data:
            if required:
                raise ScheduleError("missing required key", path=self.path, key=self.sub(name))
            return default
        v = self.data[name]
        want = self.plain[name]
        types = want if isinstance(want, tuple) else (want,)
        if not isinstance(v, types) or (isinstance(v, bool) and bool not in types):
            names = " or ".join(t.__name__ for t in types)
            raise ScheduleError(
                f"expected {names}, got {type(v).__name__} {v!r}",
                path=self.path,
                key=self.sub(name),
            )
        return v

    def choice(self, name: str, options: Any, default: str) -> str:
        """String value from ``options``."""
        v = self.p(name, default)
        if v not in options:
            close = difflib.get_close_matches(str(v), list(options), n=1, cutoff=0.4)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ScheduleError(
                f"unknown value {v!r}{hint}; expected one of {sorted(options)}",
                path=self.path,
                key=self.sub(name),
            )
        return v
