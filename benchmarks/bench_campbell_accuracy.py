"""Benchmark: low-speed accuracy of the Campbell lines against converged full-order values.

F.1 rotor (analysis/models/laval_aniso.toml, 28 DOF), the benchmark grid (200 speeds
0-1500 rpm) and a few of its speeds below 300 rpm. There the higher modes are far above
the harmonic window ``|lambda| <= 4 Omega (U + 1)`` that decides the Hill truncation U of
the dense full path (and of the reduced sweep's selection): their eigenvectors spread
over many harmonic blocks and need much larger U.

Reference per speed: Floquet (``eigen_floquet``: no truncation, the monodromy matrix to
a multiplier error below 1e-6) exponents, each on the branch whose Floquet mode has its
displacement energy in harmonic 0 (the basic one), below the watched cutoff; cross-check:
the distance of each to the nearest eigenvalue of the dense full-order Hill matrix at
``U_ref`` (all its eigenvalues). Compared with the reference (modulo harmonic copies
``lambda + j 2 k Omega``, folded to Im >= 0, since a Campbell line may be any copy of its
exponent): every line point below the cutoff of the default (reduced) Campbell diagram on
the whole grid, and of the dense ``full=True`` path on the grid up to 300 rpm (the same
speeds and warm starts). ``spacing`` is the distance from a value to the second-nearest
reference copy: a match is only meaningful well below it.

Printed: per speed, per reference mode, the reference value, the relative difference of
the reduced and the dense values nearest to it (modulo copies; "not rep." where no reduced value is
within 1e-4: the reduced sweep does not report a value whose truncation is not
converged); then the largest relative difference of every reported point of either path, the reduced sweep's CPU time
and the number of eigenvalues it did not report (truncation not converged by u_max).

Run: ``python benchmarks/bench_campbell_accuracy.py [--quick]``
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RPM = np.pi / 30.0


def copies(lam: np.ndarray, omega: float, k: int = 400) -> np.ndarray:
    """Every copy ``lambda + j 2 Omega m`` (|m| <= k) and its conjugate, folded to Im >= 0."""
    lam = np.asarray(lam, dtype=complex)
    m = 2j * omega * np.arange(-k, k + 1)
    c = np.concatenate([(lam[:, None] + m).ravel(), (np.conj(lam)[:, None] + m).ravel()])
    return np.where(c.imag < 0, np.conj(c), c)


def nearest(x: complex, ref: np.ndarray, omega: float) -> tuple[float, float]:
    """Relative distance of ``x`` to the nearest copy of ``ref`` and to the second-nearest
    distinct one (the spacing that makes the match meaningful)."""
    d = np.sort(np.abs(copies(ref, omega) - x))
    d = d[np.concatenate([[True], np.diff(d) > 1e-9 * abs(x)])]
    return float(d[0]) / abs(x), float(d[1]) / abs(x) if d.size > 1 else np.inf


def line_points(cb, s: int) -> np.ndarray:
    lam = np.asarray(cb.eigenvalues[s])
    return lam[np.isfinite(lam)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two speeds, U_ref 12")
    ap.add_argument("--no-floquet", action="store_true", help="skip the Floquet cross-check")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))

    from rotorlab.model import load_model
    from rotorlab.solve import campbell
    from rotorlab.solve.floquet import eigen_floquet
    from rotorlab.solve.hill import eigen_hill

    system = load_model(ROOT / "analysis" / "models" / "laval_aniso.toml").assemble()
    rpm = np.linspace(0.0, 1500.0, 200)
    w = rpm * RPM
    picks = [10, 20] if args.quick else [3, 6, 10, 20, 30, 39]
    u_ref = 12
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c0 = time.process_time()
        red = campbell(system, w)
        t_red = time.process_time() - c0
        low = w[: max(picks) + 2]
        full = campbell(system, low, full=True)
    cut = red.info["reduction"]["cutoff_rad_s"]
    per = red.info["per_speed"]
    n_drop = sum(len(p.get("unconverged_eigenvalues", [])) for p in per)
    print(
        f"F.1 laval_aniso, {w.size} speeds 0-1500 rpm: reduced Campbell {t_red:.2f} s CPU; "
        f"{n_drop} eigenvalues at {sum(1 for p in per if p.get('unconverged_eigenvalues'))} "
        f"speeds not reported (truncation not converged by u_max)"
    )
    worst = {"reduced": 0.0, "dense": 0.0}
    for s in picks:
        om = float(w[s])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fl = eigen_floquet(system, om, max_steps=16384)
            h = eigen_hill(system, om, harmonics=u_ref)
        fe = np.asarray(fl.eigenvalues)
        ref = fe[(fe.imag > 0) & (np.abs(fe) < cut)]
        ref = ref[np.argsort(ref.imag)]
        hall = np.concatenate([np.asarray(h.eigenvalues), np.asarray(h.redundant)])
        dh = np.array([nearest(x, hall, om)[0] for x in ref])
        conv = np.full(ref.size, bool(fl.info["error_estimate"] <= 1e-6))
        print(
            f"\n{rpm[s]:.2f} rpm (Omega {om:.3f} rad/s, 2 Omega {2 * om:.3f} rad/s): reference "
            f"Floquet ({fl.info['steps']} steps, multiplier error {fl.info['error_estimate']:.1e}),"
            f" {ref.size} exponents below the cutoff; dense Hill U={u_ref} within "
            f"{np.max(dh, initial=0.0):.1e} of them; reduced U per value "
            f"{[int(u) for u in per[s].get('mode_harmonics', [])]}, dense --full "
            f"U={full.info['per_speed'][s]['harmonics']}"
        )
        print("  mode ref [rad/s]    U_ref  reduced rel.diff   dense --full rel.diff")
        rp, fp = line_points(red, s), line_points(full, s)
        rp, fp = rp[np.abs(rp) < cut], fp[np.abs(fp) < cut]
        for x, ok, d_h in zip(ref, conv, dh, strict=True):
            cells = []
            for col, pts in enumerate((rp, fp)):
                if pts.size == 0:
                    cells.append("        -")
                    continue
                d = min(nearest(p, np.array([x]), om)[0] for p in pts)
                # every reported point is compared below; a mode without a point within
                # 1e-4 is not reported (reduced: its truncation not converged by u_max)
                cells.append(f"{d:9.1e}" if d <= 1e-4 or col == 1 else " not rep.")
            print(
                f"  {x.imag:12.5f}{'' if ok else ' (not conv.)':12s} {d_h:7.0e}   {cells[0]}"
                f"            {cells[1]}"
            )
        refc = ref[conv]
        for name, pts in (("reduced", rp), ("dense", fp)):
            bad = []
            for p in pts:
                d, sp = nearest(p, refc, om)
                worst[name] = max(worst[name], d)
                if d > 1e-4:
                    bad.append(f"{p.imag:.3f} ({d:.1e}, spacing {sp:.1e})")
            print(
                f"  {name}: {pts.size} line points, largest difference to a converged reference "
                f"copy {max((nearest(p, refc, om)[0] for p in pts), default=0.0):.1e}"
                + (f"; > 1e-4: {', '.join(bad)}" if bad else "")
            )
    print(
        f"\nlargest relative difference to the converged reference (modulo copies) over "
        f"{len(picks)} speeds: reduced {worst['reduced']:.1e}, dense --full {worst['dense']:.1e}"
        " (target 1e-4)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
