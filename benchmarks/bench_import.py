"""Import cost of ``import rotorlab`` vs a baseline ``import numpy`` measured in the same run.

Prints the median wall time of a fresh interpreter importing rotorlab, the same for
numpy alone (rotorlab's floor), their ratio, and checks that matplotlib, pandas and
rerun are not imported eagerly. Target: <= 0.5 s on the 2-core CI machine.

Usage: python benchmarks/bench_import.py [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time


def _time_import(stmt: str, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", stmt], check=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="3 repeats instead of 11")
    args = ap.parse_args()
    n = 3 if args.quick else 11
    base = _time_import("import numpy", n)
    empty = _time_import("pass", n)
    rl = _time_import("import rotorlab, rotorlab.cli, rotorlab.model", n)
    heavy = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, rotorlab, rotorlab.cli, rotorlab.model; "
            "print(','.join(m for m in ('matplotlib','pandas','rerun') if m in sys.modules))",
        ],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    print(f"interpreter start      : {empty * 1e3:8.1f} ms (median of {n})")
    print(f"import numpy (baseline): {base * 1e3:8.1f} ms")
    print(f"import rotorlab        : {rl * 1e3:8.1f} ms  ratio vs numpy {rl / base:5.2f}")
    print(f"heavy modules imported eagerly: {heavy or 'none'}")
    ok = rl <= 0.5 and not heavy
    print("import target (<= 0.5 s, no matplotlib/pandas/rerun):", "met" if ok else "NOT met")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
