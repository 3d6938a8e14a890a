"""Generate the bad-input corpus under tests/data/bad/ (deterministic; run from anywhere).

    python tests/data/make_bad_inputs.py [OUT_DIR]

Writes the MCAP cases (``mcap_*.mcap``) and, if tests/data/make_bad_mat.py exists,
calls its ``make_bad_mat(OUT_DIR)`` for the .mat cases. Every case is small
(a 3 s, 1 kHz, two-probe recording) and its bytes depend only on this script and
the library versions (fixed seeds, fixed clock).
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FS = 1000.0
N = 3000
T0_NS = 1_700_000_000_000_000_000  # fixed epoch clock
RPM = 600.0
MSG = 500  # samples per message -> 6 messages per probe

#: case file name -> what is wrong (documentation and test ids)
CASES = {
    "mcap_empty.mcap": "empty file (0 bytes)",
    "mcap_not_mcap.mcap": "text file with an .mcap name",
    "mcap_truncated.mcap": "valid file cut in the middle of its fourth chunk (a probe chunk)",
    "mcap_corrupt_chunk.mcap": "uncompressed chunk with flipped sample bytes -> CRC mismatch",
    "mcap_corrupt_zstd.mcap": "zstd chunk with flipped bytes",
    "mcap_wrong_schema.mcap": "probe channel with a foreign schema name",
    "mcap_bad_fields.mcap": "rotorlab.SampleBlock schema whose samples are float, not double",
    "mcap_missing_schema.mcap": "probe channel without a schema (schema id 0)",
    "mcap_no_keyphasor.mcap": "no /tacho channel (usable, warning)",
    "mcap_keyphasor_dropout.mcap": "keyphasor pulses missing around t = 1.5 s (usable, warning)",
    "mcap_nan_run.mcap": "NaN run in disk_z samples 1234-1299 (usable, reported)",
    "mcap_nonmonotonic.mcap": "disk_y message 3 starts before message 2",
    "mcap_duplicate_ts.mcap": "disk_y messages 2 and 3 have the same t0_ns",
    "mcap_tacho_nonmonotonic.mcap": "keyphasor pulse 7 earlier than pulse 6",
    "mcap_mismatched_rates.mcap": "disk_y at 1000 Hz, disk_z at 800 Hz (usable, reported)",
    "mcap_unknown_unit.mcap": "disk_y unit 'inch'",
    "mcap_missing_unit.mcap": "disk_z without unit metadata",
}


def signals(n: int = N, fs: float = FS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1X + 2X whirl at RPM in metres, a little noise, and keyphasor times (ns)."""
    rng = np.random.default_rng(2024)
    t = np.arange(n) / fs
    w = RPM / 60.0 * 2 * np.pi
    y = 20e-6 * np.cos(w * t - 0.3) + 3e-6 * np.cos(2 * w * t - 1.0) + 0.2e-6 * rng.normal(size=n)
    z = 20e-6 * np.sin(w * t - 0.3) + 3e-6 * np.sin(2 * w * t - 1.0) + 0.2e-6 * rng.normal(size=n)
    pulses = T0_NS + np.round(np.arange(0.0, n / fs, 60.0 / RPM) * 1e9).astype(np.int64)
    return np.round(y, 12), np.round(z, 12), pulses


def _raw_mcap(path: Path, channels, *, tacho=None, compression="zstd", schema_data=None):
    """Write an MCAP with explicit messages (profile protobuf encoding, no rotorlab.index).

    channels: list of (topic, metadata, [(t0_ns, fs, samples)], schema) where schema is
    None (profile SampleBlock), "none" (no schema) or (name, encoding, data).
    """
    from mcap.writer import CompressionType, Writer

    from rotorlab.io.mcap import schema as ms

    comp = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}[compression]
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=1 << 30, compression=comp)
        w.start(library="rotorlab-bad-inputs")
        fds = ms.file_descriptor_set()
        sid = w.register_schema(ms.SAMPLE_BLOCK, "protobuf", fds)
        for topic, meta, msgs, schema in channels:
            if schema is None:
                s = sid
            elif schema == "none":
                s = 0
            else:
                s = w.register_schema(*schema)
            cid = w.register_channel(topic, "protobuf", s, meta)
            for i, (t0, fs, x) in enumerate(msgs):
                w.add_message(cid, t0, ms.encode_sample_block(t0, fs, x), t0, i)
            w.flush()
        if tacho is not None:
            pid = w.register_schema(ms.PULSE_BLOCK, "protobuf", fds)
            cid = w.register_channel("/tacho", "protobuf", pid, {"unit": "ns"})
            w.add_message(cid, int(tacho[0]), ms.encode_pulse_block(tacho), int(tacho[0]), 0)
            w.flush()
        w.finish()


def _blocks(x: np.ndarray, fs: float = FS, t0: int = T0_NS, per: int = MSG):
    return [(t0 + round(a * 1e9 / fs), fs, x[a : a + per]) for a in range(0, x.size, per)]


def _meta(unit="m", direction=0.0):
    return {"unit": unit, "direction_deg": repr(direction), "axial_position_m": "0.2"}


def _good(path: Path, **kw) -> Path:
    """A valid rotorlab file through rotorlab's own writer."""
    from rotorlab.io import Recording, write_recording

    y, z, pulses = signals()
    probes = kw.pop("probes", None) or {
        "disk_y": (y, FS, 0.0, 0.2),
        "disk_z": (z, FS, 90.0, 0.2),
    }
    tacho = kw.pop("tacho", pulses)
    rec = Recording.from_arrays(
        probes=probes,
        tacho_times_s=None if tacho is None else (np.asarray(tacho) / 1e9),
        metadata={"rig": "bad-input corpus"},
        t0_s=T0_NS / 1e9,
    )
    return write_recording(rec, path, message_samples=MSG, chunk_messages=2, **kw)


def make_bad_mcap(out: Path) -> list[Path]:
    """Write every MCAP case into ``out``; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    y, z, pulses = signals()
    made = []

    def p(name):
        made.append(out / name)
        return out / name

    p("mcap_empty.mcap").write_bytes(b"")
    p("mcap_not_mcap.mcap").write_text("time,disk_y\n0.0,1.0\n")

    # truncated: cut in the middle of the first probe chunk after the first time slice
    tmp = out / ".good.mcap"
    _good(tmp)
    data = tmp.read_bytes()
    from rotorlab.io.mcap.file import McapFile

    f = McapFile(tmp)
    cut = [c for c in f.chunks[3:] if c.length > 4000][0]
    f.close()
    p("mcap_truncated.mcap").write_bytes(data[: cut.offset + cut.length // 2])

    # corrupt chunk: uncompressed chunks, flip bytes inside the second chunk's samples
    _good(tmp, compression="none")
    data = bytearray(tmp.read_bytes())
    f = McapFile(tmp)
    second = f.chunks[1]
    f.close()
    mid = second.offset + second.length // 2
    for k in range(mid, mid + 8):
        data[k] ^= 0xFF
    p("mcap_corrupt_chunk.mcap").write_bytes(bytes(data))

    _good(tmp)
    data = bytearray(tmp.read_bytes())
    f = McapFile(tmp)
    second = f.chunks[1]
    f.close()
    mid = second.offset + second.length // 2
    for k in range(mid, mid + 16):
        data[k] ^= 0x5A
    p("mcap_corrupt_zstd.mcap").write_bytes(bytes(data))
    tmp.unlink()

    good_z = ("/probe/disk_z", _meta(direction=90.0), _blocks(z), None)
    _raw_mcap(
        p("mcap_wrong_schema.mcap"),
        [
            ("/probe/disk_y", _meta(), _blocks(y), ("sensor_msgs.Range", "jsonschema", b"{}")),
            good_z,
        ],
        tacho=pulses,
    )
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet()
    fds.ParseFromString(__import__("rotorlab.io.mcap.schema", fromlist=["x"]).file_descriptor_set())
    fds.file[0].message_type[0].field[2].type = descriptor_pb2.FieldDescriptorProto.TYPE_FLOAT
    _raw_mcap(
        p("mcap_bad_fields.mcap"),
        [
            (
                "/probe/disk_y",
                _meta(),
                _blocks(y),
                ("rotorlab.SampleBlock", "protobuf", fds.SerializeToString()),
            ),
            good_z,
        ],
        tacho=pulses,
    )
    _raw_mcap(
        p("mcap_missing_schema.mcap"),
        [("/probe/disk_y", _meta(), _blocks(y), "none"), good_z],
        tacho=pulses,
    )
    _good(p("mcap_no_keyphasor.mcap"), tacho=None)
    keep = np.ones(pulses.size, bool)
    keep[15:17] = False  # pulses at 1.5 s and 1.6 s missing
    _good(p("mcap_keyphasor_dropout.mcap"), tacho=pulses[keep])
    zn = z.copy()
    zn[1234:1300] = np.nan
    _good(
        p("mcap_nan_run.mcap"),
        probes={"disk_y": (y, FS, 0.0, 0.2), "disk_z": (zn, FS, 90.0, 0.2)},
    )
    b = _blocks(y)
    b[3] = (b[2][0] + 100_000_000, FS, b[3][2])  # starts 0.1 s after message 2 began (< its end)
    _raw_mcap(
        p("mcap_nonmonotonic.mcap"), [("/probe/disk_y", _meta(), b, None), good_z], tacho=pulses
    )
    b = _blocks(y)
    b[3] = (b[2][0], FS, b[3][2])
    _raw_mcap(
        p("mcap_duplicate_ts.mcap"), [("/probe/disk_y", _meta(), b, None), good_z], tacho=pulses
    )
    bad_p = pulses.copy()
    bad_p[7] = bad_p[5] + 1
    _raw_mcap(
        p("mcap_tacho_nonmonotonic.mcap"),
        [("/probe/disk_y", _meta(), _blocks(y), None), good_z],
        tacho=bad_p,
    )
    _raw_mcap(
        p("mcap_mismatched_rates.mcap"),
        [
            ("/probe/disk_y", _meta(), _blocks(y), None),
            ("/probe/disk_z", _meta(direction=90.0), _blocks(z[:2400], fs=800.0, per=400), None),
        ],
        tacho=pulses,
    )
    _raw_mcap(
        p("mcap_unknown_unit.mcap"),
        [("/probe/disk_y", _meta(unit="inch"), _blocks(y), None), good_z],
        tacho=pulses,
    )
    no_unit = {"direction_deg": "90.0", "axial_position_m": "0.2"}
    _raw_mcap(
        p("mcap_missing_unit.mcap"),
        [
            ("/probe/disk_y", _meta(), _blocks(y), None),
            ("/probe/disk_z", no_unit, _blocks(z), None),
        ],
        tacho=pulses,
    )
    (out / "mcap_cases.json").write_text(json.dumps(CASES, indent=1) + "\n")
    made.append(out / "mcap_cases.json")
    return made


def main(argv: list[str] | None = None) -> int:
    """Write the corpus (MCAP cases, plus .mat cases from make_bad_mat.py if present)."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else HERE / "bad"
    made = make_bad_mcap(out)
    mat_script = HERE / "make_bad_mat.py"
    if mat_script.exists():
        spec = importlib.util.spec_from_file_location("make_bad_mat", mat_script)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        made += list(mod.make_bad_mat(out))
    for m in made:
        print(m)
    return 0


if __name__ == "__main__":
    sys.exit(main())
