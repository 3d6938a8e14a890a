"""``rotorlab track RECORDING``: the measured order track with flags, unstable ranges, resonances."""

from __future__ import annotations

import argparse
import sys


def _orders(text: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(v) for v in text.split(",") if v.strip() != "")
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--orders {text!r}: expected a comma list of integers >= 0, e.g. 0,1,2"
        ) from None
    if not vals or min(vals) < 0 or len(set(vals)) != len(vals):
        raise argparse.ArgumentTypeError(
            f"--orders {text!r}: expected distinct integers >= 0, e.g. 0,1,2"
        )
    return vals


def _rpm_range(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--tacholess-rpm {text!r}: expected LOW:HIGH in rpm, e.g. 300:3000"
        ) from None
    if not 0 < lo < hi:
        raise argparse.ArgumentTypeError(f"--tacholess-rpm {text!r}: need 0 < LOW < HIGH (rpm)")
    return lo, hi


def register(subparsers) -> None:
    """Add the ``track`` subcommand."""
    p = subparsers.add_parser(
        "track",
        help="measured order track (orders 0/1X/2X amplitude and phase lag per dwell and ramp) with flags",
        description=(
            "Order tracking of a recording: speed from the keyphasor (repaired), dwell/ramp "
            "segmentation, per-dwell least-squares orders over whole revolutions, computed "
            "order tracking on ramps, non-synchronous content, flags (unstable, clipped, "
            "transient, no_data, tacholess), unstable speed ranges and resonance speeds. "
            "Amplitudes are 0-peak metres unless --units um-pp; phases are phase lags "
            "(deg, keyphasor mark to positive peak)."
        ),
    )
    p.add_argument(
        "recording",
        nargs="+",
        help="recording file (.mcap, .mat) or folder of .mat dwell files; several recordings "
        "or a campaign folder track a campaign (one summary row per recording)",
    )
    p.add_argument("--orders", type=_orders, default=(0, 1, 2), help="orders, e.g. 0,1,2 (default)")
    p.add_argument(
        "--slow-roll",
        type=float,
        metavar="RPM",
        help="subtract the order vectors of the dwell nearest RPM (runout compensation)",
    )
    p.add_argument("--probes", help="comma list of probes (default: all)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--csv", metavar="FILE", help="write the order track as CSV (atomically)")
    out.add_argument(
        "--json",
        nargs="?",
        const="-",
        metavar="FILE",
        help="JSON (rows + summary) to FILE, or to stdout without FILE",
    )
    out.add_argument(
        "--parquet", metavar="FILE", help="write the order track as Parquet (needs pyarrow)"
    )
    camp = p.add_argument_group("campaigns (several recordings or a campaign folder)")
    camp.add_argument(
        "--summary",
        metavar="FILE",
        help="write the one-row-per-recording summary (.csv or .parquet, atomically)",
    )
    camp.add_argument(
        "--tracks",
        metavar="FILE",
        help="write every recording's order track, stacked with a recording column (.csv or .parquet)",
    )
    camp.add_argument(
        "--jobs", type=int, default=1, metavar="N", help="worker processes (default 1: serial)"
    )
    camp.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler (tcp://host:8786; needs the dask extra)",
    )
    p.add_argument("--map", dest="mapping", metavar="FILE", help="TOML mapping of a foreign layout")
    p.add_argument("--format", dest="format", metavar="F", help="format name (default: by suffix)")
    p.add_argument(
        "--recover",
        action="store_true",
        help="salvage a damaged (e.g. truncated) recording: track what the complete chunks hold",
    )
    p.add_argument(
        "--units",
        choices=("m", "um-pp"),
        default="m",
        help="display amplitudes as 0-peak metres (m, default) or pk-pk micrometres (um-pp; "
        "an extra column amplitude_um_pp; amplitude_m stays)",
    )
    p.add_argument("--no-ramps", action="store_true", help="dwells only (skip ramp tracking)")
    p.add_argument(
        "--growth-threshold",
        type=float,
        default=0.2,
        metavar="1/S",
        help="envelope growth rate above which a dwell is flagged unstable (default 0.2 1/s)",
    )
    p.add_argument(
        "--tacholess-rpm",
        type=_rpm_range,
        metavar="LOW:HIGH",
        help="without keyphasor/speed/set-points: search the 1X line in this rpm band",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Track the recording and print or write the result; returns 0."""
    import json

    import numpy as np

    from rotorlab.errors import RotorlabError
    from rotorlab.fileutil import atomic_write
    from rotorlab.io import read_recording
    from rotorlab.signal.flags import FlagOptions
    from rotorlab.signal.track import TrackOptions, track

    opt = TrackOptions(
        ramps=not args.no_ramps,
        tacholess_rpm_range=args.tacholess_rpm,
        flags=FlagOptions(growth_threshold_1_per_s=args.growth_threshold),
    )
    probes = None if not args.probes else [s.strip() for s in args.probes.split(",")]
    from rotorlab.cli._common import check_output_path

    for name in ("csv", "json", "parquet", "summary", "tracks"):
        path = getattr(args, name)
        if path and path != "-":
            check_output_path(path, f"--{name}")
    from rotorlab.signal.campaign import expand_recordings

    paths = expand_recordings(args.recording)
    if len(args.recording) > 1 or [str(p) for p in paths] != [str(args.recording[0])]:
        return _campaign(args, paths, opt)
    if args.summary or args.tracks or args.jobs != 1 or args.scheduler:
        raise RotorlabError(
            "--summary, --tracks, --jobs and --scheduler apply to campaigns: give several "
            "recordings or a campaign folder",
            key="--summary",
        )
    with read_recording(
        args.recording[0], format=args.format, mapping=args.mapping, recover=args.recover
    ) as rec:
        result = track(
            rec, orders=args.orders, slow_roll_rpm=args.slow_roll, probes=probes, options=opt
        )
    um = args.units == "um-pp"
    df = _length_columns(result.to_dataframe(um_pp=um), um)
    summary = result.summary()
    if args.csv:
        with atomic_write(args.csv, "w", newline="") as f:  # header first; convention column
            df.to_csv(f, index=False)
        print(f"wrote {len(df)} rows to {args.csv}")
        _print_summary(summary, sys.stdout, um=um)
        return 0
    if args.parquet:
        from rotorlab.signal.campaign import write_table

        write_table(df, _with_suffix(args.parquet, ".parquet", "--parquet"))
        print(f"wrote {len(df)} rows to {args.parquet}")
        _print_summary(summary, sys.stdout, um=um)
        return 0
    if args.json is not None:
        payload = _finite(dict(summary))
        payload["rows"] = json.loads(
            df.drop(columns=["phase_convention"]).to_json(orient="records", double_precision=15)
        )
        text = json.dumps(payload, indent=1, allow_nan=False)
        if args.json == "-":
            print(text)
        else:
            with atomic_write(args.json, "w") as f:
                f.write(text + "\n")
            print(f"wrote {len(df)} rows to {args.json}")
        return 0
    show = df[df["segment"] != "ramp"] if (df["segment"] == "ramp").any() else df
    # one unit system in the table: every length column in the --units chosen
    cols = ["speed_rpm", "probe", "order", "amplitude_um_pp" if um else "amplitude_m", "phase_deg"]
    cols += ["flags", "n_revolutions", "amplitude_std_um_pp" if um else "amplitude_std_m"]
    cols += ["phase_std_deg", "nonsync_rms_um" if um else "nonsync_rms_m"]
    cols += ["nonsync_freq_hz", "growth_rate_1_per_s"]
    import pandas as pd

    with pd.option_context(
        "display.width", 200, "display.max_columns", 20, "display.max_rows", 500
    ):
        print(f"# {result.phase_convention}{_units_note(um)}")
        print(show[cols].to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    n_ramp = int(np.sum(df["segment"] == "ramp"))
    if n_ramp:
        print(f"({n_ramp} ramp rows not shown; use --csv or --json)")
    _print_summary(summary, sys.stdout, um=um)
    return 0


def _with_suffix(path: str, suffix: str, option: str) -> str:
    from rotorlab.errors import RotorlabError

    if not str(path).lower().endswith(suffix):
        raise RotorlabError(f"{option} expects a {suffix} file name", path=path, key=option)
    return path


def _campaign(args: argparse.Namespace, paths, opt) -> int:
    """Track every recording of a campaign; print (and write) the summary table."""
    import pandas as pd

    from rotorlab.errors import RotorlabError
    from rotorlab.parallel import get_executor
    from rotorlab.signal.campaign import track_many, write_table

    for name in ("csv", "json", "parquet"):
        if getattr(args, name):
            raise RotorlabError(
                f"--{name} writes one recording's track; for a campaign use --summary and --tracks",
                key=f"--{name}",
            )
    if args.recover:
        raise RotorlabError("--recover applies to one recording at a time", key="--recover")
    import dataclasses

    opt = dataclasses.replace(
        opt,
        orders=tuple(args.orders),
        slow_roll_rpm=args.slow_roll,
        probes=None if not args.probes else tuple(s.strip() for s in args.probes.split(",")),
    )
    for name, path in (("--summary", args.summary), ("--tracks", args.tracks)):
        if path and not str(path).lower().endswith((".csv", ".parquet")):
            raise RotorlabError(f"{name} expects a .csv or .parquet file name", path=path, key=name)
    if args.jobs < 1:
        raise RotorlabError(f"--jobs {args.jobs}: expected 1 or more", key="--jobs")
    print(f"campaign: {len(paths)} recordings", file=sys.stderr)
    with get_executor(workers=args.jobs, dask_scheduler=args.scheduler) as ex:
        res = track_many(paths, options=opt, format=args.format, mapping=args.mapping, executor=ex)
    table = res.summary_table()
    if args.summary:
        write_table(table, args.summary)
        print(f"wrote {len(table)} summary rows to {args.summary}")
    if args.tracks:
        tracks = res.to_dataframe()
        write_table(tracks, args.tracks)
        print(f"wrote {len(tracks)} order-track rows to {args.tracks}")
    show = table.drop(columns=["sha256", "error"]).assign(
        recording=[str(p).rsplit("/", 1)[-1] for p in table.recording]
    )
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(show.to_string(index=False))
    for item in res.items:
        if not item.ok:
            print(f"error: {item.recording}: {item.error}", file=sys.stderr)
    n_bad = sum(not i.ok for i in res.items)
    print(f"{len(res.items) - n_bad} of {len(res.items)} recordings tracked ({res.executor})")
    return 1 if n_bad else 0


def _units_note(um: bool) -> str:
    if not um:
        return "; lengths in m (amplitudes 0-peak, order 0: mean)"
    return (
        "; *_um_pp columns in um peak-to-peak (order 0: um mean), nonsync_rms_um in um rms"
        "; *_m columns in m 0-peak"
    )


def _length_columns(df, um: bool):
    """With ``--units um-pp``: every length column also in um (pk-pk; rms for nonsync).

    The SI ``*_m`` columns stay in CSV/JSON (the order-track schema); the text table
    shows one unit system.
    """
    if not um:
        return df
    import numpy as np

    pp = np.where(df["order"].to_numpy() == 0, 1e6, 2e6)  # order 0 is a mean, not an amplitude
    at = df.columns.get_loc("amplitude_std_m") + 1
    df.insert(at, "amplitude_std_um_pp", df["amplitude_std_m"].to_numpy(float) * pp)
    at = df.columns.get_loc("nonsync_rms_m") + 1
    df.insert(at, "nonsync_rms_um", df["nonsync_rms_m"].to_numpy(float) * 1e6)
    return df


def _finite(obj):
    """Replace NaN/inf floats by None (strict JSON)."""
    import math

    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _print_summary(s: dict, out, *, um: bool = False) -> None:
    from rotorlab.cli._common import range_decimals

    print(
        f"speed source: {s['speed_source']}; dwells {s['n_dwells']}, ramps {s['n_ramps']}", file=out
    )
    rep = s["pulse_repair"]
    if rep:
        print(
            f"keyphasor: {rep['n_doubles_removed']} doubled removed, {rep['n_missed_inserted']} "
            f"missed inserted, {rep['n_outliers_removed']} outliers, {rep['n_gaps']} gaps; "
            f"jitter {rep['jitter_rms_s'] * 1e6:.2f} us rms",
            file=out,
        )
    rng = s["unstable_ranges_rpm"]
    print(
        "unstable ranges: "
        + (
            ", ".join(
                f"{a:.{max(1, range_decimals(a, b) - 1)}f}-{b:.{max(1, range_decimals(a, b) - 1)}f} rpm"
                for a, b in rng
            )
            if rng
            else "none"
        ),
        file=out,
    )
    res = s["resonances"]
    print(
        "resonance speeds (1X peaks): "
        + (
            ", ".join(
                f"{r['speed_rpm']:.1f} rpm at {r['probe']} ("
                + (
                    f"{r['amplitude_m'] * 2e6:.3g} um pk-pk, "
                    if um
                    else f"{r['amplitude_m']:.3g} m 0-pk, "
                )
                + f"phase change {r['phase_change_deg']:.0f} deg)"
                for r in res
            )
            if res
            else "none"
        ),
        file=out,
    )
    for n in s["notes"]:
        print(f"note: {n}", file=out)
