"""Print the virtual rig's agreement figures (what tests/rig asserts, with the numbers).

    python3 analysis/rig_agreement.py [--fe]

1. noise-free dwells tracked by rotorlab.signal.track vs the Hill forced response
   (unbalance + gravity), worst relative complex error of 1X/2X over both probes;
2. free-response growth / decay rate vs the largest Floquet exponent;
3. global error ratio of the integrator when the step is halved (4th order: 16);
4. tracked 1X of a ramp through the resonances at 1 ms vs 0.25 ms steps.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "rig"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fe", action="store_true", help="also the FE dwell (about 30-60 s)")
    args = ap.parse_args(argv)
    import test_rig_floquet as fl
    import test_rig_integrate as it
    import test_rig_steady as st

    from rotorlab.model import load_model
    from rotorlab.model.system import PeriodicMatrix
    from rotorlab.rig import simulate
    from rotorlab.rig.integrate import LinearRig
    from rotorlab.rig.profile import SpeedProfile
    from rotorlab.units import RPM_TO_RAD_S as RPM

    models = ROOT / "analysis" / "models"
    print(
        "1. dwell vs Hill (d = 20 N s/m, unbalance at 40 deg), worst |X_sim - X_hill| / |X_hill|:"
    )
    for name in ("laval2dof_aniso", "laval2dof_rigid"):
        for rpm in (300.0, 1200.0):
            r = dataclasses.replace(
                load_model(models / f"{name}.toml"),
                d_ext_y=20.0,
                d_ext_z=20.0,
                unbalance_phase_deg=40.0,
            )
            errs = st._errors(r.assemble("fixed"), simulate(r, st._dwell(rpm), seed=0))
            print(f"   {name:16s} {rpm:6.0f} rpm: {max(e[2] for e in errs):.2e}")
    if args.fe:
        s = load_model(models / "laval_aniso.toml").assemble("fixed")
        m0 = np.real(s.M.harmonics(0.0)[0])
        s = dataclasses.replace(s, C=s.C + PeriodicMatrix.constant(16.0 * m0))
        errs = st._errors(s, simulate(s, st._dwell(500.0, settle=1.5, revs=20, fs=1000.0), seed=0))
        print(f"   laval_aniso (FE)    500 rpm: {max(e[2] for e in errs):.2e}")
    print("2. growth / decay rate vs Floquet (d = 2 N s/m):")
    for name, rpm in (
        ("laval2dof_rigid", 905.0),
        ("laval2dof_aniso", 780.0),
        ("laval2dof_aniso", 900.0),
        ("laval2dof_rigid", 500.0),
        ("laval2dof_aniso", 1200.0),
    ):
        r = dataclasses.replace(
            load_model(models / f"{name}.toml"), d_ext_y=2.0, d_ext_z=2.0, gravity=0.0
        )
        w = rpm * RPM
        sigma, freqs = fl._floquet_rate(r, w)
        if sigma > 0:
            t, rr, _ = fl._free_run(
                r, rpm, np.log(3e-3 / 1e-6) / sigma + 1.0, x0=np.array([1e-6, 1e-6, 0, 0])
            )
            fit, _ = fl._rate(t, rr, w, freqs, 1e-4, 1e-3)
        else:
            t, rr, _ = fl._free_run(r, rpm, 8.0, x0=np.array([1e-3, 0.5e-3, 0, 0]))
            fit, _ = fl._rate(t, rr, w, freqs, 1e-3 * np.exp(sigma * 7), 1e-3 * np.exp(sigma))
        print(
            f"   {name:16s} {rpm:6.0f} rpm: fitted {fit:+.5f} 1/s, Floquet {sigma:+.5f} 1/s, rel {abs(fit / sigma - 1):.1e}"
        )
    print("3. error ratio per step halving, 600->1000 rpm ramp (h = 4, 2, 1 ms vs 0.25 ms):")
    prof = SpeedProfile()
    prof.hold(0.0, start_rad_s=600 * RPM)
    prof.ramp(1000 * RPM, 400 * RPM)
    rig = LinearRig(it._rotor(2.0).assemble("fixed"), prof)
    for scheme in ("magnus4", "cf4"):
        ref = it._final(rig, 4e-3 / 16, 1.0, scheme)
        e = [np.linalg.norm(it._final(rig, 4e-3 / 2**k, 1.0, scheme) - ref) for k in range(3)]
        print(
            f"   {scheme}: errors {', '.join(f'{v:.2e}' for v in e)} m; ratios {e[0] / e[1]:.2f}, {e[1] / e[2]:.2f}"
        )
    print("4. ramp 400->1100 rpm at 25 rpm/s, tracked 1X at 1 ms vs 0.25 ms:")
    a, _ = it._ramp_track(1)
    b, _ = it._ramp_track(4)
    za = a.amplitude_m.to_numpy() * np.exp(-1j * np.radians(a.phase_deg.to_numpy()))
    zb = b.amplitude_m.to_numpy() * np.exp(-1j * np.radians(b.phase_deg.to_numpy()))
    print(
        f"   {len(a)} rows, max |dX| / max |X| = {np.max(np.abs(za - zb)) / np.max(np.abs(zb)):.2e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
