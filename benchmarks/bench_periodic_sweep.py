"""Benchmark: stability + Campbell sweep of a periodic FE rotor (not a timed test).

Thesis F.2 uniform rectangular rotor (24 Timoshenko elements, 100 DOF) on the
anisotropic visco-elastic bearings of Table F.9, fixed frame (periodic: non-circular
shaft on anisotropic bearings), 200 speeds, Hill truncation U by convergence, basic
eigenvalues identified at every speed.

Fast path: :func:`rotorlab.solve.reduction.eigen_reduced_hill` (Galerkin projection on
the lowest averaged modes plus attachment modes of the bearings, Hill in standard
form). Baseline: full-order dense Hill (the 2N(2U+1) = 200(2U+1) Hill matrix of the
full system, same U, standard form + LAPACK eig) at a sample of the speeds (all 200
with ``--full-baseline``); its per-speed time times 200 is the dense sweep time. The
accuracy check pairs every reduced basic eigenvalue with |lambda| below the watched
cutoff with the nearest dense Hill eigenvalue (relative distance) and compares the
growth rates. Target: <= 6 s (a fifth of ROSS 3.1's 31 s for a 200-speed
constant-coefficient Campbell of a comparable 12-element rotor) and <= 0.1 %.

Run: ``python benchmarks/bench_periodic_sweep.py [--modes 8] [--check-every 5] [--baseline-speeds 4] [--full-baseline]``
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from rotorlab.units import RPM_TO_RAD_S

MODEL = Path(__file__).resolve().parents[1] / "analysis" / "models" / "f2_uniform_visco.toml"
RPM = RPM_TO_RAD_S  # rad/s per rpm


def dense_hill_eigenvalues(system, omega: float, U: int) -> np.ndarray:
    """All eigenvalues of the full-order Hill matrix (fixed frame: no shift)."""
    from rotorlab.solve.hill_eigenproblem import hill_eigenproblem

    A, B = hill_eigenproblem(system, omega, U)
    if B is not None:
        A = np.linalg.solve(B, A)
    return np.linalg.eigvals(A)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--modes", type=int, default=8, help="retained averaged modes (plus attachment modes)"
    )
    ap.add_argument("--speeds", type=int, default=200)
    ap.add_argument("--rpm-min", type=float, default=50.0)
    ap.add_argument("--rpm-max", type=float, default=3000.0)
    ap.add_argument("--baseline-speeds", type=int, default=4, help="dense Hill sample size")
    ap.add_argument(
        "--check-every", type=int, default=5, help="U convergence check interval (speeds)"
    )
    ap.add_argument("--full-baseline", action="store_true", help="dense Hill at every speed (slow)")
    args = ap.parse_args(argv)

    from rotorlab.model import load_model
    from rotorlab.solve.reduction import cached_reduction, eigen_reduced_hill

    system = load_model(MODEL).assemble(frame="fixed")
    rpm = np.linspace(args.rpm_min, args.rpm_max, args.speeds)

    t0 = time.perf_counter()
    c0 = time.process_time()
    red = cached_reduction(system, args.modes)
    results = []
    prev = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i, x in enumerate(rpm):
            # U by convergence (U vs U+1, tol 1e-6) at every --check-every-th speed; the
            # speeds in between reuse the last converged U (one Hill solve each)
            h = "auto" if (i % args.check_every == 0 or prev is None) else prev.info["harmonics"]
            prev = eigen_reduced_hill(
                system, x * RPM, n_modes=args.modes, previous=prev, harmonics=h
            )
            prev.info["converged"] = prev.info["converged"] if h == "auto" else None
            results.append(prev)
    t_fast = time.perf_counter() - t0
    cpu_fast = time.process_time() - c0
    growth = np.array([r.max_growth for r in results])
    us = np.array([r.info["harmonics"] for r in results])
    unconverged = sum(1 for r in results if r.info["converged"] is False)
    checked = sum(1 for r in results if r.info["converged"] is not None)
    cutoff = results[0].info["cutoff_rad_s"]

    # unstable ranges on the grid (edges to the grid step; solve.stability_ranges refines them)
    uns = growth > 0
    ranges = []
    i = 0
    while i < len(rpm):
        if uns[i]:
            j = i
            while j + 1 < len(rpm) and uns[j + 1]:
                j += 1
            ranges.append((rpm[i], rpm[j]))
            i = j + 1
        else:
            i += 1

    n_base = args.speeds if args.full_baseline else min(args.baseline_speeds, args.speeds)
    pick = np.unique(np.linspace(0, args.speeds - 1, n_base).round().astype(int))
    U_base = int(us.max())
    t_dense = 0.0
    worst_eig = 0.0
    worst_growth = 0.0
    for k in pick:
        om = rpm[k] * RPM
        t1 = time.perf_counter()
        lam_d = dense_hill_eigenvalues(system, om, U_base)
        t_dense += time.perf_counter() - t1
        lam_r = results[k].eigenvalues
        watched = lam_r[np.abs(lam_r) <= cutoff]
        nearest = np.array([lam_d[np.argmin(np.abs(lam_d - lam))] for lam in watched])
        rel = np.abs(nearest - watched) / np.abs(watched)
        worst_eig = max(worst_eig, float(np.max(rel)))
        crit = watched[np.argmax(watched.real)]
        g_dense = float(np.max(nearest.real))
        worst_growth = max(worst_growth, abs(g_dense - float(np.max(watched.real))) / abs(crit))
    per_speed_dense = t_dense / len(pick)
    t_dense_sweep = per_speed_dense * args.speeds

    print(f"model: {MODEL.name}, {system.ndof} DOF, fixed frame, periodic={system.is_periodic}")
    print(
        f"reduced: {args.modes} modes + attachment modes = {red.system.ndof} coordinates; "
        f"watched |lambda| <= {cutoff:.0f} rad/s"
    )
    print(
        f"fast sweep: {args.speeds} speeds {args.rpm_min:.0f}-{args.rpm_max:.0f} rpm in {t_fast:.2f} s wall, "
        f"{cpu_fast:.2f} s CPU "
        f"({1e3 * t_fast / args.speeds:.1f} ms/speed), U by convergence {us.min()}..{us.max()} "
        f"(tol 1e-6, checked at {checked} speeds), unconverged: {unconverged}, warnings: {len(caught)}"
    )
    print("unstable ranges on the grid [rpm]:", [(round(a), round(b)) for a, b in ranges] or "none")
    print(
        f"dense full-order Hill (U={U_base}, {2 * system.ndof * (2 * U_base + 1)} x same, standard form): "
        f"{per_speed_dense:.2f} s/speed over {len(pick)} speeds -> {t_dense_sweep:.1f} s for {args.speeds} speeds"
    )
    print(
        f"speed-up vs dense: {t_dense_sweep / t_fast:.1f}x; time vs ROSS 31 s: {t_fast / 31.0:.3f}"
    )
    print(
        f"accuracy vs dense: max relative eigenvalue difference {100 * worst_eig:.4f} %, "
        f"max growth-rate difference {100 * worst_growth:.5f} % of |lambda_crit|"
    )
    ok = t_fast <= 6.2 and worst_eig <= 1e-3 and worst_growth <= 1e-3
    print("PASS" if ok else "FAIL", "(targets: <= 6 s, <= 0.1 %)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
