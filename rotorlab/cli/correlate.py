"""``rotorlab correlate``: measured (recording or test log) vs model, verdict and HTML report."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def _rpm_pair(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--operating-range {text!r}: expected LO:HI in rpm, e.g. 1100:1300"
        ) from None
    if not 0 <= lo < hi:
        raise argparse.ArgumentTypeError(
            f"--operating-range {text!r}: need 0 <= LO < HI (rpm), got LO={lo:g}, HI={hi:g}"
        )
    return lo, hi


def _positive_rpm(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--slow-roll {text!r}: expected a speed in rpm") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"--slow-roll {text!r}: the speed must be > 0 rpm")
    return v


def _keys(text: str) -> list[str]:
    keys = [k.strip() for k in text.split(",") if k.strip()]
    if not keys:
        raise argparse.ArgumentTypeError(
            f"--update {text!r}: expected a comma list of model key paths, e.g. "
            "bearings.k_y_N_per_m,damping.external_N_s_per_m"
        )
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise argparse.ArgumentTypeError(f"--update {text!r}: key(s) given twice: {', '.join(dup)}")
    return keys


def register(subparsers) -> None:
    """Add the ``correlate`` subcommand."""
    p = subparsers.add_parser(
        "correlate",
        help="correlate a recording or test log with a rotor model; HTML report + metrics.json",
        description=(
            "Measured vs predicted: order-tracks the recording (or reads the test log of "
            "observed features), predicts the model's order tracks, resonances and unstable "
            "ranges on the measured speeds, pairs resonances and ranges, fits the unbalance "
            "and a speed scale, checks API 613/684-style rules, optionally updates model "
            "parameters, and writes DIR/report.html, DIR/metrics.json and the figures. "
            "Speeds in rpm; the report shows amplitudes in um pk-pk and phase lags in deg. "
            "Several recordings or a campaign folder: one report per recording in "
            "DIR/<name>/ and one summary row per recording (--summary, default "
            "DIR/summary.csv); exit code 1 if a recording failed."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--recording",
        metavar="PATH",
        nargs="+",
        action="extend",
        help="recording (.mcap, .mat, folder of .mat dwells); several recordings (repeat the "
        "option or list them) or a campaign folder correlate a campaign: DIR/<name>/ per "
        "recording and one summary row per recording",
    )
    src.add_argument(
        "--test-log",
        metavar="FILE",
        help="TOML test log of observed resonances and unstable ranges (docs/test-log-format.md)",
    )
    p.add_argument("--map", dest="mapping", metavar="F", help="TOML mapping of a foreign layout")
    p.add_argument("--model", required=True, metavar="MODEL", help="rotor model file (.toml)")
    p.add_argument("--report", required=True, metavar="DIR", help="report folder (created)")
    p.add_argument(
        "--update",
        type=_keys,
        metavar="KEYS",
        help="comma list of model key paths to fit, e.g. bearings.k_y_N_per_m,damping.external_N_s_per_m",
    )
    p.add_argument(
        "--operating-range",
        type=_rpm_pair,
        metavar="LO:HI",
        help="operating speed range [rpm] for the API 684 separation margins",
    )
    p.add_argument(
        "--slow-roll",
        type=_positive_rpm,
        metavar="RPM",
        help="subtract the measured order vectors at this slow-roll speed (runout)",
    )
    p.add_argument(
        "--rrd",
        metavar="FILE.rrd",
        help="also write a Rerun recording of measured vs predicted (open with `rerun FILE.rrd`)",
    )
    camp = p.add_argument_group("campaigns (several recordings or a campaign folder)")
    camp.add_argument(
        "--summary",
        metavar="FILE",
        help="write the one-row-per-recording summary as .csv or .parquet (atomically; "
        "default DIR/summary.csv)",
    )
    camp.add_argument(
        "--jobs", type=int, default=1, metavar="N", help="worker processes (default 1: serial)"
    )
    camp.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler (tcp://host:8786; needs the dask extra; the "
        "workers write the reports, so DIR must be a path they can write)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress output on stderr")
    p.set_defaults(func=run)


class _Progress:
    """Progress on stderr (tqdm), off with --quiet or when stderr is not a terminal.

    Callable as ``progress(stage)``, ``progress(stage, fraction)`` (0..1, the
    correlation engine's form) or ``progress(stage, done, total)``.
    """

    def __init__(self, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=None, file=sys.stderr, leave=False, bar_format="{desc} [{elapsed}]"
            )

    def __call__(self, message: str = "", done: float | None = None, total=None, **_kw) -> None:
        if self.bar is None:
            return
        text = str(message)
        if done is not None and total:
            text += f" ({done:g}/{total:g})"
        elif done is not None and 0.0 <= float(done) <= 1.0:
            text += f" {float(done):.0%}"
        self.bar.set_description_str(f"correlate: {text}")
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _check_inputs(args: argparse.Namespace) -> None:
    from rotorlab.errors import RotorlabError

    if args.mapping and not args.recording:
        raise RotorlabError("--map applies to --recording only", key="--map", path=args.mapping)
    if args.slow_roll is not None and not args.recording:
        raise RotorlabError(
            "--slow-roll needs a --recording (a test log has no order vectors)", key="--slow-roll"
        )
    for flag, path in (
        *(("--recording", r) for r in args.recording or ()),
        ("--test-log", args.test_log),
        ("--model", args.model),
        ("--map", args.mapping),
    ):
        if path is not None and not Path(path).exists():
            raise RotorlabError("no such file or folder", path=path, key=flag)
    for flag, path in (("--test-log", args.test_log), ("--model", args.model)):
        if path is not None and Path(path).is_dir():
            raise RotorlabError("is a folder, expected a TOML file", path=path, key=flag)
    rep = Path(args.report)
    if not rep.absolute().parent.is_dir():
        raise RotorlabError(
            f"parent folder {rep.absolute().parent} does not exist (only the report folder "
            "itself is created)",
            path=rep,
            key="--report",
        )
    if rep.exists() and not rep.is_dir():
        raise RotorlabError("exists and is not a folder", path=rep, key="--report")
    if args.rrd is not None:
        rrd = Path(args.rrd)
        if rrd.suffix != ".rrd":
            raise RotorlabError("expected a file name ending in .rrd", path=rrd, key="--rrd")
        if not rrd.absolute().parent.is_dir():
            raise RotorlabError(
                f"parent folder {rrd.absolute().parent} does not exist", path=rrd, key="--rrd"
            )


def _rerun_view():
    """``rotorlab.viz.rerun_view`` or a clear error when this build has no Rerun view."""
    from rotorlab.errors import RotorlabError

    try:
        from rotorlab.viz import rerun_view
    except ImportError as exc:
        raise RotorlabError(
            f"the Rerun view (rotorlab.viz.rerun_view) is not available: {exc}", key="--rrd"
        ) from None
    return rerun_view


def _campaign_paths(args: argparse.Namespace) -> list[Path] | None:
    """The campaign's recordings, or ``None`` for one recording (the single report)."""
    from rotorlab.errors import RotorlabError
    from rotorlab.signal.campaign import expand_recordings

    if not args.recording:
        paths = None
    else:
        try:
            found = expand_recordings(args.recording)
        except ValueError as exc:
            raise RotorlabError(str(exc), key="--recording") from None
        single = len(args.recording) == 1 and [str(p) for p in found] == [args.recording[0]]
        paths = None if single else found
    if paths is None and (args.summary or args.jobs != 1 or args.scheduler):
        raise RotorlabError(
            "--summary, --jobs and --scheduler apply to campaigns: give several recordings "
            "or a campaign folder with --recording",
            key="--summary" if args.summary else "--jobs" if args.jobs != 1 else "--scheduler",
        )
    if paths is not None:
        if args.rrd:
            raise RotorlabError(
                "--rrd writes one recording's Rerun view; correlate that recording alone",
                key="--rrd",
            )
        if args.jobs < 1:
            raise RotorlabError(f"--jobs {args.jobs}: expected 1 or more", key="--jobs")
        if args.summary:
            from rotorlab.cli._common import check_output_path

            if not str(args.summary).lower().endswith((".csv", ".parquet")):
                raise RotorlabError(
                    "expected a .csv or .parquet file name", path=args.summary, key="--summary"
                )
            check_output_path(args.summary, "--summary")
    return paths


def run(args: argparse.Namespace) -> int:
    """Correlate, write the report, print the verdict; returns 0 (2 on bad input; 1 when a
    recording of a campaign failed)."""
    _check_inputs(args)
    paths = _campaign_paths(args)
    if paths is not None:
        return _run_campaign(args, paths)
    if args.recording:
        args.recording = args.recording[0]
    rerun_view = _rerun_view() if args.rrd else None
    progress = _Progress(enabled=not args.quiet and sys.stderr.isatty())
    try:
        return _run(args, progress, rerun_view)
    except KeyboardInterrupt:
        progress.close()
        print("rotorlab correlate: interrupted; no report written", file=sys.stderr)
        return 130
    except Exception as exc:
        from rotorlab.errors import RotorlabError

        progress.close()
        if isinstance(exc, RotorlabError | OSError | ValueError) or os.environ.get(
            "ROTORLAB_DEBUG"
        ):
            raise
        print(
            f"rotorlab correlate: internal error: {type(exc).__name__}: {exc} "
            "(set ROTORLAB_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1
    finally:
        progress.close()


def _run(args, progress, rerun_view) -> int:
    from rotorlab.correlate import correlate
    from rotorlab.report import write_report
    from rotorlab.report.tables import verdict_lines

    result = correlate(
        model=args.model,
        recording=args.recording,
        test_log=args.test_log,
        mapping=args.mapping,
        slow_roll_rpm=args.slow_roll,
        operating_range_rpm=args.operating_range,
        update=args.update,
        progress=progress,
    )
    rrd = None
    if rerun_view is not None:
        progress("Rerun recording")
        rrd = Path(args.rrd)
        rerun_view(
            correlation=result,
            recording=args.recording,
            test_log=args.test_log,
            model=args.model,
            mapping=args.mapping,
            save=rrd,
            progress=progress.bar is not None,
        )
    progress("report")
    path = write_report(result, args.report, rrd=rrd, progress=progress)
    progress.close()
    for line in verdict_lines(result):
        print(line)
    for w in result.warnings:
        print(f"warning: {w}")
    print(f"report: {path}")
    print(f"metrics: {path.with_name('metrics.json')}")
    if result.update is not None and (result.update.updated_model_toml or "").strip():
        print(f"updated model: {path.with_name('updated_model.toml')}")
    if rrd is not None:
        print(f"rerun: {rrd}")
    return 0


def _run_campaign(args: argparse.Namespace, paths: list[Path]) -> int:
    """Correlate every recording; reports in DIR/<name>/, the summary table printed and
    written; 1 if any recording failed."""
    import pandas as pd

    from rotorlab.correlate.campaign import correlate_many
    from rotorlab.parallel import get_executor

    print(f"campaign: {len(paths)} recordings", file=sys.stderr)
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(paths), file=sys.stderr, leave=False, desc="correlate", unit="rec")
    try:
        with get_executor(workers=args.jobs, dask_scheduler=args.scheduler) as ex:
            res = correlate_many(
                paths,
                model=args.model,
                report_dir=args.report,
                executor=ex,
                progress=None if bar is None else bar.update,
                mapping=args.mapping,
                slow_roll_rpm=args.slow_roll,
                operating_range_rpm=args.operating_range,
                update=args.update,
            )
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        print(
            "rotorlab correlate: interrupted; the reports written so far are complete, "
            "no summary written",
            file=sys.stderr,
        )
        return 130
    finally:
        if bar is not None:
            bar.close()
    table = res.to_dataframe()
    summary = Path(args.summary) if args.summary else Path(args.report) / "summary.csv"
    res.write_summary(summary)
    cols = [
        "recording",
        "status",
        "measured_unstable_ranges_rpm",
        "predicted_unstable_ranges_rpm",
        "resonance_rms_error_rpm",
        "edge_rms_error_rpm",
        "log_amplitude_rms_1x",
        "frac_1x",
        "rules_failed",
    ]
    show = table[cols].assign(recording=[Path(p).name for p in table.recording])
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(show.to_string(index=False, float_format=lambda v: f"{v:.4g}", na_rep="-"))
    for item in res.items:
        if not item.ok:
            where = "" if item.recording in item.error else f"{item.recording}: "
            print(f"error: {where}{item.error}", file=sys.stderr)
    n_bad = res.n_failed
    print(f"wrote {len(table)} summary rows to {summary}")
    print(f"reports: {Path(args.report) / '<recording>'}/report.html")
    print(f"{len(paths) - n_bad} of {len(paths)} recordings correlated ({res.executor})")
    return 1 if n_bad else 0
