"""Acceptance: noise-free simulated dwells agree with Hill's forced response to 1e-4.

A stable dwell, integrated in the fixed frame from rest and tracked with
``rotorlab.signal.track.track`` (keyphasor reference, whole revolutions), must give the
same 1X and 2X complex amplitudes (amplitude and phase lag, docs/conventions.md) as the
harmonic balance of the same model and the same loads (unbalance + gravity). The
damping is raised so that the start transient has decayed below 1e-6 of the response
when the record starts (decay rate d / 2m = 4.7 1/s for the Laval rotor, settle 6 s:
e^-28); the remaining error is the integrator's, measured 1e-7..4e-6 (Laval, FE) at
h = 0.5 ms, so the bound 1e-4 holds with margin.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.model.system import PeriodicMatrix
from rotorlab.rig import schedule_from_dict, simulate
from rotorlab.signal.track import track
from rotorlab.solve.hill import response_hill

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
TOL = 1e-4


def _dwell(rpm, *, settle=6.0, revs=40, fs=2000.0):
    return schedule_from_dict(
        {
            "logger": {"sample_rate_hz": fs, "unit": "m"},
            "run": {"ramp_rate_rpm_per_s": 400.0},
            "steps": [{"kind": "dwell", "speed_rpm": rpm, "settle_s": settle, "revolutions": revs}],
        }
    )


def _errors(system, rec):
    rows = track(rec, orders=(0, 1, 2)).to_dataframe()
    out = []
    for _, row in rows.iterrows():
        if row["order"] == 0:
            continue
        hill = response_hill(system, row["speed_rpm"] * np.pi / 30.0, load="both")
        x_hill = hill.probe_orders[row["probe"]][row["order"]]
        x_sim = row["amplitude_m"] * np.exp(-1j * np.radians(row["phase_deg"]))
        out.append(
            (row["probe"], row["order"], abs(x_sim - x_hill) / abs(x_hill), row["flags"], row)
        )
    return out


@pytest.mark.parametrize("name", ["laval2dof_aniso", "laval2dof_rigid"])
@pytest.mark.parametrize("rpm", [300.0, 1200.0])
def test_laval_dwell_matches_hill(name, rpm):
    rotor = dataclasses.replace(load_model(MODELS / f"{name}.toml"), d_ext_y=20.0, d_ext_z=20.0)
    rotor = dataclasses.replace(rotor, unbalance_phase_deg=40.0)  # phase reference is exercised
    rec = simulate(rotor, _dwell(rpm), seed=0)
    errs = _errors(rotor.assemble("fixed"), rec)
    assert len(errs) == 4  # two probes x (1X, 2X)
    for probe, order, err, flags, _ in errs:
        assert err < TOL, (probe, order, err)
        assert "unstable" not in flags


def test_phase_lag_convention_of_the_unbalance_angle():
    """1X phase lag moves by the unbalance angle: +40 deg of unbalance (about +x, rotation
    positive) is reached 40 deg of rotation earlier, so the lag drops by 40 deg (circular
    shaft, so that the unbalance angle relative to the principal axes does not matter)."""
    nominal = load_model(MODELS / "laval2dof_rigid.toml")
    base = dataclasses.replace(
        nominal, k_zeta_s=nominal.k_eta_s, d_ext_y=20.0, d_ext_z=20.0, gravity=0.0
    )
    ph = []
    for delta in (0.0, 40.0):
        rec = simulate(dataclasses.replace(base, unbalance_phase_deg=delta), _dwell(300.0), seed=0)
        df = track(rec, orders=(1,)).to_dataframe()
        ph.append(float(df[df.probe == "disk_y"].phase_deg.iloc[0]))
    assert (ph[0] - ph[1]) % 360.0 == pytest.approx(40.0, abs=1e-3)


@pytest.mark.slow
def test_fe_dwell_matches_hill():
    """FE model (laval_aniso.toml, 28 DOFs) with mass-proportional damping 16 M (decay 8 1/s)."""
    rotor = load_model(MODELS / "laval_aniso.toml")
    s = rotor.assemble("fixed")
    m0 = np.real(s.M.harmonics(0.0)[0])
    s = dataclasses.replace(s, C=s.C + PeriodicMatrix.constant(16.0 * m0))
    rec = simulate(s, _dwell(500.0, settle=1.5, revs=20, fs=1000.0), seed=0)
    assert rec.simulation.scheme == "cf4"  # stiff: h |lambda|max >> 1
    errs = _errors(s, rec)
    assert len(errs) == 4
    for probe, order, err, _, _ in errs:
        assert err < TOL, (probe, order, err)
