"""Recordings: one :class:`Recording` whatever the file format.

Formats are looked up in :mod:`rotorlab.io.registry` by suffix (``.mcap`` ->
``"mcap"``, ``.mat`` -> ``"mat"``, a folder -> ``"mat-folder"``) or by an explicit
``format=``. Importing this package imports no format library (numpy only).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rotorlab.errors import MappingError, RecordingError
from rotorlab.io.backend import ProbeInfo, RecordingBackend, RecordingMetadata, SampleRun
from rotorlab.io.recording import Block, Recording, Signal
from rotorlab.io.registry import formats, get_format, guess_format, register_format

# The format packages register themselves on import (MCAP first: the default listed first).
# isort: off
import rotorlab.io.mcap  # noqa: E402, F401
import rotorlab.io.matlab  # noqa: E402, F401

# isort: on
__all__ = [
    "Block",
    "MappingError",
    "ProbeInfo",
    "Recording",
    "RecordingBackend",
    "RecordingError",
    "RecordingMetadata",
    "SampleRun",
    "Signal",
    "formats",
    "get_format",
    "guess_format",
    "read_recording",
    "register_format",
    "write_recording",
]


def read_recording(
    path: str | Path,
    *,
    format: str | None = None,
    mapping: Any = None,
    recover: bool = False,
    **options: Any,
) -> Recording:
    """Open a recording file (or folder).

    Parameters
    ----------
    path
        File or folder.
    format
        Registry format name; by default chosen from the suffix (folder -> ``"mat-folder"``).
    mapping
        Explicit layout mapping for foreign files: a path to a TOML file, a dict, or a
        :class:`rotorlab.io.mapping.Mapping`.
    recover
        Salvage the readable part of a damaged file (e.g. a truncated MCAP) instead of
        failing; what was salvaged is reported in the summary's warnings.
    **options
        Passed to the format's reader.

    Returns
    -------
    Recording

    Raises
    ------
    RecordingError
        If the file is missing, malformed, or the format cannot be determined.
    """
    p = Path(path)
    if not p.exists():
        raise RecordingError("no such file or folder", path=p)
    spec = get_format(format) if format else guess_format(p)
    opener = spec.load_reader()
    backend = opener(p, mapping=mapping, recover=recover, **options)
    return Recording(backend)


def write_recording(
    recording_or_arrays: Recording | Mapping[str, Any],
    path: str | Path,
    *,
    format: str | None = None,
    **options: Any,
) -> Path:
    """Write a recording atomically.

    Parameters
    ----------
    recording_or_arrays
        A :class:`Recording`, or keyword arguments of :meth:`Recording.from_arrays`
        as a dict (``{"probes": {...}, "tacho_times_s": ..., ...}``).
    path
        Output file.
    format
        Registry format name; by default from the suffix.
    **options
        Passed to the writer (e.g. ``compression="zstd"``, ``encoding="json"`` for MCAP).

    Returns
    -------
    Path
        The written file.
    """
    rec = (
        recording_or_arrays
        if isinstance(recording_or_arrays, Recording)
        else Recording.from_arrays(**recording_or_arrays)
    )
    p = Path(path)
    spec = get_format(format) if format else guess_format(p, for_writing=True)
    spec.load_writer()(rec, p, **options)
    return p
