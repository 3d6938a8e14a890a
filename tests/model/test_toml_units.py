"""Unit suffixes: the same rotor written in other units assembles to the same matrices."""

import numpy as np

from rotorlab.model import load_model

SI = """
name = "u"
beam_theory = "timoshenko"
rotation = "negative_x"
[materials.steel]
E_Pa = 2.1e11
rho_kg_per_m3 = 7850.0
G_Pa = 8.1e10
[[shaft]]
material = "steel"
length_m = 0.4
n_elements = 4
beta_deg = 30.0
section = { shape = "explicit", area_m2 = 4.0e-4, I_eta_m4 = 1.2e-8, I_zeta_m4 = 2.0e-8, shear_coefficient = 0.85 }
[[disks]]
position_m = 0.2
mass_kg = 3.0
J_p_kg_m2 = 0.02
J_eta_kg_m2 = 0.011
J_zeta_kg_m2 = 0.012
unbalance_kg_m = 2.0e-4
unbalance_phase_deg = 90.0
[[bearings]]
position_m = 0.0
k_yy_N_per_m = 2.0e6
k_zz_N_per_m = 3.0e6
d_yy_N_s_per_m = 150.0
[[bearings]]
position_m = 0.4
rigid = true
[[probes]]
name = "p"
position_m = 0.25
direction_deg = 45.0
[gravity]
acceleration_m_per_s2 = 9.81
direction_deg = 90.0
"""

OTHER = """
name = "u"
beam_theory = "timoshenko"
rotation = "negative_x"
[materials.steel]
E_GPa = 210.0
rho_g_per_cm3 = 7.85
G_MPa = 81000.0
[[shaft]]
material = "steel"
length_mm = 400.0
n_elements = 4
beta_rad = 0.5235987755982988
section = { shape = "explicit", area_mm2 = 400.0, I_eta_mm4 = 12000.0, I_zeta_mm4 = 20000.0, shear_coefficient = 0.85 }
[[disks]]
position_mm = 200.0
mass_g = 3000.0
J_p_kg_mm2 = 20000.0
J_eta_kg_mm2 = 11000.0
J_zeta_kg_mm2 = 12000.0
unbalance_g_mm = 200.0
unbalance_phase_rad = 1.5707963267948966
[[bearings]]
position_mm = 0.0
k_yy_N_per_mm = 2000.0
k_zz_kN_per_m = 3000.0
d_yy_kN_s_per_m = 0.15
[[bearings]]
position_um = 400000.0
rigid = true
[[probes]]
name = "p"
position_mm = 250.0
direction_rad = 0.7853981633974483
[gravity]
acceleration_m_per_s2 = 9.81
direction_deg = 90.0
"""


def test_unit_suffixes_are_equivalent(tmp_path):
    a, b = tmp_path / "si.toml", tmp_path / "other.toml"
    a.write_text(SI)
    b.write_text(OTHER)
    ra, rb = load_model(a), load_model(b)
    assert ra.rotation_sign == rb.rotation_sign == -1
    for frame in ("fixed", "rotating"):
        sa, sb = ra.assemble(frame), rb.assemble(frame)
        assert sa.dof_labels == sb.dof_labels
        for name in ("M", "C", "K"):
            ta, tb = getattr(sa, name).terms, getattr(sb, name).terms
            assert set(ta) == set(tb)
            for key in ta:
                # unit factors are decimal powers; their float products differ at 1e-16, amplified
                # by cancellations (centrifugal vs Coriolis) to ~1e-11: allow 1e-9 of the matrix scale
                np.testing.assert_allclose(
                    tb[key], ta[key], rtol=1e-9, atol=1e-9 * np.abs(ta[key]).max()
                )
        for name in ("unbalance", "gravity"):
            fa, fb = sa.loads[name], sb.loads[name]
            for key in fa.terms:
                np.testing.assert_allclose(fb.terms[key], fa.terms[key], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(sb.probes[0].row_a, sa.probes[0].row_a, rtol=1e-12, atol=1e-15)
        assert sb.probes[0].direction_deg == sa.probes[0].direction_deg == 45.0
