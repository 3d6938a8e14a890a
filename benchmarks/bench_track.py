"""Order-tracking throughput vs merely reading the same samples, and peak memory vs length.

A stepped test (2 probes, 20 kHz, dwells of 25 s joined by 5 s ramps, 1X + 2X +
noise, keyphasor) is written once per length to an MCAP file in /tmp with
rotorlab's writer. Then, each in a fresh interpreter and in the same run:

* ``read``: stream every sample of both probes once with ``Recording.iter_blocks``
  (rotorlab's MCAP reader, 10 s blocks);
* ``track``: ``rotorlab.signal.track.track(rec, orders=(0, 1, 2))`` on the same file.

Libraries are imported before timing and each operation is timed as the best of
3 runs in the same interpreter (steady state, OS file cache warm for both).

Throughput = samples (both probes) / wall time (target: track >= 50 % of read). The CPU
time of the process (``time.process_time``, all threads) is the load-independent figure:
on a shared, loaded machine the wall-clock ratio swings with the load (and the read-ahead
thread then overlaps nothing), the CPU ratio does not. Printed per length: the CPU ratio
read/track (tracking costs at most as much CPU as reading when it is >= 100 %) and the
CPU of the tracking work alone, track - read (``track()`` reads every sample through the
same reader), as a fraction of the reading.

The children import the ``rotorlab`` of this checkout (the directory above
``benchmarks/``), not an installed copy.
Wall time is taken in an untraced interpreter; peak memory = ``tracemalloc``
peak during the same operation in a second interpreter (numpy buffers are traced); "flat in recording length" means the peak at 2x the length is within
1.25x of the peak at 1x.

Usage: python benchmarks/bench_track.py [--quick] [--stages]
  --quick: 60 s and 120 s recordings (full: 150 s and 300 s).
  --stages: also print the CPU of each stage of ``track()`` on the longer recording
            (reads, speed reference, segmentation, dwell fit, non-synchronous content,
            clip statistics, ramp resampling and blocks, summary; read-ahead off so that
            every stage runs on the calling thread, best of 5) next to the read.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # measure this checkout's rotorlab, not an installed one
    sys.path.insert(0, str(ROOT))

FS = 20_000.0
DWELL_S, RAMP_S = 25.0, 5.0
REPEATS = 5  # best of 5 (same for read and track): steady-state throughput


def _make(path: Path, duration_s: float) -> None:
    import numpy as np

    from rotorlab.io import Recording, write_recording

    n_steps = int(round(duration_s / (DWELL_S + RAMP_S)))
    rpms = [600.0 + 150.0 * k for k in range(n_steps)]
    # piecewise-linear speed profile -> exact angle, pulses by root finding of the quadratic
    kt, kr = [0.0], [rpms[0]]
    t = 0.0
    for j, r in enumerate(rpms):
        if j:
            t += RAMP_S
            kt.append(t)
            kr.append(r)
        t += DWELL_S
        kt.append(t)
        kr.append(r)
    kt, kw = np.array(kt), np.array(kr) * 2 * np.pi / 60
    alpha = np.diff(kw) / np.diff(kt)
    kth = np.concatenate([[0.0], np.cumsum(0.5 * (kw[1:] + kw[:-1]) * np.diff(kt))])
    ts = np.arange(int(kt[-1] * FS)) / FS
    i = np.clip(np.searchsorted(kt, ts, side="right") - 1, 0, kt.size - 2)
    tau = ts - kt[i]
    th = kth[i] + kw[i] * tau + 0.5 * alpha[i] * tau**2
    k = np.arange(int(kth[-1] / (2 * np.pi)) + 1)
    tgt = 2 * np.pi * k
    j = np.clip(np.searchsorted(kth, tgt, side="right") - 1, 0, kt.size - 2)
    a, w, c = 0.5 * alpha[j], kw[j], kth[j] - tgt
    with np.errstate(invalid="ignore", divide="ignore"):
        tq = (-2 * c) / (w + np.sqrt(np.maximum(w * w - 4 * a * c, 0.0)))
    pulses = kt[j] + np.where(np.abs(a) > 0, tq, -c / w)
    rng = np.random.default_rng(0)
    y = (
        50e-6 * np.cos(th - 0.7)
        + 20e-6 * np.cos(2 * th - 5.0)
        + 3e-6 * rng.standard_normal(ts.size)
    )
    z = (
        40e-6 * np.cos(th - 2.3)
        + 15e-6 * np.cos(2 * th - 1.0)
        + 3e-6 * rng.standard_normal(ts.size)
    )
    rec = Recording.from_arrays(
        probes={"disk_y": (y * 1e6, FS, 0.0, 0.3), "disk_z": (z * 1e6, FS, 90.0, 0.3)},
        tacho_times_s=pulses,
        unit="um",
        metadata={"dwell_setpoints_rpm": rpms},
    )
    write_recording(rec, path)


def _child(mode: str, path: str, trace: bool) -> None:
    import tracemalloc

    import numpy as np  # noqa: F401  (library imports are not throughput: load them first)
    import scipy.fft  # noqa: F401
    import scipy.interpolate  # noqa: F401
    import scipy.linalg  # noqa: F401
    import scipy.signal  # noqa: F401

    from rotorlab.io import read_recording
    from rotorlab.signal.track import track

    read_cpu = [0.0]  # CPU of the reads inside track() (per-thread clock: the read-ahead thread)

    def op(rec):
        if mode == "read":
            acc = 0.0
            for blk in rec.iter_blocks(block_s=10.0):
                for v in blk.samples.values():
                    acc += float(v[0])
            return 0
        return len(track(rec, orders=(0, 1, 2)).rows["order"])

    with read_recording(path) as rec:
        n = sum(i.n_samples for i in rec.probes.values())
        read_many = rec.read_many

        def timed_read_many(*a, **k):
            c = time.thread_time()
            try:
                return read_many(*a, **k)
            finally:
                read_cpu[0] += time.thread_time() - c

        rec.read_many = timed_read_many
        best = best_cpu = float("inf")
        best_read_cpu = 0.0
        for _ in range(1 if trace else REPEATS):
            if trace:
                tracemalloc.start()
            read_cpu[0] = 0.0
            c0 = time.process_time()
            t0 = time.perf_counter()
            rows = op(rec)
            best = min(best, time.perf_counter() - t0)
            cpu = time.process_time() - c0
            if cpu < best_cpu:
                best_cpu, best_read_cpu = cpu, read_cpu[0]
            peak = tracemalloc.get_traced_memory()[1] if trace else 0
            if trace:
                tracemalloc.stop()
    print(
        json.dumps(
            {
                "mode": mode,
                "samples": n,
                "seconds": best,
                "cpu_seconds": best_cpu,
                "read_cpu_seconds": best_read_cpu,
                "peak_bytes": peak,
                "rows": rows,
            }
        )
    )


def _stages(path: str) -> None:
    """Per-stage CPU split of ``track()`` (thread CPU time, exclusive of nested stages)."""
    import collections
    import functools

    import rotorlab.signal.dwell as dwell
    import rotorlab.signal.ramp as ramp
    import rotorlab.signal.track as tr
    from rotorlab.io import read_recording
    from rotorlab.signal.options import TrackOptions

    acc: dict[str, float] = collections.defaultdict(float)
    stack: list[float] = []

    def wrap(owner, name, label):
        f = getattr(owner, name)

        @functools.wraps(f)
        def timed(*a, **k):
            c = time.thread_time()
            stack.append(0.0)
            try:
                return f(*a, **k)
            finally:
                dt = time.thread_time() - c
                acc[label] += dt - stack.pop()
                if stack:
                    stack[-1] += dt

        setattr(owner, name, timed)

    wrap(dwell.DwellFit, "envelope", "dwell: envelope (growth)")
    wrap(dwell.DwellFit, "residual_tail", "dwell: residual of the tail")
    wrap(dwell.DwellFit, "__init__", "dwell: least-squares fit")
    for owner, name, label in (
        (tr, "speed_reference", "speed reference"),
        (tr, "segment_speed", "segmentation"),
        (tr, "_analysis_windows", "analysis windows"),
        (tr, "track_dwell", "dwell: rows, orbits, rest"),
        (dwell, "nonsync_content", "dwell: non-synchronous (Welch)"),
        (dwell, "clip_stats", "dwell: clip statistics"),
        (dwell, "growth_rate", "dwell: envelope (growth)"),
        (tr, "track_ramp", "ramp: rows, rest"),
        (ramp, "angle_resample", "ramp: anti-alias + angle resampling"),
        (ramp, "block_orders", "ramp: block FFTs"),
        (ramp, "clip_stats", "ramp: clip statistics"),
        (tr, "_no_data_rows", "summary"),
        (tr, "unstable_ranges_of_rows", "summary"),
        (tr, "resonances_of_rows", "summary"),
        (tr.TrackRows, "arrays", "summary"),
    ):
        wrap(owner, name, label)
    opt = TrackOptions(orders=(0, 1, 2), prefetch=False)
    with read_recording(path) as rec:
        wrap(rec, "read_many", "reads (read_many)")
        tr.track(rec, options=opt)
        best = None
        for _ in range(REPEATS):
            acc.clear()
            c = time.thread_time()
            tr.track(rec, options=opt)
            total = time.thread_time() - c
            if best is None or total < best[0]:
                best = (total, dict(acc))
        base = float("inf")
        for _ in range(REPEATS):
            c = time.thread_time()
            for blk in rec.iter_blocks(block_s=10.0):
                for v in blk.samples.values():
                    float(v[0])
            base = min(base, time.thread_time() - c)
    total, stages = best
    stages["rest of track()"] = total - sum(stages.values())
    print(f"per-stage CPU of track() on {Path(path).name} (read-ahead off, best of {REPEATS}):")
    for name, v in sorted(stages.items(), key=lambda kv: -kv[1]):
        print(f"  {name:38s} {v * 1e3:7.1f} ms  {v / total * 100:5.1f} %")
    work = total - stages["reads (read_many)"]
    print(
        f"  total {total * 1e3:.1f} ms = reads {stages['reads (read_many)'] * 1e3:.1f} ms + "
        f"tracking work {work * 1e3:.1f} ms; the read alone (iter_blocks) {base * 1e3:.1f} ms: "
        f"CPU ratio read/track {base / total * 100:.1f} %"
    )


def _run(mode: str, path: Path) -> dict:
    """Time in one fresh interpreter (untraced), peak memory in another (tracemalloc)."""
    timed = _spawn(mode, path, trace=False)
    traced = _spawn(mode, path, trace=True)
    timed["peak_bytes"] = traced["peak_bytes"]
    return timed


def _spawn(mode: str, path: Path, *, trace: bool) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--child", mode, str(path), "1" if trace else "0"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--quick", action="store_true", help="60 s and 120 s instead of 150 s and 300 s"
    )
    ap.add_argument("--stages", action="store_true", help="per-stage CPU split of track()")
    ap.add_argument("--child", nargs=3, metavar=("MODE", "PATH", "TRACE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        if args.child[0] == "stages":
            _stages(args.child[1])
            return 0
        _child(args.child[0], args.child[1], args.child[2] == "1")
        return 0
    lengths = (60.0, 120.0) if args.quick else (150.0, 300.0)
    print(
        f"stepped test, 2 probes x {FS / 1e3:.0f} kHz, dwells {DWELL_S:.0f} s + ramps {RAMP_S:.0f} s"
    )
    results = {}
    for L in lengths:
        path = Path(f"/tmp/rotorlab_bench_track_{int(L)}s.mcap")
        if not path.exists():
            t0 = time.perf_counter()
            _make(path, L)
            print(
                f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.1f} s"
            )
        rd = _run("read", path)
        tr = _run("track", path)
        results[L] = (rd, tr)
        r_tp = rd["samples"] / rd["seconds"] / 1e6
        t_tp = tr["samples"] / tr["seconds"] / 1e6
        rc, tc = rd["cpu_seconds"], tr["cpu_seconds"]
        print(
            f"{L:5.0f} s: read {r_tp:7.2f} MS/s ({rd['seconds']:.2f} s, peak {rd['peak_bytes'] / 1e6:.1f} MB) | "
            f"track {t_tp:7.2f} MS/s ({tr['seconds']:.2f} s, peak {tr['peak_bytes'] / 1e6:.1f} MB, "
            f"{tr['rows']} rows) | track/read = {t_tp / r_tp * 100:5.1f} % (wall)"
        )
        print(
            f"         CPU time: read {rc:.3f} s, track {tc:.3f} s | CPU ratio read/track = "
            f"{rc / tc * 100:5.1f} % | tracking work (track - read) = {tc - rc:.3f} s = "
            f"{(tc - rc) / rc * 100:5.1f} % of the read | reads inside track() "
            f"{tr['read_cpu_seconds']:.3f} s CPU"
        )
    (_r1, t1), (r2, t2) = results[lengths[0]], results[lengths[1]]
    ratio = (t2["samples"] / t2["seconds"]) / (r2["samples"] / r2["seconds"])
    cpu = r2["cpu_seconds"] / t2["cpu_seconds"]
    mem = t2["peak_bytes"] / t1["peak_bytes"]
    print(
        f"throughput target (track >= 50 % of read at {lengths[1]:.0f} s): {'met' if ratio >= 0.5 else 'NOT met'} ({ratio * 100:.1f} %)"
    )
    print(
        f"CPU target (read/track >= 100 % at {lengths[1]:.0f} s): {'met' if cpu >= 1.0 else 'NOT met'} "
        f"({cpu * 100:.1f} %; tracking work alone {(t2['cpu_seconds'] - r2['cpu_seconds']) / r2['cpu_seconds'] * 100:.1f} % of the read)"
    )
    print(
        f"peak memory {lengths[1]:.0f} s / {lengths[0]:.0f} s = {mem:.2f} (flat if <= 1.25): {'met' if mem <= 1.25 else 'NOT met'}"
    )
    if args.stages:  # in a fresh interpreter, like the timed runs
        path = Path(f"/tmp/rotorlab_bench_track_{int(lengths[1])}s.mcap")
        out = subprocess.run(
            [sys.executable, __file__, "--child", "stages", str(path), "0"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        print(out.rstrip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
