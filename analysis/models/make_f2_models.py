"""Write the thesis' Appendix F.2 rectangular-shaft rotor model files (all variants).

Run from anywhere: ``python analysis/models/make_f2_models.py``. The files it writes are
committed; this script documents how they were made and regenerates them identically.

Shaft variants (Table F.6, F.10): sections of the 45 x 35 mm rectangle laid end to end
over 1.2 m; "A" sections have beta = 0 (width 45 mm along eta), "B" sections are turned
by beta = 90 deg. Section patterns (chosen so that the resultant non-circularity of
eq. 7.1 equals the value quoted in section 7.2.2.1: 2 sym -> 1, 6 sym -> 1/3, the other
symmetric and all asymmetric ones -> 0):

* uniform: one section;
* 2 sym ``AA``, 2 asym ``AB`` (0.6 m each);
* 4 sym ``ABBA``, 4 asym ``ABAB`` (0.3 m);
* 6 sym ``ABAABA``, 6 asym ``ABABAB`` (0.2 m);
* 12 sym ``ABABABBABABA``, 12 asym ``ABAB...AB`` (0.1 m);
* Table F.10, 2 sections asymmetric ``A B`` with (A, B) = (0.8, 0.4), (0.9, 0.3),
  (1.0, 0.2), (1.1, 0.1) m (mu_R = 0.33, 0.5, 0.66, 0.83; mu_R = 0 is ``2asym``);
* Table F.10, 4 sections symmetric ``A B B A`` with (A, B) = (0.4, 0.2), (0.5, 0.1) m
  (mu_R = 0.33, 0.66; footnote 46: the A length sits at both ends; mu_R = 0 is ``4sym``).

Every shaft uses 0.05 m elements (24 in all; the thesis does not print its mesh), so
the central disk (x = 0.6 m) and every section boundary are nodes. Bearings: rigid,
Table F.8 (anisotropic elastic) and Table F.9 (anisotropic visco-elastic), bearing 1
at x = 0, bearing 2 at x = 1.2 m.
"""

from __future__ import annotations

from pathlib import Path

from rotorlab.fileutil import atomic_write

HERE = Path(__file__).resolve().parent
ELEMENT_M = 0.05

SHAFTS: dict[str, tuple[str, list[tuple[float, float]], str]] = {
    # name: (description, [(length_m, beta_deg), ...], source)
    "uniform": ("uniform rectangular shaft", [(1.2, 0.0)], "Table F.5, section 7.2.1"),
    "2sym": ("2 sections symmetric (AA)", [(0.6, 0.0), (0.6, 0.0)], "Table F.6"),
    "2asym": (
        "2 sections asymmetric (AB), mu_R = 0",
        [(0.6, 0.0), (0.6, 90.0)],
        "Table F.6 / F.10",
    ),
    "4sym": (
        "4 sections symmetric (ABBA), mu_R = 0",
        [(0.3, 0.0), (0.3, 90.0), (0.3, 90.0), (0.3, 0.0)],
        "Table F.6 / F.10",
    ),
    "4asym": (
        "4 sections asymmetric (ABAB)",
        [(0.3, 0.0), (0.3, 90.0), (0.3, 0.0), (0.3, 90.0)],
        "Table F.6",
    ),
    "6sym": (
        "6 sections symmetric (ABAABA), mu_R = 1/3",
        [(0.2, b) for b in (0, 90, 0, 0, 90, 0)],
        "Table F.6",
    ),
    "6asym": (
        "6 sections asymmetric (ABABAB)",
        [(0.2, b) for b in (0, 90, 0, 90, 0, 90)],
        "Table F.6",
    ),
    "12sym": (
        "12 sections symmetric (ABABABBABABA)",
        [(0.1, b) for b in (0, 90, 0, 90, 0, 90, 90, 0, 90, 0, 90, 0)],
        "Table F.6",
    ),
    "12asym": (
        "12 sections asymmetric (ABAB...AB)",
        [(0.1, 90.0 * (i % 2)) for i in range(12)],
        "Table F.6",
    ),
    "2asym_mur033": (
        "2 sections asymmetric, A 0.8 m + B 0.4 m, mu_R = 0.33",
        [(0.8, 0.0), (0.4, 90.0)],
        "Table F.10",
    ),
    "2asym_mur050": (
        "2 sections asymmetric, A 0.9 m + B 0.3 m, mu_R = 0.50",
        [(0.9, 0.0), (0.3, 90.0)],
        "Table F.10",
    ),
    "2asym_mur066": (
        "2 sections asymmetric, A 1.0 m + B 0.2 m, mu_R = 0.66",
        [(1.0, 0.0), (0.2, 90.0)],
        "Table F.10",
    ),
    "2asym_mur083": (
        "2 sections asymmetric, A 1.1 m + B 0.1 m, mu_R = 0.83",
        [(1.1, 0.0), (0.1, 90.0)],
        "Table F.10",
    ),
    "4sym_mur033": (
        "4 sections symmetric, A 0.4 + B 0.2 + B 0.2 + A 0.4 m, mu_R = 0.33",
        [(0.4, 0.0), (0.2, 90.0), (0.2, 90.0), (0.4, 0.0)],
        "Table F.10",
    ),
    "4sym_mur066": (
        "4 sections symmetric, A 0.5 + B 0.1 + B 0.1 + A 0.5 m, mu_R = 0.66",
        [(0.5, 0.0), (0.1, 90.0), (0.1, 90.0), (0.5, 0.0)],
        "Table F.10",
    ),
}

BEARINGS: dict[str, tuple[str, str]] = {
    "rigid": (
        "rigid bearings",
        """[[bearings]]
name = "bearing1"
position_m = 0.0
rigid = true

[[bearings]]
name = "bearing2"
position_m = 1.2
rigid = true
""",
    ),
    "elastic": (
        "anisotropic elastic bearings (Table F.8)",
        """[[bearings]]
name = "bearing1"
position_m = 0.0
k_yy_N_per_m = 2.49e7
k_yz_N_per_m = 0.0
k_zy_N_per_m = 0.0
k_zz_N_per_m = 1.76e7

[[bearings]]
name = "bearing2"
position_m = 1.2
k_yy_N_per_m = 1.10e8
k_yz_N_per_m = 0.0
k_zy_N_per_m = 0.0
k_zz_N_per_m = 2.17e8
""",
    ),
    "visco": (
        "anisotropic visco-elastic bearings (Table F.9)",
        """[[bearings]]
name = "bearing1"
position_m = 0.0
k_yy_N_per_m = 2.49e7
k_yz_N_per_m = -3.01e7
k_zy_N_per_m = 4.77e7
k_zz_N_per_m = 1.76e7
d_yy_N_s_per_m = 6.01e5
d_yz_N_s_per_m = 2.21e5
d_zy_N_s_per_m = 2.21e5
d_zz_N_s_per_m = 7.76e5

[[bearings]]
name = "bearing2"
position_m = 1.2
k_yy_N_per_m = 1.10e8
k_yz_N_per_m = -1.34e7
k_zy_N_per_m = 2.21e8
k_zz_N_per_m = 2.17e8
d_yy_N_s_per_m = 1.01e6
d_yz_N_s_per_m = 9.95e5
d_zy_N_s_per_m = 9.95e5
d_zz_N_s_per_m = 3.12e6
""",
    ),
}

HEADER = """# Thesis Appendix F.2: rotor with a rectangular shaft -- {shaft_desc}, {bearing_desc}.
# Generated by analysis/models/make_f2_models.py ({source}); edit the script, not this file.
# Shaft: 45 mm (along eta) x 35 mm rectangle, L = 1.2 m, E = 2.1e11 Pa, rho = 7850 kg/m^3
# (Table F.5: I_eta = 1.6078e-7 m^4, I_zeta = 2.6578e-7 m^4, shaft mass 14.837 kg).
# Timoshenko data (not printed in the thesis, assumed): nu = 0.3 -> G = E/2.6 = 80.77 GPa,
# shear coefficient = Cowper's rectangle value 10(1+nu)/(12+11nu) = 0.8497.
# Disk (Table F.7): rho 7850, Ri = 0.0285 m, Ro = 0.2 m, H = 0.054 m -> 52.187 kg, at
# mid-span; eps = 0.383 mm -> m*eps = 52.187 kg * 0.383 mm. Mesh: 0.05 m elements.
name = "{name}"
type = "fe"
beam_theory = "timoshenko"
rotation = "positive_x"

[materials.steel]
E_Pa = 2.1e11
rho_kg_per_m3 = 7850.0
nu = 0.3

"""

TAIL = """[[disks]]
name = "disk"
position_m = 0.6
material = "steel"
inner_radius_m = 0.0285
outer_radius_m = 0.2
thickness_m = 0.054
unbalance_kg_m = {unb:.6g}
unbalance_phase_deg = 0.0

{bearings}
[[probes]]
name = "disk_y"
position_m = 0.6
direction_deg = 0.0

[[probes]]
name = "disk_z"
position_m = 0.6
direction_deg = 90.0

[gravity]
acceleration_m_per_s2 = 9.81
direction_deg = 90.0
"""

SECTION = """[[shaft]]
material = "steel"
length_m = {length:.6g}
n_elements = {n}
beta_deg = {beta:.6g}
section = {{ shape = "rectangle", width_m = 0.045, height_m = 0.035 }}

"""


def render(shaft: str, bearing: str) -> str:
    """Text of the model file ``f2_<shaft>_<bearing>.toml``."""
    desc, secs, source = SHAFTS[shaft]
    bdesc, btext = BEARINGS[bearing]
    total = sum(length for length, _ in secs)
    assert abs(total - 1.2) < 1e-12, shaft
    import math

    mass = 7850.0 * math.pi * (0.2**2 - 0.0285**2) * 0.054
    out = HEADER.format(
        shaft_desc=desc, bearing_desc=bdesc, source=source, name=f"f2_{shaft}_{bearing}"
    )
    for length, beta in secs:
        out += SECTION.format(length=length, n=round(length / ELEMENT_M), beta=beta)
    out += TAIL.format(unb=mass * 0.383e-3, bearings=btext)
    return out


def main() -> None:
    for shaft in SHAFTS:
        for bearing in BEARINGS:
            with atomic_write(HERE / f"f2_{shaft}_{bearing}.toml", "w") as f:
                f.write(render(shaft, bearing))


if __name__ == "__main__":
    main()
