"""``rotorlab chart``: stability charts of the Laval rotor (thesis figures 4.10-4.14)."""

from __future__ import annotations

import argparse
import sys

from rotorlab.cli._common import check_output_path, parse_grid


def register(subparsers) -> None:
    """Add the ``chart`` subcommand."""
    p = subparsers.add_parser(
        "chart",
        help="stability chart over shaft non-circularity x bearing anisotropy x speed (Laval rotor)",
        description=(
            "Stability chart of a Laval rotor with non-circular shaft on anisotropic bearings "
            "(dimensionless: omega_av = sqrt(k0s/m) = 1, mu_s = (k_eta-k_zeta)/(k_eta+k_zeta), "
            "mu_b = (k_yb-k_zb)/(k_yb+k_zb), k0b = k_yb + k_zb, D = d/(2 m omega_av)), by Hill's method."
        ),
    )
    p.add_argument(
        "--mu-s",
        type=parse_grid,
        default=parse_grid("0:0.5:0.05"),
        help="shaft non-circularity grid [-] (default 0:0.5:0.05)",
    )
    p.add_argument(
        "--mu-b",
        type=parse_grid,
        default=parse_grid("0,0.25,0.5,0.75"),
        help="bearing anisotropy grid [-] (default 0,0.25,0.5,0.75)",
    )
    p.add_argument(
        "--speed-ratio",
        type=parse_grid,
        default=parse_grid("0.1:2.0:0.02"),
        help="Omega/omega_av grid [-] (default 0.1:2.0:0.02)",
    )
    p.add_argument(
        "--stiffness-ratio",
        type=parse_grid,
        default=parse_grid("10,1,0.1"),
        help="k0b/k0s values (default 10,1,0.1)",
    )
    p.add_argument(
        "--damping", type=parse_grid, default=parse_grid("0"), help="damping ratios D (default 0)"
    )
    p.add_argument(
        "--stiffness",
        choices=("exact", "linearized"),
        default="exact",
        help="series stiffness model (default exact)",
    )
    p.add_argument("--harmonics", default="auto", help="Hill truncation U or 'auto' (default auto)")
    p.add_argument(
        "--criterion",
        choices=("basic", "max_real"),
        default="basic",
        help="growth criterion (default basic)",
    )
    p.add_argument("--out", metavar="FILE", help="write the chart data (.csv or .npz)")
    p.add_argument("--plot", metavar="FILE", help="write a plot (.png/.svg/.pdf)")
    p.add_argument(
        "--workers", type=int, default=1, help="worker processes (default 1; 0 = one per CPU)"
    )
    p.add_argument(
        "--dask-scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler (tcp://host:8786)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute, save, plot and summarize a chart."""
    from rotorlab.errors import RotorlabError
    from rotorlab.parallel import get_executor
    from rotorlab.solve.chart import compute_chart

    harmonics = args.harmonics
    if harmonics != "auto":
        try:
            harmonics = int(harmonics)
        except ValueError:
            raise RotorlabError(
                f"--harmonics must be an integer >= 0 or 'auto', got {args.harmonics!r}"
            ) from None
    for opt, suffixes in (("out", (".csv", ".npz")), ("plot", (".png", ".svg", ".pdf"))):
        val = getattr(args, opt)
        if val and not val.lower().endswith(suffixes):
            raise RotorlabError(
                f"--{opt} {val!r}: expected a file ending in {' or '.join(suffixes)}"
            )
        if val:
            check_output_path(val, f"--{opt}")
    progress = not args.quiet and sys.stderr.isatty()
    with get_executor(workers=args.workers, dask_scheduler=args.dask_scheduler) as ex:
        res = compute_chart(
            mu_s=args.mu_s,
            mu_b=args.mu_b,
            speed_ratio=args.speed_ratio,
            stiffness_ratio=args.stiffness_ratio,
            damping=args.damping,
            stiffness=args.stiffness,
            harmonics=harmonics,
            criterion=args.criterion,
            executor=ex,
            progress=progress,
        )
    if args.out:
        res.save(args.out)
    if args.plot:
        from rotorlab.viz.chart_plots import plot_chart

        plot_chart(res, args.plot)
    unst = res.unstable
    print(
        f"stability chart: {args.stiffness} stiffness, criterion {args.criterion}, harmonics {args.harmonics}"
    )
    print("k0b/k0s  D       mu_b    unstable_fraction  max_growth_over_omega_av  not_converged")
    for i, r in enumerate(res.stiffness_ratio):
        for j, d in enumerate(res.damping):
            for k, b in enumerate(res.mu_b):
                frac = float(unst[i, j, k].mean())
                gmax = float(res.growth[i, j, k].max())
                print(
                    f"{r:<8g} {d:<7g} {b:<7g} {frac:<18.4f} {gmax:<25.4e} {int(res.not_converged[i, j, k].sum())}"
                )
    if args.out:
        print(f"wrote {args.out}")
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
