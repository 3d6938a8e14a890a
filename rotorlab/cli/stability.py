"""``rotorlab stability MODEL --rpm START:STOP:STEP [--json]``: unstable speed ranges."""

from __future__ import annotations

import argparse

from rotorlab.cli import _analysis
from rotorlab.cli.campbell import add_full_flag, reduction_note


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stability",
        help="unstable speed ranges (edges refined by root finding) and critical speeds",
        description="Unstable speed ranges of a rotor model; edges refined with brentq to --rpm-tol.",
    )
    _analysis.add_model_arguments(p)
    p.add_argument(
        "--rpm-tol",
        type=float,
        default=0.05,
        metavar="RPM",
        help="edge tolerance in rpm (default 0.05)",
    )
    p.add_argument(
        "--tongues",
        action="store_true",
        help="hill/floquet: also search narrow parametric tongues between grid points "
        "(multiplier collisions; guarantees ranges down to ~2e-4 rpm), from the top speed "
        "down; costs up to --tongue-budget times the sweep (default 3) and warns below which "
        "speed it stopped",
    )
    p.add_argument(
        "--tongue-budget",
        type=float,
        default=3.0,
        metavar="X",
        help="cost limit of --tongues as a multiple of the sweep (default 3)",
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--csv", metavar="FILE", help="also write the grid growth rates (CSV)")
    add_full_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rotorlab.cli._common import range_decimals
    from rotorlab.errors import RotorlabError
    from rotorlab.solve.stability_ranges import stability

    if args.rpm_tol <= 0:
        raise RotorlabError("--rpm-tol must be > 0 (rpm)", key="--rpm-tol")
    if args.tongue_budget <= 0:
        raise RotorlabError("--tongue-budget must be > 0", key="--tongue-budget")
    _analysis.check_outputs(args, "--csv")
    w = _analysis.speeds_rad_s(args)
    system = _analysis.resolve(args, _analysis.load(args))
    with (
        _analysis.feedback(args, len(w)) as fb,
        _analysis.executor(args, system, len(w)) as ex,
    ):
        res = stability(
            system,
            w,
            rpm_tol=args.rpm_tol,
            tongues=args.tongues,
            tongue_budget=args.tongue_budget,
            executor=ex,
            progress=fb.update,
            full=args.full,
            **_analysis.sweep_kwargs(args),
        )
    if args.csv:
        _analysis.write_csv(res.to_dataframe(), args.csv)
    if args.json:
        _analysis.print_json(res.to_dict())
        return 0
    d = res.to_dict()
    print(f"model: {d['model']}   method: {d['method']}   frame: {d['frame']}")
    print(
        f"speeds: {d['speed_range_rpm'][0]:g}-{d['speed_range_rpm'][1]:g} rpm ({d['n_speeds']} points), "
        f"edge tolerance {d['rpm_tol']:g} rpm, growth threshold {d['growth_tol_1_per_s']:.3g} 1/s"
    )
    if not res.unstable_ranges_rpm:
        print("no unstable speed range in the grid")
    else:
        print(f"{'unstable from [rpm]':>20} {'to [rpm]':>12}")
        for (lo, hi), (olo, ohi) in zip(res.unstable_ranges_rpm, res.open_ends, strict=True):
            nd = range_decimals(lo, hi)  # enough digits to show the width of a narrow tongue
            print(f"{lo:>19.{nd}f}{'<' if olo else ' '} {hi:>11.{nd}f}{'>' if ohi else ' '}")
        if any(a or b for a, b in res.open_ends):
            print("(< / >: range continues beyond the grid)")
    note = reduction_note(res.info)
    if note:
        print(reduction_note(res.info, "range edges refined on the full model"))
    print(f"narrower ranges than {res.min_width_rpm:.3g} rpm may be missed ({res.min_width_basis})")
    crit = ", ".join(f"{c:.2f}" for c in res.critical_speeds_rpm) or "none"
    print(f"critical speeds [rpm]: {crit}  ({res.critical_speed_basis})")
    return 0
