"""Benchmark: unbalance response sweep, rotorlab's default against its old path and ROSS.

Rotor: the 6-element F.1 Laval rotor of analysis/models/laval_aniso.toml with a circular
8 mm shaft (so its coefficients are constant and ROSS can model it too) on the same
anisotropic bearings, given viscous damping (5 / 50 N s/m in y / z) so that its peaks are
finite; 500 speeds 10-1500 rpm, unbalance 2.12e-3 kg m at the disk, 1 BLAS thread.

Timed, interleaved, median of the repeats (each repeat on a slightly shifted grid, so
that no cache of a previous call can answer):

* new: ``response_sweep(system, speeds)`` as a user calls it (stability flags on, peaks
  refined; the flags come from the energy argument, no eigen solve for this rotor);
* old: the previous default, the same response sweep plus the eigen solve at every speed
  to flag growing free vibrations (``eigen_grid`` + the ``1e-9 max |Lambda|`` rule);
* plain: a bare per-speed complex solve of ``(K + j Omega C - Omega^2 M) q = F`` (numpy),
  the floor of any frequency-domain response;
* ROSS (``ross-rotordynamics``, if importable here or with ``--ross-python PY``): the same
  rotor built from ROSS elements (Euler-Bernoulli shaft, the disk's mass and inertias, the
  same bearings), ``Rotor.run_unbalance_response`` on the same speeds, in a worker
  subprocess with one BLAS thread that runs one repeat when asked (interleaved too; its
  first call, like rotorlab's, is left out of the timing).

Checks printed: the new flags equal the old ones, the new response equals the plain
solve (max relative difference), and ROSS's grid peaks sit at the same speeds.

Usage: python benchmarks/bench_response.py [--quick] [--repeats N] [--ross-python PY]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MODEL_TOML = """
name = "f1_circular_damped"
type = "fe"
beam_theory = "euler-bernoulli"
rotation = "positive_x"

[materials.steel]
E_Pa = 2.1e11
rho_kg_per_m3 = 7850.0
nu = 0.3

[[shaft]]
material = "steel"
length_m = 0.446
n_elements = 6
beta_deg = 0.0
section = { shape = "circle", diameter_m = 0.008 }

[[disks]]
name = "disk"
position_m = 0.223
material = "steel"
outer_radius_m = 0.1
thickness_m = 0.00861
unbalance_kg_m = 2.12336e-3
unbalance_phase_deg = 0.0

[[bearings]]
name = "left"
position_m = 0.0
k_yy_N_per_m = 11520.0
k_zz_N_per_m = 9.33e7
d_yy_N_s_per_m = 5.0
d_zz_N_s_per_m = 50.0

[[bearings]]
name = "right"
position_m = 0.446
k_yy_N_per_m = 11520.0
k_zz_N_per_m = 9.33e7
d_yy_N_s_per_m = 5.0
d_zz_N_s_per_m = 50.0

[[probes]]
name = "disk_y"
position_m = 0.223
direction_deg = 0.0

[[probes]]
name = "disk_z"
position_m = 0.223
direction_deg = 90.0
"""

RPM_LO, RPM_HI = 10.0, 1500.0


def speeds_rad_s(n: int, repeat: int):
    """The benchmark grid [rad/s], shifted by a relative 1e-7 per repeat (no cache hits)."""
    import numpy as np

    return np.linspace(RPM_LO, RPM_HI, n) * (np.pi / 30.0) * (1.0 + 1e-7 * repeat)


# --------------------------------------------------------------------------- ROSS worker


def ross_worker(n: int) -> None:
    """Build the rotor in ROSS, then time one ``run_unbalance_response`` per line read.

    Runs as a subprocess (``--ross-worker N``): prints ``ready`` once built, then reads a
    repeat index per line from stdin and answers a JSON line with the time and the grid
    peaks, so that the main process can interleave ROSS with rotorlab's repeats.
    """
    import numpy as np
    import ross as rs

    steel = rs.Material(name="steel_bench", rho=7850.0, E=2.1e11, Poisson=0.3)
    shaft = [
        rs.ShaftElement(
            L=0.446 / 6,
            idl=0.0,
            odl=0.008,
            material=steel,
            shear_effects=False,
            rotary_inertia=False,
            gyroscopic=True,
        )
        for _ in range(6)
    ]
    radius, thickness = 0.1, 0.00861
    m = 7850.0 * np.pi * radius**2 * thickness
    disk = rs.DiskElement(
        n=3, m=m, Id=m * (3 * radius**2 + thickness**2) / 12, Ip=0.5 * m * radius**2
    )
    bearings = [
        rs.BearingElement(n=node, kxx=11520.0, kyy=9.33e7, cxx=5.0, cyy=50.0) for node in (0, 6)
    ]
    rotor = rs.Rotor(shaft, [disk], bearings)
    print(json.dumps({"ready": True, "version": rs.__version__}), flush=True)
    for line in sys.stdin:
        k = int(line)
        w = speeds_rad_s(n, k)
        t0 = time.perf_counter()
        res = rotor.run_unbalance_response(
            node=3, unbalance_magnitude=2.12336e-3, unbalance_phase=0.0, frequency=w
        )
        dt = time.perf_counter() - t0
        amp = np.abs(res.forced_resp)
        dof = rotor.number_dof  # disk x (rotorlab y) and y (rotorlab z)
        peaks = [float(w[np.argmax(amp[3 * dof + j])] * 30.0 / np.pi) for j in (0, 1)]
        print(json.dumps({"time": dt, "peaks_rpm": peaks}), flush=True)


class RossProcess:
    """The ROSS worker subprocess (one BLAS thread), asked for one timed run at a time."""

    def __init__(self, python: str, n: int) -> None:
        env = {
            **os.environ,
            "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
        }
        self.proc = subprocess.Popen(
            [python, __file__, "--ross-worker", str(n)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env=env,
        )
        self.version = self._answer().get("version", "?")

    def _answer(self) -> dict:
        for line in self.proc.stdout:
            if line.startswith("{"):
                return json.loads(line)
        raise RuntimeError(f"ROSS worker ended (exit {self.proc.wait()})")

    def run(self, k: int) -> dict:
        self.proc.stdin.write(f"{k}\n")
        self.proc.stdin.flush()
        return self._answer()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


# --------------------------------------------------------------------------- rotorlab


def old_default(system, w):
    """The previous default: response sweep plus the eigen solve at every speed for the flags."""
    import numpy as np

    from rotorlab.solve.grid import eigen_grid
    from rotorlab.solve.response import response_sweep

    res = response_sweep(system, w, flag_unstable=False)
    eigs = eigen_grid("constant", system, {"harmonics": "auto"}, w, None)
    scale = max(float(np.max(np.abs(e.eigenvalues))) for e in eigs)
    tol = 1e-9 * max(scale, 1.0)
    return res, np.array([e.max_growth > tol for e in eigs])


def plain_solve(system, w):
    """Bare per-speed complex solve of the unbalance response at the probes (the floor)."""
    import numpy as np

    from rotorlab.solve.constant import constant_matrices
    from rotorlab.solve.forced import load_harmonics

    rows = {
        p.name: np.cos(np.radians(p.direction_deg)) * p.row_a
        + np.sin(np.radians(p.direction_deg)) * p.row_b
        for p in system.probes
    }
    out = {name: np.empty(w.size, dtype=complex) for name in rows}
    for i, om in enumerate(w):
        M, C, K = constant_matrices(system, om)
        f = load_harmonics(system, om, "unbalance")[1]
        q = np.linalg.solve(K + 1j * om * C - om**2 * M, f)
        for name, r in rows.items():
            out[name][i] = 2.0 * (r @ q)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 speeds, 2 repeats")
    ap.add_argument("--speeds", type=int, default=None, help="number of speeds (default 500)")
    ap.add_argument("--repeats", type=int, default=None, help="interleaved repeats (default 5)")
    ap.add_argument("--ross-python", default=None, help="a Python interpreter that imports ross")
    ap.add_argument("--no-ross", action="store_true", help="skip ROSS even if importable")
    ap.add_argument("--ross-worker", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.ross_worker:
        ross_worker(args.ross_worker)
        return 0
    n = args.speeds or (100 if args.quick else 500)
    repeats = args.repeats or (2 if args.quick else 5)

    import numpy as np

    import rotorlab  # noqa: F401  (pins BLAS to one thread)
    from rotorlab.model import load_model
    from rotorlab.solve.response import response_sweep

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "f1_circular_damped.toml"
        path.write_text(MODEL_TOML)
        system = load_model(path).assemble()
    print(
        f"rotor {system.name}: {system.ndof} DOF, {system.frame} frame, "
        f"{'periodic' if system.is_periodic else 'constant'} coefficients; {n} speeds "
        f"{RPM_LO:g}-{RPM_HI:g} rpm, {repeats} interleaved repeats"
    )
    ross_python = args.ross_python
    if ross_python is None and not args.no_ross and importlib.util.find_spec("ross"):
        ross_python = sys.executable
    ross = None
    if ross_python and not args.no_ross:
        try:
            ross = RossProcess(ross_python, n)
            ross.run(repeats)  # ROSS's first call (JIT, caches) out of the timing, as below
        except (OSError, RuntimeError) as exc:
            print(f"ROSS worker failed: {exc}")
            ross = None
    response_sweep(system, speeds_rad_s(8, 0))  # imports and first-call costs out of the timing
    old_default(system, speeds_rad_s(8, 0))
    t_new, t_old, t_plain, t_ross = [], [], [], []
    ross_peaks: list[float] = []
    for k in range(repeats):
        w = speeds_rad_s(n, k)
        t0 = time.perf_counter()
        new = response_sweep(system, w)
        t_new.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        old, old_flags = old_default(system, w)
        t_old.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        plain = plain_solve(system, w)
        t_plain.append(time.perf_counter() - t0)
        if ross is not None:
            answer = ross.run(k)
            t_ross.append(answer["time"])
            ross_peaks = answer["peaks_rpm"]
    if ross is not None:
        ross.close()
    med = statistics.median
    print(
        f"new default response_sweep : {med(t_new):.3f} s (eigen solves: {new.info['eigen_speeds']})"
    )
    print(f"old default (eigen/speed)  : {med(t_old):.3f} s")
    print(f"plain per-speed solve      : {med(t_plain):.3f} s")
    if t_ross:
        print(f"ROSS {ross.version} run_unbalance_response: {med(t_ross):.3f} s")
    print(f"ratio old / new            : {med(t_old) / med(t_new):.2f}x")
    print(f"ratio new / plain solve    : {med(t_new) / med(t_plain):.2f}x")
    if t_ross:
        print(f"ratio ROSS / new           : {med(t_ross) / med(t_new):.2f}x")
    else:
        print("ROSS: not importable here (pass --ross-python PY to compare)")
    same_flags = bool(np.array_equal(new.unstable, old_flags))
    same_peaks = [round(p.speed_rpm, 4) for p in new.peaks] == [
        round(p.speed_rpm, 4) for p in old.peaks
    ]
    rel = max(
        float(np.max(np.abs(new.probe_orders[p][1] - plain[p]) / np.max(np.abs(plain[p]))))
        for p in plain
    )
    print(
        f"check: flags equal to the old path: {same_flags} ({int(new.unstable.sum())} unstable); "
        f"peaks equal: {same_peaks}; 1X vs plain solve max rel. diff {rel:.1e}"
    )
    print("refined peaks [rpm]:", ", ".join(f"{p.probe} {p.speed_rpm:.3f}" for p in new.peaks))
    if ross_peaks:
        grid_peaks = [
            float(new.speeds_rpm[np.argmax(np.abs(new.probe_orders[p][1]))])
            for p in ("disk_y", "disk_z")
        ]
        print(
            f"check: grid peaks rotorlab y/z {grid_peaks[0]:.2f}/{grid_peaks[1]:.2f} rpm, "
            f"ROSS x/y {ross_peaks[0]:.2f}/{ross_peaks[1]:.2f} rpm"
        )
    return 0 if same_flags and same_peaks and rel < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
