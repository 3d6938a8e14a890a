"""Validation of one TOML table with unit-suffixed keys, shared by every TOML input.

Model files, rig descriptions and test logs write each dimensional value with its unit
in the key name (``length_mm``, ``settle_s``, ``speed_rpm`` ...). :class:`TomlTable`
checks one table of such a file: unknown keys (with a did-you-mean hint), a dimensional
key written without a unit, a value given twice in two units, wrong types, non-finite
numbers, and it converts the values to SI. Every error is an instance of the error class
the caller names (e.g. :class:`rotorlab.errors.ModelFileError`) and names the file and
the dotted key.

Two kinds of keys:

* *quantities* ``{base: dimension}``: written ``<base>_<unit>`` with any unit of that
  dimension in ``units``; read with :meth:`TomlTable.q` (and :meth:`TomlTable.qlist` when
  lists are allowed).
* *plain* keys ``{name: type or tuple of types}``: read with :meth:`TomlTable.p`,
  :meth:`TomlTable.choice`, or, for keys whose one unit is part of the name
  (``speed_rpm``), :meth:`TomlTable.number`, :meth:`TomlTable.text`,
  :meth:`TomlTable.interval`.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, Literal

from rotorlab.errors import RotorlabError

#: any type: a plain key whose type is checked by the reader (number/text/interval)
ANY = object


class TomlTable:
    """One TOML table being validated.

    Parameters
    ----------
    data
        The table (a dict; anything else is an error).
    key
        Its dotted key in the file, e.g. ``"steps[3]"`` (``""`` for the top level).
    path
        The file (named in every error).
    error
        Exception class raised (a :class:`~rotorlab.errors.RotorlabError`).
    units
        ``{dimension: {unit suffix: factor to SI}}`` for the quantities.
    quantities
        ``{base name: dimension}`` of the dimensional keys (written ``base_<unit>``).
    plain
        ``{name: type or tuple of types}`` of the other keys (:data:`ANY` for any type).
    lists
        Whether a quantity may be a list of numbers (read with :meth:`qlist`); otherwise a
        list is "expected a number".
    hint
        What the unknown-key message lists when no close match exists: ``"names"``, the
        plain names then the quantity base names; ``"keys"``, every valid key (quantities
        with each unit suffix), sorted.

    Attributes
    ----------
    values
        ``{base: value in SI}`` of the quantities given.
    raw_keys
        ``{base: key as written}`` of the quantities given.
    """

    def __init__(
        self,
        data: Any,
        key: str,
        path: Path | str,
        *,
        error: type[RotorlabError],
        units: Mapping[str, Mapping[str, float]] | None = None,
        quantities: Mapping[str, str] | None = None,
        plain: Mapping[str, Any] | None = None,
        lists: bool = False,
        hint: Literal["names", "keys"] = "names",
    ) -> None:
        self.path, self.key, self.error = path, key, error
        self.units = units or {}
        self.quantities = dict(quantities or {})
        self.plain = dict(plain or {})
        self.lists, self.hint = lists, hint
        if not isinstance(data, dict):
            raise error(f"expected a table, got {type(data).__name__}", path=path, key=key or None)
        self.data = data
        self.values: dict[str, Any] = {}
        self.raw_keys: dict[str, str] = {}
        for k, v in data.items():
            if k in self.plain:
                continue
            base = self._match(k)
            if base is None:
                if k in self.quantities:
                    units_ = ", ".join(f"{k}_{u}" for u in self.units[self.quantities[k]])
                    raise self._error(
                        f"missing unit: write the value with a unit suffix, e.g. {units_}", k
                    )
                self._unknown(k)
            if base in self.values:
                raise self._error(f"{base!r} given twice (as {self.raw_keys[base]!r} and {k!r})", k)
            factor = self.units[self.quantities[base]][k[len(base) + 1 :]]
            if self.lists and isinstance(v, list):
                self.values[base] = [self._finite(x, f"{k}[{i}]") * factor for i, x in enumerate(v)]
            else:
                self.values[base] = self._finite(v, k) * factor
            self.raw_keys[base] = k

    # -- keys and errors ----------------------------------------------------------

    def sub(self, k: str) -> str:
        """Dotted key of ``k`` in this table."""
        return f"{self.key}.{k}" if self.key else k

    def _error(self, message: str, k: str) -> RotorlabError:
        return self.error(message, path=self.path, key=self.sub(k))

    def err(self, message: str, k: str | None = None) -> RotorlabError:
        """Error naming the file and key ``k`` of this table (the table itself if ``None``).

        ``k`` is a plain name, a key as written, or the base name of a quantity (then the
        key as written in the file is named).
        """
        if not k:
            return self.error(message, path=self.path, key=self.key or None)
        return self._error(message, self.raw_keys.get(k, k))

    def valid_keys(self) -> list[str]:
        """Every key this table accepts (quantities with each unit suffix)."""
        keys = list(self.plain)
        for base, dim in self.quantities.items():
            keys.extend(f"{base}_{u}" for u in self.units[dim])
        return keys

    def _match(self, k: str) -> str | None:
        for base, dim in self.quantities.items():
            if k.startswith(base + "_") and k[len(base) + 1 :] in self.units[dim]:
                return base
        return None

    def _unknown(self, k: str) -> None:
        valid = self.valid_keys()
        close = difflib.get_close_matches(k, valid, n=1, cutoff=0.5)
        if close:
            hint = f"; did you mean {close[0]!r}?"
        elif self.hint == "keys":
            hint = f"; valid keys: {sorted(valid)}"
        else:
            hint = f"; valid keys: {sorted(self.plain) + sorted(self.quantities)}"
        raise self._error(f"unknown key {k!r}{hint}", k)

    def _finite(self, v: Any, k: str) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self._error(f"expected a number, got {type(v).__name__} {v!r}", k)
        if not math.isfinite(v):
            raise self._error(f"expected a finite number, got {v!r}", k)
        return float(v)

    def has(self, base: str) -> bool:
        """True when ``base`` (quantity or plain key) is given."""
        return base in self.values or base in self.data

    # -- quantities -------------------------------------------------------------

    def q(
        self,
        base: str,
        *,
        default: float | None = None,
        required: bool = False,
        positive: bool = False,
        nonneg: bool = False,
    ) -> Any:
        """Scalar quantity in SI (in the unit of factor 1 of its dimension).

        Absent: an error "missing required value" when ``required``, else ``default``.
        """
        if base not in self.values:
            if required:
                units = " or ".join(
                    f"{base}_{u}" for u in list(self.units[self.quantities[base]])[:2]
                )
                raise self._error(f"missing required value {units}", base)
            return default
        v = self.values[base]
        if isinstance(v, list):
            raise self.err(
                f"expected a number, got a list {self.data[self.raw_keys[base]]!r}", base
            )
        if positive and not v > 0:
            raise self.err(f"must be > 0, got {self.data[self.raw_keys[base]]!r}", base)
        if nonneg and v < 0:
            raise self.err(f"must be >= 0, got {self.data[self.raw_keys[base]]!r}", base)
        return v

    def qlist(self, base: str, *, length: int | None = None) -> list[float] | None:
        """List quantity in SI (``None`` if absent); needs ``lists=True``."""
        if base not in self.values:
            return None
        v = self.values[base]
        if not isinstance(v, list) or (length is not None and len(v) != length):
            want = f"a list of {length} numbers" if length else "a list of numbers"
            raise self.err(f"expected {want}, got {self.data[self.raw_keys[base]]!r}", base)
        return v

    # -- plain keys -------------------------------------------------------------

    def p(self, name: str, *, default: Any = None, required: bool = False) -> Any:
        """Plain value, type-checked against ``plain[name]`` (a bool is not an int).

        Absent: an error "missing required key" when ``required``, else ``default``.
        """
        if name not in self.data:
            if required:
                raise self._error("missing required key", name)
            return default
        v = self.data[name]
        want = self.plain[name]
        types = want if isinstance(want, tuple) else (want,)
        if not isinstance(v, types) or (isinstance(v, bool) and bool not in types):
            names = " or ".join(t.__name__ for t in types)
            raise self._error(f"expected {names}, got {type(v).__name__} {v!r}", name)
        return v

    def choice(self, name: str, options: Iterable[str], *, default: str | None = None) -> str:
        """String value from ``options``; absent: ``default``, or "missing required key"
        when ``default`` is ``None``."""
        v = self.p(name, default=default, required=default is None)
        if v not in options:
            close = difflib.get_close_matches(str(v), list(options), n=1, cutoff=0.4)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self._error(f"unknown value {v!r}{hint}; expected one of {sorted(options)}", name)
        return v

    def number(
        self,
        name: str,
        *,
        default: float | None = None,
        positive: bool = False,
        nonneg: bool = False,
    ) -> float | None:
        """Plain finite number whose unit is part of the key name (``speed_rpm``).

        Absent: ``default``. Any non-number or non-finite value reads "expected a finite
        number, got <value>".
        """
        if name not in self.data:
            return default
        v = self.data[name]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self._error(f"expected a finite number, got {v!r}", name)
        if positive and not v > 0:
            raise self._error(f"must be > 0, got {v!r}", name)
        if nonneg and v < 0:
            raise self._error(f"must be >= 0, got {v!r}", name)
        return float(v)

    def text(self, name: str, *, default: str = "") -> str:
        """Plain string (absent: ``default``); else "expected a string, got <value>"."""
        v = self.data.get(name, default)
        if not isinstance(v, str):
            raise self._error(f"expected a string, got {v!r}", name)
        return v

    def interval(self, name: str, *, unit: str) -> tuple[float, float] | None:
        """``[low, high]`` pair of finite numbers with ``high > low`` (``None`` if absent)."""
        if name not in self.data:
            return None
        v = self.data[name]
        if (
            not isinstance(v, list)
            or len(v) != 2
            or any(isinstance(x, bool) or not isinstance(x, int | float) for x in v)
            or not all(math.isfinite(x) for x in v)
        ):
            raise self._error(f"expected [low, high] (two numbers in {unit}), got {v!r}", name)
        lo, hi = float(v[0]), float(v[1])
        if not hi > lo:
            raise self._error(f"range runs backwards or is empty: [{v[0]}, {v[1]}] {unit}", name)
        return lo, hi
