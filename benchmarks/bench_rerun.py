"""Writing the Rerun view vs merely reading the same recording.

A stepped run-up (2 probes, 20 kHz, dwells of 25 s joined by 5 s ramps, 1X + 2X + noise,
keyphasor) is written once to an MCAP file in /tmp with rotorlab's writer. Then, in one
fresh interpreter:

* ``read``: stream every sample of both probes once with ``Recording.iter_blocks``
  (10 s blocks) -- the baseline;
* ``log``: ``rotorlab.viz.rerun_view(recording=..., measured=..., predicted=..., save=...)``:
  every raw sample (send_columns), speed and keyphasor, 1X/2X waveforms, per-dwell orbits,
  spectra and vectors, and the comparison curves, written to an .rrd in /tmp.

The measured order track (tracked once, with spectra) and a model-side comparison track
(1X/2X at both probes on a 2 rpm grid) are made before timing: tracking and solving are
not logging. Libraries are imported first; each operation is the best of 2 runs. Target:
log time <= 3 x read time. CPU time (``time.process_time``, all threads, including
rerun's encoder threads) is printed too: on a shared machine the wall clock swings with
the load.

Usage: python benchmarks/bench_rerun.py [--quick]
  --quick: a 60 s recording (full: 300 s).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FS = 20_000.0
DWELL_S, RAMP_S = 25.0, 5.0
REPEATS = 2


def _make(path: Path, duration_s: float) -> None:
    import numpy as np

    from rotorlab.io import Recording, write_recording

    n_steps = int(round(duration_s / (DWELL_S + RAMP_S)))
    kt, kr = [], []
    for j in range(n_steps):
        t0 = j * (DWELL_S + RAMP_S)
        kt += [t0, t0 + DWELL_S]
        kr += [600.0 + 150.0 * j] * 2
    t = np.arange(int(n_steps * (DWELL_S + RAMP_S) * FS)) / FS
    w = np.interp(t, kt, kr) * 2 * np.pi / 60
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) / FS)])
    pulses = np.interp(2 * np.pi * np.arange(int(theta[-1] / (2 * np.pi)) + 1), theta, t)
    rng = np.random.default_rng(0)
    y = 50 * np.cos(theta - 0.7) + 20 * np.cos(2 * theta - 5.0) + 3 * rng.standard_normal(t.size)
    z = 40 * np.cos(theta - 2.3) + 15 * np.cos(2 * theta - 1.0) + 3 * rng.standard_normal(t.size)
    rec = Recording.from_arrays(
        probes={"disk_y": (y, FS, 0.0, 0.3), "disk_z": (z, FS, 90.0, 0.3)},
        tacho_times_s=pulses,
        unit="um",
    )
    write_recording(rec, path)


def _prediction(rpm_lo: float, rpm_hi: float):
    import numpy as np

    from rotorlab.ordertrack import OrderTrack

    rpm = np.arange(rpm_lo, rpm_hi + 1.0, 2.0)
    parts = []
    for p in ("disk_y", "disk_z"):
        for n in (1, 2):
            x = 5e-5 / (1 - (rpm / 900.0) ** 2 + 0.05j) / n
            parts.append(
                OrderTrack.from_complex(
                    source="model",
                    label="bench",
                    speed_rpm=rpm,
                    probe=np.full(rpm.size, p, dtype=object),
                    order=np.full(rpm.size, n),
                    amplitude=x,
                )
            )
    return OrderTrack.concat(parts)


def _floor(rec) -> float:
    """Wall time of only sending the raw samples (same blocks) to an in-memory rerun sink:
    what rerun's send path costs before any encoding, compression or file I/O."""
    import rerun as rr

    from rotorlab.viz.rerun_signals import RAW_BLOCK_S, NsTimeColumn

    stream = rr.RecordingStream("rotorlab-bench", recording_id="floor")
    stream.memory_recording()
    t0 = time.perf_counter()
    for p in rec.probes:
        for blk in rec.iter_blocks([p], block_s=RAW_BLOCK_S):
            stream.send_columns(
                f"signals/{p}",
                indexes=[NsTimeColumn.from_seconds(blk.times())],
                columns=rr.Scalars.columns(scalars=blk.samples[p] * 1e6),
            )
    stream.flush()
    return time.perf_counter() - t0


def _child(path: str) -> None:
    import numpy as np
    import rerun  # noqa: F401  (library imports are not throughput: load them first)
    import rerun.blueprint  # noqa: F401
    import scipy.interpolate  # noqa: F401
    import scipy.signal  # noqa: F401

    from rotorlab.io import read_recording
    from rotorlab.signal.track import TrackOptions, track
    from rotorlab.viz.rerun_view import rerun_view

    out = Path(tempfile.gettempdir()) / "rotorlab_bench_rerun.rrd"
    with read_recording(path) as rec:
        n = sum(i.n_samples for i in rec.probes.values())
        t0 = time.perf_counter()
        measured = track(rec, orders=(0, 1, 2), options=TrackOptions(spectra=True))
        t_track = time.perf_counter() - t0
        sp = measured.rows["speed_rpm"]
        pred = _prediction(float(np.nanmin(sp)) - 50.0, float(np.nanmax(sp)) + 50.0)
        best = {k: float("inf") for k in ("read", "log", "read_cpu", "log_cpu")}
        for _ in range(REPEATS):
            c0, t0 = time.process_time(), time.perf_counter()
            acc = 0.0
            for blk in rec.iter_blocks(block_s=10.0):
                for v in blk.samples.values():
                    acc += float(v[0])
            best["read"] = min(best["read"], time.perf_counter() - t0)
            best["read_cpu"] = min(best["read_cpu"], time.process_time() - c0)
            c0, t0 = time.process_time(), time.perf_counter()
            rerun_view(recording=rec, measured=measured, predicted=pred, save=out)
            best["log"] = min(best["log"], time.perf_counter() - t0)
            best["log_cpu"] = min(best["log_cpu"], time.process_time() - c0)
            best["floor"] = min(best.get("floor", float("inf")), _floor(rec))
    size = out.stat().st_size
    out.unlink()
    print(
        json.dumps(
            {"samples": n, "track_s": t_track, "rrd_bytes": size, "pred_rows": len(pred), **best}
        )
    )


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="60 s instead of 300 s")
    ap.add_argument("--child", metavar="PATH", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.child)
        return 0
    length = 60.0 if args.quick else 300.0
    path = Path(tempfile.gettempdir()) / f"rotorlab_bench_rerun_{int(length)}s.mcap"
    if not path.exists():
        t0 = time.perf_counter()
        _make(path, length)
        print(
            f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.1f} s"
        )
    res = subprocess.run(
        [sys.executable, __file__, "--child", str(path)], capture_output=True, text=True
    )
    if res.returncode:
        print(res.stderr, file=sys.stderr)
        return 1
    r = json.loads(res.stdout.strip().splitlines()[-1])
    ratio = r["log"] / r["read"]
    print(
        f"{length:.0f} s, 2 probes x {FS / 1e3:.0f} kHz ({r['samples'] / 1e6:.1f} MS), "
        f"{r['pred_rows']} comparison rows: read {r['read']:.2f} s | log (rerun_view -> "
        f"{r['rrd_bytes'] / 1e6:.0f} MB .rrd) {r['log']:.2f} s | tracking (not timed in the "
        f"ratio) {r['track_s']:.2f} s"
    )
    print(
        f"log/read = {ratio:.2f} wall (target <= 3): {'met' if ratio <= 3.0 else 'NOT met'}; "
        f"CPU time (all threads; stabler on a loaded machine) read {r['read_cpu']:.2f} s, "
        f"log {r['log_cpu']:.2f} s, ratio {r['log_cpu'] / r['read_cpu']:.2f}"
    )
    print(
        f"floor: reading + sending the raw samples to rerun's in-memory sink (no encoding or "
        f"file) {r['floor']:.2f} s = {r['floor'] / r['read']:.2f} x read"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
