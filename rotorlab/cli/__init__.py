"""The ``rotorlab`` command line. Each subcommand is a thin layer over the Python API.

Subcommand modules live in ``rotorlab/cli/<name>.py`` and define
``register(subparsers) -> None``, which adds a parser and sets
``func=<callable(args) -> int>`` via ``set_defaults``. Subcommand modules must
not import heavy libraries at module level (import inside the function).

Call :func:`main` in-process from tests: ``main(["campbell", ...])`` returns the
exit code.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: Subcommand modules, in help order.
SUBCOMMANDS: tuple[str, ...] = (
    "campbell",
    "stability",
    "response",
    "chart",
    "ingest",
    "convert",
    "track",
    "correlate",
    "view",
)


def build_parser() -> argparse.ArgumentParser:
    from rotorlab import __version__

    parser = argparse.ArgumentParser(
        prog="rotorlab",
        description="Rotordynamics test-rig correlation: models, Hill/Floquet solvers, recordings, order tracking.",
    )
    parser.add_argument("--version", action="version", version=f"rotorlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        try:
            module = importlib.import_module(f"rotorlab.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"rotorlab.cli.{name}":
                continue  # subcommand not built yet
            raise
        module.register(sub)
    return parser


def _pin_blas_threads() -> None:
    """One BLAS thread per process unless the user set it.

    rotorlab parallelises sweeps over speeds with processes; multi-threaded BLAS
    on top oversubscribes small machines (measured 10-20x slower eigenproblems on
    2 cores). Only effective when numpy has not been imported yet.
    """
    import os

    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code (0 ok, 1 failure, 2 usage/input error)."""
    if "numpy" not in sys.modules:
        _pin_blas_threads()
    from rotorlab.errors import RotorlabError

    parser = build_parser()
    args = parser.parse_args(None if argv is None else list(argv))
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except RotorlabError as exc:
        print(f"rotorlab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"rotorlab {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
