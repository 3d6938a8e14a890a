"""``rotorlab convert IN OUT``: lossless conversion between recording formats (.mat <-> MCAP)."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Add the ``convert`` subcommand."""
    p = subparsers.add_parser(
        "convert",
        help="convert a recording between formats (e.g. .mat file or folder <-> .mcap), lossless",
        description=(
            "Read IN through the format registry and write OUT atomically. Samples are copied "
            "in the file's unit, bit for bit; metadata, keyphasor and speed channel are kept."
        ),
    )
    p.add_argument("input", help="input recording (file or folder)")
    p.add_argument("output", help="output file (.mcap or .mat)")
    p.add_argument("--map", dest="mapping", metavar="FILE", help="TOML mapping of a foreign input")
    p.add_argument("--from", dest="format_in", metavar="F", help="input format (default: suffix)")
    p.add_argument("--to", dest="format_out", metavar="F", help="output format (default: suffix)")
    p.add_argument("--recover", action="store_true", help="salvage a damaged input")
    p.add_argument(
        "--compression", choices=("zstd", "lz4", "none"), help="MCAP chunk compression (zstd)"
    )
    p.add_argument(
        "--encoding", choices=("protobuf", "json"), help="MCAP message encoding (protobuf)"
    )
    p.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Convert; returns 0 on success."""
    from pathlib import Path

    from rotorlab.cli._common import check_output_path
    from rotorlab.errors import RecordingError
    from rotorlab.io import get_format, guess_format, read_recording, write_recording

    out = Path(args.output)
    check_output_path(args.output, "OUT")
    if out.exists() and not args.force:
        raise RecordingError("output exists; pass --force to overwrite it", path=out)
    spec = get_format(args.format_out) if args.format_out else guess_format(out, for_writing=True)
    options = {}
    if spec.name == "mcap":
        if args.compression:
            options["compression"] = args.compression
        if args.encoding:
            options["encoding"] = args.encoding
    elif args.compression or args.encoding:
        raise RecordingError(
            f"--compression/--encoding apply to MCAP output, not format {spec.name!r}", path=out
        )
    with read_recording(
        args.input, format=args.format_in, mapping=args.mapping, recover=args.recover
    ) as rec:
        write_recording(rec, out, format=spec.name, **options)
        n = sum(p.n_samples for p in rec.probes.values())
        print(
            f"wrote {out} ({spec.name}): {len(rec.probes)} probes ({', '.join(rec.probes)}), "
            f"{n} samples, {rec.duration_s:.3f} s, keyphasor {'yes' if rec.has_tacho else 'no'}, "
            f"speed channel {'yes' if rec.has_speed else 'no'}"
        )
        for w in rec.backend.warnings():
            if w.startswith("recovered:"):
                print(f"salvage: {w[len('recovered:') :].strip()}")
    return 0
