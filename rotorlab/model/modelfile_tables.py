"""Model-file parts shared by both model types: units, table validation, materials,
cross sections, gravity (see ``docs/model-format.md``).

Every error is a :class:`rotorlab.errors.ModelFileError` naming the file and the key.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

from rotorlab.errors import ModelFileError
from rotorlab.model import sections as secmod
from rotorlab.model.rotor import Material
from rotorlab.tomltable import TomlTable

UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6},
    "mass": {"kg": 1.0, "g": 1e-3},
    "modulus": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "N_per_m2": 1.0, "N_per_mm2": 1e6},
    "density": {"kg_per_m3": 1.0, "g_per_cm3": 1e3},
    "stiffness": {"N_per_m": 1.0, "kN_per_m": 1e3, "MN_per_m": 1e6, "N_per_mm": 1e3},
    "damping": {"N_s_per_m": 1.0, "kN_s_per_m": 1e3},
    "inertia": {"kg_m2": 1.0, "kg_mm2": 1e-6},
    "area": {"m2": 1.0, "mm2": 1e-6},
    "area_moment": {"m4": 1.0, "mm4": 1e-12},
    "angle": {"deg": 1.0, "rad": 180.0 / math.pi},  # angles are kept in degrees
    "acceleration": {"m_per_s2": 1.0},
    "mass_eccentricity": {"kg_m": 1.0, "g_mm": 1e-6, "kg_mm": 1e-3},
}

BEAM_THEORY_NAMES = {"euler-bernoulli", "rayleigh", "timoshenko"}
ROTATIONS = {"positive_x": 1, "negative_x": -1}
SHAPES = {
    "circle": ("diameter",),
    "hollow_circle": ("outer_diameter", "inner_diameter"),
    "rectangle": ("width", "height"),
    "circle_two_flats": ("diameter", "flat_distance"),
    "explicit": ("area", "I_eta", "I_zeta"),
}
SECTION_QUANTITIES = {
    "diameter": "length",
    "outer_diameter": "length",
    "inner_diameter": "length",
    "width": "length",
    "height": "length",
    "flat_distance": "length",
    "area": "area",
    "I_eta": "area_moment",
    "I_zeta": "area_moment",
    "J_p": "area_moment",
}


def model_table(
    data: Any,
    key: str,
    path: Path,
    *,
    quantities: dict[str, str],
    plain: dict[str, type | tuple[type, ...]],
) -> TomlTable:
    """A model-file table: model units, scalar quantities only."""
    return TomlTable(
        data, key, path, error=ModelFileError, units=UNITS, quantities=quantities, plain=plain
    )


def list_of_tables(data: Any, key: str, path: Path) -> list:
    """The array of tables ``[[key]]`` (empty when absent); anything else is an error."""
    if data is None:
        return []
    if not isinstance(data, list):
        raise ModelFileError(
            f"expected an array of tables ([[{key}]]), got {type(data).__name__}",
            path=path,
            key=key,
        )
    return data


def check_unique_names(names: list[str], key: str, path: Path) -> None:
    """Error naming ``key[i].name`` of the first repeated name."""
    seen = set()
    for i, n in enumerate(names):
        if n in seen:
            raise ModelFileError(f"duplicate name {n!r}", path=path, key=f"{key}[{i}].name")
        seen.add(n)


def read_gravity(data: Any, path: Path) -> tuple[float, float]:
    """``[gravity]``: (acceleration [m/s^2], direction [deg]); (0, 90) when absent."""
    if data is None:
        return 0.0, 90.0
    t = model_table(
        data,
        "gravity",
        path,
        quantities={"acceleration": "acceleration", "direction": "angle"},
        plain={},
    )
    return t.q("acceleration", nonneg=True, required=True), t.q("direction", default=90.0)


def read_materials(data: Any, path: Path) -> dict[str, Material]:
    """``[materials.<name>]`` tables: E, rho and G (or Poisson's ratio nu)."""
    if not isinstance(data, dict):
        raise ModelFileError(
            "expected a table of materials [materials.<name>]", path=path, key="materials"
        )
    out = {}
    for mname, mdata in data.items():
        t = model_table(
            mdata,
            f"materials.{mname}",
            path,
            quantities={"E": "modulus", "rho": "density", "G": "modulus"},
            plain={"nu": (int, float)},
        )
        E = t.q("E", positive=True, required=True)
        rho = t.q("rho", positive=True, required=True)
        if t.has("G") and t.has("nu"):
            raise t.err("give either G or nu, not both", "nu")
        if t.has("G"):
            G = t.q("G", positive=True, required=True)
        else:
            nu = t.p("nu", required=True)
            if not -1.0 < nu < 0.5:
                raise t.err(f"Poisson's ratio must be in (-1, 0.5), got {nu!r}", "nu")
            G = E / (2.0 * (1.0 + nu))
        out[mname] = Material(mname, E, rho, G)
    return out


def material_ref(
    t: TomlTable, materials: dict[str, Material], *, required: bool = True
) -> Material | None:
    """The material named by the table's ``material`` key (``None`` if absent and not required)."""
    mname = t.p("material", required=required)
    if mname is None:
        return None
    if mname not in materials:
        close = difflib.get_close_matches(mname, list(materials), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise t.err(f"unknown material {mname!r}{hint}; defined: {sorted(materials)}", "material")
    return materials[mname]


def read_cross_section(
    data: Any, key: str, path: Path, nu: float, theory: str = ""
) -> secmod.Section:
    """The ``section`` table of a shaft: its shape and the dimensions the shape takes."""
    t = model_table(
        data,
        key,
        path,
        quantities=SECTION_QUANTITIES,
        plain={"shape": str, "shear_coefficient": (int, float)},
    )
    shape = t.choice("shape", SHAPES)
    allowed = set(SHAPES[shape]) | ({"J_p"} if shape == "explicit" else set())
    for base, raw in t.raw_keys.items():
        if base not in allowed:
            raise t.err(
                f"{raw!r} does not apply to shape {shape!r}; it takes {sorted(allowed)} (+ shear_coefficient)",
                raw,
            )
    kappa = t.p("shear_coefficient")
    if kappa is not None and not 0 < kappa <= 1.5:
        raise t.err(f"shear coefficient must be in (0, 1.5], got {kappa!r}", "shear_coefficient")
    v = {b: t.q(b, positive=True, required=True) for b in SHAPES[shape]}
    if shape == "circle":
        return secmod.circle(diameter=v["diameter"], nu=nu, shear_coefficient=kappa)
    if shape == "hollow_circle":
        if v["inner_diameter"] >= v["outer_diameter"]:
            raise t.err(
                "inner diameter must be smaller than the outer diameter",
                t.raw_keys["inner_diameter"],
            )
        return secmod.hollow_circle(
            outer_diameter=v["outer_diameter"],
            inner_diameter=v["inner_diameter"],
            nu=nu,
            shear_coefficient=kappa,
        )
    if shape == "rectangle":
        return secmod.rectangle(
            width=v["width"], height=v["height"], nu=nu, shear_coefficient=kappa
        )
    if shape == "circle_two_flats":
        if v["flat_distance"] >= v["diameter"]:
            raise t.err(
                "flat distance must be smaller than the diameter", t.raw_keys["flat_distance"]
            )
        return secmod.circle_two_flats(
            diameter=v["diameter"], flat_distance=v["flat_distance"], nu=nu, shear_coefficient=kappa
        )
    jp = t.q("J_p", default=v["I_eta"] + v["I_zeta"], positive=True)
    if kappa is None and theory == "timoshenko":
        raise t.err(
            "an explicit section needs shear_coefficient for beam_theory = 'timoshenko'",
            "shear_coefficient",
        )
    return secmod.Section(
        v["area"], v["I_eta"], v["I_zeta"], jp, 1.0 if kappa is None else kappa, "explicit"
    )
