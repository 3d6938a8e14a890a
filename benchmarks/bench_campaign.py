"""Campaign tracking: 8 recordings on a local 2-worker Dask cluster and a process pool vs serial.

Eight stepped run-ups (2 probes, 20 kHz, 12 dwells of 10 s, 1X + noise, keyphasor) are
written once to a temporary folder; then :func:`rotorlab.signal.campaign.track_many`
tracks the folder serially, on a 2-process pool and on a local Dask cluster of two
worker processes (one thread each), in the same run. Printed: wall time of each,
the speed-up ratio serial / parallel, and whether the stacked order tracks equal the
serial ones exactly. On a 2-core machine the ideal speed-up is 2; pool/cluster start-up
is included (a campaign pays it once).

Usage: python benchmarks/bench_campaign.py [--quick] [--rate HZ] [--dwell-s S]
(--quick: 4 recordings of 6 dwells)
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _write(
    path: Path, resonance_rpm: float, n_dwells: int, seed: int, fs: float, dwell_s: float
) -> None:
    from rotorlab.io import Recording, write_recording

    rng = np.random.default_rng(seed)
    rpms = np.linspace(600.0, 1400.0, n_dwells)
    ys, zs, pulses, t0 = [], [], [], 0.0
    for rpm in rpms:
        t = np.arange(int(dwell_s * fs)) / fs
        r = rpm / resonance_rpm
        x = 20e-6 * r**2 / (1 - r**2 + 2j * 0.05 * r) * np.exp(1j * rpm / 60 * 2 * np.pi * t)
        ys.append(x.real + rng.normal(0, 5e-8, t.size))
        zs.append((-1j * x).real + rng.normal(0, 5e-8, t.size))
        pulses.append(t0 + np.arange(0.0, dwell_s, 60.0 / rpm))
        t0 += dwell_s
    rec = Recording.from_arrays(
        probes={
            "disk_y": (np.concatenate(ys), fs, 0.0, 0.2),
            "disk_z": (np.concatenate(zs), fs, 90.0, 0.2),
        },
        tacho_times_s=np.concatenate(pulses),
    )
    write_recording(rec, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rate", type=float, default=20000.0, help="sample rate [Hz] (default 20 kHz)")
    ap.add_argument("--dwell-s", type=float, default=10.0, help="dwell length [s] (default 10)")
    args = ap.parse_args(argv)
    n_rec, n_dwells = (4, 6) if args.quick else (8, 12)

    import distributed

    from rotorlab.parallel import get_executor
    from rotorlab.signal.campaign import track_many
    from rotorlab.signal.track import TrackOptions

    opt = TrackOptions(ramps=False)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        for k in range(n_rec):
            _write(d / f"run{k:02d}.mcap", 900.0 + 40.0 * k, n_dwells, k, args.rate, args.dwell_s)
        t = time.perf_counter()
        serial = track_many([d], options=opt)
        t_serial = time.perf_counter() - t
        t = time.perf_counter()
        with get_executor(workers=2) as ex:
            pool = track_many([d], options=opt, executor=ex)
        t_pool = time.perf_counter() - t
        t = time.perf_counter()
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            dask = track_many([d], options=opt, executor=get_executor(dask_client=client))
        t_dask = time.perf_counter() - t
        ref = serial.to_dataframe()
        same_pool = pool.to_dataframe().equals(ref)
        same_dask = dask.to_dataframe().equals(ref)
    print(
        f"{n_rec} recordings x {n_dwells} dwells x {args.dwell_s:g} s, 2 probes at {args.rate:g} Hz"
    )
    print(f"serial                   {t_serial:7.2f} s")
    print(
        f"process pool (2 workers) {t_pool:7.2f} s   speed-up {t_serial / t_pool:.2f}  identical: {same_pool}"
    )
    print(
        f"Dask LocalCluster (2x1)  {t_dask:7.2f} s   speed-up {t_serial / t_dask:.2f}  identical: {same_dask}"
    )
    return 0 if same_pool and same_dask else 1


if __name__ == "__main__":
    sys.exit(main())
