"""Correlate the thesis' experimental findings (analysis/testlogs) with the bundled models.

    python analysis/correlate_thesis_logs.py [--fe-aniso]

Prints, as a Markdown table, every resonance and unstable-range pair with its error for the
chapter-4 Laval models (linearized and exact stiffness) and the FE models of Appendix F.1
(the anisotropic FE model on a 20 rpm grid over 300-1040 rpm with --fe-aniso: ~1 min), then
the thesis-aniso model updating (k_y, I_eta, I_zeta, damping free; ~2-3 min) with --update.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def rows(result, tag: str, log: str) -> list[str]:
    out = []
    for p in result.resonance_pairs:
        m = (
            f"{p.measured.order}X {p.measured.band_rpm[0]:g}-{p.measured.band_rpm[1]:g}"
            if p.measured
            else "-"
        )
        pr = f"{p.predicted.order}X {p.predicted.speed_rpm:.1f}" if p.predicted else "-"
        e = f"{p.error_rpm:+.1f} rpm ({p.error_pct:+.1f} %)" if p.status == "paired" else p.status
        out.append(f"| {log} | {tag} | {m} | {pr} | {e} |")
    for p in result.range_pairs:
        m = f"unstable {p.measured.lo_rpm:g}-{p.measured.hi_rpm:g}" if p.measured else "-"
        pr = f"{p.predicted.lo_rpm:.1f}-{p.predicted.hi_rpm:.1f}" if p.predicted else "-"
        e = (
            f"{p.lo_error_rpm:+.1f} / {p.hi_error_rpm:+.1f} rpm, Jaccard {p.jaccard:.2f}"
            if p.status == "paired"
            else p.status
        )
        out.append(f"| {log} | {tag} | {m} | {pr} | {e} |")
    s = result.summary
    out.append(f"| {log} | {tag} | edge RMS | | {s['edge_rms_error_rpm']:.1f} rpm |")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fe-aniso", action="store_true", help="also the FE anisotropic model (slow)")
    ap.add_argument("--update", action="store_true", help="also the thesis-aniso updating (slow)")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    import rotorlab

    models, logs = ROOT / "analysis" / "models", ROOT / "analysis" / "testlogs"
    cases = [
        ("laval2dof_rigid", "rigid", "linearized", None),
        ("laval2dof_rigid", "rigid", "exact", None),
        ("laval_rigid", "rigid", None, None),
        ("laval2dof_aniso", "aniso", "linearized", None),
        ("laval2dof_aniso", "aniso", "exact", None),
    ]
    if args.fe_aniso:
        cases.append(("laval_aniso", "aniso", None, np.arange(300.0, 1041.0, 20.0)))
    print("| log | model | measured [rpm] | predicted [rpm] | error (measured - predicted) |")
    print("|---|---|---|---|---|")
    for model, log, stiffness, speeds in cases:
        r = rotorlab.correlate(
            model=models / f"{model}.toml",
            test_log=logs / f"thesis_{log}.toml",
            stiffness=stiffness,
            speeds_rpm=speeds,
            campbell=False,
        )
        tag = model + (f" ({stiffness})" if stiffness else " (FE)")
        print("\n".join(rows(r, tag, log)))
    if args.update:
        keys = "bearings.k_y_N_per_m,shaft.I_eta_m4,shaft.I_zeta_m4,damping.external_N_s_per_m=0:5"
        r = rotorlab.correlate(
            model=models / "laval2dof_aniso.toml",
            test_log=logs / "thesis_aniso.toml",
            stiffness="exact",
            update=keys,
            campbell=False,
        )
        u = r.update
        print(
            f"\nupdating ({keys}): edge RMS {u.before['edge_rms_error_rpm']:.1f} -> "
            f"{u.after['edge_rms_error_rpm']:.1f} rpm, {u.n_evaluations} evaluations, "
            f"converged={u.converged}"
        )
        for p in u.parameters:
            ratio = f"{100 * (p.final / p.initial - 1):+.1f} %" if p.initial else "(from 0)"
            print(
                f"  {p.key}: {p.initial:.6g} -> {p.final:.6g} {p.unit} {ratio}"
                + (" AT BOUND" if p.at_bound else f" (+- {p.std:.3g})")
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
