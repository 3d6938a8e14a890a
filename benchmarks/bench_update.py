"""Model-updating speed: the local Jacobian vs finite differences of full evaluations.

Case: the thesis' anisotropic-bearing test log (analysis/testlogs/thesis_aniso.toml) and the
exact chapter-4 Laval model (analysis/models/laval2dof_aniso.toml, Hill), k_y and I_zeta
free. Both paths run in the same process, alternately (``--repeats``), from the same start (CPU time of this process: BLAS is pinned to one thread, and on a shared
machine wall time follows the other users' load):

* **old** (``jacobian="full"``): every Jacobian column is a full evaluation (stability on
  the dense grid, every response, every refinement), forward differences;
* **new** (``jacobian="local"``, the default for test logs): the residual vector is still a
  full evaluation, each Jacobian column re-locates only the paired resonances and range
  edges in a 1 rpm window of the perturbed model (:mod:`rotorlab.correlate.sensitivity`).

An *evaluation* is one parameter vector's residuals: a full evaluation, or one Jacobian
column (local or full). Printed per path: CPU (and wall) time of the whole update, evaluations and
evaluations per second, the fitted parameters and edge RMS; then the ratios new / old and
the parameter differences in units of their standard errors. Also the time of one plain
prediction (what ``correlate`` does once) for scale.

``--case rigid``: the rigid-bearing log and the linearized Laval model (constant
coefficients), I_eta and I_zeta free.

Usage: python benchmarks/bench_update.py [--quick] [--repeats N] [--case aniso|rigid]
(--quick: max_nfev 8 instead of 40)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: case -> (model, test log, Laval stiffness, free parameters)
CASES = {
    "aniso": ("laval2dof_aniso", "thesis_aniso", "exact", "bearings.k_y_N_per_m,shaft.I_zeta_m4"),
    "rigid": ("laval2dof_rigid", "thesis_rigid", "linearized", "shaft.I_eta_m4,shaft.I_zeta_m4"),
}


def _run(model, log, jacobian: str, max_nfev: int, stiffness: str, keys: str):
    from rotorlab.correlate.update import update_model

    t0, c0 = time.perf_counter(), time.process_time()
    u = update_model(
        model, keys, test_log=log, stiffness=stiffness, max_nfev=max_nfev, jacobian=jacobian
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    info = u.jacobian_info
    n_local = info.get("n_local_columns", 0)
    return u, cpu, u.n_evaluations + n_local, wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="max_nfev 8 instead of 40")
    ap.add_argument("--repeats", type=int, default=1, help="alternating runs of each path")
    ap.add_argument(
        "--case",
        choices=sorted(CASES),
        default="aniso",
        help="aniso (default; Hill, exact stiffness) or rigid (constant coefficients, "
        "I_eta and I_zeta free)",
    )
    args = ap.parse_args(argv)
    from rotorlab.correlate import load_test_log, predict

    name, logname, stiffness, keys = CASES[args.case]
    model = ROOT / "analysis" / "models" / f"{name}.toml"
    log = load_test_log(ROOT / "analysis" / "testlogs" / f"{logname}.toml")
    print(f"{model.name} vs {logname}.toml, stiffness {stiffness}, free: {keys}")
    t0 = time.perf_counter()
    p = predict(model, like=log, stiffness=stiffness, campbell=False)
    t_plain = time.perf_counter() - t0
    n = 8 if args.quick else 40
    runs: dict[str, list] = {"full": [], "local": []}
    for _ in range(args.repeats):
        for jac in ("full", "local"):
            runs[jac].append(_run(model, log, jac, n, stiffness, keys))
    print(f"plain prediction: {t_plain:.2f} s ({p.info['n_solves']} response solves)")
    best = {}
    for jac, label in (("full", "old (full FD Jacobian)"), ("local", "new (local Jacobian) ")):
        u, dt, n_ev, wall = min(runs[jac], key=lambda r: r[1])
        best[jac] = (u, dt, n_ev)
        extra = ""
        if u.jacobian_info:
            i = u.jacobian_info
            extra = (
                f"; {i['n_local_columns']} local columns ({i['n_local_solves']} single-speed "
                f"solves), {i['n_fallback_columns']} fell back to full"
            )
        print(
            f"{label}: {dt:6.2f} s CPU ({wall:.2f} s wall), {u.n_evaluations} full "
            f"evaluations{extra}; "
            f"{n_ev / dt:.2f} evaluations/s; converged={u.converged}; edge RMS "
            f"{u.before['edge_rms_error_rpm']:.2f} -> {u.after['edge_rms_error_rpm']:.2f} rpm"
        )
        print(
            "    "
            + ", ".join(f"{q.key} = {q.final:.6g} +- {q.std:.3g} {q.unit}" for q in u.parameters)
        )
    (uo, to, no), (un, tn, nn) = best["full"], best["local"]
    print(f"ratio evaluations/s new / old: {(nn / tn) / (no / to):.2f}")
    print(f"ratio update CPU time old / new: {to / tn:.2f}")
    for a, b in zip(uo.parameters, un.parameters, strict=True):
        s = max(a.std, b.std)
        print(
            f"  {a.key}: new - old = {b.final - a.final:+.4g} {a.unit} "
            f"({(b.final - a.final) / s:+.3f} standard errors)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
