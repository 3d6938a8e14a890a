"""Acceptance: the bundled virtual-rig recordings ingest and track end to end, and
``track`` flags ``unstable`` on thesis_rig_aniso.mcap only at the unstable ranges of its
rig truth.

The truth is rebuilt from the file's own metadata (``extra.rig.truth.truth_model``), and
its unstable ranges are computed here with rotorlab.solve.stability (not read back).
Accepted: every dwell flagged ``unstable`` lies inside a truth range or at most
EDGE_RPM = 12 rpm (two of the 5 rpm refinement steps, plus the set-point scatter) beyond
its edges; there the rotor arrives unsettled from the fast approach through the ranges
below and from stopper contact in the previous dwell (those rows also carry
``transient``) or decays slowly (largest Floquet exponent -0.25 1/s at 660 rpm, against
-1.41 1/s away from the ranges). Every truth range must contain flagged dwells, and no
dwell farther away is flagged.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from rotorlab.cli import main
from rotorlab.io import read_recording
from rotorlab.model.laval import LavalRotor
from rotorlab.signal.track import track
from rotorlab.solve.stability_ranges import stability

REC = Path(__file__).resolve().parents[2] / "recordings"
EDGE_RPM = 12.0


@pytest.mark.parametrize(
    "name", ["thesis_rig_rigid.mcap", "thesis_rig_aniso.mcap", "thesis_rig_aniso_mat"]
)
def test_ingest(name, capsys):
    assert main(["ingest", str(REC / name), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    probes = {p["name"]: p for p in out["probes"]}
    assert probes["disk_y"]["unit"] == "mm" and probes["disk_z"]["direction_deg"] == 90.0
    if name.endswith(".mcap"):
        # the only findings are the simulated keyphasor dropouts (probability 0.002 per pulse)
        assert all(w.startswith("keyphasor dropout") for w in out["warnings"]), out["warnings"]
    else:  # one file per dwell: the logger stopped between dwells, no keyphasor saved
        assert len(out["probes"]) == 2 and out["probes"][0]["n_segments"] == 94
    with read_recording(REC / name) as rec:
        rig = rec.metadata.extra["rig"]
        assert rig["truth"]["changed_parameters"]  # the truth differs from the nominal model
        assert rig["schedule"]["sensors"]["noise_rms_m"] > 0
        assert rec.metadata.dwell_setpoints_rpm[0] == 50.0
        assert rec.metadata.dwell_setpoints_rpm[-1] == 1350.0


def test_mat_folder_is_the_mcap_run(tmp_path):
    """The .mat dwell folder holds the dwell records of the same run, sample for sample."""
    with (
        read_recording(REC / "thesis_rig_aniso_mat") as mat,
        read_recording(REC / "thesis_rig_aniso.mcap") as mc,
    ):
        assert not mat.has_tacho  # the thesis rig saved the two laser signals only
        segs = mat.segments("disk_y")
        assert len(segs) == len(mc.metadata.dwell_setpoints_rpm) == 94
        for k in (0, 40, 93):
            s = segs[k]
            t0 = (s.t0_ns - mc.start_ns) / 1e9
            a, b = mc.index_range("disk_y", t_start=t0, t_stop=t0 + s.n_samples / 1000.0)
            assert b - a == s.n_samples
            assert np.array_equal(
                mat.read_raw("disk_y", start=s.start, stop=s.stop),
                mc.read_raw("disk_y", start=a, stop=b),
            )


@pytest.fixture(scope="module")
def aniso_track():
    with read_recording(REC / "thesis_rig_aniso.mcap") as rec:
        truth = rec.metadata.extra["rig"]["truth"]["truth_model"]
        return track(rec).to_dataframe(), LavalRotor(**truth)


def test_track_cli_runs(tmp_path):
    out = tmp_path / "t.csv"
    assert main(["track", str(REC / "thesis_rig_rigid.mcap"), "--csv", str(out)]) == 0
    assert out.stat().st_size > 0


def test_unstable_flags_only_in_the_truth_ranges(aniso_track):
    df, truth = aniso_track
    st = stability(truth.assemble("fixed"), np.arange(30.0, 1400.1, 5.0) * np.pi / 30.0)
    ranges = st.unstable_ranges_rpm
    assert len(ranges) == 3  # the truth keeps the three ranges of thesis §4.3.4
    dwell = df[(df.segment == "dwell") & (df.order == 1)]
    flagged = sorted(
        {
            round(v, 2)
            for v, f in zip(dwell.speed_rpm, dwell["flags"], strict=True)
            if "unstable" in f
        }
    )
    assert flagged

    def distance(v):
        return min(0.0 if lo <= v <= hi else min(abs(v - lo), abs(v - hi)) for lo, hi in ranges)

    outside = [v for v in flagged if distance(v) > EDGE_RPM]
    assert outside == [], (outside, ranges)
    for lo, hi in ranges:
        assert any(lo <= v <= hi for v in flagged), (lo, hi, flagged)
    # the stable stretches between and around the ranges are not flagged
    quiet = dwell[[distance(v) > EDGE_RPM for v in dwell.speed_rpm]]
    assert len(quiet) > 100
