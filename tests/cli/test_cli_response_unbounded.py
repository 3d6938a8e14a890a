"""`rotorlab response` on an undamped model: peaks reported as unbounded with their speed,
unstable speeds listed (text and JSON)."""

import json
from pathlib import Path

import pytest

from rotorlab.cli import main

ANISO2 = str(Path(__file__).resolve().parents[2] / "analysis" / "models" / "laval2dof_aniso.toml")


@pytest.mark.slow  # 3 s on a loaded 2-core machine
def test_undamped_response_text_and_json(capsys):
    assert main(["response", ANISO2, "--rpm", "300:1000:10", "--load", "gravity"]) == 0
    out = capsys.readouterr().out
    # 2X gravity resonances of the undamped model (thesis 4.2: ~330 and ~450 rpm)
    lines = [ln for ln in out.splitlines() if ln.strip().startswith("disk_z") and " 2 " in ln]
    assert any("333.8" in ln and "unbounded" in ln for ln in lines), out
    assert "grows without bound" in out
    # unstable grid runs (thesis 4.3.4 measured 615-695, 760-820, 870-990 rpm)
    assert "unstable grid speeds [rpm]: 660-680, 760-800, 870-940" in out
    assert main(["response", ANISO2, "--rpm", "300:1000:10", "--load", "gravity", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["unstable_speeds_rpm"][:3] == [660.0, 670.0, 680.0]
    assert all(p["unbounded"] and p["amplitude_m"] is None for p in d["peaks"])
