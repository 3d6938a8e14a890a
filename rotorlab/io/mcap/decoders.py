"""Message decoders of MCAP channels: the rotorlab profile's and mapped foreign layouts'.

A decoder turns one message (``data``, ``log_time``) into ``(t0_ns, sample_rate_hz, samples)``;
a header decoder gives ``(t0_ns, sample_rate_hz, n_samples)`` without the samples (protobuf
profile channels only, used to index a file by one scan). The reader
(:mod:`rotorlab.io.mcap.reader`) picks one per channel.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rotorlab.errors import MappingError, RecordingError
from rotorlab.io.mapping import TIME_UNITS_NS
from rotorlab.io.mcap import schema as ms
from rotorlab.io.mcap.file import McapFile
from rotorlab.io.mcap.mapping import ChannelMap

__all__ = ["Decoder", "Header", "mapped_decoder", "profile_decoders"]

# decode(data, log_time) -> (t0_ns, sample_rate_hz | None, samples)
Decoder = Callable[[memoryview, int], tuple[int, float | None, np.ndarray]]
# header(data, log_time) -> (t0_ns, sample_rate_hz | None, n_samples)
Header = Callable[[memoryview, int], tuple[int, float | None, int]]


def _err(file: McapFile, msg: str, *, key: str, cls: type = RecordingError) -> RecordingError:
    return cls(msg, path=file.path, key=key)


def profile_decoders(file: McapFile, cid: int, kind: str) -> tuple[Decoder, Header | None]:
    """Decoder (and header-only decoder, protobuf only) of a rotorlab-profile channel.

    Parameters
    ----------
    file
        The open file.
    cid
        Channel id.
    kind
        ``"probe"``, ``"speed"`` (schema ``rotorlab.SampleBlock``) or ``"tacho"``
        (``rotorlab.PulseBlock``).

    Raises
    ------
    RecordingError
        Naming the topic if the schema or encoding is not the profile's.
    """
    ch = file.channels[cid]
    schema = file.schemas.get(ch.schema_id)
    want = ms.PULSE_BLOCK if kind == "tacho" else ms.SAMPLE_BLOCK
    if schema is None:
        raise _err(
            file,
            f"channel has no schema (schema id {ch.schema_id}); expected schema {want} "
            "(encoding protobuf or jsonschema)",
            key=ch.topic,
        )
    if schema.name != want:
        raise _err(
            file,
            f"channel has schema {schema.name!r} ({schema.encoding}); expected {want} "
            "(or pass a mapping for a foreign layout)",
            key=ch.topic,
        )
    if schema.encoding == "protobuf" and ch.message_encoding == "protobuf":
        try:
            if kind == "tacho":
                ms.check_pulse_block(schema.data)
                return (lambda d, lt: (lt, None, ms.decode_pulse_block(d))), None
            layout = ms.sample_block_layout(schema.data)
        except ms.SchemaMismatch as exc:
            raise _err(file, f"schema {schema.name}: {exc}", key=ch.topic) from None
        return (
            lambda d, lt: ms.decode_sample_block(d, layout),
            lambda d, lt: ms.decode_sample_block(d, layout, header_only=True),
        )
    if schema.encoding == "jsonschema" and ch.message_encoding == "json":
        if kind == "tacho":
            return (lambda d, lt: (lt, None, ms.decode_pulse_block_json(d))), None
        return (lambda d, lt: ms.decode_sample_block_json(d)), None
    raise _err(
        file,
        f"schema encoding {schema.encoding!r} / message encoding {ch.message_encoding!r}; "
        "expected protobuf/protobuf or jsonschema/json",
        key=ch.topic,
    )


def mapped_decoder(file: McapFile, cid: int, cmap: ChannelMap, kind: str) -> Decoder:
    """Decoder of a channel described by a mapping (JSON or protobuf messages).

    Parameters
    ----------
    file
        The open file.
    cid
        Channel id.
    cmap
        The channel's mapping.
    kind
        ``"probe"``, ``"speed"`` or ``"tacho"``.

    Raises
    ------
    MappingError
        If the message encoding is not supported by mappings; at decode time, if a mapped
        field is not in a message.
    """
    path = file.path
    ch = file.channels[cid]
    schema = file.schemas.get(ch.schema_id)
    enc = ch.message_encoding
    if enc == "json":
        parse = ms.json_loads
    elif enc == "protobuf" and schema is not None and schema.encoding == "protobuf":
        cls = _protobuf_class(schema.data, schema.name)
        parse = lambda d: _parsed(cls, d)  # noqa: E731
    else:
        raise _err(
            file,
            f"message encoding {enc!r} (schema {getattr(schema, 'name', None)!r}) is not "
            "supported by mappings; expected json or protobuf",
            key=ch.topic,
            cls=MappingError,
        )
    tscale = TIME_UNITS_NS[cmap.time_unit if kind != "tacho" else cmap.unit or "ns"]

    def decode(data, log_time):
        obj = parse(data)
        if kind == "tacho":
            if cmap.field is None:
                return log_time, None, np.array([log_time], np.int64)
            v = _get(obj, cmap.field, ch.topic, path)
            return log_time, None, np.atleast_1d(np.asarray(_time_ns(v, tscale), np.int64))
        v = _get(obj, cmap.field, ch.topic, path)
        samples = np.atleast_1d(np.asarray(_as_list(v), dtype=np.float64))
        if cmap.time_field is None:
            t0 = log_time
        else:
            t0 = int(_time_ns(_get(obj, cmap.time_field, ch.topic, path), tscale))
        fs = cmap.sample_rate_hz
        if cmap.sample_rate_field is not None:
            fs = float(_get(obj, cmap.sample_rate_field, ch.topic, path))
        return t0, fs, samples

    return decode


def _protobuf_class(fds_bytes: bytes, full_name: str):
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet()
    fds.ParseFromString(fds_bytes)
    pool = descriptor_pool.DescriptorPool()
    pending = list(fds.file)
    for _ in range(len(pending) + 1):  # add files once their dependencies are in
        rest = []
        for fd in pending:
            try:
                pool.Add(fd)
            except TypeError:
                rest.append(fd)
        pending = rest
        if not pending:
            break
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(full_name))


def _parsed(cls, data):
    msg = cls()
    try:
        msg.ParseFromString(bytes(data))
    except Exception as exc:
        raise ms.DecodeError(f"protobuf parse failed ({exc})") from None
    return msg


def _get(obj, dotted: str, topic: str, path):
    cur = obj
    for part in dotted.split("."):
        if isinstance(cur, dict):
            if part not in cur:
                raise MappingError(
                    f"mapped field {dotted!r} not in message (has fields {sorted(cur)})",
                    path=path,
                    key=topic,
                )
            cur = cur[part]
        else:
            names = (
                [f.name for f in getattr(cur, "DESCRIPTOR", None).fields]
                if hasattr(cur, "DESCRIPTOR")
                else []
            )
            if part not in names:
                raise MappingError(
                    f"mapped field {dotted!r} not in message (has fields {sorted(names)})",
                    path=path,
                    key=topic,
                )
            cur = getattr(cur, part)
    return cur


def _as_list(v):
    if isinstance(v, int | float | list | tuple):
        return v
    try:
        return list(v)
    except TypeError:
        raise ms.DecodeError(f"mapped field holds {type(v).__name__}; expected numbers") from None


def _time_ns(v, scale: float):
    """A time field in ns: a number or list (times ``scale``), or {sec, nsec} / Timestamp."""
    if isinstance(v, dict):
        sec = v.get("sec", v.get("seconds"))
        nsec = v.get("nsec", v.get("nanos", 0))
        if sec is None:
            raise ms.DecodeError(f"time field {v!r} has no sec/seconds")
        return int(sec) * 1_000_000_000 + int(nsec)
    if hasattr(v, "seconds") and hasattr(v, "nanos"):
        return int(v.seconds) * 1_000_000_000 + int(v.nanos)
    if isinstance(v, int | float):
        return int(round(v * scale))
    return np.round(np.asarray([float(x) for x in v]) * scale).astype(np.int64)
