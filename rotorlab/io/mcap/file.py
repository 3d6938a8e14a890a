"""Low-level, lazy access to an MCAP file: summary, chunks, message indexes, salvage.

The summary section (read with the ``mcap`` library's :class:`~mcap.reader.SeekingReader`)
gives schemas, channels, statistics and one index entry per chunk; a chunk is read
and decompressed only when a message in it is needed, and its CRC is checked. A
file without a usable footer/summary is walked record by record (without trusting
the footer): a complete but summary-less file is scanned with a warning; a
truncated file is an error unless ``recover=True``, which keeps every complete
chunk and reports the salvaged extent.
"""

from __future__ import annotations

import io
import struct
from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from rotorlab.errors import RecordingError

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_METADATA, OP_DATA_END = 7, 8, 12, 15
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, crc
FOOTER_LEN = 1 + 8 + 20


def _crc32_function():
    """The CRC-32 (IEEE, zlib's polynomial) used for chunk checks.

    ISA-L's (``isal``, carry-less multiplication: ~14 GB/s here) when installed, else
    :func:`zlib.crc32` (~2 GB/s; on a JSON chunk that is a quarter of the decompression time).
    Both give the same value (tests/io/test_mcap_crc.py).
    """
    try:
        from isal.isal_zlib import crc32
    except ImportError:  # pragma: no cover - isal is a dependency; kept for source installs
        from zlib import crc32
    return crc32


crc32 = _crc32_function()


@dataclass
class ChunkRef:
    """Where one chunk is and what it holds."""

    offset: int
    length: int  # whole record, including opcode and length
    message_start_time: int
    message_end_time: int
    compression: str | None = None
    uncompressed_size: int | None = None
    message_index_offsets: dict[int, int] = field(default_factory=dict)


class McapFile:
    """An open MCAP file (see module docstring).

    Attributes
    ----------
    schemas, channels
        id -> :mod:`mcap.records` ``Schema`` / ``Channel``.
    chunks
        :class:`ChunkRef` in file order.
    statistics
        ``mcap.records.Statistics`` or ``None``.
    metadata
        name -> string map of the metadata records.
    has_summary
        Whether a summary section with chunk indexes was used.
    warnings
        Problems found (salvage report, summary-less scan).
    loose_messages
        ``(file offset, record length)`` of messages outside chunks (walk mode only).
    """

    def __init__(self, path: str | Path, *, recover: bool = False, validate_crcs: bool = True):
        self.path = Path(path)
        self.recover = recover
        self.validate_crcs = validate_crcs
        self.warnings: list[str] = []
        self.schemas: dict = {}
        self.channels: dict = {}
        self.chunks: list[ChunkRef] = []
        self.statistics = None
        self.metadata: dict[str, dict[str, str]] = {}
        self.has_summary = False
        self.loose_messages: list[tuple[int, int]] = []
        self.salvaged: dict | None = None
        self._cache: OrderedDict[int, bytes] = OrderedDict()
        self._cache_size = 4
        self._zstd = None
        try:
            self._f = open(self.path, "rb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise RecordingError(f"cannot open ({exc.strerror})", path=self.path) from None
        try:
            self.size = self._f.seek(0, io.SEEK_END)
            self._open()
        except BaseException:
            self._f.close()
            raise

    # ---------------------------------------------------------------- opening

    def _err(self, msg: str, *, key: str | None = None, offset: int | None = None):
        return RecordingError(msg, path=self.path, key=key, offset=offset, offset_unit="byte")

    def _open(self) -> None:
        if self.size == 0:
            raise self._err(
                f"empty file (0 bytes); expected an MCAP file starting with magic {MAGIC!r}",
                offset=0,
            )
        self._f.seek(0)
        head = self._f.read(len(MAGIC))
        if head != MAGIC:
            raise self._err(
                f"not an MCAP file: starts with {head!r}, expected magic {MAGIC!r}", offset=0
            )
        footer = self._footer()
        if footer is not None and footer[0] > 0:
            self._load_summary()
            if self.chunks or not self.statistics or self.statistics.message_count == 0:
                self.has_summary = True
                return
        if footer is not None and footer[0] == 0:
            self.warnings.append(
                "file has no summary section: scanned every record to index it (slower open)"
            )
        self._walk(complete=footer is not None)

    def _footer(self) -> tuple[int, int] | None:
        if self.size < len(MAGIC) * 2 + FOOTER_LEN:
            return None
        self._f.seek(self.size - len(MAGIC) - FOOTER_LEN)
        raw = self._f.read(FOOTER_LEN + len(MAGIC))
        if raw[-len(MAGIC) :] != MAGIC or raw[0] != OP_FOOTER:
            return None
        length = struct.unpack_from("<Q", raw, 1)[0]
        if length != 20:
            return None
        summary_start, summary_offset_start = struct.unpack_from("<QQ", raw, 9)
        if summary_start >= self.size:
            return None
        return summary_start, summary_offset_start

    def _load_summary(self) -> None:
        from mcap.reader import SeekingReader

        try:
            self._f.seek(0)
            reader = SeekingReader(self._f)
            summary = reader.get_summary()
            metas = list(reader.iter_metadata()) if summary is not None else []
        except Exception as exc:  # mcap raises McapError subclasses, struct/Value errors
            raise self._err(
                f"summary section is unreadable ({type(exc).__name__}: {exc}); expected a valid "
                "MCAP summary (try recover=True / --recover to scan the data section)",
                offset=self._footer()[0] if self._footer() else None,
            ) from None
        if summary is None:
            return
        self.schemas = dict(summary.schemas)
        self.channels = dict(summary.channels)
        self.statistics = summary.statistics
        for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            self.chunks.append(
                ChunkRef(
                    ci.chunk_start_offset,
                    ci.chunk_length,
                    ci.message_start_time,
                    ci.message_end_time,
                    ci.compression,
                    ci.uncompressed_size,
                    dict(ci.message_index_offsets),
                )
            )
        for m in metas:
            self.metadata[m.name] = dict(m.metadata)

    def _walk(self, *, complete: bool) -> None:
        """Walk top-level records from the header on, without trusting the footer."""
        from mcap.data_stream import ReadDataStream
        from mcap.records import Channel, Metadata, Schema

        pos = len(MAGIC)
        end_of_data = None
        n_records = 0
        while pos < self.size:
            self._f.seek(pos)
            raw = self._f.read(9)
            if len(raw) < 9:
                end_of_data = ("record header", pos, 9)
                break
            op, length = _REC.unpack(raw)
            rec_end = pos + 9 + length
            if rec_end > self.size:
                end_of_data = (_OPNAMES.get(op, f"opcode {op:#x}"), pos, 9 + length)
                break
            if op == OP_CHUNK:
                body = self._f.read(min(length, 28 + 4 + 64))
                start, end = struct.unpack_from("<QQ", body, 0)
                self.chunks.append(ChunkRef(pos, 9 + length, start, end))
            elif op in (OP_SCHEMA, OP_CHANNEL, OP_METADATA):
                stream = ReadDataStream(io.BytesIO(self._f.read(length)))
                if op == OP_SCHEMA:
                    s = Schema.read(stream)
                    self.schemas[s.id] = s
                elif op == OP_CHANNEL:
                    c = Channel.read(stream)
                    self.channels[c.id] = c
                else:
                    m = Metadata.read(stream)
                    self.metadata[m.name] = dict(m.metadata)
            elif op == OP_MESSAGE:
                self.loose_messages.append((pos, 9 + length))
            elif op in (OP_DATA_END, OP_FOOTER):
                break
            n_records += 1
            pos = rec_end
        if end_of_data is None:
            return
        what, at, need = end_of_data
        t_end = max((c.message_end_time for c in self.chunks), default=None)
        t_beg = min((c.message_start_time for c in self.chunks), default=None)
        msg = (
            f"file is truncated: a {what} record starts at byte {at} and needs {need} bytes, "
            f"but the file ends at byte {self.size}; expected a complete MCAP file "
            "(data section, summary and footer)"
        )
        if not self.recover:
            raise self._err(
                msg + ". Pass recover=True (CLI: --recover) to salvage the "
                f"{len(self.chunks)} complete chunks before it",
                offset=at,
            )
        self.salvaged = {
            "complete_chunks": len(self.chunks),
            "valid_bytes": at,
            "file_bytes": self.size,
            "dropped_bytes": self.size - at,
            "first_message_time_ns": t_beg,
            "last_message_time_ns": t_end,
        }
        span = (
            "no messages"
            if t_end is None
            else f"messages logged from {t_beg} to {t_end} ns ({(t_end - t_beg) / 1e9:.6f} s)"
        )
        self.warnings.append(
            f"recovered: {msg}; salvaged bytes 0-{at} ({len(self.chunks)} complete chunks, "
            f"{n_records} records, {span}), dropped the last {self.size - at} bytes"
        )

    # ---------------------------------------------------------------- access

    def chunk_data(self, k: int) -> bytes:
        """Decompressed records of chunk ``k`` (CRC-checked, cached)."""
        if k in self._cache:
            self._cache.move_to_end(k)
            return self._cache[k]
        # evict before decompressing: the allocator can then hand the freed (cache-warm)
        # memory to the new chunk (a 4.8 MB JSON chunk decompresses 30 % faster so)
        while len(self._cache) >= self._cache_size:
            self._cache.popitem(last=False)
        ref = self.chunks[k]
        self._f.seek(ref.offset)
        raw = self._f.read(ref.length)
        if len(raw) < ref.length or raw[0] != OP_CHUNK:
            raise self._err(
                f"chunk index points at byte {ref.offset}, but no complete Chunk record is "
                "there; expected a Chunk record (the file is damaged or truncated)",
                key=self._chunk_topics(ref),
                offset=ref.offset,
            )
        start, end, usize, crc = _CHUNK_HEAD.unpack_from(raw, 9)
        p = 9 + _CHUNK_HEAD.size
        clen = struct.unpack_from("<I", raw, p)[0]
        comp = raw[p + 4 : p + 4 + clen].decode()
        p += 4 + clen
        rlen = struct.unpack_from("<Q", raw, p)[0]
        body = memoryview(raw)[p + 8 : p + 8 + rlen]
        try:
            if comp == "zstd":
                if self._zstd is None:
                    import zstandard

                    self._zstd = zstandard.ZstdDecompressor()
                data = self._zstd.decompress(body, max_output_size=usize)
            elif comp == "lz4":
                import lz4.frame

                data = lz4.frame.decompress(body)
            elif comp == "":
                data = bytes(body)
            else:
                raise self._err(
                    f"chunk compression {comp!r} unsupported; expected 'zstd', 'lz4' or ''",
                    offset=ref.offset,
                )
        except RecordingError:
            raise
        except Exception as exc:
            raise self._err(
                f"chunk does not decompress ({comp}: {exc}); expected {usize} bytes of "
                f"records (file corrupted)",
                key=self._chunk_topics(ref),
                offset=ref.offset,
            ) from None
        if len(data) != usize:
            raise self._err(
                f"chunk decompressed to {len(data)} bytes, expected {usize} (file corrupted)",
                key=self._chunk_topics(ref),
                offset=ref.offset,
            )
        if self.validate_crcs and crc:
            got = crc32(data)
            if got != crc:
                raise self._err(
                    f"chunk CRC mismatch: computed {got:#010x}, expected {crc:#010x} "
                    "(file corrupted)",
                    key=self._chunk_topics(ref),
                    offset=ref.offset,
                )
        self._cache[k] = data
        return data

    def release(self, k: int, channel_id: int) -> None:
        """Drop chunk ``k`` from the cache: a sequential reader of ``channel_id`` is done with it.

        Keeping passed chunks makes every new chunk land in cold memory; reading a long
        window chunk by chunk then decompresses ~20-30 % slower than with one chunk alive.
        A chunk that (per the chunk index) also holds other channels, or whose channels are
        unknown (no summary), stays cached: the next probe's read of the window needs it.
        """
        if set(self.chunks[k].message_index_offsets) == {channel_id}:
            self._cache.pop(k, None)

    def _chunk_topics(self, ref: ChunkRef) -> str:
        ids = sorted(ref.message_index_offsets)
        topics = [self.channels[i].topic for i in ids if i in self.channels]
        return ",".join(topics) if topics else "chunk"

    def iter_chunk_records(self, k: int) -> Iterator[tuple[int, int, int]]:
        """``(opcode, offset, record_length)`` of every record in chunk ``k``."""
        data = self.chunk_data(k)
        pos, n = 0, len(data)
        while pos + 9 <= n:
            op, length = _REC.unpack_from(data, pos)
            if pos + 9 + length > n:
                raise self._err(
                    f"record at offset {pos} inside the chunk runs past the chunk end",
                    offset=self.chunks[k].offset,
                )
            yield op, pos, 9 + length
            pos += 9 + length

    def register_chunk_schemas(self, k: int) -> None:
        """Add schemas/channels defined inside chunk ``k`` (summary-less files)."""
        from mcap.data_stream import ReadDataStream
        from mcap.records import Channel, Schema

        data = self.chunk_data(k)
        for op, pos, ln in self.iter_chunk_records(k):
            if op == OP_SCHEMA:
                s = Schema.read(ReadDataStream(io.BytesIO(data[pos + 9 : pos + ln])))
                self.schemas.setdefault(s.id, s)
            elif op == OP_CHANNEL:
                c = Channel.read(ReadDataStream(io.BytesIO(data[pos + 9 : pos + ln])))
                self.channels.setdefault(c.id, c)

    def message_at(self, k: int, offset: int) -> tuple[int, int, memoryview]:
        """``(channel_id, log_time, data)`` of the Message record at ``offset`` of chunk ``k``.

        ``k = -1`` means a message outside chunks at file byte ``offset``.
        """
        if k < 0:
            self._f.seek(offset)
            head = self._f.read(9)
            op, length = _REC.unpack(head)
            buf = head + self._f.read(length)
            offset = 0
        else:
            buf = self.chunk_data(k)
            op, length = _REC.unpack_from(buf, offset)
        if op != OP_MESSAGE:
            raise self._err(
                f"expected a Message record at offset {offset} of chunk {k}, found opcode {op}",
                offset=self.chunks[k].offset if k >= 0 else offset,
            )
        cid, _seq, log_time, _pub = _MSG.unpack_from(buf, offset + 9)
        return cid, log_time, memoryview(buf)[offset + 9 + _MSG.size : offset + 9 + length]

    def message_index(self, k: int, channel_id: int):
        """MessageIndex of ``channel_id`` in chunk ``k``: uint64 array ``(m, 2)`` of
        ``(log_time, offset)``, sorted by offset (file order)."""
        import numpy as np

        off = self.chunks[k].message_index_offsets.get(channel_id)
        if off is None:
            return np.zeros((0, 2), np.uint64)
        self._f.seek(off)
        head = self._f.read(9)
        op, length = _REC.unpack(head)
        if op != OP_MESSAGE_INDEX:
            raise self._err(f"expected a MessageIndex record, found opcode {op}", offset=off)
        body = self._f.read(length)
        _cid, rlen = struct.unpack_from("<HI", body, 0)
        arr = np.frombuffer(body, "<u8", rlen // 8, 6).reshape(-1, 2)
        return arr[np.argsort(arr[:, 1], kind="stable")]

    def close(self) -> None:
        """Close the file and drop cached chunks."""
        self._cache.clear()
        self._f.close()


_OPNAMES = {
    OP_HEADER: "Header",
    OP_SCHEMA: "Schema",
    OP_CHANNEL: "Channel",
    OP_MESSAGE: "Message",
    OP_CHUNK: "Chunk",
    OP_MESSAGE_INDEX: "MessageIndex",
    OP_CHUNK_INDEX: "ChunkIndex",
    OP_METADATA: "Metadata",
    OP_DATA_END: "DataEnd",
}
