"""Integrator accuracy: fourth-order convergence on a ramp, and a tracked ramp through a
resonance that does not change when the step is refined.

Convergence: the state after a 600 -> 1000 rpm ramp (angular acceleration, so the
tangential unbalance term and psi(t) in closed form are exercised) is compared with a
reference at h/16; halving h must divide the error by 2^4 = 16 (both Magnus schemes are
fourth order). Measured ratios 15.9-16.1; accepted 13-19 (the pre-asymptotic range).

Ramp: 400 -> 1100 rpm at 25 rpm/s through the two resonances of the damped anisotropic
rotor (668, 903 rpm), tracked by ``rotorlab.signal.track.track``'s ramp path at the
logger rate 1 kHz (step 1 ms) and at 4 substeps (0.25 ms): the tracked 1X complex
amplitudes must agree to 1e-3 of the largest 1X (the issue's bound).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.rig import schedule_from_dict, simulate
from rotorlab.rig.integrate import LinearRig, integrate
from rotorlab.rig.profile import RPM, SpeedProfile
from rotorlab.signal.track import track

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def _rotor(d=20.0):
    return dataclasses.replace(load_model(MODELS / "laval2dof_aniso.toml"), d_ext_y=d, d_ext_z=d)


def _final(rig, h, t_end, scheme):
    n = int(round(t_end / h))
    x0 = np.array([1e-4, -2e-4, 0.0, 0.0])
    last = None
    for c in integrate(rig, step_s=h, n_steps=n, x0=x0, scheme=scheme):
        last = c.q[-1]
    return last


@pytest.mark.parametrize("scheme", ["magnus4", "cf4"])
def test_fourth_order_convergence_on_a_ramp(scheme):
    prof = SpeedProfile()
    prof.hold(0.0, start_rad_s=600 * RPM)
    prof.ramp(1000 * RPM, 400 * RPM)  # 1 s ramp
    rig = LinearRig(_rotor(2.0).assemble("fixed"), prof)
    t_end = 1.0
    h0 = 4e-3
    ref = _final(rig, h0 / 16, t_end, scheme)
    errs = [np.linalg.norm(_final(rig, h0 / 2**k, t_end, scheme) - ref) for k in range(3)]
    ratios = [errs[k] / errs[k + 1] for k in range(2)]
    assert all(13.0 < r < 19.0 for r in ratios), (errs, ratios)
    assert errs[-1] / np.linalg.norm(ref) < 1e-5


def test_constant_coefficients_are_exact_whatever_the_step():
    """Circular shaft, isotropic rigid bearings, gravity only, constant speed: A~ is
    constant, one step of any length is the exact exponential."""
    nominal = load_model(MODELS / "laval2dof_rigid.toml")
    rotor = dataclasses.replace(
        nominal, k_zeta_s=nominal.k_eta_s, unbalance=0.0, d_ext_y=3.0, d_ext_z=3.0
    )
    prof = SpeedProfile()
    prof.hold(2.0, start_rad_s=500 * RPM)
    rig = LinearRig(rotor.assemble("fixed"), prof)
    a = _final(rig, 0.5, 2.0, "magnus4")
    b = _final(rig, 1e-3, 2.0, "magnus4")
    assert np.allclose(a, b, rtol=1e-10, atol=1e-15)
    # independent check: scipy's matrix exponential of the constant A~ over 2 s
    import scipy.linalg as sla

    x = sla.expm(2.0 * rig.matrices(np.zeros(1))[0]) @ np.array([1e-4, -2e-4, 0.0, 0.0, 1.0])
    assert np.allclose(b, x[:2], rtol=1e-9, atol=1e-15)


def _ramp_track(substeps):
    sched = schedule_from_dict(
        {
            "logger": {"sample_rate_hz": 1000.0, "unit": "m"},
            "integration": {"substeps": substeps},
            "steps": [
                {"kind": "dwell", "speed_rpm": 400.0, "settle_s": 2.0, "revolutions": 4},
                {"kind": "ramp", "to_rpm": 1100.0, "rate_rpm_per_s": 25.0, "logged": True},
            ],
        }
    )
    rec = simulate(_rotor(20.0), sched, seed=0, logger="continuous")
    df = track(rec, orders=(1,)).to_dataframe()
    df = df[df.segment == "ramp"]
    return df, rec


def test_tracked_ramp_through_resonance_converges():
    a, rec = _ramp_track(1)
    b, _ = _ramp_track(4)
    assert len(a) == len(b) > 100
    assert a.speed_rpm.min() < 600 and a.speed_rpm.max() > 1000
    za = a.amplitude_m.to_numpy() * np.exp(-1j * np.radians(a.phase_deg.to_numpy()))
    zb = b.amplitude_m.to_numpy() * np.exp(-1j * np.radians(b.phase_deg.to_numpy()))
    scale = np.max(np.abs(zb))
    peak = a.speed_rpm.to_numpy()[np.argmax(np.abs(zb))]
    assert 640 < peak < 930  # the ramp passes a resonance
    assert np.max(np.abs(za - zb)) / scale < 1e-3


def test_no_unstable_range_at_this_damping():
    """The ramp test's rotor (d = 20 N s/m) is stable over the ramp: a resonance, not an instability."""
    from rotorlab.solve.stability_ranges import stability

    st = stability(_rotor(20.0).assemble("fixed"), np.arange(400.0, 1101.0, 10.0) * RPM)
    assert st.unstable_ranges_rpm == []
