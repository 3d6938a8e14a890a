"""Acceptance: free responses grow / decay at the Floquet rate; growth ends on the stopper.

The free response (no loads) from a small initial displacement is integrated at a
constant speed. Its radius at the disk is ``r(t)^2 = e^{2 sigma t} Q(t)`` once the modes with
the largest real part of the exponent dominate, ``Q`` a trigonometric sum over their
frequencies and 2 Omega images; sigma is fitted by variable projection over the stretch
where ``r`` grows from 1e-4 to 1e-3 m (decay: from 1e-3 m down for 6 s). The fitted slope must equal the largest real part of the Floquet
exponents (rotorlab.solve.floquet.eigen_floquet) within 2 % (the required bound; measured
better than 0.1 %). Inside the range the stopper then holds the rotor: the radius stays
within the clearance plus the contact spring's compression at impact.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.rig import Stopper, schedule_from_dict, simulate
from rotorlab.solve.floquet import eigen_floquet

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
CLEARANCE = 3e-3


def _free_run(rotor, rpm, seconds, *, x0, stopper=None, fs=2000.0):
    sched = schedule_from_dict(
        {
            "logger": {"sample_rate_hz": fs, "unit": "m"},
            "steps": [{"kind": "dwell", "speed_rpm": rpm, "settle_s": 0.0, "record_s": seconds}],
        }
    )
    # start directly at speed: no ramp
    sched = dataclasses.replace(sched, start_rpm=rpm)
    rec = simulate(rotor, sched, seed=0, loads=(), x0=x0, stopper=stopper or False)
    y = rec.read("disk_y").samples
    z = rec.read("disk_z").samples
    t = np.arange(y.size) / fs
    return t, np.hypot(y, z), rec


def _rate(t, r, omega, freqs, lo, hi):
    """Growth rate sigma of ``r^2 = e^{2 sigma t} Q(t)`` on the stretch from the first time
    ``r > lo`` to the first time ``r > hi`` (decay: reversed), where ``Q`` is a
    trigonometric sum over the frequencies ``2k Omega`` and ``f_i +- f_j + 2k Omega``
    (``f_i`` = the frequencies of the exponents with the largest real part): variable projection, ``sigma`` by
    bounded scalar minimisation, the trigonometric coefficients by linear least squares."""
    from scipy.optimize import minimize_scalar

    above_lo, above_hi = np.flatnonzero(r > lo), np.flatnonzero(r > hi)
    if r[-1] > r[0]:
        a, b = above_lo[0], above_hi[0]
    else:
        a, b = above_hi[-1], above_lo[-1]
    tt, rr = t[a:b], r[a:b] ** 2
    pairs = {round(abs(a + sg * b), 9) for a in freqs for b in freqs for sg in (1, -1)}
    f = sorted({abs(p + 2 * k * omega) for p in pairs | {0.0} for k in range(-4, 5)})
    cols = []
    for w in f:
        cols += [np.cos(w * tt), np.sin(w * tt)] if w else [np.ones_like(tt)]
    basis = np.column_stack(cols)
    t0 = tt[0]

    def resid(sig):
        m = basis * np.exp(2 * sig * (tt - t0))[:, None]
        c, *_ = np.linalg.lstsq(m, rr, rcond=None)
        return float(np.sum((m @ c - rr) ** 2) / np.sum(rr**2))

    res = minimize_scalar(resid, bounds=(-20.0, 20.0), method="bounded", options={"xatol": 1e-6})
    return float(res.x), float(np.ptp(tt))


def _floquet_rate(rotor, omega):
    """Largest real part of the Floquet exponents and the frequencies of the exponents
    that have it (to 1e-6 1/s)."""
    lam = eigen_floquet(rotor.assemble("fixed"), omega).eigenvalues
    top = float(np.max(lam.real))
    return top, sorted({round(abs(float(v.imag)), 9) for v in lam if v.real > top - 1e-6})


@pytest.mark.parametrize(
    ("name", "rpm"),
    [("laval2dof_rigid", 905.0), ("laval2dof_aniso", 780.0), ("laval2dof_aniso", 900.0)],
)
def test_growth_at_floquet_rate_until_the_stopper(name, rpm):
    rotor = dataclasses.replace(
        load_model(MODELS / f"{name}.toml"), d_ext_y=2.0, d_ext_z=2.0, gravity=0.0
    )
    omega = rpm * np.pi / 30.0
    sigma, freqs = _floquet_rate(rotor, omega)
    assert sigma > 0.5  # inside an unstable range
    stop = Stopper(clearance_m=CLEARANCE, stiffness_N_per_m=2e6, centre_m=(0.0, 0.0))
    seconds = np.log(CLEARANCE / 1e-6) / sigma + 3.0
    t, r, rec = _free_run(rotor, rpm, seconds, x0=np.array([1e-6, 1e-6, 0.0, 0.0]), stopper=stop)
    fit, span = _rate(t, r, omega, freqs, 1e-4, 1e-3)
    assert span > 0.3
    assert fit == pytest.approx(sigma, rel=0.02), (fit, sigma)
    # held by the stopper: the rotor reaches the ring and growth stops there; impacts
    # compress the contact spring by v sqrt(m / k_c) ~ 0.25 mm at most (v ~ 0.25 m/s)
    assert rec.simulation.contact_steps > 0
    assert CLEARANCE < r.max() < CLEARANCE * 1.15
    last, before = r[t > t[-1] - 1.0], r[(t > t[-1] - 2.0) & (t <= t[-1] - 1.0)]
    assert last.max() < 1.05 * before.max()


@pytest.mark.slow  # 1 s on a loaded 2-core machine
@pytest.mark.parametrize(("name", "rpm"), [("laval2dof_rigid", 500.0), ("laval2dof_aniso", 1200.0)])
def test_decay_at_floquet_rate_outside(name, rpm):
    rotor = dataclasses.replace(
        load_model(MODELS / f"{name}.toml"), d_ext_y=2.0, d_ext_z=2.0, gravity=0.0
    )
    omega = rpm * np.pi / 30.0
    sigma, freqs = _floquet_rate(rotor, omega)
    assert sigma < 0
    t, r, _ = _free_run(rotor, rpm, 8.0, x0=np.array([1e-3, 0.5e-3, 0.0, 0.0]))
    fit, span = _rate(t, r, omega, freqs, 1e-3 * np.exp(sigma * 7.0), 1e-3 * np.exp(sigma * 1.0))
    assert span > 4.0
    assert fit == pytest.approx(sigma, rel=0.02), (fit, sigma)
