"""``rotorlab simulate MODEL --schedule SCHEDULE.toml --out REC(.mcap|folder) [--seed N]``.

Runs the virtual rig (:func:`rotorlab.rig.simulate`): the model integrated in the fixed
frame through the schedule's speed steps, with the schedule's imperfections and stopper,
written as an MCAP recording (profile v1) or a folder of one .mat file per dwell.
"""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="virtual rig: time-integrate a model through a speed schedule into a recording",
        description="Simulate a test-rig run of MODEL through SCHEDULE (docs/rig.md) and write "
        "the recording (MCAP, or a folder of one .mat file per dwell).",
    )
    p.add_argument("model", metavar="MODEL", help="rotor model file (TOML)")
    p.add_argument("--schedule", required=True, metavar="SCHEDULE.toml", help="speed schedule")
    p.add_argument(
        "--out", required=True, metavar="REC", help="output: FILE.mcap or a new folder (.mat files)"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (noise, jitter); default 0")
    p.add_argument(
        "--stiffness",
        choices=("exact", "linearized"),
        default="exact",
        help="Laval models: exact periodic series stiffness (default) or the thesis' linearization",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rotorlab.errors import RotorlabError

    out = Path(args.out)
    if out.suffix.lower() != ".mcap" and out.suffix != "":
        raise RotorlabError(
            "expected an output ending in .mcap or a folder name without suffix", key="--out"
        )
    if out.exists() and (out.is_file() or any(out.iterdir())):
        raise RotorlabError("output exists; refusing to overwrite it", path=out, key="--out")
    from rotorlab.model import load_model
    from rotorlab.rig import load_schedule, simulate
    from rotorlab.rig.simulation import write

    schedule = load_schedule(args.schedule)
    model = load_model(args.model)
    if hasattr(model, "k_eta_s"):
        system = model.assemble("fixed", stiffness=args.stiffness)
        g = getattr(model, "gravity_direction_deg", None)
    else:
        system = model.assemble("fixed")
        g = getattr(model, "gravity_direction_deg", None)
    bar = None
    show = not args.quiet and sys.stderr.isatty()

    def progress(frac: float) -> None:
        nonlocal bar
        if not show:
            return
        if bar is None:
            from tqdm import tqdm

            bar = tqdm(total=1000, desc="simulate", unit="‰", leave=False, file=sys.stderr)
        bar.update(int(frac * 1000) - bar.n)

    try:
        rec = simulate(system, schedule, seed=args.seed, progress=progress, gravity_direction_deg=g)
        write(rec, out)
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        print("rotorlab simulate: interrupted; nothing written", file=sys.stderr)
        return 130
    finally:
        if bar is not None:
            bar.close()
    info = rec.simulation
    n = next(iter(rec.probes.values())).n_samples
    print(
        f"wrote {out}: {len(rec.probes)} probes x {n} samples at {schedule.sample_rate_hz:g} Hz, "
        f"{rec.tacho_times_ns().size} keyphasor pulses, {len(schedule.dwell_setpoints_rpm)} dwells; "
        f"{info.simulated_s:.1f} s simulated in {info.elapsed_s:.1f} s "
        f"(step {info.step_s * 1e3:.3g} ms, {info.scheme}, stopper contact in {info.contact_steps} steps)"
    )
    return 0
