"""Schemas of the rotorlab MCAP profile v1 and fast decoders for their messages.

Two message types (package ``rotorlab``)::

    message SampleBlock { int64 t0_ns = 1; double sample_rate_hz = 2; repeated double samples = 3; }
    message PulseBlock  { repeated int64 pulse_times_ns = 1; }

They are written with schema encoding ``protobuf`` (a serialized
``google.protobuf.FileDescriptorSet``) and may be read with schema encoding
``jsonschema`` / message encoding ``json`` (fields of the same names).

Decoding speed: ``samples`` is a packed ``repeated double`` (wire type 2: tag,
varint byte length, raw little-endian float64s), so :func:`decode_sample_block`
walks the few top-level fields in Python and hands the packed payload to
:func:`numpy.frombuffer` (no per-sample Python work). The field numbers are taken
from the file's own descriptor after checking the field types
(:func:`sample_block_layout`), so a foreign schema that has the same fields under
other numbers is decoded correctly, and a schema that does not fit is an error.

JSON SampleBlocks are parsed with simdjson (pysimdjson), which writes the ``samples``
array straight into a float64 buffer without making a Python float per sample (about
twice orjson + :func:`numpy.fromiter` on 10k-sample blocks; both parse numbers correctly
rounded, so the values are bit-identical). Anything simdjson does not take — non-number
or nested elements, ``NaN``/``Infinity`` tokens (which Python's json writer emits for
non-finite samples), numbers out of range — goes the general way: orjson, and
:func:`json.loads` where orjson refuses, so every file the standard parser reads still
reads, with the same values, and malformed blocks give the same errors.
"""

from __future__ import annotations

import json
import struct
import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import orjson

SAMPLE_BLOCK = "rotorlab.SampleBlock"
PULSE_BLOCK = "rotorlab.PulseBlock"

PROTO_TEXT = """syntax = "proto3";
package rotorlab;

// A batch of uniformly spaced samples of one channel (rotorlab MCAP profile v1).
message SampleBlock {
  int64 t0_ns = 1;            // time of the first sample, ns
  double sample_rate_hz = 2;  // uniform sample rate, Hz
  repeated double samples = 3;  // samples in the channel's unit (packed)
}

// Once-per-revolution keyphasor mark times.
message PulseBlock {
  repeated int64 pulse_times_ns = 1;  // ns (packed)
}
"""

SAMPLE_BLOCK_JSONSCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": SAMPLE_BLOCK,
    "type": "object",
    "properties": {
        "t0_ns": {"type": ["integer", "string"], "description": "time of first sample, ns"},
        "sample_rate_hz": {"type": "number"},
        "samples": {"type": "array", "items": {"type": "number"}},
    },
    "required": ["t0_ns", "sample_rate_hz", "samples"],
}

PULSE_BLOCK_JSONSCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": PULSE_BLOCK,
    "type": "object",
    "properties": {
        "pulse_times_ns": {"type": "array", "items": {"type": ["integer", "string"]}},
    },
    "required": ["pulse_times_ns"],
}


@lru_cache(maxsize=1)
def file_descriptor_set() -> bytes:
    """Serialized ``FileDescriptorSet`` of ``rotorlab/recording.proto``."""
    from google.protobuf import descriptor_pb2

    F = descriptor_pb2.FieldDescriptorProto
    fd = descriptor_pb2.FileDescriptorProto(
        name="rotorlab/recording.proto", package="rotorlab", syntax="proto3"
    )
    m = fd.message_type.add(name="SampleBlock")
    m.field.add(name="t0_ns", number=1, type=F.TYPE_INT64, label=F.LABEL_OPTIONAL, json_name="t0Ns")
    m.field.add(
        name="sample_rate_hz",
        number=2,
        type=F.TYPE_DOUBLE,
        label=F.LABEL_OPTIONAL,
        json_name="sampleRateHz",
    )
    m.field.add(
        name="samples", number=3, type=F.TYPE_DOUBLE, label=F.LABEL_REPEATED, json_name="samples"
    )
    p = fd.message_type.add(name="PulseBlock")
    p.field.add(
        name="pulse_times_ns",
        number=1,
        type=F.TYPE_INT64,
        label=F.LABEL_REPEATED,
        json_name="pulseTimesNs",
    )
    return descriptor_pb2.FileDescriptorSet(file=[fd]).SerializeToString()


class SchemaMismatch(ValueError):
    """The schema does not carry the expected fields (message explains what is missing)."""


@dataclass(frozen=True)
class SampleBlockLayout:
    """Field numbers of a SampleBlock-like protobuf message."""

    t0: int
    rate: int
    samples: int


def _find_message(fds_bytes: bytes, full_name: str):
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet()
    try:
        fds.ParseFromString(fds_bytes)
    except Exception as exc:  # protobuf raises DecodeError (a Message error)
        raise SchemaMismatch(f"schema data is not a FileDescriptorSet ({exc})") from None
    pkg_name, _, msg_name = full_name.rpartition(".")
    for f in fds.file:
        if f.package != pkg_name:
            continue
        for m in f.message_type:
            if m.name == msg_name:
                return m
    names = [f"{f.package}.{m.name}" for f in fds.file for m in f.message_type]
    raise SchemaMismatch(f"FileDescriptorSet has no message {full_name!r} (has {names})")


def sample_block_layout(fds_bytes: bytes, full_name: str = SAMPLE_BLOCK) -> SampleBlockLayout:
    """Check a protobuf schema for SampleBlock fields and return their numbers.

    Raises
    ------
    SchemaMismatch
        If a field is missing or has the wrong type.
    """
    from google.protobuf import descriptor_pb2

    F = descriptor_pb2.FieldDescriptorProto
    m = _find_message(fds_bytes, full_name)
    fields = {f.name: f for f in m.field}
    want = {
        "t0_ns": ({F.TYPE_INT64, F.TYPE_SINT64, F.TYPE_SFIXED64}, F.LABEL_OPTIONAL),
        "sample_rate_hz": ({F.TYPE_DOUBLE}, F.LABEL_OPTIONAL),
        "samples": ({F.TYPE_DOUBLE}, F.LABEL_REPEATED),
    }
    for name, (types, label) in want.items():
        f = fields.get(name)
        expect = {"samples": "repeated double", "t0_ns": "int64"}.get(name, "double")
        if f is None:
            raise SchemaMismatch(
                f"message {full_name} has no field {name!r} ({expect}); schema has fields "
                f"{sorted(fields)}"
            )
        if f.type not in types or f.label != label:
            got = F.Type.Name(f.type).removeprefix("TYPE_").lower()
            if f.label == F.LABEL_REPEATED:
                got = "repeated " + got
            raise SchemaMismatch(f"message {full_name} field {name!r} is {got}; expected {expect}")
    if fields["t0_ns"].type != F.TYPE_INT64:
        raise SchemaMismatch(f"message {full_name}: t0_ns must be int64 (varint) in profile v1")
    return SampleBlockLayout(
        fields["t0_ns"].number, fields["sample_rate_hz"].number, fields["samples"].number
    )


def check_pulse_block(fds_bytes: bytes, full_name: str = PULSE_BLOCK) -> None:
    """Check a protobuf schema for the PulseBlock field (raises :class:`SchemaMismatch`)."""
    from google.protobuf import descriptor_pb2

    F = descriptor_pb2.FieldDescriptorProto
    m = _find_message(fds_bytes, full_name)
    f = {x.name: x for x in m.field}.get("pulse_times_ns")
    if f is None or f.type != F.TYPE_INT64 or f.label != F.LABEL_REPEATED:
        raise SchemaMismatch(f"message {full_name} needs field 'pulse_times_ns' (repeated int64)")


# ----------------------------------------------------------------------- decoding


class DecodeError(ValueError):
    """A message's bytes do not decode as the schema says."""


def _varint(buf, pos: int) -> tuple[int, int]:
    result = 0
    shift = 0
    while True:
        if pos >= len(buf):
            raise DecodeError("truncated varint")
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        if not b & 0x80:
            return result, pos
        shift += 7
        if shift > 63:
            raise DecodeError("varint too long")


_F8 = struct.Struct("<d")


def decode_sample_block(
    data, layout: SampleBlockLayout = SampleBlockLayout(1, 2, 3), *, header_only: bool = False
) -> tuple[int, float, np.ndarray | int]:
    """Decode a protobuf SampleBlock.

    Parameters
    ----------
    data
        Message bytes (``bytes`` or ``memoryview``).
    layout
        Field numbers (from :func:`sample_block_layout`).
    header_only
        Return the sample count instead of the samples.

    Returns
    -------
    (t0_ns, sample_rate_hz, samples or count)
        ``samples`` is a read-only float64 view on ``data`` when packed (copy it if kept).
    """
    if layout == _WRITER_LAYOUT:
        fast = _decode_writer_layout(data, header_only)
        if fast is not None:
            return fast
    t0 = 0
    rate = 0.0
    parts: list[np.ndarray] = []
    count = 0
    pos = 0
    n = len(data)
    while pos < n:
        key, pos = _varint(data, pos)
        field, wt = key >> 3, key & 7
        if wt == 0:
            v, pos = _varint(data, pos)
            if field == layout.t0:
                t0 = v - (1 << 64) if v >= 1 << 63 else v
        elif wt == 1:
            if pos + 8 > n:
                raise DecodeError(f"truncated fixed64 field {field}")
            if field == layout.rate:
                rate = _F8.unpack_from(data, pos)[0]
            elif field == layout.samples:  # unpacked repeated double
                count += 1
                if not header_only:
                    parts.append(np.frombuffer(data, "<f8", 1, pos))
            pos += 8
        elif wt == 2:
            ln, pos = _varint(data, pos)
            if pos + ln > n:
                raise DecodeError(
                    f"field {field} length {ln} runs past the message end ({n} bytes)"
                )
            if field == layout.samples:
                if ln % 8:
                    raise DecodeError(f"packed samples length {ln} is not a multiple of 8")
                count += ln // 8
                if not header_only:
                    parts.append(np.frombuffer(data, "<f8", ln // 8, pos))
            pos += ln
        elif wt == 5:
            pos += 4
        else:
            raise DecodeError(f"unsupported wire type {wt} (field {field})")
    if header_only:
        return t0, rate, count
    if len(parts) == 1:
        return t0, rate, parts[0]
    samples = np.concatenate(parts) if parts else np.empty(0)
    return t0, rate, samples


_WRITER_LAYOUT = SampleBlockLayout(1, 2, 3)


def _decode_writer_layout(data, header_only: bool):
    """:func:`decode_sample_block` for the field order rotorlab writes (t0_ns varint, rate
    fixed64, one packed samples field, nothing else); ``None`` for any other message, which
    the general loop then decodes (or rejects with its error)."""
    n = len(data)
    if n < 12 or data[0] != 0x08:
        return None
    try:
        t0, pos = _varint(data, 1)
        if pos + 10 > n or data[pos] != 0x11 or data[pos + 9] != 0x1A:
            return None
        rate = _F8.unpack_from(data, pos + 1)[0]
        ln, pos = _varint(data, pos + 10)  # byte length of the packed samples
    except DecodeError:
        return None
    if pos + ln != n or ln % 8:
        return None
    if t0 >= 1 << 63:
        t0 -= 1 << 64
    if header_only:
        return t0, rate, ln // 8
    return t0, rate, np.frombuffer(data, "<f8", ln // 8, pos)


def decode_sample_block_upb(data) -> tuple[int, float, np.ndarray]:
    """Decode with the protobuf runtime (upb) — the reference the fast path is checked against."""
    msg = _message_classes()[0]()
    msg.ParseFromString(bytes(data))
    return int(msg.t0_ns), float(msg.sample_rate_hz), np.asarray(msg.samples, dtype=np.float64)


def decode_pulse_block(data) -> np.ndarray:
    """Decode a protobuf PulseBlock into int64 ns (protobuf runtime; pulses are few)."""
    msg = _message_classes()[1]()
    try:
        msg.ParseFromString(bytes(data))
    except Exception as exc:
        raise DecodeError(f"PulseBlock does not parse ({exc})") from None
    return np.asarray(msg.pulse_times_ns, dtype=np.int64)


def encode_sample_block(t0_ns: int, sample_rate_hz: float, samples: np.ndarray) -> bytes:
    """Protobuf encoding of a SampleBlock (packed samples), built without per-sample work."""
    body = np.ascontiguousarray(samples, dtype="<f8").tobytes()
    out = bytearray()
    if t0_ns:
        out += b"\x08" + _enc_varint(t0_ns & ((1 << 64) - 1))
    if sample_rate_hz:
        out += b"\x11" + _F8.pack(sample_rate_hz)
    if body:
        out += b"\x1a" + _enc_varint(len(body)) + body
    return bytes(out)


def encode_pulse_block(pulse_times_ns: np.ndarray) -> bytes:
    """Protobuf encoding of a PulseBlock."""
    msg = _message_classes()[1]()
    msg.pulse_times_ns.extend(int(v) for v in np.asarray(pulse_times_ns, dtype=np.int64))
    return msg.SerializeToString()


def _enc_varint(v: int) -> bytes:
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        if v:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


@lru_cache(maxsize=1)
def _message_classes():
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    fds = descriptor_pb2.FileDescriptorSet()
    fds.ParseFromString(file_descriptor_set())
    for f in fds.file:
        pool.Add(f)
    return (
        message_factory.GetMessageClass(pool.FindMessageTypeByName(SAMPLE_BLOCK)),
        message_factory.GetMessageClass(pool.FindMessageTypeByName(PULSE_BLOCK)),
    )


def _json_int(v) -> int:
    if isinstance(v, bool) or not isinstance(v, int | str):
        raise DecodeError(f"expected an integer (or integer string), got {v!r}")
    return int(v)


def json_loads(data) -> object:
    """Parse one JSON message (bytes-like): orjson, or :func:`json.loads` where orjson refuses.

    Raises
    ------
    DecodeError
        If neither parser accepts the message.
    """
    try:
        return orjson.loads(data)
    except orjson.JSONDecodeError:
        pass
    try:
        return json.loads(bytes(data))
    except ValueError as exc:
        raise DecodeError(f"message is not JSON ({exc})") from None


def _float_array(values, what: str) -> np.ndarray:
    if not isinstance(values, list):
        raise DecodeError(f"JSON {what} must be an array of numbers, got {type(values).__name__}")
    try:
        return np.fromiter(values, dtype=np.float64, count=len(values))
    except (TypeError, ValueError) as exc:
        raise DecodeError(f"JSON {what} must be an array of numbers ({exc})") from None


_SIMDJSON = threading.local()  # one parser per thread (a parser is not thread-safe)


def _simdjson_parser():
    """This thread's parser and the module (for its Object and Array types)."""
    parser = getattr(_SIMDJSON, "parser", None)
    if parser is None:
        import simdjson

        parser = _SIMDJSON.parser = (simdjson.Parser(), simdjson)
    return parser


def _decode_sample_block_simdjson(data) -> tuple[int, float, np.ndarray] | None:
    """The simdjson path of :func:`decode_sample_block_json`; ``None`` where it does not apply.

    Applies to an object with numeric ``t0_ns``-or-string, ``sample_rate_hz`` and a flat
    array ``samples`` of numbers (the only ``[`` in the message: simdjson's buffer export
    would flatten nested arrays). Everything else, including every malformed message, is
    left to the general path, which reports the error.
    """
    buf = bytes(data)
    first = buf.find(b"[")
    if first < 0 or buf.rfind(b"[") != first:
        return None
    parser, simdjson = _simdjson_parser()
    try:
        doc = parser.parse(buf)
    except (ValueError, RuntimeError):  # not JSON simdjson takes (e.g. NaN tokens)
        return None
    try:
        if not isinstance(doc, simdjson.Object):
            return None
        t0 = doc.get("t0_ns", doc.get("t0Ns"))
        rate = doc.get("sample_rate_hz", doc.get("sampleRateHz"))
        samples = doc.get("samples")
        if t0 is None or not isinstance(rate, int | float) or isinstance(rate, bool):
            return None
        if not isinstance(samples, simdjson.Array):
            return None
        try:
            # as_buffer fills a new buffer of its own (not the parser's), so no copy is needed
            arr = np.frombuffer(samples.as_buffer(of_type="d"), dtype=np.float64)
        except (TypeError, ValueError):  # an element that is not a number
            return None
        return _json_int(t0), float(rate), arr
    finally:
        del doc  # the parser is reused only once no document of it is referenced


def decode_sample_block_json(data) -> tuple[int, float, np.ndarray]:
    """Decode a JSON SampleBlock (``t0_ns`` may be an integer or a string, as in proto3 JSON)."""
    fast = _decode_sample_block_simdjson(data)
    if fast is not None:
        return fast
    return decode_sample_block_json_general(data)


def decode_sample_block_json_general(data) -> tuple[int, float, np.ndarray]:
    """:func:`decode_sample_block_json` without the simdjson path: orjson, else json.loads.

    The path every message simdjson does not take goes; also the benchmark's baseline.
    """
    obj = json_loads(data)
    if not isinstance(obj, dict):
        raise DecodeError("JSON message is not an object")
    t0 = obj.get("t0_ns", obj.get("t0Ns"))
    rate = obj.get("sample_rate_hz", obj.get("sampleRateHz"))
    samples = obj.get("samples")
    if t0 is None or rate is None or samples is None:
        raise DecodeError(
            f"JSON SampleBlock needs keys t0_ns, sample_rate_hz, samples; has {sorted(obj)}"
        )
    return _json_int(t0), float(rate), _float_array(samples, "samples")


def decode_pulse_block_json(data) -> np.ndarray:
    """Decode a JSON PulseBlock."""
    obj = json_loads(data)
    v = obj.get("pulse_times_ns", obj.get("pulseTimesNs")) if isinstance(obj, dict) else None
    if v is None:
        raise DecodeError("JSON PulseBlock needs key pulse_times_ns")
    return np.array([_json_int(x) for x in v], dtype=np.int64)


def encode_sample_block_json(t0_ns: int, sample_rate_hz: float, samples: np.ndarray) -> bytes:
    """JSON encoding (floats as shortest round-trip repr, so decoding is bit-exact)."""
    return json.dumps(
        {"t0_ns": int(t0_ns), "sample_rate_hz": float(sample_rate_hz), "samples": samples.tolist()},
        allow_nan=True,
    ).encode()


def encode_pulse_block_json(pulse_times_ns: np.ndarray) -> bytes:
    """JSON encoding of a PulseBlock."""
    return json.dumps({"pulse_times_ns": [int(v) for v in pulse_times_ns]}).encode()
