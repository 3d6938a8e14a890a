"""Benchmark: the default (reduced, refined on the full model) periodic FE sweep vs the full path.

F.1 rotor (analysis/models/laval_aniso.toml: 6 elements, non-circular shaft, anisotropic
bearings, 28 DOF, fixed frame), 200 speeds 0-1500 rpm: ``stability`` and ``campbell``
through the public API, default (reduced sweep) against ``full=True`` (dense full-order
Hill at every speed, today's path), in the same run. Printed: the time ratios, the range
edges of both and of an accurate full-order bisection (dense Hill with automatic U, to
1e-4 rpm: the full path's own edges carry its 0.05 rpm brentq tolerance), and the
largest relative frequency difference of the Campbell lines (every line point of the
full path below the reduced path's cutoff against the nearest reduced line point).

End to end through the CLI (subprocesses, one BLAS thread as the CLI pins): the README's
stability command and F.2 on the F.9 bearings (analysis/models/f2_uniform_visco.toml,
100 DOF) ``stability`` and ``campbell`` on 200 speeds; its full-path baseline is timed
on a few speeds and scaled to 200 (``--f2-full``: all 200, very slow).

Run: ``python benchmarks/bench_reduced_sweep.py [--quick] [--f2-full] [--no-cli]
[--only stability|campbell] [--repeat N]`` (``--repeat``: each full/reduced pair timed N
times, the ratios' min and median printed; the machine may be shared).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "analysis" / "models"
RPM = np.pi / 30.0


def _timed(fn):
    """Result, wall seconds and CPU seconds of ``fn()`` (CPU: less sensitive to the load of a
    shared machine; both are printed, the ratio is given for each)."""
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def _cli(args: list[str]) -> tuple[float, float, str]:
    """Wall and CPU seconds of ``python -m rotorlab ARGS`` (a fresh process)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "rotorlab", *args, "--quiet"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out


def accurate_edges(system, edges_rpm, *, half_width=0.3, tol=1e-4):
    """Full-order edges by bisection on the dense Hill growth rate around each edge [rpm]."""
    from rotorlab.solve.hill import eigen_hill

    def unstable(rpm):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return eigen_hill(system, rpm * RPM).max_growth > 1e-6

    out = []
    for x in edges_rpm:
        a, b = x - half_width, x + half_width
        ua, ub = unstable(a), unstable(b)
        if ua == ub:
            out.append(float("nan"))
            continue
        while b - a > tol:
            m = 0.5 * (a + b)
            if unstable(m) == ua:
                a = m
            else:
                b = m
        out.append(0.5 * (a + b))
    return np.array(out)


def line_difference(full, red, cutoff, rpm_min=0.0):
    """Largest relative distance of a full-path line point (defined, |lambda| < cutoff,
    speed >= rpm_min) to the nearest reduced line point at the same speed."""
    worst, where = 0.0, None
    for s in range(full.speeds_rad_s.size):
        if full.speeds_rpm[s] < rpm_min:
            continue
        f = full.eigenvalues[s]
        ok = np.isfinite(f) & (np.abs(f) < cutoff)
        if full.defined is not None:
            ok &= full.defined[s]
        r = red.eigenvalues[s][np.isfinite(red.eigenvalues[s])]
        for x in f[ok]:
            d = float(np.min(np.abs(r - x))) / abs(x) if r.size else np.inf
            if d > worst:
                worst, where = d, (float(full.speeds_rpm[s]), abs(x))
    return worst, where


def _edges(system, st_full, st_red) -> None:
    """Range edges of both paths against an accurate full-order bisection."""
    e_full = np.ravel(st_full.unstable_ranges_rpm)
    e_red = np.ravel(st_red.unstable_ranges_rpm)
    print("edges full path [rpm]:   ", np.round(e_full, 3).tolist())
    print("edges reduced path [rpm]:", np.round(e_red, 3).tolist())
    if e_full.size == e_red.size and e_full.size:
        acc = accurate_edges(system, e_red)
        print("edges bisection [rpm]:   ", np.round(acc, 4).tolist())
        print(
            f"max |reduced - full path| = {np.max(np.abs(e_red - e_full)):.4f} rpm "
            f"(full path's own tolerance 0.05 rpm); max |reduced - bisection| = "
            f"{np.nanmax(np.abs(e_red - acc)):.4f} rpm, |full path - bisection| = "
            f"{np.nanmax(np.abs(e_full - acc)):.4f} rpm (target 0.05 rpm)"
        )
    else:
        print("FAIL: different numbers of unstable ranges")


def _reported_vs_full(cb_full, cb_red, cutoff, rpm_max):
    """Largest relative distance of a reported reduced line point (speed < ``rpm_max``) to
    the nearest copy (modulo ``j 2 Omega`` and conjugation) of a full-path point at the same
    speed, and where it is."""
    from rotorlab.solve.reduced_truncation import class_distance

    worst, where = 0.0, None
    for s in range(cb_red.speeds_rad_s.size):
        if cb_red.speeds_rpm[s] >= rpm_max:
            continue
        r = cb_red.eigenvalues[s][np.isfinite(cb_red.eigenvalues[s])]
        f = cb_full.eigenvalues[s]
        f = f[np.isfinite(f) & (np.abs(f) < cutoff)]
        if not f.size:
            continue
        dist = class_distance(r[:, None], f[None, :], float(cb_full.speeds_rad_s[s])).min(axis=1)
        for x, dx in zip(r, dist, strict=True):
            d = float(dx) / abs(x)
            if d > worst:
                worst, where = d, (float(cb_red.speeds_rpm[s]), abs(x))
    return worst, where


def _lines(cb_full, cb_red) -> None:
    """Campbell lines of the reduced path against the full path's.

    At and above 300 rpm both paths are converged in U: every full-path point must have a
    reduced point within 1e-4. Below 300 rpm the full path is not converged for the modes
    above its harmonic window (benchmarks/bench_campbell_accuracy.py compares both with
    Floquet exponents), and the reduced path leaves out the values it cannot converge:
    there the printed figures are what the reduced path reports against the full path
    (bounded by the full path's own truncation error, up to ~2e-4), and how many full-path
    points have no reported counterpart."""
    cut = cb_red.info["reduction"]["cutoff_rad_s"]
    d, where = line_difference(cb_full, cb_red, cut, rpm_min=300.0)
    print(
        f"campbell lines >= 300 rpm: max relative frequency difference {d:.2e} "
        f"at {where} (speed rpm, |lambda| rad/s) (target 1e-4)"
    )
    d, where = _reported_vs_full(cb_full, cb_red, cut, 300.0)
    print(
        f"campbell lines < 300 rpm, each reported reduced value against the nearest copy of a "
        f"full-path value: max relative difference {d:.2e} at {where} (the full path itself is "
        "up to ~2e-4 off there: bench_campbell_accuracy.py has the Floquet reference)"
    )
    info = cb_red.info["reduction"]
    print(
        f"campbell values left out by the reduced path (truncation not converged by u_max): "
        f"{info['unreported_eigenvalues']} at {info['unreported_speeds']} speeds"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="40 speeds 600-950 rpm, no CLI runs")
    ap.add_argument("--f2-full", action="store_true", help="F.2 full-path baseline on all speeds")
    ap.add_argument("--no-cli", action="store_true", help="skip the CLI runs")
    ap.add_argument(
        "--repeat", type=int, default=1, help="time each full/reduced pair N times (min/median)"
    )
    ap.add_argument(
        "--only", choices=("stability", "campbell"), help="time only this sweep (no CLI runs)"
    )
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))  # this checkout's rotorlab, also when run as a script

    from rotorlab.model import load_model
    from rotorlab.solve import campbell, stability

    system = load_model(MODELS / "laval_aniso.toml").assemble()
    rpm = np.linspace(600, 950, 40) if args.quick else np.linspace(0, 1500, 200)
    w = rpm * RPM
    print(
        f"F.1 laval_aniso: {system.ndof} DOF, {system.frame} frame, {w.size} speeds "
        f"{rpm[0]:g}-{rpm[-1]:g} rpm"
    )

    runs = {"stability": stability, "campbell": campbell}
    done: dict[str, tuple] = {}
    for name, fn in runs.items():
        if args.only and name != args.only:
            continue
        walls, cpus = [], []
        for rep in range(max(1, args.repeat)):
            full, tf, cf = _timed(lambda fn=fn: fn(system, w, full=True))
            red, tr, cr = _timed(lambda fn=fn: fn(system, w))
            walls.append(tf / tr)
            cpus.append(cf / cr)
            print(
                f"{name} run {rep + 1}: full {tf:.1f} s wall / {cf:.1f} s CPU, reduced "
                f"{tr:.2f} s wall / {cr:.2f} s CPU -> {tf / tr:.1f}x wall, {cf / cr:.1f}x CPU "
                "(target >= 30x)"
            )
        if len(walls) > 1:
            print(
                f"{name} over {len(walls)} runs: wall min {min(walls):.1f}x median "
                f"{np.median(walls):.1f}x, CPU min {min(cpus):.1f}x median {np.median(cpus):.1f}x"
            )
        done[name] = (full, red)
    red = next(iter(done.values()))[1].info["reduction"]
    print(
        f"reduced model: {red['coordinates']} of {red['full_dof']} DOF, watched |lambda| <= "
        f"{red['cutoff_rad_s']:.0f} rad/s; reduction error up to {red['max_reduction_error']:.1e}"
        f" (removed), left after refinement {red['max_refine_residual']:.1e}"
    )
    if "stability" in done:
        _edges(system, *done["stability"])
    if "campbell" in done:
        _lines(*done["campbell"])
    if args.quick or args.no_cli or args.only:
        return 0

    print("CLI end to end (fresh processes):")
    wall, cpu, _ = _cli(
        ["stability", "analysis/models/laval_aniso.toml", "--rpm", "0:1500:10", "--json"]
    )
    print(f"README stability command: {wall:.1f} s wall, {cpu:.1f} s CPU (target < 10 s)")
    f2 = "analysis/models/f2_uniform_visco.toml"
    grid = ["--rpm", "15:3000:15"]  # 200 speeds
    for cmd in ("stability", "campbell"):
        wall, cpu, _ = _cli([cmd, f2, *grid, "--json"])
        print(f"F.2/F.9 {cmd}, 200 speeds: {wall:.1f} s wall, {cpu:.1f} s CPU (target < 10 s)")
    n = 200 if args.f2_full else 3
    sub = ["--rpm", f"{3000 - 15 * (n - 1)}:3000:15"]
    wall, cpu, _ = _cli(["stability", f2, *sub, "--json", "--full"])
    print(
        f"F.2/F.9 stability --full on {n} speeds: {wall:.1f} s wall -> "
        f"{wall * 200 / n:.0f} s for 200 speeds (scaled; includes one process start)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
