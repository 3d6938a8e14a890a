"""Model-updating speed: evaluations per second vs one plain prediction in the same run.

Case: the thesis' anisotropic-bearing test log (analysis/testlogs/thesis_aniso.toml) and the
exact chapter-4 Laval model (analysis/models/laval2dof_aniso.toml, Hill). A plain
prediction is what ``correlate`` does once (stability, gravity and unbalance basis
responses, solver-refined peaks); an updating evaluation solves only what the residuals
need (here: stability and the gravity response, the test log observes 2X only) and
results are cached per parameter vector. Prints both times and their ratio.

Usage: python benchmarks/bench_update.py [--quick]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--quick",
        action="store_true",
        help="max_nfev 8 instead of 40 (Jacobian evaluations come on top)",
    )
    args = ap.parse_args()
    from rotorlab.correlate import load_test_log, predict
    from rotorlab.correlate.update import update_model

    model = ROOT / "analysis" / "models" / "laval2dof_aniso.toml"
    log = load_test_log(ROOT / "analysis" / "testlogs" / "thesis_aniso.toml")
    t0 = time.perf_counter()
    p = predict(model, like=log, stiffness="exact", campbell=False)
    t_plain = time.perf_counter() - t0
    n = 8 if args.quick else 40
    t0 = time.perf_counter()
    u = update_model(
        model,
        "bearings.k_y_N_per_m,shaft.I_zeta_m4",
        test_log=log,
        stiffness="exact",
        max_nfev=n,
    )
    t_upd = time.perf_counter() - t0
    per = t_upd / u.n_evaluations
    print(f"plain prediction: {t_plain:.2f} s ({p.info['n_solves']} solves)")
    print(
        f"updating: {u.n_evaluations} evaluations in {t_upd:.2f} s = {1 / per:.2f} evaluations/s "
        f"({per:.2f} s each)"
    )
    print(f"ratio evaluation / plain prediction: {per / t_plain:.2f}")
    print(
        f"edge RMS {u.before['edge_rms_error_rpm']:.2f} -> {u.after['edge_rms_error_rpm']:.2f} rpm "
        f"(k_y, I_zeta free; converged={u.converged})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
