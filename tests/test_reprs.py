"""repr() of result objects: sizes and ranges in one short line, never whole arrays."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def model_results():
    from rotorlab.model import load_model
    from rotorlab.solve.campbell_diagram import campbell
    from rotorlab.solve.response import response_sweep
    from rotorlab.solve.stability_ranges import stability

    m = load_model(ROOT / "analysis" / "models" / "laval2dof_rigid.toml")
    w = np.arange(0.0, 1500.0 + 1e-9, 100.0) * np.pi / 30  # 16 speeds
    resp = response_sweep(m, w)
    return campbell(m, w), stability(m, w), resp, resp.to_ordertrack()


def _short(r) -> str:
    text = repr(r)
    assert "array(" not in text and "\n" not in text and len(text) < 400, text
    return text


def test_model_result_reprs(model_results):
    camp, stab, resp, track = (_short(r) for r in model_results)
    assert camp.startswith("CampbellResult(model='laval2dof_rigid'")
    assert "16 speeds 0 to 1500 rpm" in camp and "modes 16x2x" in camp
    # F.1/F.2 rigid Laval rotor: one unstable range 828.6-977.0 rpm (eq. 4.7)
    assert "unstable [828.6" in stab and "2 critical speeds" in stab
    assert "probes [disk_y, disk_z]" in resp and "orders [1]" in resp
    assert track.startswith("OrderTrack(source='model'") and "32 rows" in track


def test_measured_track_repr():
    from rotorlab.io import read_recording
    from rotorlab.signal.track import track

    with read_recording(ROOT / "recordings" / "sample_runup.mcap") as rec:
        res = track(rec)
    text = _short(res)
    n = len(res.rows["speed_rpm"])
    assert f"{n} rows" in text and "16 dwells, 15 ramps" in text and "keyphasor" in text
    _short(res.to_ordertrack())
