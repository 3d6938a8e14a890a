"""Peak memory of summarising and streaming MCAP recordings of two lengths.

    python benchmarks/bench_memory.py [--quick] [--rate HZ] [--minutes A B] [--tmp DIR]

Writes two recordings (default 10 and 60 minutes, 2 probes at 20 kHz, rotorlab's
writer fed by an on-demand synthetic backend, so writing is bounded too) to --tmp,
then in a fresh subprocess per case measures the peak resident set size
(``resource.getrusage(...).ru_maxrss``) and the peak of Python/numpy allocations
(``tracemalloc``, started after the imports) of

- ``summary``: ``read_recording(path).summary()`` (reads index and keyphasor only)
- ``stream``:  ``iter_blocks(block_s=1.0)`` over every sample of both probes

and prints them side by side with the ratio long/short (flat = about 1).
``--quick`` uses 1 and 6 minutes.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time, tracemalloc
sys.path.insert(0, {root!r})
from rotorlab.io import read_recording
import rotorlab.io.mcap.reader, rotorlab.io.summary, mcap.reader, zstandard  # imports not traced
tracemalloc.start()
t = time.perf_counter()
with read_recording({path!r}) as rec:
    if {mode!r} == "summary":
        s = rec.summary()
        n = s.probes[0]["n_samples"]
    else:
        n = 0
        for block in rec.iter_blocks(block_s=1.0):
            n += block.n_samples
dt = time.perf_counter() - t
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps({{"n": n, "seconds": dt, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "traced_mb": peak / 1e6}}))
"""


def measure(path: Path, mode: str) -> dict:
    """Run one case in a fresh interpreter; returns its JSON report."""
    code = CHILD.format(root=str(ROOT), path=str(path), mode=mode)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 and 6 minutes")
    ap.add_argument("--minutes", type=float, nargs=2, default=None)
    ap.add_argument("--rate", type=float, default=20000.0)
    ap.add_argument("--tmp", default="/tmp")
    ap.add_argument("--keep", action="store_true", help="keep the generated files")
    args = ap.parse_args(argv)
    minutes = args.minutes or ([1.0, 6.0] if args.quick else [10.0, 60.0])
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_mcap_read import SyntheticBackend

    from rotorlab.io import Recording, write_recording

    paths = []
    for m in minutes:
        p = Path(args.tmp) / f"bench_mem_{m:g}min.mcap"
        t = time.perf_counter()
        write_recording(Recording(SyntheticBackend(m * 60, args.rate)), p)
        print(f"wrote {p}: {p.stat().st_size / 1e9:.2f} GB in {time.perf_counter() - t:.1f} s")
        paths.append(p)
    res = {
        (m, mode): measure(p, mode)
        for m, p in zip(minutes, paths, strict=True)
        for mode in ("summary", "stream")
    }
    print(f"2 probes x {args.rate:g} Hz; peak memory per case (fresh interpreter each):")
    print(f"{'case':10s} " + " ".join(f"{m:>8g} min RSS/traced [MB]   time [s]" for m in minutes))
    for mode in ("summary", "stream"):
        cells = [res[(m, mode)] for m in minutes]
        line = " ".join(
            f"{c['rss_mb']:12.1f} /{c['traced_mb']:8.1f}  {c['seconds']:10.2f}" for c in cells
        )
        ratio = cells[1]["rss_mb"] / cells[0]["rss_mb"]
        tratio = cells[1]["traced_mb"] / cells[0]["traced_mb"]
        print(f"{mode:10s} {line}   RSS ratio {ratio:.2f}, traced ratio {tratio:.2f}")
        n_expect = int(minutes[1] * 60 * args.rate)
        assert cells[1]["n"] == n_expect, (cells[1]["n"], n_expect)
    if not args.keep:
        for p in paths:
            p.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
