"""Read throughput of rotorlab's MCAP reader against the mcap library and np.fromfile.

    python benchmarks/bench_mcap_read.py [--quick] [--seconds S] [--rate HZ] [--tmp DIR]

Generates (in --tmp, default /tmp) a recording of 2 probes x RATE Hz x S s
(default 20 kHz x 300 s; --quick: 60 s) written by rotorlab (protobuf, zstd), the
same samples as a raw float64 file, and a JSON-encoded MCAP, then measures in one
run (best of 5 interleaved rounds, 3 without --quick; warm page cache), all as MB/s of
float64 sample payload:

- ``np.fromfile``                 the raw bytes, the upper bound of any reader
- ``mcap raw``                    the mcap library iterating the file's raw messages
                                  (SeekingReader.iter_messages, no decoding)
- ``rotorlab (numpy decode)``     Recording.read of both probes into float64 arrays
- ``rotorlab (upb decode)``       the same with the protobuf runtime's decoder
- ``mcap raw / rotorlab json``    the JSON-encoded file (rotorlab also without its chunk
                                  CRC check, which the mcap library skips by default)

and prints the ratios; the requirement is rotorlab >= 50 % of mcap raw, for the protobuf
file and for the JSON file (JSON samples are parsed by simdjson into a float64 buffer,
see rotorlab.io.mcap.schema).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotorlab.io import read_recording, write_recording  # noqa: E402
from rotorlab.io.backend import ProbeInfo, RecordingBackend, RecordingMetadata  # noqa: E402
from rotorlab.io.mcap import schema as ms  # noqa: E402
from rotorlab.io.recording import Recording  # noqa: E402


class SyntheticBackend(RecordingBackend):
    """Samples computed on demand (bounded memory): 1X + 2X + noise, full float64 mantissas."""

    format_name = "synthetic"

    def __init__(self, seconds: float, rate: float, probes=("disk_y", "disk_z"), rpm=1200.0):
        self.n = int(seconds * rate)
        self.rate = rate
        self.names = probes
        self.w = rpm / 60 * 2 * np.pi
        self.t0_ns = 1_768_471_200_000_000_000
        self.rev_s = 60.0 / rpm

    def probe_infos(self):
        return {
            p: ProbeInfo(
                p, "m", 90.0 * k, 0.2, self.rate, self.n, self.t0_ns / 1e9, None, self.t0_ns
            )
            for k, p in enumerate(self.names)
        }

    def read_samples(self, probe, start, stop):
        k = self.names.index(probe)
        i = np.arange(start, stop)
        ph = self.w * i / self.rate - k * np.pi / 2
        # deterministic per-sample pseudo-noise (any window gives the same samples)
        noise = np.modf(np.sin(i * 12.9898 + k * 78.233) * 43758.5453)[0]
        return 2e-5 * np.cos(ph) + 3e-6 * np.cos(2 * ph) + 2e-7 * noise

    def tacho_times_ns(self, t_start_ns=None, t_stop_ns=None):
        n_rev = int(self.n / self.rate / self.rev_s)
        return self.t0_ns + np.round(np.arange(n_rev) * self.rev_s * 1e9).astype(np.int64)

    def metadata(self):
        return RecordingMetadata(rig="benchmark", notes="synthetic")


def best_of(fn, n=3):
    """Minimum wall time of ``n`` calls, minimum CPU time, and the last result."""
    best, cpu, out = float("inf"), float("inf"), None
    for _ in range(n):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return best, cpu, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 s instead of 300 s")
    ap.add_argument("--seconds", type=float, default=None)
    ap.add_argument("--rate", type=float, default=20000.0)
    ap.add_argument("--tmp", default="/tmp")
    args = ap.parse_args(argv)
    seconds = args.seconds or (60.0 if args.quick else 300.0)
    tmp = Path(args.tmp)
    rec = Recording(SyntheticBackend(seconds, args.rate))
    pb = tmp / f"bench_read_{int(seconds)}s.mcap"
    js = tmp / f"bench_read_{int(seconds)}s_json.mcap"
    raw = tmp / f"bench_read_{int(seconds)}s.f64"
    t = time.perf_counter()
    write_recording(rec, pb)
    t_write = time.perf_counter() - t
    with open(raw, "wb") as f:
        for p in rec.probes:
            rec.read_raw(p).astype("<f8").tofile(f)
    t = time.perf_counter()
    write_recording(rec, js, encoding="json")
    t_write_json = time.perf_counter() - t
    payload = sum(p.n_samples for p in rec.probes.values()) * 8
    mb = payload / 1e6
    print(
        f"recording: 2 probes x {args.rate:g} Hz x {seconds:g} s = {mb:.1f} MB of float64 samples; "
        f"protobuf+zstd file {pb.stat().st_size / 1e6:.1f} MB (written in {t_write:.1f} s, "
        f"{mb / t_write:.0f} MB/s), JSON file {js.stat().st_size / 1e6:.1f} MB "
        f"(written in {t_write_json:.1f} s)"
    )

    def fromfile():
        return np.fromfile(raw, dtype="<f8").size

    def mcap_raw(path):
        from mcap.reader import make_reader

        def run():
            n = 0
            with open(path, "rb") as f:
                for _schema, _channel, message in make_reader(f).iter_messages():
                    n += len(message.data)
            return n

        return run

    def rotorlab_read(path, decoder=None, **options):
        def run():
            with read_recording(path, **options) as r:
                if decoder is not None:
                    for t in r.backend._tables.values():
                        t.decode = decoder
                out = {p: r.read(p).samples for p in r.probes}
            return sum(v.size for v in out.values())

        return run

    upb = lambda d, lt: ms.decode_sample_block_upb(d)  # noqa: E731
    orjson_path = lambda d, lt: ms.decode_sample_block_json_general(d)  # noqa: E731
    rows = [
        ("np.fromfile", fromfile),
        ("mcap raw (protobuf+zstd)", mcap_raw(pb)),
        ("rotorlab (numpy decode)", rotorlab_read(pb)),
        ("rotorlab (upb decode)", rotorlab_read(pb, upb)),
        ("mcap raw (json)", mcap_raw(js)),
        ("rotorlab json", rotorlab_read(js)),
        ("rotorlab json, orjson path", rotorlab_read(js, orjson_path)),
        ("rotorlab json, no CRC check", rotorlab_read(js, validate_crcs=False)),
    ]
    # Interleaved rounds (each row once per round, best time per row): on a shared machine the
    # load changes within seconds, and a ratio of two rows measured minutes apart says little.
    rounds = 5 if args.quick else 3
    best = dict.fromkeys((name for name, _ in rows), float("inf"))
    cpu = dict(best)
    for _ in range(rounds):
        for name, fn in rows:
            dt, dc, _n = best_of(fn, 1)
            best[name] = min(best[name], dt)
            cpu[name] = min(cpu[name], dc)
    rates = {}
    for name, _fn in rows:
        dt = best[name]
        rates[name] = mb / dt
        print(f"{name:28s} {dt:8.3f} s  {mb / dt:9.1f} MB/s  (CPU {cpu[name]:.3f} s)")
    print(f"(best of {rounds} interleaved rounds)")
    # check the two decoders and the raw file agree (bit-exact) once
    with read_recording(pb) as r:
        raw_all = np.fromfile(raw, dtype="<f8")
        got = np.concatenate([r.read(p).samples for p in r.probes])
        assert np.array_equal(raw_all, got), "rotorlab read differs from the raw bytes"
    ratio = rates["rotorlab (numpy decode)"] / rates["mcap raw (protobuf+zstd)"]
    print(
        f"ratio rotorlab / mcap raw (protobuf+zstd): {ratio:.2f}  (requirement >= 0.50: "
        f"{'PASS' if ratio >= 0.5 else 'FAIL'})"
    )
    print(
        f"ratio numpy decode / upb decode: "
        f"{rates['rotorlab (numpy decode)'] / rates['rotorlab (upb decode)']:.2f}"
    )
    print(
        f"ratio rotorlab / np.fromfile: {rates['rotorlab (numpy decode)'] / rates['np.fromfile']:.3f}; "
        f"mcap raw / np.fromfile: {rates['mcap raw (protobuf+zstd)'] / rates['np.fromfile']:.3f}"
    )
    ratio_json = rates["rotorlab json"] / rates["mcap raw (json)"]
    print(
        f"ratio rotorlab json orjson path / mcap raw json: "
        f"{rates['rotorlab json, orjson path'] / rates['mcap raw (json)']:.2f} (wall), "
        f"{cpu['mcap raw (json)'] / cpu['rotorlab json, orjson path']:.2f} (CPU)"
    )
    print(
        f"ratio rotorlab json / mcap raw json, CPU time: "
        f"{cpu['mcap raw (json)'] / cpu['rotorlab json']:.2f}"
    )
    # the mcap library does not check chunk CRCs by default; rotorlab does (validate_crcs)
    print(
        "ratio rotorlab json without its chunk CRC check / mcap raw json: "
        f"{rates['rotorlab json, no CRC check'] / rates['mcap raw (json)']:.2f}"
    )
    print(
        f"ratio rotorlab json / mcap raw json: {ratio_json:.2f}  (requirement >= 0.50: "
        f"{'PASS' if ratio_json >= 0.5 else 'FAIL'})"
    )
    for p in (pb, js, raw):
        p.unlink()
    return 0 if ratio >= 0.5 and ratio_json >= 0.5 else 1


if __name__ == "__main__":
    sys.exit(main())
