"""``rotorlab view``: a Rerun recording (.rrd) comparing a run-up with a model; optional viewer."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers) -> None:
    """Add the ``view`` subcommand."""
    p = subparsers.add_parser(
        "view",
        help="Rerun view (.rrd) of a run-up: raw, 1X/2X filtered, orbits, measured vs predicted",
        description=(
            "Write a Rerun recording with the raw probe traces, keyphasor and speed, the "
            "1X/2X filtered waveforms, per-dwell orbits, spectra and order vectors (timeline "
            "'time'), and measured vs predicted 1X/2X amplitude and phase, unstable ranges, "
            "resonance speeds and the Campbell diagram on speed axes, with a default "
            "blueprint. Headless by default (writes the file); --spawn opens the viewer "
            "shipped with rerun-sdk. Entity paths: docs/rerun-view.md."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--recording", metavar="PATH", help="recording (.mcap, .mat, .mat folder)")
    src.add_argument("--test-log", metavar="FILE", help="test log (observed resonances/ranges)")
    p.add_argument("--map", dest="mapping", metavar="F", help="TOML mapping of a foreign layout")
    p.add_argument("--model", metavar="MODEL", help="rotor model TOML: predicted curves")
    p.add_argument(
        "--save",
        metavar="FILE.rrd",
        help="output file (default without --spawn: <recording name>.rrd in the current folder)",
    )
    p.add_argument(
        "--spawn",
        action="store_true",
        help="open the Rerun viewer shipped with rerun-sdk on the result (needs a display)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the view; returns 0 (errors go through the CLI's RotorlabError handler)."""
    from rotorlab.errors import RotorlabError

    if args.mapping and not args.recording:
        raise RotorlabError("--map applies to --recording only")
    src = args.recording or args.test_log
    if not Path(src).exists():
        raise RotorlabError("no such file or folder", path=src)
    if args.model and not Path(args.model).exists():
        raise RotorlabError("model file not found", path=args.model)
    save = args.save
    if save is None and not args.spawn:
        save = f"{Path(src).stem or 'view'}.rrd"
    if save is not None and Path(save).suffix != ".rrd":
        raise RotorlabError("expected an output file name ending in .rrd", path=save)
    try:
        import rerun  # noqa: F401
    except ImportError as exc:  # pragma: no cover - rerun-sdk is a dependency
        raise RotorlabError(f"rerun-sdk is not importable: {exc}") from None
    from rotorlab.viz.rerun_view import rerun_view

    progress = not args.quiet and sys.stderr.isatty()
    print(f"rotorlab view: reading {src}", file=sys.stderr)
    try:
        out = rerun_view(
            recording=args.recording,
            test_log=args.test_log,
            model=args.model,
            mapping=args.mapping,
            save=save,
            spawn=args.spawn,
            progress=progress,
        )
    except KeyboardInterrupt:
        print("rotorlab view: interrupted; nothing written", file=sys.stderr)
        return 130
    if out is not None:
        print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0
