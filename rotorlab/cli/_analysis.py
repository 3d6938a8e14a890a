"""Options shared by the model-analysis subcommands (campbell, stability, response).

Heavy imports (the model loader, solvers, pandas, matplotlib) happen inside the
functions, never at import time.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rotorlab.cli._common import MAX_SPEEDS, check_output_path, max_speeds_arg, rpm_grid

#: ``--jobs`` default: periodic-system sweeps with at least this many speeds use 2 workers
AUTO_JOBS_MIN_SPEEDS = 40


def harmonics_arg(text: str) -> int | str:
    """``--harmonics``: a non-negative integer U or ``auto``."""
    if text == "auto":
        return text
    try:
        u = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--harmonics {text!r}: expected an integer U >= 0 or 'auto'"
        ) from None
    if u < 0:
        raise argparse.ArgumentTypeError(f"--harmonics {text!r}: U must be >= 0")
    return u


def add_model_arguments(
    p: argparse.ArgumentParser,
    *,
    methods: tuple[str, ...] = ("auto", "constant", "hill", "floquet"),
) -> None:
    """MODEL, --rpm, --max-speeds, --method, --harmonics, --stiffness, --frame, --jobs, --quiet."""
    p.add_argument(
        "model",
        metavar="MODEL",
        help="rotor model file (TOML), e.g. analysis/models/laval_rigid.toml",
    )
    p.add_argument(
        "--rpm",
        required=True,
        type=rpm_grid,
        metavar="START:STOP:STEP",
        help="speed grid in rpm (STOP inclusive, START >= 0) or an increasing comma list",
    )
    p.add_argument(
        "--max-speeds",
        type=max_speeds_arg,
        default=MAX_SPEEDS,
        metavar="N",
        help=f"refuse --rpm grids of more than N speeds (default {MAX_SPEEDS:,}: a Hill sweep "
        "takes ~0.01-1 s per speed and keeps every speed's eigenvalues and mode shapes)",
    )
    p.add_argument(
        "--method",
        choices=methods,
        default="auto",
        help="per-speed method; auto = constant for constant-coefficient systems, else hill "
        "(floquet: Laval models only)",
    )
    p.add_argument(
        "--harmonics",
        type=harmonics_arg,
        default="auto",
        metavar="U|auto",
        help="Hill truncation order U (harmonics of 2*Omega kept: -U..U) or auto (convergence)",
    )
    p.add_argument(
        "--stiffness",
        choices=("exact", "linearized"),
        default=None,
        help='Laval models (type = "laval") on anisotropic bearings: exact series stiffness '
        "(eq. 3.17/3.21) or linearized",
    )
    p.add_argument(
        "--frame",
        choices=("auto", "fixed", "rotating"),
        default="auto",
        help="frame to assemble in (auto: the one with constant coefficients when there is one)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="worker processes (1: serial, 0: one per CPU; default: 2 (at most the CPUs) "
        f"for Hill sweeps of periodic systems with >= {AUTO_JOBS_MIN_SPEEDS} speeds, else 1)",
    )
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar on stderr (warnings still shown)"
    )


def load(args: argparse.Namespace) -> Any:
    """The model named on the command line (a RotorlabError if it cannot be read)."""
    from rotorlab.errors import RotorlabError

    try:
        from rotorlab.model import load_model
    except (ImportError, AttributeError) as exc:  # pragma: no cover - loader not installed
        raise RotorlabError(f"the model loader is not available: {exc}", path=args.model) from None
    try:
        return load_model(args.model)
    except ModuleNotFoundError as exc:
        raise RotorlabError(f"the model loader is not available: {exc}", path=args.model) from None


def sweep_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of the rotorlab.solve sweeps from the common options."""
    return {
        "method": args.method,
        "harmonics": args.harmonics,
        "frame": args.frame,
        "stiffness": args.stiffness,
    }


def speeds_rad_s(args: argparse.Namespace):
    """The ``--rpm`` grid in rad/s; refused (before allocating) beyond ``--max-speeds``."""
    from rotorlab.errors import RotorlabError
    from rotorlab.units import rpm_to_rad_s

    try:
        rpm = args.rpm.to_array(max_speeds=args.max_speeds)
    except argparse.ArgumentTypeError as exc:
        raise RotorlabError(str(exc)) from None
    return rpm_to_rad_s(rpm)


def resolve(args: argparse.Namespace, model: Any) -> Any:
    """The model's :class:`~rotorlab.model.system.PeriodicSystem` for ``--frame``/``--stiffness``.

    Refuses, in the CLI's words, options the model does not take: ``--stiffness`` on
    an FE model, and ``--method floquet`` on an FE model (its monodromy needs time
    steps resolving the highest FE natural frequency over a whole period: minutes
    per speed).
    """
    from rotorlab.errors import RotorlabError
    from rotorlab.model.laval import LavalRotor
    from rotorlab.solve.grid import resolve_system

    laval = isinstance(model, LavalRotor)
    if args.stiffness is not None and not laval:
        raise RotorlabError(
            '--stiffness applies to Laval models (type = "laval" in the model file); this is an '
            "FE rotor model, whose shaft stiffness comes from its elements: leave --stiffness out",
            path=args.model,
            key="--stiffness",
        )
    if getattr(args, "method", None) == "floquet" and not laval:
        raise RotorlabError(
            "--method floquet integrates the equations over each period with time steps that "
            "resolve the highest natural frequency; for an FE rotor model that takes minutes "
            "per speed. Use --method hill (the default: auto) for FE models; a Floquet "
            "cross-check of an FE model runs on its reduced model from Python: "
            "rotorlab.solve.floquet.eigen_floquet(system, omega, reduce_modes=16)",
            path=args.model,
            key="--method",
        )
    return resolve_system(model, frame=args.frame, stiffness=args.stiffness)


def feedback(args: argparse.Namespace, total: int) -> Any:
    """Progress bar (``total`` speed evaluations) and warning lines of a command."""
    from rotorlab.cli._feedback import Feedback

    return Feedback(args.command, total=total, quiet=args.quiet)


def executor(args: argparse.Namespace, system: Any = None, n_speeds: int = 0):
    """A context-managed executor from ``--jobs``.

    Without ``--jobs``: 2 worker processes (at most ``os.cpu_count()``) when ``system``
    has periodic coefficients and the grid has at least ``AUTO_JOBS_MIN_SPEEDS`` speeds
    (Hill sweeps cost ~0.1-1 s per speed; starting a worker ~1 s), else serial. Worker
    processes inherit rotorlab's BLAS thread policy (:mod:`rotorlab._threads`), so that
    the workers do not oversubscribe the cores.
    """
    import os

    from rotorlab.parallel import get_executor

    workers = args.jobs
    if workers is None:
        periodic = bool(getattr(system, "is_periodic", False))
        workers = (
            min(2, os.cpu_count() or 1) if periodic and n_speeds >= AUTO_JOBS_MIN_SPEEDS else 1
        )
    return get_executor(workers=workers)


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def write_csv(df, path: str) -> None:
    """Write a DataFrame atomically (the folder must exist: see :func:`check_outputs`)."""
    from rotorlab.fileutil import atomic_write

    with atomic_write(path, "w", newline="") as f:
        df.to_csv(f, index=False)


def check_png(path: str, option: str = "--plot") -> None:
    from rotorlab.errors import RotorlabError

    if not str(path).lower().endswith(".png"):
        raise RotorlabError(f"{option} expects a .png file name", path=path, key=option)
    check_output_path(path, option)


def check_outputs(args: argparse.Namespace, *options: str) -> None:
    """Refuse, before any work, output files whose folder does not exist."""
    for opt in options:
        path = getattr(args, opt.lstrip("-").replace("-", "_"), None)
        if path and path != "-":
            check_output_path(path, opt)
