"""``rotorlab ingest PATH``: what is in a recording, and what is wrong with it."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Add the ``ingest`` subcommand."""
    p = subparsers.add_parser(
        "ingest",
        help="summarise a recording (probes, units, rates, duration, speed, dwells, gaps, warnings)",
        description=(
            "Summarise a recording without reading its samples where the format allows "
            "(MCAP written by rotorlab: summary and index only). Speed range and dwell steps "
            "are estimated from the keyphasor (or the speed channel)."
        ),
    )
    p.add_argument("path", help="recording file (.mcap, .mat) or folder of .mat dwell files")
    p.add_argument("--map", dest="mapping", metavar="FILE", help="TOML mapping of a foreign layout")
    p.add_argument("--format", dest="format", metavar="F", help="format name (default: by suffix)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--recover", action="store_true", help="salvage a damaged (e.g. truncated) file")
    p.add_argument(
        "--scan",
        action="store_true",
        help="also read every sample once (bounded memory) to report NaN runs",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the summary; returns 0."""
    import json

    from rotorlab.io import read_recording

    with read_recording(
        args.path, format=args.format, mapping=args.mapping, recover=args.recover
    ) as rec:
        summary = rec.summary(scan=args.scan)
    if args.json:
        print(json.dumps(summary.to_dict(), indent=1))
    else:
        print(summary.to_text())
    return 0
