"""The bundled virtual-rig recordings correlated with their nominal models: the verdict a
test engineer expects, checked against the rig truth (recordings/README.md and each file's
``extra.rig.truth``). The nominal models differ from the truth on purpose (aniso: k_y
+4 %, damping 6 N s/m vs 0, unbalance 1.10e-4 kg m at 310 deg vs 2.125e-3 at 0; rigid:
2 MN/m bearings vs rigid), so model-vs-measurement errors of a few rpm are real."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rotorlab
from rotorlab.io import read_recording

ROOT = Path(__file__).resolve().parents[2]
REC = ROOT / "recordings"
MODELS = ROOT / "analysis" / "models"


def _truth(name):
    with read_recording(REC / f"thesis_rig_{name}.mcap") as rec:
        t = rec.metadata.extra["rig"]["truth"]
        dirs = {n: float(p.direction_deg) for n, p in rec.probes.items()}
    return t, dirs


@pytest.fixture(scope="module")
def aniso():
    return rotorlab.correlate(
        recording=REC / "thesis_rig_aniso.mcap", model=MODELS / "laval2dof_aniso.toml"
    )


@pytest.fixture(scope="module")
def rigid():
    return rotorlab.correlate(
        recording=REC / "thesis_rig_rigid.mcap", model=MODELS / "laval2dof_rigid.toml"
    )


def _pairs(r, status="paired"):
    return [p for p in r.range_pairs if p.status == status]


@pytest.mark.slow  # 6 s on a loaded 2-core machine
def test_aniso_verdict(aniso):
    # 2X gravity resonances paired (measured dwell peaks ~337/450 rpm vs predicted
    # 333.9/449.8 rpm; within 1 %: the rig's k_y is 4 % stiffer -> ~2 % at the y mode)
    two = {p.measured.probe: p for p in aniso.resonance_pairs if p.status == "paired"}
    assert set(two) == {"disk_y", "disk_z"}
    assert all(p.measured.order == 2 and abs(p.error_pct) < 1.0 for p in two.values())
    # no measured 1X resonance: both 1X criticals lie inside unstable ranges
    assert not [r for r in aniso.measured_resonances if r.order == 1]
    assert not [p for p in aniso.resonance_pairs if p.status == "measured_only"]
    # the three unstable ranges, each paired, Jaccard > 0.5, no measured-only range
    assert len(aniso.measured_ranges) == 3 and len(_pairs(aniso)) == 3
    assert not _pairs(aniso, "measured_only")
    assert all(p.jaccard > 0.5 for p in _pairs(aniso))
    assert not any("has no predicted counterpart" in w for w in aniso.warnings)


@pytest.mark.slow  # 17 s on a loaded 2-core machine
def test_measured_ranges_against_the_rig_truth(aniso, rigid):
    # measured edges (midway between dwells, +-2.5 rpm at the 5 rpm refinement steps) vs
    # the truth model's own ranges: within 5 rpm (half a step plus one dwell flagged just
    # outside an edge, e.g. rigid 975 rpm vs 972.9), except where the rig's rotor sits
    # unsettled on a range edge (aniso 870-880 rpm: rotor on the stopper but steady,
    # seen only at 885 rpm: 11.8 rpm); every edge within 12.5 rpm
    for r, name in ((aniso, "aniso"), (rigid, "rigid")):
        truth, _ = _truth(name)
        tr = sorted(truth["truth_unstable_ranges_rpm"])
        got = sorted((g.lo_rpm, g.hi_rpm) for g in r.measured_ranges)
        assert len(got) == len(tr)
        err = np.abs(np.array(got) - np.array(tr)).ravel()
        assert err.max() < 12.5, (got, tr)
        assert np.sum(err > 5.0) <= (1 if name == "aniso" else 0), (got, tr)


@pytest.mark.slow  # shares a module fixture: one real correlation of a rig recording (~4-6 s)
def test_rigid_verdict(rigid):
    (p,) = _pairs(rigid)
    assert not _pairs(rigid, "measured_only")
    # truth 828.1-972.9 rpm, nominal prediction 828.6-977.0 rpm
    assert p.jaccard > 0.9
    assert abs(p.measured.lo_rpm - p.predicted.lo_rpm) < 3.0
    assert abs(p.measured.hi_rpm - p.predicted.hi_rpm) < 3.0
    two = [q for q in rigid.resonance_pairs if q.status == "paired"]
    assert two and all(q.measured.order == 2 and abs(q.error_pct) < 1.0 for q in two)
    assert not [q for q in rigid.resonance_pairs if q.status == "measured_only"]


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_track_and_correlation_see_the_same_features(aniso, rigid):
    # one rule: rotorlab track's ranges are the outermost unstable dwells of the
    # correlation's measured ranges (edges midway, +- half the spacing)
    from rotorlab.signal.track import track

    for r, name in ((aniso, "aniso"), (rigid, "rigid")):
        with read_recording(REC / f"thesis_rig_{name}.mcap") as rec:
            mt = track(rec)
        inner = [
            (g.lo_rpm + g.lo_uncertainty_rpm, g.hi_rpm - g.hi_uncertainty_rpm)
            for g in r.measured_ranges
        ]
        np.testing.assert_allclose(np.array(mt.unstable_ranges_rpm), np.array(inner), atol=1e-9)
        m1 = sorted((x.probe, round(x.speed_rpm)) for x in r.measured_resonances if x.order == 1)
        t1 = sorted((x.probe, round(x.speed_rpm)) for x in mt.resonances)
        assert m1 == t1


@pytest.mark.slow  # shares a module fixture: one real correlation of a rig recording (~4-6 s)
@pytest.mark.parametrize("name", ["aniso", "rigid"])
def test_unbalance_and_runout_against_the_truth(name, aniso, rigid):
    # nominal models (undamped; aniso k_y 4 % soft, rigid bearings 2 MN/m): the fit uses
    # dwells 5 % outside the predicted unstable ranges with relative residuals and a
    # soft-L1 loss. Accepted: 5 % / 5 deg of the truth (measured: aniso 1.100e-4 kg m at
    # 310.4 deg vs 1.10e-4 at 310; rigid 1.270e-4 at 34.8 deg vs 1.30e-4 at 35)
    res = {"aniso": aniso, "rigid": rigid}[name]
    truth, dirs = _truth(name)
    t = truth["truth_model"]
    (f,) = res.unbalance_fit
    assert f.magnitude_kg_m == pytest.approx(t["unbalance"], rel=0.05)
    dang = (f.angle_deg - t["unbalance_phase_deg"] + 180.0) % 360.0 - 180.0
    assert abs(dang) < 5.0
    # the 1X runout, fitted jointly (truth aniso 18 um at 75 deg, rigid 12 um at 120 deg
    # from the rotor reference): a probe at direction th sees it with phase lag th - angle
    # (rotorlab.rig.sensors.runout_signal, positive rotation)
    (ro,) = [r for r in truth["runout"] if r["order"] == 1]
    fits = {r.probe: r for r in res.runout_fit}
    assert set(fits) == set(dirs)
    for p, r in fits.items():
        assert r.amplitude_m == pytest.approx(ro["amplitude_m"], abs=1e-6)  # within 1 um
        lag = (dirs[p] - ro["angle_deg"]) % 360.0
        assert abs((r.phase_deg - lag + 180.0) % 360.0 - 180.0) < 3.0
