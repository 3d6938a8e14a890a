"""Wall time of the README's correlation, split into ingest, tracking, prediction,
updating and report, each as a ratio to the ingest time measured in the same run.

The README command is

    rotorlab correlate --recording recordings/thesis_rig_aniso.mcap \
        --model analysis/models/laval2dof_aniso.toml --report report

Stages (public API, libraries imported before timing):

* ``ingest``: open the recording and stream every probe sample and the keyphasor once
  (``read_recording`` + ``Recording.iter_blocks``) - the baseline;
* ``tracking``, ``prediction``, ``correlation``: one
  ``rotorlab.correlate.correlate(model=..., recording=...)`` call, split at the stage
  changes its ``progress(stage, fraction)`` callback reports ("reading input" and
  "tracking" -> tracking, "prediction: ..." -> prediction, "unbalance fit" up to "done"
  -> correlation: unbalance fit, pairing, metrics, rules);
* ``updating``: the "model updating" stage of ``correlate(..., update=KEYS)``, KEYS = the
  bearing stiffness and the two shaft second moments (``--quick``: the stiffness only);
* ``report``: ``rotorlab.report.write_report`` (figures, HTML, metrics.json);
* ``cli``: the README command itself in a fresh interpreter (imports included): what a
  user waits for after installation; the README promises under 60 s.

Usage: python benchmarks/bench_correlate.py [--quick]
  --quick: every stage once, updating one key (full: best of 3, updating once).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RECORDING = ROOT / "recordings" / "thesis_rig_aniso.mcap"
MODEL = ROOT / "analysis" / "models" / "laval2dof_aniso.toml"
UPDATE_KEYS = ["bearings.k_y_N_per_m", "shaft.I_eta_m4", "shaft.I_zeta_m4"]


def _best(fn, repeats: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="each stage once (full: best of 3)")
    args = ap.parse_args(argv)
    repeats = 1 if args.quick else 3

    import matplotlib.backends.backend_agg  # noqa: F401  (imports are not stage time)
    import numpy as np  # noqa: F401
    import scipy.linalg  # noqa: F401
    import scipy.optimize  # noqa: F401

    from rotorlab.correlate.core import correlate
    from rotorlab.io import read_recording
    from rotorlab.report import write_report

    def ingest():
        n = 0
        with read_recording(RECORDING) as rec:
            for blk in rec.iter_blocks(block_s=10.0):
                n += sum(v.size for v in blk.samples.values())
            pulses = rec.tacho_times_ns()
            n += 0 if pulses is None else pulses.size
        return n

    def staged(**kw):
        """correlate(**kw) with the wall time spent in each progress stage."""
        marks: list[tuple[str, float]] = []

        def progress(stage, fraction=None):
            if not marks or marks[-1][0] != stage:
                marks.append((stage, time.perf_counter()))

        t0 = time.perf_counter()
        res = correlate(model=MODEL, recording=RECORDING, progress=progress, **kw)
        marks.append(("end", time.perf_counter()))
        spent = {"tracking": 0.0, "prediction": 0.0, "correlation": 0.0, "updating": 0.0}
        for (stage, ta), (_, tb) in zip(marks, marks[1:], strict=False):
            if stage in ("reading input", "tracking"):
                spent["tracking"] += tb - ta
            elif stage.startswith("prediction"):
                spent["prediction"] += tb - ta
            elif stage == "model updating":
                spent["updating"] += tb - ta
            else:
                spent["correlation"] += tb - ta
        spent["tracking"] += marks[0][1] - t0 if marks else 0.0
        return spent, res

    t = {}
    t["ingest"], n_samples = _best(ingest, repeats)
    runs = [staged() for _ in range(repeats)]
    for k in ("tracking", "prediction", "correlation"):
        t[k] = min(r[0][k] for r in runs)
    result = runs[0][1]
    keys = UPDATE_KEYS[:1] if args.quick else UPDATE_KEYS
    spent_u, result_u = staged(update=keys)
    t["updating"] = spent_u["updating"]
    with tempfile.TemporaryDirectory() as tmp:
        t["report"], _ = _best(lambda: write_report(result, Path(tmp) / "report"), repeats)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "rotorlab",
                "correlate",
                "--recording",
                str(RECORDING),
                "--model",
                str(MODEL),
                "--report",
                str(Path(tmp) / "cli"),
                "--quiet",
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        t["cli"] = time.perf_counter() - t0
    if proc.returncode != 0:
        print(proc.stderr, file=sys.stderr)
        return 1
    base = t["ingest"]
    print(f"recording {RECORDING.name}: {n_samples} samples + pulses; model {MODEL.name}")
    print(f"{'stage':<12} {'wall [s]':>9} {'/ ingest':>9}")
    for k in ("ingest", "tracking", "prediction", "correlation", "updating", "report", "cli"):
        print(f"{k:<12} {t[k]:9.3f} {t[k] / base:9.1f}")
    print(
        f"README command (fresh interpreter, imports included): {t['cli']:.1f} s "
        f"({'within' if t['cli'] < 60 else 'OVER'} the README's 60 s)"
    )
    if result_u.update is not None:
        u = result_u.update
        print(
            f"updating {', '.join(keys)}: {u.n_evaluations} evaluations, "
            f"{'converged' if u.converged else 'not converged'}; "
            + ", ".join(
                f"{k} {u.before[k]:.4g} -> {u.after.get(k, float('nan')):.4g}" for k in u.before
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
