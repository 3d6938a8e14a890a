"""Model updating against the thesis' experimental ranges."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

import rotorlab
from rotorlab.model.modelfile import model_from_data
from rotorlab.solve import stability
from rotorlab.units import RPM_TO_RAD_S

from .conftest import MODELS, TESTLOGS

RIGID_KEYS = "shaft.I_eta_m4,shaft.I_zeta_m4"


def test_rigid_update_fits_range_and_resonance():
    # rigid bearings, linearized (constant coefficients: fast): the shaft's two second moments
    # set the gravity resonance (mean stiffness) and the unstable range (its edges are the
    # two bending natural speeds), 3 residuals for 2 parameters
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_rigid.toml",
        test_log=TESTLOGS / "thesis_rigid.toml",
        stiffness="linearized",
        update=RIGID_KEYS,
    )
    u = r.update
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["update"]["n_evaluations"] == u.n_evaluations > 2
    assert u.converged and not any(p.at_bound for p in u.parameters)
    assert u.after["chi2"] < u.before["chi2"]
    assert u.after["edge_rms_error_rpm"] < u.before["edge_rms_error_rpm"]
    # independent check: the updated model file's own stability range gives the after edges
    data = tomllib.loads(u.updated_model_toml)
    model = model_from_data(data, "updated.toml")
    st = stability(
        model, np.arange(50.0, 1351.0, 50.0) * RPM_TO_RAD_S, stiffness="linearized", rpm_tol=0.01
    )
    ((lo, hi),) = st.unstable_ranges_rpm
    (pair,) = [p for p in u.range_pairs_after if p.status == "paired"]
    assert pair.predicted.lo_rpm == pytest.approx(lo, abs=0.1)
    assert pair.predicted.hi_rpm == pytest.approx(hi, abs=0.1)
    rms = math.sqrt(((800.0 - lo) ** 2 + (1040.0 - hi) ** 2) / 2)
    assert u.after["edge_rms_error_rpm"] == pytest.approx(rms, abs=0.1)
    for p in u.parameters:
        assert math.isfinite(p.std) and p.std > 0 and p.unit == "m4"
        key = p.key.split(".")[1]
        assert data["shaft"][key] == pytest.approx(p.final)
    # the header states what changed
    assert u.updated_model_toml.startswith(
        "# Updated by rotorlab correlate from laval2dof_rigid.toml"
    )


def test_parameter_at_bound_is_reported():
    # the rig is stiffer than the model: capping I_eta and I_zeta at +1 % must hit the bounds
    i_eta, i_zeta = 1.4082e-10, 1.9576e-10
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_rigid.toml",
        test_log=TESTLOGS / "thesis_rigid.toml",
        stiffness="linearized",
        update=[
            f"shaft.I_eta_m4={0.9 * i_eta}:{1.01 * i_eta}",
            f"shaft.I_zeta_m4={0.9 * i_zeta}:{1.01 * i_zeta}",
        ],
    )
    hit = [p for p in r.update.parameters if p.at_bound]
    assert hit and all(p.final == pytest.approx(p.upper) for p in hit)
    assert all(math.isnan(p.std) for p in hit)
    assert any("upper bound" in w and "shaft.I_" in w for w in r.warnings)


def test_non_convergence_is_a_stated_warning():
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_rigid.toml",
        test_log=TESTLOGS / "thesis_rigid.toml",
        stiffness="linearized",
        update=RIGID_KEYS,
        update_options={"max_nfev": 2},
    )
    assert not r.update.converged
    assert any("did not converge" in w for w in r.warnings)


@pytest.mark.slow
def test_aniso_update_exact_laval():
    # bearing stiffness, both second moments and the external damping free (thesis 4.3.4 log)
    keys = "bearings.k_y_N_per_m,shaft.I_eta_m4,shaft.I_zeta_m4,damping.external_N_s_per_m=0:5"
    r = rotorlab.correlate(
        model=MODELS / "laval2dof_aniso.toml",
        test_log=TESTLOGS / "thesis_aniso.toml",
        stiffness="exact",
        update=keys,
        campbell=False,
    )
    u = r.update
    par = {p.key: p for p in u.parameters}
    # before: the 25.8 rpm of the independent check; after: ~10 rpm (an independent check
    # reached 9.6 rpm with k_y -8 %, I_eta -8 %, I_zeta +17 %, almost no damping)
    assert u.before["edge_rms_error_rpm"] == pytest.approx(25.8, abs=0.1)
    assert u.after["edge_rms_error_rpm"] < 11.0
    assert par["bearings.k_y_N_per_m"].final / 11520.0 == pytest.approx(0.92, abs=0.03)
    assert par["shaft.I_eta_m4"].final / 1.4082e-10 == pytest.approx(0.92, abs=0.04)
    assert par["shaft.I_zeta_m4"].final / 1.9576e-10 == pytest.approx(1.17, abs=0.03)
    assert par["damping.external_N_s_per_m"].final < 0.05  # essentially undamped
    # independent: the updated file's own stability ranges are the "after" ranges
    model = model_from_data(tomllib.loads(u.updated_model_toml), "updated.toml")
    st = stability(
        model, np.arange(50.0, 1351.0, 25.0) * RPM_TO_RAD_S, stiffness="exact", rpm_tol=0.01
    )
    after = [p for p in u.range_pairs_after if p.status == "paired"]
    assert len(after) == 3
    for p in after:
        lo, hi = min(st.unstable_ranges_rpm, key=lambda x: abs(x[0] - p.predicted.lo_rpm))
        assert (p.predicted.lo_rpm, p.predicted.hi_rpm) == pytest.approx((lo, hi), abs=0.3)


def test_fe_model_update_by_material_key():
    # FE file: a material key path; the rig is stiffer than the model (thesis 4.3.3), so the
    # fitted modulus rises; the resonance error shrinks (independent: the updated file's own
    # response peak)
    r = rotorlab.correlate(
        model=MODELS / "laval_rigid.toml",
        test_log=TESTLOGS / "thesis_rigid.toml",
        update="materials.steel.E_Pa",
    )
    (p,) = r.update.parameters
    assert p.unit == "Pa" and p.final > p.initial and not p.at_bound
    assert r.update.after["chi2"] < r.update.before["chi2"]
    data = tomllib.loads(r.update.updated_model_toml)
    assert data["materials"]["steel"]["E_Pa"] == pytest.approx(p.final)
    from rotorlab.solve import response_sweep

    model = model_from_data(data, "updated.toml")
    g = np.arange(420.0, 520.0, 1.0)
    res = response_sweep(model, g * RPM_TO_RAD_S, load="gravity", flag_unstable=False)
    peak = min((q.speed_rpm for q in res.peaks if q.order == 2), key=lambda s: abs(s - 475.0))
    (after,) = [q for q in r.update.resonance_pairs_after if q.status == "paired"]
    assert after.predicted.speed_rpm == pytest.approx(peak, abs=0.1)
    assert abs(after.error_rpm) < abs(r.resonance_pairs[0].error_rpm)
