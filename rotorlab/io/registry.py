"""Registry of recording formats, resolved lazily by module path strings.

A format is registered with the dotted path of its reader (and optionally writer)
function, so ``import rotorlab.io`` imports no format library. A reader function
has the signature::

    open_backend(path: Path, *, mapping=None, recover=False, **options) -> RecordingBackend

and a writer function::

    write(recording: Recording, path: Path, **options) -> None   # writes atomically

The built-in formats register themselves in their packages' ``__init__``
(:mod:`rotorlab.io.mcap`, :mod:`rotorlab.io.matlab`), which import nothing else; formats
not built in can be added at run time with :func:`register_format`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rotorlab.errors import RecordingError

__all__ = ["FormatSpec", "formats", "get_format", "guess_format", "register_format"]


@dataclass(frozen=True)
class FormatSpec:
    """One registered format.

    Attributes
    ----------
    name
        Format name used with ``format=`` (e.g. ``"mcap"``).
    reader
        ``"package.module:function"`` opening a backend, or ``None`` (write-only).
    writer
        ``"package.module:function"`` writing a recording, or ``None`` (read-only).
    suffixes
        File suffixes (lower case, with dot) this format is chosen for by default.
    directory
        True if the format reads a folder.
    description
        One line for ``--help`` texts.
    """

    name: str
    reader: str | None
    writer: str | None = None
    suffixes: tuple[str, ...] = ()
    directory: bool = False
    description: str = ""

    def load_reader(self) -> Callable[..., Any]:
        """Import and return the reader function."""
        if self.reader is None:
            raise RecordingError(f"format {self.name!r} cannot be read", key=self.name)
        return _resolve(self.reader)

    def load_writer(self) -> Callable[..., Any]:
        """Import and return the writer function."""
        if self.writer is None:
            raise RecordingError(f"format {self.name!r} cannot be written", key=self.name)
        return _resolve(self.writer)


_FORMATS: dict[str, FormatSpec] = {}


def register_format(
    name: str,
    *,
    reader: str | None,
    writer: str | None = None,
    suffixes: tuple[str, ...] = (),
    directory: bool = False,
    description: str = "",
    replace: bool = False,
) -> FormatSpec:
    """Register a format by module path strings (nothing is imported here).

    Parameters
    ----------
    name
        Format name.
    reader, writer
        ``"module:function"`` strings.
    suffixes
        Default file suffixes (e.g. ``(".mcap",)``); the first registered format
        owning a suffix is its default.
    directory
        The format reads/writes a folder.
    description
        One-line description.
    replace
        Allow replacing an existing registration.
    """
    if name in _FORMATS and not replace:
        raise ValueError(f"format {name!r} is already registered")
    spec = FormatSpec(
        name, reader, writer, tuple(s.lower() for s in suffixes), directory, description
    )
    _FORMATS[name] = spec
    return spec


def formats() -> dict[str, FormatSpec]:
    """All registered formats by name."""
    return dict(_FORMATS)


def get_format(name: str) -> FormatSpec:
    """The :class:`FormatSpec` called ``name``.

    Raises
    ------
    RecordingError
        Naming the registered formats if ``name`` is unknown.
    """
    try:
        return _FORMATS[name]
    except KeyError:
        raise RecordingError(
            f"unknown format {name!r}; expected one of {sorted(_FORMATS)}", key="format"
        ) from None


def guess_format(path: str | Path, *, for_writing: bool = False) -> FormatSpec:
    """Pick a format from the suffix of ``path`` (a folder -> the directory format).

    Raises
    ------
    RecordingError
        If the suffix is unknown or several formats claim it; pass ``format=``.
    """
    p = Path(path)
    is_dir = p.is_dir() if not for_writing else (p.suffix == "" and not p.is_file())
    if is_dir:
        cands = [s for s in _FORMATS.values() if s.directory]
    else:
        suffix = "".join(p.suffixes[-1:]).lower()
        cands = [s for s in _FORMATS.values() if suffix and suffix in s.suffixes]
    if for_writing:
        cands = [c for c in cands if c.writer] or cands
    else:
        cands = [c for c in cands if c.reader] or cands
    if len(cands) >= 1:
        return cands[0]
    known = ", ".join(
        s.name
        + (f" ({', '.join(s.suffixes)})" if s.suffixes else "")
        + (" (a folder)" if s.directory else "")
        for s in _FORMATS.values()
    )
    what = "a folder" if is_dir else (f"suffix {suffix!r}" if suffix else "no suffix")
    raise RecordingError(
        f"cannot tell the recording format from the name ({what}); known formats: {known}. "
        "Rename the file or name its format: rotorlab ingest/track --format F, rotorlab "
        "convert --from F / --to F (Python: format='F')",
        path=p,
    )


def _resolve(target: str) -> Callable[..., Any]:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)
