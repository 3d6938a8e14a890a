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
    "simulate",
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


#: Exit status after Ctrl-C (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130
#: Exit status when the reader of stdout went away (128 + SIGPIPE, like ``yes | head``).
EXIT_BROKEN_PIPE = 141


def _stdout_gone() -> int:
    """stdout's reader closed the pipe: stop quietly, like Unix tools do."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the interpreter's final flush must not fail
    except (OSError, ValueError):
        pass
    return EXIT_BROKEN_PIPE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code.

    0 ok, 1 failure, 2 usage/input error, 130 interrupted (Ctrl-C: worker processes
    are stopped at once, one line on stderr), 141 stdout closed by its reader
    (``rotorlab ingest ... --json | head``: nothing on stderr).
    """
    from rotorlab.cli._common import join_negative_values
    from rotorlab.errors import RotorlabError  # importing rotorlab pinned BLAS threads

    parser = build_parser()
    raw = sys.argv[1:] if argv is None else list(argv)
    try:
        args = parser.parse_args(join_negative_values(raw))
    except KeyboardInterrupt:
        print("rotorlab: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    name = f"rotorlab {args.command}"
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return _stdout_gone()
    except RotorlabError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
