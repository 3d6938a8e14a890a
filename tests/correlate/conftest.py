"""Fixtures for the correlation tests: model files with known truth and a synthetic
recording of the "true" model (a stepped run-up written with Recording.from_arrays and the
MCAP writer, from rotorlab's Hill steady-state response plus noise)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model.params import dump_toml, resolve, set_values

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "analysis" / "models"
TESTLOGS = ROOT / "analysis" / "testlogs"

#: the known truth of the synthetic recording
K_Y_NOMINAL = 11520.0  # N/m, each bearing (Table F.4): the nominal model
K_Y_TRUE = 12800.0  # N/m: the nominal model is 10 % low
U_NOMINAL = 2.125e-3  # kg m (m * eps, eps = 1 mm) in the nominal model
U_TRUE = 2.125e-5  # kg m: the nominal unbalance is 100 x the true one
ANGLE_TRUE_DEG = 40.0
DAMPING = 12.0  # N s/m external damping at the disk, both models (D ~ 3 %)
NOISE_M = 1e-6  # rms probe noise
FS_HZ = 2000.0


def write_model(path: Path, values: dict[str, float], base: str = "laval2dof_aniso") -> Path:
    """A copy of a bundled model file with ``{key path: value}`` set."""
    data = tomllib.loads((MODELS / f"{base}.toml").read_text())
    refs = {resolve(data, k): v for k, v in values.items()}
    path.write_text(dump_toml(set_values(data, refs), header=f"test model from {base}.toml"))
    return path


def synth_recording(model_path: Path, rpms: np.ndarray, *, seed: int = 7, dwell_s: float = 2.0):
    """Stepped run-up of ``model_path``: dwells at ``rpms`` (>= 12 revolutions each), short
    linear ramps between them; probe signal = sum over orders of Re(X_m exp(j m theta)) of
    the Hill steady state (quasi-steady on the ramps), + white noise; one keyphasor pulse
    per revolution at theta = 2 pi k."""
    from rotorlab.io import Recording
    from rotorlab.model import load_model
    from rotorlab.solve import response_sweep
    from rotorlab.units import RPM_TO_RAD_S

    model = load_model(model_path)
    r = response_sweep(
        model, rpms * RPM_TO_RAD_S, load="both", refine_peaks=False, flag_unstable=False
    )
    rng = np.random.default_rng(seed)
    t_b, rpm_b = [0.0], [rpms[0]]
    for s in rpms:
        if len(t_b) > 1:
            t_b.append(t_b[-1] + 0.3)
            rpm_b.append(s)
        t_b.append(t_b[-1] + max(dwell_s, 12 * 60.0 / s))
        rpm_b.append(s)
    t_b, rpm_b = np.array(t_b), np.array(rpm_b)
    n = int(t_b[-1] * FS_HZ)
    t = np.arange(n) / FS_HZ
    rpm = np.interp(t, t_b, rpm_b)
    theta = np.concatenate(([0.0], np.cumsum(0.5 * (rpm[1:] + rpm[:-1]) * RPM_TO_RAD_S / FS_HZ)))
    probes = {}
    for p, orders in r.probe_orders.items():
        sig = np.zeros(n)
        for m, x in orders.items():
            xi = np.interp(rpm, rpms, x.real) + 1j * np.interp(rpm, rpms, x.imag)
            sig += (xi * np.exp(1j * m * theta)).real
        sig += NOISE_M * rng.standard_normal(n)
        d = {q.name: q.direction_deg for q in model.probes}[p]
        probes[p] = {
            "samples": sig,
            "sample_rate_hz": FS_HZ,
            "direction_deg": d,
            "axial_position_m": 0.223,
            "unit": "m",
        }
    k = np.arange(1, int(theta[-1] / (2 * np.pi)) + 1)
    pulses = np.interp(2 * np.pi * k, theta, t)
    return Recording.from_arrays(
        probes,
        tacho_times_s=pulses,
        metadata={"notes": f"SYNTHETIC truth recording of {model_path.name}"},
    )


@pytest.fixture(scope="session")
def truth(tmp_path_factory):
    """Nominal and true model files and the MCAP recording of the true model."""
    from rotorlab.io import write_recording

    d = tmp_path_factory.mktemp("truth")
    nominal = write_model(d / "nominal.toml", {"damping.external_N_s_per_m": DAMPING})
    true = write_model(
        d / "true.toml",
        {
            "damping.external_N_s_per_m": DAMPING,
            "bearings.k_y_N_per_m": K_Y_TRUE,
            "disk.unbalance_kg_m": U_TRUE,
            "disk.unbalance_phase_deg": ANGLE_TRUE_DEG,
        },
    )
    rpms = np.arange(150.0, 760.0, 10.0)  # 2X and 1X resonances of both models inside
    rec = synth_recording(true, rpms)
    path = write_recording(rec, d / "truth.mcap")
    return {"nominal": nominal, "true": true, "recording": path, "rpms": rpms}
