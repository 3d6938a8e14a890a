"""Campaigns: 8 recordings tracked and 8 correlated, on a 2-process pool and a local
2-worker Dask cluster vs serial, in the same run.

Tracking: eight stepped run-ups (2 probes, 20 kHz, 12 dwells of 10 s, 1X + noise,
keyphasor) written once to a temporary folder, tracked with
:func:`rotorlab.signal.campaign.track_many`. Correlation: eight copies of bundled
recordings (``thesis_rig_aniso.mcap``, the ``thesis_rig_aniso_mat/`` dwell folder,
``sample_runup.mcap``, in turn) against ``analysis/models/laval2dof_aniso.toml`` with
:func:`rotorlab.correlate.correlate_many`, each report written (what a user gets).

Each parallel executor is timed twice: **cold** (the pool or cluster is started inside the
timing: a one-off campaign pays the ~3 s of worker start-up and imports) and **warm** (started, and
two recordings of the campaign's kind processed on it, before the timing: the workers of a
user's running cluster have done such work before, imports and caches included). Each round runs serial, the four parallel configurations and serial again; with
``--repeats N`` the best (minimum) wall time of each configuration over the rounds is
compared, as the load of a shared machine drifts (every time is printed). Printed:
wall time, the speed-up serial / parallel, and whether the result equals the serial one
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


def _one_round(run, warm, same, ref) -> list[tuple[str, float, bool]]:
    """Serial, then pool and Dask cluster each cold and warm, then serial again."""
    import distributed

    from rotorlab.parallel import get_executor

    rows = []
    t = time.perf_counter()
    out = run(None, "serial")
    rows.append(("serial", time.perf_counter() - t, same(out, ref)))
    t = time.perf_counter()
    with get_executor(workers=2) as ex:
        out = run(ex, "pool_cold")
    rows.append(("process pool (2) cold", time.perf_counter() - t, same(out, ref)))
    with get_executor(workers=2) as ex:
        warm(ex)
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
        warm(get_executor(dask_client=client))
        t = time.perf_counter()
        out = run(get_executor(dask_client=client), "dask_warm")
        rows.append(("Dask LocalCluster (2x1) warm", time.perf_counter() - t, same(out, ref)))
    t = time.perf_counter()
    out = run(None, "serial_again")
    rows.append(("serial", time.perf_counter() - t, same(out, ref)))
    return rows


def _run_all(label: str, run, warm, same, repeats: int) -> bool:
    """``repeats`` rounds; prints every time and the speed-ups of the best times."""
    ref = run(None, "reference")
    times: dict[str, list[float]] = {}
    ok: dict[str, bool] = {}
    for _ in range(repeats):
        for name, sec, same_ in _one_round(run, warm, same, ref):
            times.setdefault(name, []).append(sec)
            ok[name] = ok.get(name, True) and same_
    print(label)
    # the load of a shared machine drifts: best (minimum) time of each configuration
    t_serial = min(times["serial"])
    for name, secs in times.items():
        ratio = "" if name == "serial" else f"   speed-up {t_serial / min(secs):.2f}"
        all_ = ", ".join(f"{v:.1f}" for v in secs)
        print(f"  {name:30s} {min(secs):7.2f} s{ratio}  identical: {ok[name]}  (all: {all_} s)")
    return all(ok.values())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rate", type=float, default=20000.0, help="sample rate [Hz] (default 20 kHz)")
    ap.add_argument("--dwell-s", type=float, default=10.0, help="dwell length [s] (default 10)")
    ap.add_argument("--only", choices=("track", "correlate"), help="run one of the two campaigns")
    ap.add_argument(
        "--repeats", type=int, default=1, help="rounds (best time of each configuration)"
    )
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
            ok &= _run_all(
                f"tracking: {n_rec} recordings x {n_dwells} dwells x {args.dwell_s:g} s, "
                f"2 probes at {args.rate:g} Hz",
                lambda ex, _tag: track_many([tr], options=opt, executor=ex),
                lambda ex: track_many(sorted(tr.iterdir())[:2], options=opt, executor=ex),
                lambda a, b: a.to_dataframe().equals(b.to_dataframe()),
                args.repeats,
            )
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

            ok &= _run_all(
                f"correlation: {len(list(co.iterdir()))} recordings vs {model.name}, reports written",
                lambda ex, tag: correlate_many(
                    [co], model=model, report_dir=d / f"rep_{tag}", executor=ex
                ),
                lambda ex: correlate_many(
                    [rec / "sample_runup.mcap"] * 2,
                    model=model,
                    report_dir=d / "rep_warm_up",
                    executor=ex,
                ),
                lambda a, b: table(a).equals(table(b)),
                args.repeats,
            )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
