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


@pytest.mark.slow  # 4 s on a loaded 2-core machine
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


@pytest.mark.slow  # 2 s on a loaded 2-core machine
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


@pytest.mark.slow  # 5 s on a loaded 2-core machine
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


def test_local_jacobian_against_finite_differences():
    """The local Jacobian (features re-located from a few solves next to each) equals a
    forward difference of full evaluations whose features are refined to 1e-4 rpm (step
    1e-3 of the range moves them by ~0.3 rpm: noise < 0.1 %, curvature ~0.3 %): 1 %."""
    from pathlib import Path

    from rotorlab.correlate import load_test_log
    from rotorlab.correlate.sensitivity import LocalJacobian
    from rotorlab.correlate.update import Evaluator
    from rotorlab.model.params import resolve

    path = Path(MODELS / "laval2dof_rigid.toml")
    data = tomllib.loads(path.read_text())
    refs = [resolve(data, k, path=path) for k in RIGID_KEYS.split(",")]
    ev = Evaluator(
        data,
        path,
        refs,
        measured=None,
        test_log=load_test_log(TESTLOGS / "thesis_rigid.toml"),
        stiffness="linearized",
        method="auto",
        harmonics="auto",
        probe_info=None,
        curves=False,
        sigma_log=0.02,
        max_pair_error_pct=20.0,
        rpm_tol=1e-4,
    )
    p0 = np.array([r.initial for r in refs])
    lo, hi = 0.5 * p0, 2.0 * p0
    x0 = (p0 - lo) / (hi - lo)
    f0 = ev.features(p0)
    feats, rows, scales = f0["layout"]
    assert sorted(f.kind for f in feats) == ["hi", "lo", "peak"]  # 1 resonance, 1 range
    lj = LocalJacobian(stiffness="linearized", method="auto", harmonics="auto")
    J = lj.columns(
        x0, feats, rows, scales, lambda x: ev.system(lo + x * (hi - lo)), None, f0["residuals"].size
    )
    assert lj.n_fallbacks == 0 and lj.n_columns == 2
    for j in range(2):
        x = x0.copy()
        x[j] += 1e-3
        col = (ev.features(lo + x * (hi - lo))["residuals"] - f0["residuals"]) / 1e-3
        np.testing.assert_allclose(J[:, j], col, rtol=0.01, atol=0.01 * np.abs(col).max())


@pytest.mark.slow  # 3 s on a loaded 2-core machine
def test_local_and_full_jacobian_reach_the_same_fit():
    # the same least-squares problem: the optimum may differ by the optimiser's tolerance
    # and the features' rpm_tol, far below the parameters' standard errors
    kw = dict(
        model=MODELS / "laval2dof_rigid.toml",
        test_log=TESTLOGS / "thesis_rigid.toml",
        stiffness="linearized",
        update=RIGID_KEYS,
    )
    full = rotorlab.correlate(**kw, update_options={"jacobian": "full"}).update
    local = rotorlab.correlate(**kw).update  # auto: local for a test log
    assert (full.jacobian, local.jacobian) == ("finite differences of full evaluations", "local")
    assert local.jacobian_info["n_local_columns"] > 0
    assert local.n_evaluations < full.n_evaluations
    for a, b in zip(full.parameters, local.parameters, strict=True):
        assert abs(a.final - b.final) < 0.2 * a.std
        assert b.std == pytest.approx(a.std, rel=0.15)
    assert local.after["chi2"] == pytest.approx(full.after["chi2"], rel=0.01)


def test_jacobian_option_checked_first():
    from rotorlab.correlate import CorrelationInputError
    from rotorlab.correlate.update import update_model

    model = MODELS / "laval2dof_rigid.toml"
    # the measured side is not looked at: the option fails before any solving
    with pytest.raises(CorrelationInputError, match="jacobian='local' needs a test log"):
        update_model(model, RIGID_KEYS, measured=object(), jacobian="local")
    with pytest.raises(CorrelationInputError, match="expected 'auto', 'local' or 'full'"):
        update_model(model, RIGID_KEYS, test_log=object(), jacobian="exact")
