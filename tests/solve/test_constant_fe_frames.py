"""A circular FE rotor (F.1 shaft made round, rigid bearings) is constant in BOTH frames:
eigenvalues, whirl labels and forced responses computed in the rotating frame and mapped
to the fixed frame must equal the fixed-frame ones. Independent of the hand-built 2-DOF
checks: gyroscopic disk, 24 DOFs, the model's frame conversion."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.solve.constant import eigen_constant
from rotorlab.solve.forced import response_constant

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


@pytest.fixture(scope="module")
def frames():
    fe = load_model(MODELS / "laval_rigid.toml")
    sec = fe.sections[0]
    i_mean = 0.5 * (sec.section.I_eta + sec.section.I_zeta)
    round_sec = dataclasses.replace(
        sec, section=dataclasses.replace(sec.section, I_eta=i_mean, I_zeta=i_mean)
    )
    circ = dataclasses.replace(fe, sections=type(fe.sections)([round_sec]))
    fixed, rot = circ.assemble(frame="fixed"), circ.assemble(frame="rotating")
    assert not fixed.is_periodic and not rot.is_periodic
    return fixed, rot


def _key(x):
    return x[np.lexsort((np.round(x.real, 5), np.round(x.imag, 5)))]


@pytest.mark.parametrize("omega", [0.0, 50.0, 150.0, 400.0])
def test_eigenvalues_and_whirl_agree_between_frames(frames, omega):
    fixed, rot = frames
    a, b = eigen_constant(fixed, omega), eigen_constant(rot, omega)
    # same physics, two frames: round-off only; 1e-6 rad/s against values up to ~1e4 rad/s
    assert _key(a.eigenvalues) == pytest.approx(_key(b.eigenvalues), abs=1e-6)
    if omega == 0.0:
        return
    # the gyroscopically split tilting pair: higher = forward, lower = backward, in both frames
    pos = a.eigenvalues.imag > 0
    f = a.eigenvalues.imag[pos]
    wa = a.info["whirl"][pos]
    fb = b.eigenvalues.imag[b.eigenvalues.imag > 0]
    wb = b.info["whirl"][b.eigenvalues.imag > 0]
    isolated = [i for i in range(f.size) if np.min(np.abs(np.delete(f, i) - f[i])) > 1.0][:2]
    lo, hi = sorted(isolated, key=lambda i: f[i])
    assert (wa[lo], wa[hi]) == ("backward", "forward")
    j_lo, j_hi = (int(np.argmin(np.abs(fb - f[i]))) for i in (lo, hi))
    assert (wb[j_lo], wb[j_hi]) == ("backward", "forward")


def test_gyroscopic_stiffening_of_the_forward_whirl(frames):
    fixed, _ = frames
    split = []
    for omega in (50.0, 150.0, 400.0):
        e = eigen_constant(fixed, omega)
        pos = e.eigenvalues.imag > 0
        f, w = e.eigenvalues.imag[pos], e.info["whirl"][pos]
        iso = [i for i in range(f.size) if np.min(np.abs(np.delete(f, i) - f[i])) > 1.0][:2]
        split.append(sorted((f[i], w[i]) for i in iso))
    back = [s[0][0] for s in split]
    fwd = [s[1][0] for s in split]
    assert all(s[0][1] == "backward" and s[1][1] == "forward" for s in split)
    assert back[0] > back[1] > back[2] and fwd[0] < fwd[1] < fwd[2]


@pytest.mark.parametrize("omega", [30.0, 80.0, 120.0])
def test_forced_response_agrees_between_frames(frames, omega):
    fixed, rot = frames
    ra = response_constant(fixed, omega, load="both").probe_orders
    rb = response_constant(rot, omega, load="both").probe_orders
    for probe, orders in ra.items():
        for m, x in orders.items():
            # a 24x24 solve per order in each frame; 1e-9 relative is round-off
            assert rb[probe].get(m, 0.0) == pytest.approx(x, rel=1e-9, abs=1e-15)
        for m in set(rb[probe]) - set(orders):  # e.g. a 2X the rotating frame carries: must be 0
            assert abs(rb[probe][m]) < 1e-15
