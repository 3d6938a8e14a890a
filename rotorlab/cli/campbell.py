"""``rotorlab campbell MODEL --rpm START:STOP:STEP [--json | --csv FILE | --plot FILE.png]``."""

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
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print the result as JSON")
    out.add_argument(
        "--csv", metavar="FILE", help="write one row per (speed, mode) with unit-suffixed columns"
    )
    out.add_argument(
        "--plot", metavar="FILE.png", help="write Campbell and damping-ratio plots (PNG)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rotorlab.solve.sweep import campbell

    if args.plot:
        _analysis.check_png(args.plot)
    system = _analysis.resolve(args, _analysis.load(args))
    w = _analysis.speeds_rad_s(args)
    with _analysis.executor(args, system, len(w)) as ex:
        res = campbell(system, w, executor=ex, **_analysis.sweep_kwargs(args))
    if args.json:
        _analysis.print_json(res.to_dict())
        return 0
    df = res.to_dataframe()
    if args.csv:
        _analysis.write_csv(df, args.csv)
        print(f"wrote {len(df)} rows ({res.speeds_rad_s.size} speeds) to {args.csv}")
        return 0
    if args.plot:
        from rotorlab.viz.plots import save_campbell

        save_campbell(res, args.plot)
        print(f"wrote {args.plot}")
        return 0
    wide = df.pivot_table(index="speed_rpm", columns="mode", values="frequency_rad_s")
    wide.columns = [f"mode{m}_rad_s" for m in wide.columns]
    print(f"# {res.model}: method {res.method}, {res.frame} frame; fixed-frame frequencies [rad/s]")
    print(wide.to_string(float_format=lambda v: f"{v:10.3f}"))
    return 0
