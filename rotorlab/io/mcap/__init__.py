"""MCAP recordings: the rotorlab profile (protobuf or JSON) and mapped foreign layouts.

Modules: :mod:`~rotorlab.io.mcap.file` (records, chunk index, truncation recovery),
:mod:`~rotorlab.io.mcap.schema` (message schemas, encode/decode),
:mod:`~rotorlab.io.mcap.mapping` (the MCAP part of a mapping TOML),
:mod:`~rotorlab.io.mcap.reader` (the backend) and :mod:`~rotorlab.io.mcap.writer`.
Importing this package only registers the format; the mcap library, protobuf and orjson
are imported when a file is opened.
"""

from __future__ import annotations

from rotorlab.io.registry import register_format

register_format(
    "mcap",
    reader="rotorlab.io.mcap.reader:open_backend",
    writer="rotorlab.io.mcap.writer:write_recording",
    suffixes=(".mcap",),
    description="MCAP, rotorlab profile v1 (protobuf or JSON; foreign layouts via --map)",
)
