"""Options shared by the model-analysis subcommands (campbell, stability, response).

Heavy imports (the model loader, solvers, pandas, matplotlib) happen inside the
functions, never at import time.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rotorlab.cli._common import parse_rpm_range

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
    """MODEL, --rpm, --method, --harmonics, --stiffness, --frame, --jobs."""
    p.add_argument(
        "model",
        metavar="MODEL",
        help="rotor model file (TOML), e.g. analysis/models/laval_rigid.toml",
    )
    p.add_argument(
        "--rpm",
        required=True,
        type=parse_rpm_range,
        metavar="START:STOP:STEP",
        help="speed grid in rpm (STOP inclusive) or a comma list",
    )
    p.add_argument(
        "--method",
        choices=methods,
        default="auto",
        help="per-speed method; auto = constant for constant-coefficient systems, else hill",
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
        help="Laval models on anisotropic bearings: exact series stiffness (eq. 3.17/3.21) or linearized",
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
    from rotorlab.units import rpm_to_rad_s

    return rpm_to_rad_s(args.rpm)


def resolve(args: argparse.Namespace, model: Any) -> Any:
    """The model's :class:`~rotorlab.model.system.PeriodicSystem` for ``--frame``/``--stiffness``."""
    from rotorlab.solve.sweep import resolve_system

    return resolve_system(model, frame=args.frame, stiffness=args.stiffness)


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
    """Write a DataFrame atomically."""
    from rotorlab.fileutil import atomic_write

    with atomic_write(path, "w", newline="") as f:
        df.to_csv(f, index=False)


def check_png(path: str, option: str = "--plot") -> None:
    from rotorlab.errors import RotorlabError

    if not str(path).lower().endswith(".png"):
        raise RotorlabError(f"{option} expects a .png file name", path=path, key=option)
