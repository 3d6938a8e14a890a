"""``rotorlab response MODEL --rpm ... --load unbalance|gravity|both --csv FILE``: order tracks."""

from __future__ import annotations

import argparse

from rotorlab.cli import _analysis
from rotorlab.cli.campbell import add_full_flag, reduction_note


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "response",
        help="unbalance/gravity response at the probes as an order track (amplitude_m, phase_deg)",
        description="Steady-state forced response versus speed at the model's fixed-frame probes; "
        "resonance peaks refined with minimize_scalar.",
    )
    _analysis.add_model_arguments(p, methods=("auto", "constant", "hill", "floquet", "timeint"))
    p.add_argument("--load", choices=("unbalance", "gravity", "both"), default="unbalance")
    p.add_argument(
        "--csv", metavar="FILE", help="write the order track (rotorlab.ordertrack columns)"
    )
    p.add_argument("--json", action="store_true", help="print the resonance peaks as JSON")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="write a Bode plot per probe (amplitude over phase lag; 0X static offset panel "
        "under gravity) as PNG",
    )
    p.add_argument(
        "--orders",
        type=_orders,
        metavar="LIST",
        help="orders to plot, e.g. 1,2,3 (default: 1,2 and 0 when --load includes gravity)",
    )
    add_full_flag(p)
    p.set_defaults(func=run)


def _orders(text: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        vals = ()
    if not vals or min(vals) < 0 or len(set(vals)) != len(vals):
        raise argparse.ArgumentTypeError(
            f"--orders {text!r}: expected distinct integers >= 0, e.g. 1,2"
        )
    return vals


def run(args: argparse.Namespace) -> int:
    from rotorlab.solve.response import response_sweep

    if args.plot:
        _analysis.check_png(args.plot)
    from rotorlab.errors import RotorlabError

    if args.method == "floquet":
        raise RotorlabError(
            "floquet gives eigenvalues only; use --method hill (or auto/constant) for forced responses",
            key="--method",
        )
    _analysis.check_outputs(args, "--csv")
    w = _analysis.speeds_rad_s(args)
    system = _analysis.resolve(args, _analysis.load(args))
    kw = _analysis.sweep_kwargs(args)
    # responses on the grid, then the eigen-analyses that flag unstable speeds
    with (
        _analysis.feedback(args, 2 * len(w)) as fb,
        _analysis.executor(args, system, len(w)) as ex,
    ):
        res = response_sweep(
            system, w, load=args.load, executor=ex, progress=fb.update, full=args.full, **kw
        )
    track = res.to_ordertrack()
    if args.csv:
        track.to_csv(args.csv)
    if args.plot:
        from rotorlab.viz.plots import save_response

        have = sorted(set().union(*(set(o) for o in res.probe_orders.values())))
        bad = [m for m in args.orders or () if m not in have]
        if bad:
            raise RotorlabError(
                f"orders {bad} not in the response (orders {have[0]}-{have[-1]})", key="--orders"
            )
        save_response(res, args.plot, orders=args.orders)
    if args.json:
        _analysis.print_json(res.to_dict())
        return 0
    print(f"model: {res.model}   load: {res.load}   method: {res.method}   frame: {res.frame}")
    if args.csv:
        print(f"wrote {len(track)} order-track rows to {args.csv}")
    if args.plot:
        print(f"wrote {args.plot}")
    n_unst = int(res.unstable.sum())
    if n_unst:
        print(f"{n_unst} of {res.unstable.size} speeds are unstable (flagged 'unstable')")
        runs, start = [], None
        for k, u in enumerate(res.unstable):
            if u and start is None:
                start = k
            if start is not None and (not u or k == res.unstable.size - 1):
                stop = k if u else k - 1
                runs.append(f"{res.speeds_rpm[start]:g}-{res.speeds_rpm[stop]:g}")
                start = None
        print(f"  unstable grid speeds [rpm]: {', '.join(runs)}")
    note = reduction_note(res.info)
    if note:
        print(reduction_note(res.info, "stability flags from its growth rates"))
    print("resonance peaks:")
    print(f"{'probe':>12} {'order':>5} {'speed [rpm]':>12} {'amplitude [m 0-pk]':>19}")
    for pk in res.peaks:
        amp = "unbounded" if pk.unbounded else f"{pk.amplitude_m:.4g}"
        print(f"{pk.probe:>12} {pk.order:>5d} {pk.speed_rpm:>12.2f} {amp:>19}")
    if any(pk.unbounded for pk in res.peaks):
        print("  (undamped model: the steady-state amplitude at these speeds grows without bound)")
    if not res.peaks:
        print("  none in the grid")
    return 0
