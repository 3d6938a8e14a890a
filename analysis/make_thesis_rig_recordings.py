"""Generate the bundled virtual-rig recordings of the thesis' Laval rig (deterministic).

    python3 analysis/make_thesis_rig_recordings.py [--out-dir recordings] [--fast]

Writes ``thesis_rig_rigid.mcap``, ``thesis_rig_aniso.mcap`` and the anisotropic run as
the one-file-per-dwell folder ``thesis_rig_aniso_mat/`` (laser signals only, as the
thesis rig saved them: no keyphasor in the .mat files).

The runs are time integrations (rotorlab.rig.simulate) of the 2-DOF Laval models
(exact periodic series stiffness, thesis ch. 3-4, App. F.1) through a stepped run-up
50-1350 rpm in 25 rpm steps, with finer steps (5 rpm) around the gravitational (2X)
resonances, the unbalance resonances and the edges of the unstable ranges of the rig
truth (thesis §4.3.3-4.3.4 refined "in regions where there were recognizably large
amplitudes"), followed by a logged coast-down. Around the unstable ranges each dwell is
approached by a fast ramp from below the first critical speed and left back to it
(the operator lifts the rotor off the stopper between those set-points). The logger runs continuously from the
first dwell record on (so the keyphasor train has no gaps).

The rig TRUTH is not the nominal model (``analysis/models/laval2dof_*.toml``): see
TRUTH below and recordings/README.md; the truth, the schedule, every imperfection, the
integration step and the seed are in each file's metadata record (``extra.rig``).
``--fast`` simulates only the dwells up to 200 rpm (a prefix of the same run: the
samples equal the first samples of the full files bit for bit; used by
tests/test_analysis_scripts.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SEED = 20260115

#: Rig truth: parameters that differ from the nominal model files (SI; angles deg).
TRUTH = {
    "rigid": {
        "model": "laval2dof_rigid",
        "changes": {
            # the "rigid" housings on the light foundation are stiff springs, not rigid
            "k_yb": 2.0e6,
            "k_zb": 2.0e6,
            # air and ball-bearing damping (the nominal models are undamped): D = 1.5 %
            "d_ext_y": 6.0,
            "d_ext_z": 6.0,
            # residual unbalance of the balanced disk: eps = 61 um at 35 deg from eta
            # (the model files assume eps = 1 mm)
            "unbalance": 1.30e-4,
            "unbalance_phase_deg": 35.0,
        },
        "runout": [(1, 12e-6, 120.0), (2, 3e-6, 200.0)],
    },
    "aniso": {
        "model": "laval2dof_aniso",
        "changes": {
            # the cantilever strips are 4 % stiffer horizontally than eq. (4.22) says
            "k_yb": 11520.0 * 1.04,
            "d_ext_y": 6.0,
            "d_ext_z": 6.0,
            # eps = 52 um at 310 deg from eta
            "unbalance": 1.10e-4,
            "unbalance_phase_deg": 310.0,
        },
        "runout": [(1, 18e-6, 75.0), (2, 5e-6, 15.0)],
    },
}

LOGGER = {"sample_rate_hz": 1000.0, "unit": "mm", "mode": "continuous"}
RUN = {"settle_s": 4.0, "revolutions": 16, "record_s": 3.0, "ramp_rate_rpm_per_s": 50.0}
SENSORS = {
    "noise_rms_um": 1.5,
    "lsb_mm": 20.0 / 65536,  # 16-bit A/D over +-10 mm
    "range_mm": [-10.0, 10.0],
    "bandwidth_hz": 800.0,
    "bandwidth_order": 2,
}
KEYPHASOR = {"jitter_us": 20.0, "dropout_probability": 0.002}
# steel ring around the 8 mm shaft, centred on the static sag, dry friction 0.3
STOPPER = {"clearance_mm": 8.0, "stiffness_N_per_m": 2.0e6, "friction": 0.3, "shaft_radius_mm": 4.0}
INTEGRATION = {"substeps": 2, "scheme": "magnus4"}
RECOVERY = {"rigid": (750.0, 1000.0), "aniso": (600.0, 300.0)}  # (speed rpm, rate rpm/s)
COAST = {"kind": "coast", "to_rpm": 40.0, "time_constant_s": 30.0, "rate_rpm_per_s": 5.0}
FAST_MAX_RPM = 200.0


def truth_rotor(name: str):
    """(nominal rotor, truth rotor) of ``"rigid"`` or ``"aniso"``."""
    from rotorlab.model import load_model

    nominal = load_model(ROOT / "analysis" / "models" / f"{TRUTH[name]['model']}.toml")
    return nominal, dataclasses.replace(nominal, **TRUTH[name]["changes"])


def truth_ranges(rotor) -> tuple[list[tuple[float, float]], list[float]]:
    """Unstable ranges and critical speeds [rpm] of a rotor over 30-1400 rpm."""
    from rotorlab.solve.stability_ranges import stability

    st = stability(rotor.assemble("fixed"), np.arange(30.0, 1400.1, 5.0) * np.pi / 30.0)
    return [tuple(map(float, r)) for r in st.unstable_ranges_rpm], [
        float(v) for v in st.critical_speeds_rpm
    ]


def setpoints(ranges, criticals) -> np.ndarray:
    """25 rpm steps plus 5 rpm steps near resonances (1X at w_n, 2X at w_n / 2) and range edges."""
    pts = list(np.arange(50.0, 1350.1, 25.0))
    marks = [c for c in criticals] + [c / 2.0 for c in criticals] + [e for r in ranges for e in r]
    for m in marks:
        lo = 5.0 * np.ceil((m - 15.0) / 5.0)
        pts.extend(np.arange(lo, m + 15.1, 5.0))
    pts = np.unique(np.round(pts, 6))
    return pts[(pts >= 50.0) & (pts <= 1350.0)]


def schedule_dict(points: np.ndarray, *, coast: bool, name: str, ranges) -> dict:
    """The schedule (as the dict of a schedule TOML file).

    Dwells from 30 rpm below the first unstable range to 30 rpm above the last are
    approached with a fast ramp (RECOVERY rate) from RECOVERY rpm, below the first
    critical speed, and left again back to it (so is the first dwell above): a rotor that reached the stopper in an
    unstable range is lifted off it before the next set-point (above the critical speed
    an asymmetric shaft can otherwise keep rolling or whipping on the ring).
    """
    runout = [
        {"order": n, "amplitude_um": a * 1e6, "angle_deg": ang}
        for n, a, ang in TRUTH[name]["runout"]
    ]
    lo, hi = ranges[0][0] - 30.0, ranges[-1][1] + 30.0
    rec_rpm, rate = RECOVERY[name]
    steps = []
    recovered = False
    for v in points:
        v = float(v)
        zone = lo <= v <= hi
        if zone or recovered:
            steps.append({"kind": "ramp", "to_rpm": v, "rate_rpm_per_s": rate})
        recovered = zone
        steps.append({"kind": "dwell", "speed_rpm": v})
        if zone:
            steps.append({"kind": "ramp", "to_rpm": rec_rpm, "rate_rpm_per_s": rate})
    if points.size and lo <= points[-1] <= hi:
        steps.pop()  # the last dwell: no recovery needed before the coast-down
    if coast:
        steps.append(dict(COAST))
    return {
        "logger": LOGGER,
        "run": RUN,
        "steps": steps,
        "sensors": SENSORS,
        "runout": runout,
        "keyphasor": KEYPHASOR,
        "stopper": STOPPER,
        "integration": INTEGRATION,
        "metadata": {
            "rig": f"virtual Laval rig after thesis §4.3 (Kassel), {'rigid' if name == 'rigid' else 'anisotropic elastic'} bearings",
            "notes": (
                "SIMULATED (rotorlab.rig): rig truth differs from the nominal model "
                f"analysis/models/{TRUTH[name]['model']}.toml, see extra.rig.truth and "
                "recordings/README.md; regenerate with python3 analysis/make_thesis_rig_recordings.py"
            ),
        },
    }


def build(name: str, *, fast: bool, progress: bool = False):
    """Simulate one bundled run; returns (Recording, truth record)."""
    from rotorlab.rig import schedule_from_dict, simulate

    nominal, truth = truth_rotor(name)
    ranges, crit = truth_ranges(truth)
    pts = setpoints(ranges, crit)
    if fast:
        pts = pts[pts <= FAST_MAX_RPM]
    sched = schedule_from_dict(
        schedule_dict(pts, coast=not fast, name=name, ranges=ranges),
        path=f"<{Path(__file__).name}:{name}>",
    )
    record = {
        "nominal_model_file": f"analysis/models/{TRUTH[name]['model']}.toml",
        "changed_parameters": {
            k: {"nominal": getattr(nominal, k), "truth": v}
            for k, v in TRUTH[name]["changes"].items()
        },
        "runout": [
            {"order": n, "amplitude_m": a, "angle_deg": ang} for n, a, ang in TRUTH[name]["runout"]
        ],
        "truth_model": {k: v for k, v in dataclasses.asdict(truth).items() if k not in ("probes",)},
        "truth_unstable_ranges_rpm": [list(r) for r in ranges],
        "truth_critical_speeds_rpm": crit,
        "generator": "python3 analysis/make_thesis_rig_recordings.py",
    }
    cb = None
    if progress:

        def cb(f: float) -> None:
            print(f"\r  {name}: {100 * f:5.1f} %", end="", file=sys.stderr, flush=True)

    rec = simulate(truth, sched, seed=SEED, truth=record, progress=cb)
    if progress:
        print(file=sys.stderr)
    return rec, record


def main(argv: list[str] | None = None) -> int:
    """Write the recordings and print what they contain."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", default=str(ROOT / "recordings"))
    ap.add_argument("--fast", action="store_true", help="only the dwells up to 200 rpm (test mode)")
    ap.add_argument("--only", choices=("rigid", "aniso"), help="generate one run only")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from rotorlab.rig.simulation import dwell_view, write

    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name in ("rigid", "aniso"):
        if args.only and name != args.only:
            continue
        t0 = time.perf_counter()
        rec, truth = build(name, fast=args.fast, progress=sys.stderr.isatty())
        path = write(rec, out / f"thesis_rig_{name}.mcap")
        msg = (
            f"wrote {path}: {path.stat().st_size / 1e6:.2f} MB, "
            f"{rec.probes['disk_y'].n_samples} samples/probe, "
            f"{len(rec.metadata.dwell_setpoints_rpm)} dwells, "
            f"stopper contact steps {rec.simulation.contact_steps}, "
            f"truth unstable ranges {truth['truth_unstable_ranges_rpm']} rpm, "
            f"{time.perf_counter() - t0:.1f} s"
        )
        print(msg)
        if name == "aniso":
            folder = out / "thesis_rig_aniso_mat"
            if folder.exists():
                import shutil

                shutil.rmtree(folder)
            write(dwell_view(rec, keyphasor=False), folder)
            size = sum(f.stat().st_size for f in folder.iterdir())
            print(f"wrote {folder}/: {len(list(folder.iterdir()))} files, {size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
