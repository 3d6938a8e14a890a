"""``rotorlab campbell MODEL --rpm START:STOP:STEP [--json | [--csv FILE] [--plot FILE.png]]``."""

from __future__ import annotations

import argparse

from rotorlab.cli import _analysis


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campbell",
        help="Campbell diagram: fixed-frame natural frequencies, damping ratios and whirl vs speed",
        description="Eigenvalues versus speed, tracked by continuity (mode shape MAC + proximity), "
        "reported in the fixed frame.",
    )
    _analysis.add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument(
        "--csv", metavar="FILE", help="write one row per (speed, mode) with unit-suffixed columns"
    )
    p.add_argument(
        "--plot", metavar="FILE.png", help="write Campbell and damping-ratio plots (PNG)"
    )
    p.add_argument(
        "--max-frequency",
        type=float,
        default=None,
        metavar="RAD_S",
        help="plot only branches below this frequency [rad/s] (default: 4 x the top speed; "
        "CSV/JSON keep every branch)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rotorlab.solve.sweep import campbell

    if args.json and (args.csv or args.plot):
        from rotorlab.errors import RotorlabError

        raise RotorlabError("--json prints to stdout; use it without --csv/--plot", key="--json")
    if args.plot:
        _analysis.check_png(args.plot)
    _analysis.check_outputs(args, "--csv")
    w = _analysis.speeds_rad_s(args)
    system = _analysis.resolve(args, _analysis.load(args))
    with (
        _analysis.feedback(args, len(w)) as fb,
        _analysis.executor(args, system, len(w)) as ex,
    ):
        res = campbell(system, w, executor=ex, progress=fb.update, **_analysis.sweep_kwargs(args))
    if args.json:
        _analysis.print_json(res.to_dict())
        return 0
    df = res.to_dataframe()
    if args.csv:
        _analysis.write_csv(df, args.csv)
        print(f"wrote {len(df)} rows ({res.speeds_rad_s.size} speeds) to {args.csv}")
    if args.plot:
        import numpy as np

        from rotorlab.viz.plots import save_campbell

        top = args.max_frequency
        if top is None:
            top = 4.0 * float(w[-1]) if float(w[-1]) > 0 else np.inf
        save_campbell(res.below(top), args.plot, unstable=res)
        print(f"wrote {args.plot}")
    if args.csv or args.plot:
        return 0
    wide = df.pivot_table(index="speed_rpm", columns="mode", values="frequency_rad_s")
    wide.columns = [f"mode{m}_rad_s" for m in wide.columns]
    print(f"# {res.model}: method {res.method}, {res.frame} frame; fixed-frame frequencies [rad/s]")
    print(wide.to_string(float_format=lambda v: f"{v:10.3f}"))
    return 0
