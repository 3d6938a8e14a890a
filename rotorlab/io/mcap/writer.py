"""Write a :class:`~rotorlab.io.recording.Recording` as an MCAP file (rotorlab profile v1).

Layout (see docs/mcap-profile-v1.md): one channel per probe ``/probe/<name>``
(``rotorlab.SampleBlock`` batches of ``message_samples`` samples, message
``log_time`` = ``publish_time`` = the block's ``t0_ns``), ``/tacho``
(``rotorlab.PulseBlock``) and ``/speed`` (``rotorlab.SampleBlock`` in rpm) when
present, the metadata record ``rotorlab.recording`` and the optional index record
``rotorlab.index``. Messages are written time slice by time slice and each channel's
messages of a slice go into their own chunk, so a reader can fetch one probe or one
time window without decompressing unrelated chunks. Chunks are zstd (default) or
lz4 compressed; the summary section carries schemas, channels, statistics, chunk
indexes and message indexes. Samples are written in the file unit of the source
recording (bit-exact copy, no unit conversion). The file appears atomically.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.fileutil import atomic_write
from rotorlab.io.mcap import schema as ms

if TYPE_CHECKING:
    from rotorlab.io.recording import Recording

PROFILE = ""  # MCAP header profile: none of the well-known ones applies; see library field
LIBRARY = "rotorlab-mcap-profile-v1"
INDEX_RECORD = "rotorlab.index"
META_RECORD = "rotorlab.recording"


def write_recording(
    rec: Recording,
    path: str | Path,
    *,
    encoding: str = "protobuf",
    compression: str = "zstd",
    message_samples: int = 10_000,
    chunk_messages: int = 32,
    write_index: bool = True,
    probe_topic_prefix: str = "/probe/",
) -> Path:
    """Write ``rec`` to ``path`` in the rotorlab MCAP profile v1.

    Parameters
    ----------
    rec
        The recording (any backend).
    path
        Output ``.mcap`` file (written atomically; the source is never touched).
    encoding
        ``"protobuf"`` (default; FileDescriptorSet schemas) or ``"json"`` (jsonschema).
    compression
        ``"zstd"``, ``"lz4"`` or ``"none"``.
    message_samples
        Samples per SampleBlock message (profile: 1000-10000 recommended).
    chunk_messages
        Messages of one channel per chunk.
    write_index
        Write the ``rotorlab.index`` metadata record (per-message sample counts), which
        lets readers open the file without decompressing any chunk.
    probe_topic_prefix
        Topic prefix of probe channels.

    Returns
    -------
    Path
    """
    from mcap.writer import CompressionType, Writer

    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
    if compression not in comp:
        raise RecordingError(
            f"unknown compression {compression!r}; expected one of {sorted(comp)}",
            key="compression",
        )
    if encoding not in ("protobuf", "json"):
        raise RecordingError(
            f"unknown encoding {encoding!r}; expected 'protobuf' or 'json'", key="encoding"
        )
    if message_samples < 1 or chunk_messages < 1:
        raise RecordingError(
            "message_samples and chunk_messages must be >= 1", key="message_samples"
        )
    path = Path(path)
    for src in rec.sources:
        if Path(src).resolve() == path.resolve():
            raise RecordingError("refusing to overwrite the input recording", path=path)
    for name, info in rec.probes.items():
        if info.sample_rate_hz is None:
            raise RecordingError(
                "profile v1 stores uniformly sampled probes (SampleBlock); this probe is "
                "timestamped — expected a sample rate",
                path=path,
                key=name,
            )

    if encoding == "protobuf":
        enc_block, enc_pulse = ms.encode_sample_block, ms.encode_pulse_block
    else:
        enc_block, enc_pulse = ms.encode_sample_block_json, ms.encode_pulse_block_json

    with atomic_write(path, "wb") as f:
        w = Writer(f, chunk_size=1 << 40, compression=comp[compression])
        w.start(profile=PROFILE, library=LIBRARY)
        if encoding == "protobuf":
            fds = ms.file_descriptor_set()
            sid_block = w.register_schema(ms.SAMPLE_BLOCK, "protobuf", fds)
            sid_pulse = w.register_schema(ms.PULSE_BLOCK, "protobuf", fds)
            menc = "protobuf"
        else:
            sid_block = w.register_schema(
                ms.SAMPLE_BLOCK, "jsonschema", json.dumps(ms.SAMPLE_BLOCK_JSONSCHEMA).encode()
            )
            sid_pulse = w.register_schema(
                ms.PULSE_BLOCK, "jsonschema", json.dumps(ms.PULSE_BLOCK_JSONSCHEMA).encode()
            )
            menc = "json"

        # plan every channel's messages: (t0_ns, start, stop) in the channel's sample indices
        plans: list[dict[str, Any]] = []
        for name, info in rec.probes.items():
            meta = {
                "unit": info.unit,
                "direction_deg": repr(float(info.direction_deg)),
                "axial_position_m": repr(float(info.axial_position_m)),
            }
            if info.sensor:
                meta["sensor"] = str(info.sensor)
            cid = w.register_channel(f"{probe_topic_prefix}{name}", menc, sid_block, meta)
            msgs = _plan(rec.segments(name), info.sample_rate_hz, message_samples)
            plans.append(
                {
                    "cid": cid,
                    "topic": f"{probe_topic_prefix}{name}",
                    "fs": info.sample_rate_hz,
                    "msgs": msgs,
                    "read": (lambda a, b, _n=name: rec.read_raw(_n, start=a, stop=b)),
                }
            )
        sinfo = rec.speed_info
        if sinfo is not None and sinfo.n_samples:
            cid = w.register_channel("/speed", menc, sid_block, {"unit": sinfo.unit})
            from rotorlab.io.backend import SampleRun

            msgs = _plan(
                [SampleRun(0, sinfo.n_samples, sinfo.t0_ns)], sinfo.sample_rate_hz, message_samples
            )
            plans.append(
                {
                    "cid": cid,
                    "topic": "/speed",
                    "fs": sinfo.sample_rate_hz,
                    "msgs": msgs,
                    "read": lambda a, b: rec.read_speed_raw(start=a, stop=b),
                }
            )
        tacho = rec.tacho_times_ns()
        tacho_cid = None
        if tacho is not None:
            tacho_cid = w.register_channel("/tacho", menc, sid_pulse, {"unit": "ns"})

        # time slices: each slice holds chunk_messages messages of the fastest channel
        slice_edges = _slice_edges(plans, chunk_messages)
        cursor = [0] * len(plans)
        t_cursor = 0
        for edge in slice_edges:
            for k, plan in enumerate(plans):
                msgs = plan["msgs"]
                i = cursor[k]
                wrote = False
                while i < len(msgs) and (edge is None or msgs[i][0] < edge):
                    t0, a, b = msgs[i]
                    data = enc_block(t0, plan["fs"], np.asarray(plan["read"](a, b)))
                    w.add_message(plan["cid"], t0, data, t0, i)
                    i += 1
                    wrote = True
                cursor[k] = i
                if wrote:
                    w.flush()
            if tacho_cid is not None:
                j = tacho.size if edge is None else int(np.searchsorted(tacho, edge, "left"))
                if j > t_cursor:
                    block = tacho[t_cursor:j]
                    w.add_message(tacho_cid, int(block[0]), enc_pulse(block), int(block[0]), 0)
                    w.flush()
                    t_cursor = j
        if write_index:
            index = {
                p["topic"]: {
                    "sample_rate_hz": p["fs"],
                    "message_samples": _run_length([b - a for _, a, b in p["msgs"]]),
                }
                for p in plans
            }
            w.add_metadata(INDEX_RECORD, {"version": "1", "channels": json.dumps(index)})
        w.add_metadata(META_RECORD, _metadata_record(rec))
        w.finish()
    _default_mode(path)
    return path


def _default_mode(path: Path) -> None:
    """Give the output the permissions a plain ``open(path, "w")`` would (mkstemp uses 0600)."""
    import os

    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def _plan(segments, fs: float, per_msg: int) -> list[tuple[int, int, int]]:
    out = []
    for seg in segments:
        for a in range(seg.start, seg.stop, per_msg):
            b = min(a + per_msg, seg.stop)
            out.append((seg.t0_ns + round((a - seg.start) * 1e9 / fs), a, b))
    return out


def _slice_edges(plans, chunk_messages: int) -> list[int | None]:
    """Slice boundaries (ns): every chunk_messages-th message start of the densest channel."""
    if not plans:
        return [None]
    ref = max(plans, key=lambda p: len(p["msgs"]))
    starts = [m[0] for m in ref["msgs"]]
    edges: list[int | None] = list(starts[chunk_messages::chunk_messages])
    edges.append(None)
    return edges


def _run_length(values: list[int]) -> list[list[int]]:
    out: list[list[int]] = []
    for v in values:
        if out and out[-1][1] == v:
            out[-1][0] += 1
        else:
            out.append([1, int(v)])
    return out


def _metadata_record(rec: Recording) -> dict[str, str]:
    m = rec.metadata
    d: dict[str, str] = {"profile": "rotorlab/1"}
    for key in ("rig", "rotor_model", "rotation_sense", "notes"):
        v = getattr(m, key)
        if v is not None:
            d[key] = str(v)
    if m.gravity_direction_deg is not None:
        d["gravity_direction_deg"] = repr(float(m.gravity_direction_deg))
    if m.dwell_setpoints_rpm is not None:
        d["dwell_setpoints_rpm"] = json.dumps([float(v) for v in m.dwell_setpoints_rpm])
    if m.extra:
        d["extra"] = json.dumps(m.extra)
    return d
