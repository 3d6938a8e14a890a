"""Campaigns: 8 recordings tracked and 8 correlated, on a 2-process pool and a local
2-worker Dask cluster vs serial, in the same run.

Tracking: eight stepped run-ups (2 probes, 20 kHz, 12 dwells of 10 s, 1X + noise,
keyphasor) written once to a temporary folder, tracked with
:func:`rotorlab.signal.campaign.track_many`. Correlation: eight copies of bundled
recordings (``thesis_rig_aniso.mcap``, the ``thesis_rig_aniso_mat/`` dwell folder,
``sample_runup.mcap``, in turn) against ``analysis/models/laval2dof_aniso.toml`` with
:func:`rotorlab.correlate.correlate_many`, each report written (what a user gets).

Each parallel executor is timed twice: **cold** (the pool or cluster is started inside the
timing: a one-off campaign pays the ~3 s of worker start-up and imports) and **warm** (started
and its workers' imports done before the timing: a user with a running cluster). Printed:
wall time, the speed-up serial / parallel (serial: the mean of a run before and a run after
the parallel ones, both printed, as the load of a shared machine drifts), and whether the result equals the serial one
exactly (stacked order tracks; summary table but for the report paths). On a 2-core
machine the ideal speed-up is 2; on a shared machine the numbers vary with the load.

Usage: python benchmarks/bench_campaign.py [--quick] [--rate HZ] [--dwell-s S] [--only track|correlate]
(--quick: 4 recordings of 6 dwells to track, 4 sample_runup copies to correlate)
"""

from __future__ import annotations

import argparse
import shutil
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


def _warm(_: int) -> bool:
    """Worker warm-up: the imports a campaign's first task would pay."""
    import rotorlab.correlate.campaign  # noqa: F401
    import rotorlab.report  # noqa: F401
    import rotorlab.signal.campaign  # noqa: F401
    import rotorlab.solve  # noqa: F401

    return True


def _run_all(label: str, run, same) -> list[tuple[str, float, bool]]:
    """Serial, then pool and Dask cluster each cold and warm; returns (name, s, same)."""
    import distributed

    from rotorlab.parallel import get_executor

    rows = []
    t = time.perf_counter()
    ref = run(None, "serial")
    rows.append(("serial", time.perf_counter() - t, True))
    t = time.perf_counter()
    with get_executor(workers=2) as ex:
        out = run(ex, "pool_cold")
    rows.append(("process pool (2) cold", time.perf_counter() - t, same(out, ref)))
    with get_executor(workers=2) as ex:
        ex.map(
            _warm,
            range(2),
        )
        t = time.perf_counter()
        out = run(ex, "pool_warm")
        rows.append(("process pool (2) warm", time.perf_counter() - t, same(out, ref)))

    def cluster():
        return distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        )

    t = time.perf_counter()
    with cluster() as c, distributed.Client(c) as client:
        out = run(get_executor(dask_client=client), "dask_cold")
    rows.append(("Dask LocalCluster (2x1) cold", time.perf_counter() - t, same(out, ref)))
    with cluster() as c, distributed.Client(c) as client:
        client.run(_warm, 0)
        t = time.perf_counter()
        out = run(get_executor(dask_client=client), "dask_warm")
        rows.append(("Dask LocalCluster (2x1) warm", time.perf_counter() - t, same(out, ref)))
    t = time.perf_counter()
    again = run(None, "serial_again")
    rows.append(("serial again (load drift)", time.perf_counter() - t, same(again, ref)))
    print(label)
    # the machine's load drifts: the baseline is the mean of the serial runs before and after
    t_serial = 0.5 * (rows[0][1] + rows[-1][1])
    for name, sec, ok in rows:
        ratio = (
            ""
            if name.startswith("serial")
            else f"   speed-up {t_serial / sec:.2f}  identical: {ok}"
        )
        print(f"  {name:30s} {sec:7.2f} s{ratio}")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rate", type=float, default=20000.0, help="sample rate [Hz] (default 20 kHz)")
    ap.add_argument("--dwell-s", type=float, default=10.0, help="dwell length [s] (default 10)")
    ap.add_argument("--only", choices=("track", "correlate"), help="run one of the two campaigns")
    args = ap.parse_args(argv)
    n_rec, n_dwells = (4, 6) if args.quick else (8, 12)

    from rotorlab.correlate.campaign import correlate_many
    from rotorlab.signal.campaign import track_many
    from rotorlab.signal.track import TrackOptions

    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        if args.only != "correlate":
            tr = d / "track"
            tr.mkdir()
            for k in range(n_rec):
                _write(
                    tr / f"run{k:02d}.mcap", 900.0 + 40.0 * k, n_dwells, k, args.rate, args.dwell_s
                )
            opt = TrackOptions(ramps=False)
            rows = _run_all(
                f"tracking: {n_rec} recordings x {n_dwells} dwells x {args.dwell_s:g} s, "
                f"2 probes at {args.rate:g} Hz",
                lambda ex, _tag: track_many([tr], options=opt, executor=ex),
                lambda a, b: a.to_dataframe().equals(b.to_dataframe()),
            )
            ok &= all(r[2] for r in rows)
        if args.only != "track":
            co = d / "correlate"
            co.mkdir()
            rec = ROOT / "recordings"
            sources = (
                [rec / "sample_runup.mcap"] * 4
                if args.quick
                else [
                    rec / "thesis_rig_aniso.mcap",
                    rec / "thesis_rig_aniso_mat",
                    rec / "sample_runup.mcap",
                ]
            )
            for k in range(4 if args.quick else 8):
                src = sources[k % len(sources)]
                dst = co / f"run{k:02d}{src.suffix}"
                (shutil.copytree if src.is_dir() else shutil.copy)(src, dst)
            model = ROOT / "analysis" / "models" / "laval2dof_aniso.toml"

            def table(c):
                return c.to_dataframe().drop(columns="report")

            rows = _run_all(
                f"correlation: {len(list(co.iterdir()))} recordings vs {model.name}, reports written",
                lambda ex, tag: correlate_many(
                    [co], model=model, report_dir=d / f"rep_{tag}", executor=ex
                ),
                lambda a, b: table(a).equals(table(b)),
            )
            ok &= all(r[2] for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
