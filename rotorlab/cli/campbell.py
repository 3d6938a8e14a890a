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
    add_full_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rotorlab.solve.campbell_diagram import campbell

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
        res = campbell(
            system,
            w,
            executor=ex,
            progress=fb.update,
            full=args.full,
            **_analysis.sweep_kwargs(args),
        )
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
    _print_table(res, args.max_frequency)
    return 0


def add_full_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--full",
        action="store_true",
        help="periodic FE models: dense full-order Hill at every speed instead of the default "
        "reduced model refined on the full model (slower; same values to the stated error)",
    )


def reduction_note(info: dict, what: str = "values refined on the full model") -> str:
    """One line on the reduced sweep (model size, measured error), or '' for the full path."""
    red = info.get("reduction")
    if not red:
        return ""
    return (
        f"reduced model: {red['coordinates']} of {red['full_dof']} DOF, {what} (its eigenvalue "
        f"error, measured by the full-order refinement: up to {red['max_reduction_error']:.1e} "
        f"relative; left after refinement {red['max_refine_residual']:.1e}); eigenvalues below "
        f"{red['cutoff_rad_s']:.4g} rad/s; --full: dense full-order Hill"
    )


def _print_table(res, max_frequency: float | None) -> None:
    """Compact table: one column per drawn line below the plot's frequency limit."""
    import numpy as np

    w = res.speeds_rad_s
    top = max_frequency if max_frequency is not None else 4.0 * float(w[-1]) or np.inf
    view = res.below(top)
    lam = view.shown()
    cols = [b for b in np.argsort(view.mode_numbers) if view.mode_numbers[b] > 0]
    cols = [b for b in cols if np.any(np.isfinite(lam[:, b]))]
    tag = {"forward": "F", "backward": "B", "planar": "P", "sideband": "S", "": ""}
    names = []
    for b in cols:
        kinds = [str(x) for x in view.whirl[:, b] if str(x)]
        kind = max(set(kinds), key=kinds.count) if kinds else ""
        names.append(f"{view.mode_numbers[b]}{tag.get(kind, '')}")
    print(
        f"# {res.model}: method {res.method}, {res.frame} frame; fixed-frame frequencies "
        f"[rad/s] below {top:.4g} rad/s; F/B forward/backward whirl, P planar, S 2*Omega "
        "sideband; '-': not one line there (docs/plots.md); --csv/--json keep every value"
    )
    note = reduction_note(res.info)
    if note:
        print(f"# {note}")
    print(f"{'speed_rpm':>9} " + " ".join(f"{n:>7}" for n in names))
    for s, rpm in enumerate(view.speeds_rpm):
        vals = [lam[s, b].imag for b in cols]
        print(
            f"{rpm:>9.1f} "
            + " ".join(f"{v:>7.2f}" if np.isfinite(v) else f"{'-':>7}" for v in vals)
        )
