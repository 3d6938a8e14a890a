"""PEP 562 lazy attributes for package ``__init__`` modules (keeps ``import rotorlab`` light)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_attributes(
    module_name: str, table: dict[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """Module-level ``__getattr__`` and ``__dir__`` resolving ``table`` on first access.

    Parameters
    ----------
    module_name
        The package's ``__name__`` (used in the AttributeError message).
    table
        Public name -> ``"module:attribute"`` (``"module:"``: the module itself).
    namespace
        The package's ``globals()``; resolved values are cached there.
    """

    def __getattr__(name: str) -> Any:
        try:
            target = table[name]
        except KeyError:
            raise AttributeError(f"module {module_name!r} has no attribute {name!r}") from None
        mod, attr = target.split(":")
        module = importlib.import_module(mod)
        value = getattr(module, attr) if attr else module  # "pkg.sub:" is the module itself
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(table))

    return __getattr__, __dir__
