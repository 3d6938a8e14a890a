"""Writing the Rerun view vs merely reading the same recording.

A stepped run-up (2 probes, 20 kHz, dwells of 25 s joined by 5 s ramps, 1X + 2X + noise,
keyphasor) is written once to an MCAP file in /tmp with rotorlab's writer. Then, in one
fresh interpreter, each operation best of REPEATS runs:

* ``read``: stream every sample of both probes once with ``Recording.iter_blocks``
  (10 s blocks) -- the baseline;
* ``log``: ``rotorlab.viz.rerun_view(recording=..., measured=..., predicted=..., save=...)``:
  every raw sample (send_columns), speed and keyphasor, 1X/2X waveforms, per-window
  orbits, spectra and vectors, and the comparison curves, written to a new .rrd in /tmp
  (the previous one is deleted before the timer starts). Its stages are printed from
  ``rerun_view(stage_times=...)``;
* ``floor``: rerun alone: the raw samples, read into memory first (not timed), sent the way
  the view sends them (same blocks, columns built from the sample buffers, both probes in
  one row per sample instant) to rerun's file sink and to its in-memory sink (no
  encoding, no file), then flushed: what rerun itself costs for the raw traces, with
  nothing of ours; and, for comparison, to the file sink as one entity per probe (one
  scalar per row: rerun's per-row cost paid twice per sample instant).

Counted in ``log``: everything ``rerun_view`` does with given tracks, including reading the
samples again. Not counted: tracking the recording (orders, spectra) and the model
prediction (a comparison track on a 2 rpm grid) -- they are made before timing; they are
not logging. Libraries are imported first. The ratio is wall time (what the user waits
for). CPU time is printed too: all threads (``time.process_time``; rerun encodes and
writes on a background thread) and the calling thread alone (``time.thread_time``); on a
shared machine the wall clock swings with the load, which is printed.

Usage: python benchmarks/bench_rerun.py [--quick]
  --quick: a 60 s recording (full: 300 s).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FS = 20_000.0
DWELL_S, RAMP_S = 25.0, 5.0
REPEATS = 3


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


def _clock(fn, *args, **kw) -> tuple[float, float, float]:
    """(wall, CPU of all threads, CPU of this thread) [s] of ``fn(*args, **kw)``."""
    t0, c0, h0 = time.perf_counter(), time.process_time(), time.thread_time()
    fn(*args, **kw)
    return time.perf_counter() - t0, time.process_time() - c0, time.thread_time() - h0


def _blocks(rec) -> list:
    """The raw blocks as the view reads them (RAW_BLOCK_S), held in memory."""
    from rotorlab.viz.rerun_signals import RAW_BLOCK_S

    return list(rec.iter_blocks(block_s=RAW_BLOCK_S))


def _floor(blocks, sink: str, out: Path, *, shared: bool = True) -> None:
    """rerun alone: send the raw samples of ``blocks`` (already read) as the view sends
    them (same blocks, columns from the buffers; ``shared``: one entity, one row per
    sample instant carrying both probes, as the view does for probes on one clock; else
    one entity per probe, one scalar per row), to rerun's file or memory sink, flush."""
    import numpy as np
    import rerun as rr

    from rotorlab.viz.rerun_signals import NsTimeColumn, scalar_column

    stream = rr.RecordingStream("rotorlab-bench", recording_id="floor")
    if sink == "file":
        stream.save(out)
    else:
        stream.memory_recording()
    offsets = None
    for blk in blocks:
        n = blk.n_samples
        if offsets is None or offsets.size < n + 1:
            offsets = np.arange(n + 1, dtype=np.int32)
            dt = np.round(np.arange(n) * (1e9 / blk.sample_rate_hz)).astype(np.int64)
        tcol = NsTimeColumn(int(round(blk.t0_s * 1e9)) + dt[:n])
        if shared:
            um = np.empty((n, len(blk.samples)))
            for i, x in enumerate(blk.samples.values()):
                np.multiply(x, 1e6, out=um[:, i])
            stream.send_columns("signals", indexes=[tcol], columns=[scalar_column(rr, um)])
            continue
        for p, x in blk.samples.items():
            stream.send_columns(
                f"signals/{p}", indexes=[tcol], columns=[scalar_column(rr, x * 1e6, offsets)]
            )
    stream.flush()
    if sink == "file":
        stream.disconnect()


def _read(rec) -> float:
    acc = 0.0
    for blk in rec.iter_blocks(block_s=10.0):
        for v in blk.samples.values():
            acc += float(v[0])
    return acc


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
        best: dict[str, list[float]] = {}
        stages: dict[str, tuple[float, float]] = {}

        def keep(name, r, extra=None):
            nonlocal stages
            if name not in best or r[0] < best[name][0]:
                best[name] = list(r)
                if extra is not None:
                    stages = dict(extra)

        size = 0
        for _ in range(REPEATS):
            keep("read", _clock(_read, rec))
            out.unlink(missing_ok=True)
            st: dict[str, tuple[float, float]] = {}
            r = _clock(
                rerun_view,
                recording=rec,
                measured=measured,
                predicted=pred,
                save=out,
                stage_times=st,
            )
            keep("log", r, st)
            size = out.stat().st_size
            out.unlink()
            blocks = _blocks(rec)
            keep("floor_file", _clock(_floor, blocks, "file", out))
            floor_size = out.stat().st_size
            out.unlink()
            keep("floor_mem", _clock(_floor, blocks, "mem", out))
            keep("floor_file_1", _clock(_floor, blocks, "file", out, shared=False))
            floor_size_1 = out.stat().st_size
            out.unlink()
            del blocks
    print(
        json.dumps(
            {
                "samples": n,
                "track_s": t_track,
                "rrd_bytes": size,
                "floor_bytes": floor_size,
                "floor_bytes_1": floor_size_1,
                "pred_rows": len(pred),
                "best": best,
                "stages": stages,
                "load": os.getloadavg(),
                "cpus": os.cpu_count(),
            }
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
    b = r["best"]
    read = b["read"][0]
    ratio = b["log"][0] / read
    print(
        f"{length:.0f} s, 2 probes x {FS / 1e3:.0f} kHz ({r['samples'] / 1e6:.1f} MS) + "
        f"{r['pred_rows']} comparison rows; best of {REPEATS}; load average "
        f"{r['load'][0]:.1f} on {r['cpus']} cores; tracking {r['track_s']:.2f} s and the "
        "prediction are made before timing (not logging)"
    )
    print(f"read (baseline): wall {read:.3f} s, CPU {b['read'][1]:.3f} s")
    print(
        f"log (rerun_view -> {r['rrd_bytes'] / 1e6:.0f} MB .rrd): wall {b['log'][0]:.3f} s, "
        f"CPU all threads {b['log'][1]:.3f} s, calling thread {b['log'][2]:.3f} s"
    )
    print(
        "  stages, wall / calling-thread CPU [s]: "
        + ", ".join(f"{k} {w:.3f}/{c:.3f}" for k, (w, c) in r["stages"].items())
    )
    print(
        f"log/read = {ratio:.2f} wall (target <= 3): {'met' if ratio <= 3.0 else 'NOT met'}; "
        f"CPU all threads {b['log'][1] / b['read'][1]:.2f}, calling thread "
        f"{b['log'][2] / b['read'][1]:.2f}"
    )
    ff, fm = b["floor_file"], b["floor_mem"]
    print(
        f"rerun alone, the raw samples already in memory, send_columns + flush "
        f"({r['floor_bytes'] / 1e6:.0f} MB): file sink wall {ff[0]:.3f} s = "
        f"{ff[0] / read:.2f} x read (CPU all threads {ff[1]:.3f} s, calling thread "
        f"{ff[2]:.3f} s, so rerun's encoder thread {ff[1] - ff[2]:.3f} s); memory sink "
        f"(no encoding, no file) wall {fm[0]:.3f} s = {fm[0] / read:.2f} x read"
    )
    f1 = b["floor_file_1"]
    print(
        f"  the same, one entity per probe (one scalar per row, {r['floor_bytes_1'] / 1e6:.0f} "
        f"MB): file sink wall {f1[0]:.3f} s = {f1[0] / read:.2f} x read, CPU all threads "
        f"{f1[1]:.3f} s (two probes per row: {ff[1] / f1[1]:.2f} of it)"
    )
    print(
        f"read + rerun alone (file sink) = {(read + ff[0]) / read:.2f} x read; the rest of "
        f"the log: {b['log'][0] - read - ff[0]:.3f} s = "
        f"{(b['log'][0] - read - ff[0]) / read:.2f} x read"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
