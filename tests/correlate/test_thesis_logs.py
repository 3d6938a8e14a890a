"""The thesis' own experimental findings (sections 4.3.3, 4.3.4) against the chapter-4 Laval
models and the FE model of Appendix F.1: every range and resonance pairing with its error,
checked against numbers computed independently here with stability()/response_sweep()."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import rotorlab
from rotorlab.model import load_model
from rotorlab.solve import response_sweep, stability
from rotorlab.units import RPM_TO_RAD_S

from .conftest import MODELS, TESTLOGS


def _independent(model_path, stiffness, grid_rpm, *, resonance_grid=None):
    """Unstable ranges (stability, edges refined to 0.01 rpm) and the solver's own refined
    2X gravity peaks (response_sweep on a 1 rpm grid), straight from rotorlab.solve."""
    m = load_model(model_path)
    kw = {} if stiffness is None else {"stiffness": stiffness}
    st = stability(m, np.asarray(grid_rpm) * RPM_TO_RAD_S, rpm_tol=0.01, **kw)
    g = np.arange(280.0, 560.0, 1.0) if resonance_grid is None else resonance_grid
    r = response_sweep(m, g * RPM_TO_RAD_S, load="gravity", flag_unstable=False, **kw)
    twos = sorted({round(p.speed_rpm, 2) for p in r.peaks if p.order == 2})
    return st.unstable_ranges_rpm, np.array(twos)


def _check(result, ranges, twos, *, n_ranges, n_res, edge_tol=0.2, res_tol=0.2):
    d = json.loads(json.dumps(result.to_dict(), allow_nan=False))  # metrics.json content
    pairs = [p for p in d["range_pairs"] if p["status"] == "paired"]
    assert len(pairs) == n_ranges
    for p in pairs:
        # the predicted range is one of the independently computed ones (edges within the
        # refinement tolerances: 0.05 rpm in correlate, 0.01 rpm here, plus grid choice)
        lo, hi = min(ranges, key=lambda r: abs(r[0] - p["predicted"]["lo_rpm"]))
        assert p["predicted"]["lo_rpm"] == pytest.approx(lo, abs=edge_tol)
        assert p["predicted"]["hi_rpm"] == pytest.approx(hi, abs=edge_tol)
        assert p["lo_error_rpm"] == pytest.approx(p["measured"]["lo_rpm"] - lo, abs=edge_tol)
        assert p["hi_error_rpm"] == pytest.approx(p["measured"]["hi_rpm"] - hi, abs=edge_tol)
        inter = max(0.0, min(hi, p["measured"]["hi_rpm"]) - max(lo, p["measured"]["lo_rpm"]))
        union = max(hi, p["measured"]["hi_rpm"]) - min(lo, p["measured"]["lo_rpm"])
        assert p["jaccard"] == pytest.approx(inter / union, abs=0.01)
    rp = [p for p in d["resonance_pairs"] if p["status"] == "paired"]
    assert len(rp) == n_res
    for p in rp:
        s = p["predicted"]["speed_rpm"]
        ref = twos[np.argmin(np.abs(twos - s))]
        assert s == pytest.approx(ref, abs=res_tol)
        assert p["error_rpm"] == pytest.approx(p["measured"]["speed_rpm"] - ref, abs=res_tol)
        assert p["error_pct"] == pytest.approx(
            100 * (p["measured"]["speed_rpm"] - ref) / ref, abs=0.1
        )
        assert p["predicted"]["unbounded"] is True  # the bundled models are undamped
        assert p["predicted"]["amplitude_m"] is None
    return d


def test_rigid_log_linearized_laval():
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_rigid.toml",
        test_log=TESTLOGS / "thesis_rigid.toml",
        stiffness="linearized",
    )
    ranges, twos = _independent(
        MODELS / "laval2dof_rigid.toml", "linearized", np.arange(50, 1351, 50.0)
    )
    d = _check(r, ranges, twos, n_ranges=1, n_res=1)
    # thesis 4.2: gravity resonance 446 rpm (eq. 4.15: 446.8), range ~829-977 rpm (fig. 4.20);
    # measured 450-500 rpm and 800-1040 rpm: +28.2 rpm (+6.3 %), edges -28.6 / +63.0 rpm
    (p,) = [p for p in d["resonance_pairs"] if p["status"] == "paired"]
    assert p["predicted"]["speed_rpm"] == pytest.approx(446.8, abs=0.1)
    assert p["error_pct"] == pytest.approx(6.3, abs=0.1)
    assert not any(x["status"] != "paired" for x in d["resonance_pairs"] + d["range_pairs"])
    rule = {x["rule"]: x for x in d["rules"]}
    assert rule["critical_speeds_within"]["passed"] is False  # 6.3 % > 5 %
    assert "+6.3 %" in rule["critical_speeds_within"]["evidence"]
    assert rule["unstable_ranges_predicted"]["passed"] is True  # Jaccard 0.62 >= 0.5


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_aniso_log_exact_laval():
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_aniso.toml",
        test_log=TESTLOGS / "thesis_aniso.toml",
        stiffness="exact",
    )
    ranges, twos = _independent(MODELS / "laval2dof_aniso.toml", "exact", np.arange(50, 1351, 25.0))
    d = _check(r, ranges, twos, n_ranges=3, n_res=2)
    # edge RMS over the six edges: an independent check with the exact Laval model gave 25.8 rpm
    e = []
    for p in d["range_pairs"]:
        e += [p["lo_error_rpm"], p["hi_error_rpm"]]
    assert d["summary"]["edge_rms_error_rpm"] == pytest.approx(math.sqrt(np.mean(np.square(e))))
    assert d["summary"]["edge_rms_error_rpm"] == pytest.approx(25.8, abs=0.1)
    # the rig is stiffer than the model (thesis 4.3.4: 475-505 vs 450 rpm): speed scale > 1
    assert d["speed_scale"]["factor"] > 1.0
    assert d["speed_scale"]["stiffness_factor"] == pytest.approx(d["speed_scale"]["factor"] ** 2)


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_aniso_log_linearized_laval():
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_aniso.toml",
        test_log=TESTLOGS / "thesis_aniso.toml",
        stiffness="linearized",
    )
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    ranges, twos = _independent(
        MODELS / "laval2dof_aniso.toml", "linearized", np.arange(50, 1351, 25.0)
    )
    # the linearized model has a narrow parametric range at its second gravity resonance
    # (~448.7-451.0 rpm): the 25 rpm grid point 450 rpm lies in it, so that peak is not a
    # resonance a rig could dwell at. The measured 475-505 rpm band then has no counterpart
    # within 20 % -- a finding, stated as a warning -- and the narrow range is predicted-only
    _check(r, ranges, twos, n_ranges=3, n_res=1)
    st = {
        (p["status"], (p["measured"] or p["predicted"])["speed_rpm"]) for p in d["resonance_pairs"]
    }
    assert ("measured_only", 490.0) in st
    assert any("490.0 rpm has no predicted counterpart" in w for w in d["warnings"])
    narrow = [p for p in d["range_pairs"] if p["status"] == "predicted_only"]
    assert (
        len(narrow) == 1 and narrow[0]["predicted"]["hi_rpm"] - narrow[0]["predicted"]["lo_rpm"] < 5
    )
    assert any(abs(lo - narrow[0]["predicted"]["lo_rpm"]) < 0.2 for lo, _hi in ranges)


@pytest.mark.slow  # 1 s on a loaded 2-core machine
def test_rigid_log_fe_model():
    r = rotorlab.correlate(
        model=MODELS / "laval_rigid.toml", test_log=TESTLOGS / "thesis_rigid.toml"
    )
    ranges, twos = _independent(MODELS / "laval_rigid.toml", None, np.arange(50, 1351, 50.0))
    d = _check(r, ranges, twos, n_ranges=1, n_res=1)
    # FE (flexible, distributed mass): 439.1 rpm 2X (Table 7.1 region), range 814-960 rpm
    (p,) = [p for p in d["resonance_pairs"] if p["status"] == "paired"]
    assert p["predicted"]["speed_rpm"] == pytest.approx(439.1, abs=0.1)


@pytest.mark.slow
def test_aniso_log_fe_model_coarse_grid():
    # Hill on the FE model is slow (~1 s per speed): a 20 rpm grid over 300-1040 rpm
    grid = np.arange(300.0, 1041.0, 20.0)
    r = rotorlab.correlate(
        model=MODELS / "laval_aniso.toml",
        test_log=TESTLOGS / "thesis_aniso.toml",
        speeds_rpm=grid,
        campbell=False,
    )
    ranges, twos = _independent(
        MODELS / "laval_aniso.toml", None, grid, resonance_grid=np.arange(300.0, 480.0, 4.0)
    )
    _check(r, ranges, twos, n_ranges=3, n_res=2, edge_tol=0.3, res_tol=0.3)
