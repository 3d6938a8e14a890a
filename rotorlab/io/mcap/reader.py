"""Read MCAP recordings: the rotorlab profile v1 (protobuf or JSON) and mapped foreign layouts.

Opening a file reads only its summary, metadata and message indexes when it was
written by rotorlab (the ``rotorlab.index`` metadata record gives each message's
sample count; message ``log_time`` is the block's ``t0_ns``). Other files —
third-party loggers, JSON, foreign layouts, summary-less or salvaged files — are
indexed by one scan over their chunks that decodes only message headers where the
encoding allows (protobuf) and is reported in the warnings.

Afterwards a window of one probe decompresses only the chunks holding its messages
(chunks are CRC-checked) and decodes the packed protobuf samples with
:func:`numpy.frombuffer` (see :mod:`rotorlab.io.mcap.schema`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import MappingError, RecordingError
from rotorlab.io.backend import (
    ProbeInfo,
    RecordingBackend,
    RecordingMetadata,
    SampleRun,
    window_sorted,
)
from rotorlab.io.mcap import schema as ms
from rotorlab.io.mcap.decoders import Decoder, Header, mapped_decoder, profile_decoders
from rotorlab.io.mcap.file import McapFile
from rotorlab.io.mcap.mapping import McapMapping, load_mapping

PROBE_PREFIX = "/probe/"
INDEX_RECORD = "rotorlab.index"
META_RECORD = "rotorlab.recording"


@dataclass
class _Table:
    """Message table of one data channel (messages in file order)."""

    topic: str
    cid: int
    decode: Decoder
    t0: np.ndarray  # int64 ns of each message's first sample
    n: np.ndarray  # int64 samples per message
    start: np.ndarray  # int64 index of each message's first sample
    chunk: np.ndarray  # int32 chunk index (-1: outside chunks)
    off: np.ndarray  # int64 offset of the record in the chunk (or file)
    fs: float | None
    segments: list[SampleRun]

    @property
    def n_samples(self) -> int:
        return int(self.n.sum())


def open_backend(
    path: str | Path,
    *,
    mapping: Any = None,
    recover: bool = False,
    validate_crcs: bool = True,
    **options: Any,
) -> McapBackend:
    """Open an MCAP recording (registry entry ``"mcap"``).

    Parameters
    ----------
    path
        ``.mcap`` file; never modified.
    mapping
        Foreign-layout mapping (TOML path, dict or :class:`~rotorlab.io.mcap.mapping.McapMapping`).
    recover
        Salvage the complete chunks of a truncated file instead of failing.
    validate_crcs
        Check chunk CRCs when decompressing (default on).
    """
    if options:
        raise TypeError(f"unknown MCAP reader options {sorted(options)}")
    return McapBackend(path, mapping=mapping, recover=recover, validate_crcs=validate_crcs)


class McapBackend(RecordingBackend):
    """:class:`~rotorlab.io.recording.RecordingBackend` for MCAP files."""

    format_name = "mcap"
    returns_new_arrays = True  # read_samples copies the decoded blocks into a new array

    def __init__(self, path, *, mapping=None, recover=False, validate_crcs=True) -> None:
        self.path = Path(path)
        self._mapping: McapMapping | None = load_mapping(mapping)
        self.file = McapFile(self.path, recover=recover, validate_crcs=validate_crcs)
        try:
            self._warnings = list(self.file.warnings)
            if not self.file.has_summary:
                for k in range(len(self.file.chunks)):
                    self.file.register_chunk_schemas(k)
            self._probe_meta: dict[str, dict[str, Any]] = {}
            self._roles = self._assign_roles()
            self._tables: dict[str, _Table] = {}
            self._build_tables()
            self._tacho = self._read_tacho()
            if self.file.salvaged is not None:
                self._drop_unsalvaged()
        except BaseException:
            self.file.close()
            raise

    def _drop_unsalvaged(self) -> None:
        """After a salvage: channels none of whose messages survived are not part of the recording.

        Their messages were all in the cut-off part; keeping them would show a probe
        without a sample rate and a channel start time of 0 ns. The salvage report
        names them.
        """
        empty = [k for k, t in self._tables.items() if t.t0.size == 0]
        if "tacho" in self._roles and (self._tacho is None or self._tacho.size == 0):
            empty.append("tacho")
        if not empty:
            return
        topics = [self.file.channels[self._roles[k][1]].topic for k in empty]
        kept = [k for k, (kind, _, _) in self._roles.items() if kind == "probe" and k not in empty]
        if not kept:
            raise self._err(
                "nothing to salvage: no complete probe message before the cut "
                f"({self.file.salvaged['complete_chunks']} complete chunks in the first "
                f"{self.file.salvaged['valid_bytes']} bytes; the channels "
                f"{', '.join(topics)} have no message there); the file is too short to recover "
                "a recording from",
                offset=self.file.salvaged["valid_bytes"],
            )
        for k in empty:
            self._roles.pop(k, None)
            self._tables.pop(k, None)
            self._probe_meta.pop(k, None)
        if "tacho" in empty:
            self._tacho = None
        self.file.salvaged["empty_channels"] = topics
        self._warnings.append(
            f"recovered: no message of {', '.join(topics)} was complete before the cut, so "
            f"the recording has {', '.join(kept)} only"
        )

    # ------------------------------------------------------------------ roles

    def _err(self, msg, *, key=None, offset=None, unit="byte", cls=RecordingError):
        return cls(msg, path=self.path, key=key, offset=offset, offset_unit=unit)

    def _topics_found(self) -> str:
        counts = getattr(self.file.statistics, "channel_message_counts", None) or {}
        parts = []
        for cid, ch in sorted(self.file.channels.items()):
            schema = self.file.schemas.get(ch.schema_id)
            sname = f"{schema.name} ({schema.encoding})" if schema else "no schema"
            cnt = counts.get(cid, "?")
            parts.append(f"{ch.topic} [{sname}, {ch.message_encoding}, {cnt} messages]")
        return "; ".join(parts) if parts else "none"

    def _assign_roles(self) -> dict[str, tuple[str, int, Any]]:
        """role key -> (kind, channel id, ChannelMap or None); kind in probe/tacho/speed."""
        by_topic = {ch.topic: cid for cid, ch in self.file.channels.items()}
        roles: dict[str, tuple[str, int, Any]] = {}
        if self._mapping is not None:
            m = self._mapping
            entries = [("probe", p) for p in m.probes.values()]
            entries += [(k, c) for k, c in (("tacho", m.tacho), ("speed", m.speed)) if c]
            missing = [c.topic for _, c in entries if c.topic not in by_topic]
            if missing:
                raise self._err(
                    f"mapping {m.source or '<dict>'} names topics {missing} that are not in the "
                    f"file; topics found: {self._topics_found()}",
                    key=missing[0],
                    cls=MappingError,
                )
            for kind, c in entries:
                roles[c.name if kind == "probe" else kind] = (kind, by_topic[c.topic], c)
            return roles
        for topic, cid in by_topic.items():
            if topic.startswith(PROBE_PREFIX) and len(topic) > len(PROBE_PREFIX):
                roles[topic[len(PROBE_PREFIX) :]] = ("probe", cid, None)
            elif topic == "/tacho":
                roles["tacho"] = ("tacho", cid, None)
            elif topic == "/speed":
                roles["speed"] = ("speed", cid, None)
        if not any(kind == "probe" for kind, _, _ in roles.values()) and self.file.salvaged:
            raise self._err(
                "nothing to salvage: no probe channel was declared before the cut at byte "
                f"{self.file.salvaged['valid_bytes']} ({self.file.salvaged['complete_chunks']} "
                "complete chunks); the file is too short to recover a recording from",
                offset=self.file.salvaged["valid_bytes"],
            )
        if not any(kind == "probe" for kind, _, _ in roles.values()):
            raise self._err(
                "no rotorlab profile v1 probe channels (topics /probe/<name> with schema "
                f"rotorlab.SampleBlock); topics found: {self._topics_found()}. Describe the "
                "layout with a mapping (--map FILE, see docs/recordings.md)",
                key="/probe/*",
                cls=MappingError,
            )
        return roles

    # ----------------------------------------------------------------- tables

    def _build_tables(self) -> None:
        data_roles = {k: r for k, r in self._roles.items() if r[0] in ("probe", "speed")}
        decs: dict[str, tuple[Decoder, Header | None]] = {}
        for key, (kind, cid, cmap) in data_roles.items():
            if cmap is None:
                decs[key] = profile_decoders(self.file, cid, kind)
            else:
                decs[key] = (mapped_decoder(self.file, cid, cmap, kind), None)
            ch = self.file.channels[cid]
            self._probe_meta[key] = self._channel_meta(key, kind, ch, cmap)
        if "tacho" in self._roles and self._roles["tacho"][2] is None:
            profile_decoders(self.file, self._roles["tacho"][1], "tacho")  # schema check at open
        fast = self._fast_rows(data_roles)
        if fast is None:
            rows = self._scan_rows(data_roles, decs)
        else:
            rows = fast
        for key, (_kind, cid, _c) in data_roles.items():
            self._tables[key] = self._table(key, cid, decs[key][0], rows[key])

    def _fast_rows(self, roles) -> dict[str, list] | None:
        """Rows from the rotorlab.index record + message indexes (no decompression)."""
        f = self.file
        rec = f.metadata.get(INDEX_RECORD)
        if not f.has_summary or rec is None or self._mapping is not None:
            if f.has_summary and rec is None:
                self._warnings.append(
                    f"no {INDEX_RECORD} record (not written by rotorlab): indexed by scanning "
                    f"{len(f.chunks)} chunks"
                )
            return None
        try:
            index = json.loads(rec["channels"])
        except (KeyError, ValueError):
            self._warnings.append(f"{INDEX_RECORD} record unreadable: indexed by scanning")
            return None
        per_cid: dict[int, list] = {cid: [] for _, cid, _ in roles.values()}
        for k, ref in enumerate(f.chunks):
            for cid in ref.message_index_offsets:
                if cid in per_cid:
                    entries = f.message_index(k, cid)
                    per_cid[cid].append((entries, k))
        counts = getattr(f.statistics, "channel_message_counts", {}) or {}
        out = {}
        for key, (_kind, cid, _c) in roles.items():
            topic = f.channels[cid].topic
            entry = index.get(topic)
            parts = per_cid[cid]
            if entry is None:
                self._warnings.append(f"{topic} not in {INDEX_RECORD}: indexed by scanning")
                return None
            m = sum(e.shape[0] for e, _ in parts)
            rl = np.array(entry["message_samples"], np.int64).reshape(-1, 2)
            ns = np.repeat(rl[:, 1], rl[:, 0])
            if ns.size != m or counts.get(cid, m) != m:
                self._warnings.append(
                    f"{topic}: {INDEX_RECORD} lists {ns.size} messages but the message index "
                    f"has {m}: indexed by scanning"
                )
                return None
            if parts:
                t0 = np.concatenate([e[:, 0] for e, _ in parts]).astype(np.int64)
                off = np.concatenate([e[:, 1] for e, _ in parts]).astype(np.int64)
                chunk = np.concatenate([np.full(e.shape[0], k, np.int32) for e, k in parts])
            else:
                t0 = off = np.zeros(0, np.int64)
                chunk = np.zeros(0, np.int32)
            out[key] = (t0, float(entry["sample_rate_hz"]), ns, chunk, off)
        return out

    def _scan_rows(self, roles, decs) -> dict[str, list]:
        f = self.file
        cid_key = {cid: key for key, (_k, cid, _c) in roles.items()}
        rows: dict[str, list] = {key: [] for key in roles}
        from rotorlab.io.mcap.file import OP_MESSAGE

        def handle(k, off, cid, lt, data, idx):
            key = cid_key[cid]
            dec, head = decs[key]
            try:
                if head is not None:
                    t0, fs, n = head(data, lt)
                else:
                    t0, fs, s = dec(data, lt)
                    n = s.size
            except ms.DecodeError as exc:
                raise self._err(
                    f"message does not decode as {f.channels[cid].topic}'s schema: {exc}",
                    key=f.channels[cid].topic,
                    offset=idx,
                    unit="message",
                ) from None
            rows[key].append((t0, fs, n, k, off))

        for k in range(len(f.chunks)):
            for op, pos, _ln in f.iter_chunk_records(k):
                if op != OP_MESSAGE:
                    continue
                cid, lt, data = f.message_at(k, pos)
                if cid in cid_key:
                    handle(k, pos, cid, lt, data, len(rows[cid_key[cid]]))
        for pos, _ln in f.loose_messages:
            cid, lt, data = f.message_at(-1, pos)
            if cid in cid_key:
                handle(-1, pos, cid, lt, data, len(rows[cid_key[cid]]))
        return {key: _columns(r) for key, r in rows.items()}

    def _table(self, key: str, cid: int, decode: Decoder, rows: tuple) -> _Table:
        topic = self.file.channels[cid].topic
        t0, rates, n, chunk, off = rows
        if not t0.size:
            z = np.zeros(0, np.int64)
            return _Table(topic, cid, decode, z, z, z, np.zeros(0, np.int32), z, None, [])
        if isinstance(rates, float):
            fs = rates
        else:
            fs = rates[0]
            for i, r in enumerate(rates):
                if r != fs:
                    raise self._err(
                        f"sample_rate_hz changes from {fs} to {r} Hz; expected one sample rate "
                        "per channel",
                        key=topic,
                        offset=i,
                        unit="message",
                    )
        if fs is not None and not (fs > 0 and math.isfinite(fs)):
            raise self._err(
                f"sample_rate_hz is {fs}; expected a positive rate",
                key=topic,
                offset=0,
                unit="message",
            )
        if fs is None and np.any(n != 1):
            raise self._err(
                "messages hold several samples but no sample rate is known; expected "
                "sample_rate_hz or sample_rate_field in the mapping",
                key=topic,
                cls=MappingError,
            )
        start = np.concatenate(([0], np.cumsum(n)[:-1])).astype(np.int64)
        segs = self._check_times(topic, t0, n, start, fs)
        return _Table(topic, cid, decode, t0, n, start, chunk, off, fs, segs)

    def _check_times(self, topic, t0, n, start, fs) -> list[SampleRun]:
        rel = lambda v: (int(v) - int(t0[0])) / 1e9  # noqa: E731
        d0 = np.diff(t0)
        dup = np.flatnonzero(d0 == 0)
        if dup.size:
            i = int(dup[0]) + 1
            raise self._err(
                f"duplicate timestamp: message {i} has t0_ns {int(t0[i])} (t = {rel(t0[i]):.6f} s "
                f"after the channel start), the same as message {i - 1}; expected strictly "
                "increasing block times",
                key=topic,
                offset=i,
                unit="message",
            )
        if fs is None:
            bad = np.flatnonzero(d0 < 0)
            if bad.size:
                i = int(bad[0]) + 1
                raise self._err(
                    f"non-monotonic timestamp: message {i} at t0_ns {int(t0[i])} is earlier than "
                    f"message {i - 1} ({int(t0[i - 1])}); expected increasing times",
                    key=topic,
                    offset=i,
                    unit="message",
                )
            return []
        period = 1e9 / fs
        expected = t0[:-1] + n[:-1] * period
        d = t0[1:] - expected
        bad = np.flatnonzero(d < -0.5 * period)
        if bad.size:
            i = int(bad[0]) + 1
            raise self._err(
                f"non-monotonic timestamp: message {i} starts at t0_ns {int(t0[i])} "
                f"(t = {rel(t0[i]):.6f} s), before the end of message {i - 1} "
                f"(expected t0_ns >= {int(round(expected[i - 1]))})",
                key=topic,
                offset=i,
                unit="message",
            )
        jitter = np.abs(d[d <= 0.5 * period])
        if jitter.size and jitter.max() > 0.01 * period:
            self._warnings.append(
                f"{topic}: block start times deviate from the sample clock by up to "
                f"{jitter.max() / period:.3f} samples; times follow the sample rate within segments"
            )
        cuts = np.flatnonzero(d > 0.5 * period) + 1
        bounds = np.concatenate(([0], cuts, [t0.size]))
        return [
            SampleRun(int(start[a]), int(n[a:b].sum()), int(t0[a]))
            for a, b in zip(bounds[:-1], bounds[1:], strict=True)
        ]

    def _channel_meta(self, key, kind, ch, cmap) -> dict[str, Any]:
        md = dict(ch.metadata or {})
        if cmap is not None:
            return {
                "unit": cmap.unit,
                "direction_deg": cmap.direction_deg,
                "axial_position_m": cmap.axial_position_m,
                "sensor": cmap.sensor,
            }
        out: dict[str, Any] = {"unit": md.get("unit"), "sensor": md.get("sensor")}
        for k in ("direction_deg", "axial_position_m"):
            if k in md:
                try:
                    out[k] = float(md[k])
                except ValueError:
                    raise self._err(
                        f"channel metadata {k}={md[k]!r} is not a number; expected a float",
                        key=f"{ch.topic}:{k}",
                    ) from None
            else:
                out[k] = math.nan
                if kind == "probe":
                    self._warnings.append(f"{ch.topic}: channel metadata has no {k}")
        return out

    def _read_tacho(self) -> np.ndarray | None:
        role = self._roles.get("tacho")
        if role is None:
            return None
        _kind, cid, cmap = role
        dec = (
            profile_decoders(self.file, cid, "tacho")[0]
            if cmap is None
            else mapped_decoder(self.file, cid, cmap, "tacho")
        )
        f = self.file
        from rotorlab.io.mcap.file import OP_MESSAGE

        parts = []
        locs = []
        if f.has_summary and all(ref.message_index_offsets for ref in f.chunks):
            for k, ref in enumerate(f.chunks):
                if cid in ref.message_index_offsets:
                    locs += [(k, int(off)) for off in f.message_index(k, cid)[:, 1]]
        else:
            for k in range(len(f.chunks)):
                locs += [
                    (k, pos)
                    for op, pos, _ in f.iter_chunk_records(k)
                    if op == OP_MESSAGE and f.message_at(k, pos)[0] == cid
                ]
            locs += [(-1, pos) for pos, _ in f.loose_messages if f.message_at(-1, pos)[0] == cid]
        for i, (k, off) in enumerate(locs):
            _cid, lt, data = f.message_at(k, off)
            try:
                parts.append(dec(data, lt)[2])
            except ms.DecodeError as exc:
                raise self._err(
                    f"pulse message does not decode: {exc}",
                    key=f.channels[cid].topic,
                    offset=i,
                    unit="message",
                ) from None
        pulses = np.concatenate(parts) if parts else np.zeros(0, np.int64)
        bad = np.flatnonzero(np.diff(pulses) <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            what = "duplicate" if pulses[i] == pulses[i - 1] else "non-monotonic"
            raise self._err(
                f"{what} keyphasor pulse time: pulse {i} at {int(pulses[i])} ns "
                f"(t = {(int(pulses[i]) - int(pulses[0])) / 1e9:.6f} s after the first pulse) "
                f"follows {int(pulses[i - 1])} ns; expected strictly increasing pulse times",
                key=f.channels[cid].topic,
                offset=i,
                unit="pulse",
            )
        return pulses

    # ------------------------------------------------------- backend interface

    def probe_infos(self) -> dict[str, ProbeInfo]:
        out = {}
        for key, (kind, _cid, _c) in self._roles.items():
            if kind != "probe":
                continue
            t = self._tables[key]
            m = self._probe_meta[key]
            t0 = int(t.t0[0]) if t.t0.size else 0
            out[key] = ProbeInfo(
                key,
                m["unit"],
                m["direction_deg"],
                m["axial_position_m"],
                t.fs,
                t.n_samples,
                t0 / 1e9,
                m["sensor"],
                t0,
            )
        return out

    def segments(self, probe: str) -> list[SampleRun] | None:
        return self._tables[probe].segments or None

    def read_samples(self, probe: str, start: int, stop: int) -> np.ndarray:
        return self._read(self._tables[probe], start, stop)

    def read_times_ns(self, probe: str, start: int, stop: int) -> np.ndarray:
        return self._tables[probe].t0[start:stop].copy()

    def _read(self, t: _Table, start: int, stop: int) -> np.ndarray:
        out = np.empty(max(0, stop - start), dtype=np.float64)
        if stop <= start:
            return out
        i0 = int(np.searchsorted(t.start, start, "right")) - 1
        i1 = int(np.searchsorted(t.start, stop, "left"))
        prev = None
        for i in range(i0, i1):
            k = int(t.chunk[i])
            if k != prev:
                # done with the previous chunk (the window's last one stays cached for the
                # next window): drop it and every view of it before the next one is loaded
                data = s = None
                if prev is not None and prev >= 0:
                    self.file.release(prev, t.cid)
                prev = k
            cid, lt, data = self.file.message_at(k, int(t.off[i]))
            try:
                t0, _fs, s = t.decode(data, lt)
            except ms.DecodeError as exc:
                raise self._err(
                    f"message does not decode: {exc}", key=t.topic, offset=i, unit="message"
                ) from None
            if cid != t.cid or s.size != t.n[i] or t0 != t.t0[i]:
                raise self._err(
                    f"message holds {s.size} samples at t0_ns {t0}; the index says {int(t.n[i])} "
                    f"samples at t0_ns {int(t.t0[i])} (file inconsistent)",
                    key=t.topic,
                    offset=i,
                    unit="message",
                )
            s0 = int(t.start[i])
            a, b = max(start, s0), min(stop, s0 + int(t.n[i]))
            out[a - start : b - start] = s[a - s0 : b - s0]
        return out

    def tacho_times_ns(self, t_start_ns=None, t_stop_ns=None):
        if self._tacho is None:
            return None
        return window_sorted(self._tacho, t_start_ns, t_stop_ns)

    def speed_info(self) -> ProbeInfo | None:
        if "speed" not in self._tables:
            return None
        t = self._tables["speed"]
        t0 = int(t.t0[0]) if t.t0.size else 0
        unit = self._probe_meta["speed"]["unit"]
        return ProbeInfo("speed", unit, math.nan, math.nan, t.fs, t.n_samples, t0 / 1e9, None, t0)

    def read_speed(self, start: int, stop: int) -> np.ndarray:
        return self._read(self._tables["speed"], start, stop)

    def metadata(self) -> RecordingMetadata:
        rec = dict(self.file.metadata.get(META_RECORD, {}))
        rec.pop("profile", None)
        d: dict[str, Any] = {
            k: rec.pop(k) for k in ("rig", "rotor_model", "rotation_sense", "notes") if k in rec
        }
        try:
            if "gravity_direction_deg" in rec:
                d["gravity_direction_deg"] = float(rec.pop("gravity_direction_deg"))
            if "dwell_setpoints_rpm" in rec:
                d["dwell_setpoints_rpm"] = tuple(json.loads(rec.pop("dwell_setpoints_rpm")))
            extra = json.loads(rec.pop("extra")) if "extra" in rec else {}
        except ValueError as exc:
            raise self._err(
                f"metadata record {META_RECORD} has a malformed value ({exc})", key=META_RECORD
            ) from None
        extra.update(rec)
        if self._mapping is not None:
            for k, v in self._mapping.metadata.items():
                d[k] = v
        d["extra"] = extra
        return RecordingMetadata.from_dict(d)

    def warnings(self) -> list[str]:
        return list(self._warnings)

    @property
    def sources(self) -> list[Path]:
        return [self.path]

    @property
    def salvaged(self) -> dict | None:
        """What ``recover=True`` kept of a truncated file (``None`` if nothing was needed)."""
        return self.file.salvaged

    def close(self) -> None:
        self.file.close()


# ----------------------------------------------------------------- helpers


def _columns(rows: list) -> tuple:
    """(t0, fs list, n, chunk, off) arrays from scanned ``(t0, fs, n, k, off)`` rows."""
    if not rows:
        z = np.zeros(0, np.int64)
        return z, [], z, np.zeros(0, np.int32), z
    t0, fs, n, k, off = zip(*rows, strict=True)
    return (
        np.array(t0, np.int64),
        list(fs),
        np.array(n, np.int64),
        np.array(k, np.int32),
        np.array(off, np.int64),
    )
