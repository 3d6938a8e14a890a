"""The shipped model files load, assemble in the expected frame and carry thesis data."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eig

from rotorlab.model import load_model
from rotorlab.model.laval import LavalRotor
from rotorlab.model.rotor import Rotor

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def _rotating_frequencies(system, omega):
    M, C, K = (
        system.M.harmonics(omega)[0],
        system.C.harmonics(omega)[0],
        system.K.harmonics(omega)[0],
    )
    n = M.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    b = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam = eig(a, b, right=False)
    return np.sort(np.abs(lam.imag))[::2], lam


def test_every_model_file_loads_and_assembles():
    files = sorted(MODELS.glob("*.toml"))
    assert len(files) >= 4
    for f in files:
        model = load_model(f)
        sysm = model.assemble()
        assert sysm.ndof > 0 and sysm.name == f.stem
        assert "gravity" in sysm.loads
        has_unbalance = (
            model.unbalance > 0
            if isinstance(model, LavalRotor)
            else any(d.unbalance for d in model.disks)
        )
        assert ("unbalance" in sysm.loads) == has_unbalance


def test_laval2dof_rigid_table_f3():
    r = load_model(MODELS / "laval2dof_rigid.toml")
    assert isinstance(r, LavalRotor) and r.mass == 2.125
    # Table F.3 prints 2 decimals (rad/s) and 4 for mu_s: half a unit of the last digit
    assert np.sqrt(r.k_eta_s / r.mass) == pytest.approx(102.31, abs=0.005)
    assert np.sqrt(r.k_zeta_s / r.mass) == pytest.approx(86.77, abs=0.005)
    assert r.mu_s == pytest.approx(0.1632, abs=5e-5)
    assert r.assemble().frame == "rotating" and not r.assemble().is_periodic


def test_laval2dof_aniso_uses_series_model():
    r = load_model(MODELS / "laval2dof_aniso.toml")
    assert r.k_yb == 11520.0 and r.k_zb == 9.33e7
    s = r.assemble()
    assert s.is_periodic  # non-circular shaft on anisotropic bearings: periodic in both frames


def test_laval_rigid_fe_matches_table_7_1_euler_bernoulli():
    r = load_model(MODELS / "laval_rigid.toml")
    assert isinstance(r, Rotor) and r.n_elements == 6
    assert r.disks[0].mass == pytest.approx(2.12336, abs=5e-6)
    s = r.assemble()
    assert s.frame == "rotating" and not s.is_periodic
    # Table 7.1, E-B column (rotating-frame natural frequencies, 2 decimals printed):
    # 0.01 rad/s tolerance (the table's last printed digit)
    for rpm, (w1, w2) in {
        500: (39.58, 145.92),
        700: (17.97, 166.74),
        800: (4.98, 177.17),
        1000: (9.00, 198.06),
    }.items():
        f, _ = _rotating_frequencies(s, rpm * np.pi / 30)
        assert f[0] == pytest.approx(w1, abs=0.01)
        assert f[1] == pytest.approx(w2, abs=0.01)
    # 900 rpm is inside the unstable range: one eigenvalue with positive real part
    _, lam = _rotating_frequencies(s, 900 * np.pi / 30)
    assert lam.real.max() > 1.0


def test_laval_aniso_fe_is_periodic_in_both_frames():
    r = load_model(MODELS / "laval_aniso.toml")
    assert r.auto_frame() == "fixed"
    assert r.assemble("fixed").max_harmonic == 1 and r.assemble("rotating").max_harmonic == 1


# Table 7.1, FEM columns (rotating-frame natural frequencies [rad/s], 6 elements, rigid bearings)
TABLE_7_1 = {
    "euler-bernoulli": {
        500: (39.58, 145.92),
        600: (28.94, 156.32),
        700: (17.97, 166.74),
        800: (4.98, 177.17),
        1000: (9.00, 198.06),
        1100: (20.89, 208.52),
    },
    "rayleigh": {
        500: (39.58, 145.92),
        600: (28.94, 156.32),
        700: (17.97, 166.74),
        800: (4.97, 177.17),
        1000: (9.00, 198.06),
        1100: (20.89, 208.52),
    },
    "timoshenko": {
        500: (39.55, 145.89),
        600: (28.91, 156.29),
        700: (17.94, 166.70),
        800: (4.92, 177.14),
        1000: (9.04, 198.03),
        1100: (20.92, 208.48),
    },
}


@pytest.mark.parametrize("theory", sorted(TABLE_7_1))
def test_laval_rigid_table_7_1_all_theories(theory):
    # 0.01 rad/s (the table prints 2 decimals). Timoshenko uses the file's
    # shear coefficient 0.82 (fitted, see the file header) and G = E/2.6.
    r = dataclasses.replace(load_model(MODELS / "laval_rigid.toml"), beam_theory=theory)
    s = r.assemble("rotating")
    for rpm, (w1, w2) in TABLE_7_1[theory].items():
        f, _ = _rotating_frequencies(s, rpm * np.pi / 30)
        assert f[0] == pytest.approx(w1, abs=0.01), rpm
        assert f[1] == pytest.approx(w2, abs=0.01), rpm
    for rpm in (850, 900, 950):  # Table 7.1: first frequency 0 (unstable range)
        f, lam = _rotating_frequencies(s, rpm * np.pi / 30)
        assert f[0] < 1e-6 and lam.real.max() > 1.0


def test_f2_uniform_rigid_zero_frequency_speeds():
    # With rigid bearings the rotating-frame system is constant; a rotating-frame natural
    # frequency vanishes where det(K0 + Omega^2 K2) = 0. Section 7.2.1.1: these speeds are the
    # unbalance resonances 1190/1540 and 2.2e4/2.8e4 rpm and the edges of the unstable ranges
    # 1190-1540, 1.9e4-2.5e4, 2.2e4-2.8e4 rpm. Tolerance 1 % (the text quotes 2-3 significant
    # figures), Timoshenko with assumed G = E/2.6 and Cowper's shear coefficient.
    from scipy.linalg import eigvals

    s = load_model(MODELS / "f2_uniform_rigid.toml").assemble("rotating")
    w2 = eigvals(s.K.terms[(0, 0)], -s.K.terms[(2, 0)])
    rpm = (
        np.sort(np.sqrt(w2.real[(w2.real > 0) & (np.abs(w2.imag) < 1e-6 * np.abs(w2.real))]))
        * 30
        / np.pi
    )
    for got, want in zip(rpm[:6], (1190, 1540, 1.9e4, 2.2e4, 2.5e4, 2.8e4), strict=True):
        # 1.9e4 and 2.5e4 are printed with 2 significant digits: +-0.05e4 (2.6 %, 2 %)
        tol = 0.05e4 if want in (1.9e4, 2.5e4) else 0.01 * want
        assert got == pytest.approx(want, abs=tol)


def test_f2_masses_tables_f5_f7():
    # Table F.5 shaft mass 14.837 kg (= 14.8365 rounded up), Table F.7 disk mass 52.187 kg:
    # 3 decimals printed -> half a unit of the last digit (plus float slack at the tie)
    for name in ("f2_uniform_rigid", "f2_12asym_visco", "f2_4sym_mur066_elastic"):
        r = load_model(MODELS / f"{name}.toml")
        assert r.shaft_mass == pytest.approx(14.837, abs=5.001e-4)
        assert r.disks[0].mass == pytest.approx(52.187, abs=5e-4)
        assert r.length == pytest.approx(1.2, abs=1e-12)
    # every F.2 shaft variant: 1.2 m, disk on the centre node, 24 elements
    for f in sorted(MODELS.glob("f2_*.toml")):
        r = load_model(f)
        assert r.n_elements == 24 and r.node_index(0.6) == 12
