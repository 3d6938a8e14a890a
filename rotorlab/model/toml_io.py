"""Read and validate rotor model files (TOML), see ``docs/model-format.md``.

Every dimensional value carries its unit in the key name: ``length_m``,
``length_mm``, ``k_yy_N_per_m``, ``E_GPa`` ... A dimensional key without a unit suffix
is an error, as is an unknown key (the message suggests the closest valid one).
Every error is a :class:`rotorlab.errors.ModelFileError` naming the file and the key.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import ModelFileError
from rotorlab.model import sections as secmod
from rotorlab.model.elements_disk import geometric_disk
from rotorlab.model.laval import LavalProbe, LavalRotor
from rotorlab.model.rotor import Bearing, Disk, Material, Probe, Rotor, ShaftSection
from rotorlab.tomltable import TomlTable

#: unit suffix -> factor to SI, per dimension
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
_SECTION_QUANT = {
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


def _table(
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


def _list_of_tables(data: Any, key: str, path: Path) -> list:
    if data is None:
        return []
    if not isinstance(data, list):
        raise ModelFileError(
            f"expected an array of tables ([[{key}]]), got {type(data).__name__}",
            path=path,
            key=key,
        )
    return data


def _recording_kind(path: Path) -> str | None:
    """``"a recording (MCAP)"`` etc. when the file starts like a recording, else None."""
    with open(path, "rb") as f:
        head = f.read(128)
    if head.startswith(b"\x89MCAP"):
        return "a recording (MCAP)"
    if head.startswith(b"MATLAB"):
        return "a recording (MATLAB .mat)"
    return None


def load_model(path: str | Path) -> Rotor | LavalRotor:
    """Read a rotor model file.

    Parameters
    ----------
    path
        TOML file; ``type = "fe"`` (default) gives a :class:`~rotorlab.model.rotor.Rotor`,
        ``type = "laval"`` a :class:`~rotorlab.model.laval.LavalRotor`.

    Raises
    ------
    ModelFileError
        The file is missing, not TOML, or any field is invalid (names file and key).
    """
    path = Path(path)
    if path.is_dir():
        raise ModelFileError(
            "is a folder; expected a rotor model file (TOML, e.g. analysis/models/laval_rigid.toml)",
            path=path,
        )
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise ModelFileError("file not found", path=path) from None
    except UnicodeDecodeError as exc:
        kind = _recording_kind(path)
        raise ModelFileError(
            f"{kind or 'a binary file'} (byte 0x{exc.object[exc.start]:02x} is not text); "
            "expected a rotor model file (TOML text, e.g. analysis/models/laval_rigid.toml)"
            + ("; a recording is read by rotorlab ingest/track/convert" if kind else ""),
            path=path,
            offset=exc.start,
        ) from None
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"at line (\d+)", str(exc))
        raise ModelFileError(
            f"not valid TOML: {exc}",
            path=path,
            offset=int(m.group(1)) if m else None,
            offset_unit="line",
        ) from None
    return model_from_data(data, path)


def model_from_data(data: dict[str, Any], path: str | Path = "<model>") -> Rotor | LavalRotor:
    """Build a model from an already parsed model-file table (same validation and errors as
    :func:`load_model`; ``path`` is named in the errors)."""
    path = Path(path)
    top = _table(
        data,
        "",
        path,
        quantities={},
        plain={
            "name": str,
            "description": str,
            "type": str,
            "beam_theory": str,
            "rotation": str,
            "materials": dict,
            "shaft": (list, dict),
            "disks": list,
            "disk": dict,
            "bearings": (list, dict),
            "probes": list,
            "gravity": dict,
            "damping": dict,
        },
    )
    kind = top.choice("type", {"fe", "laval"}, default="fe")
    name = top.p("name", default=path.stem)
    rotation = ROTATIONS[top.choice("rotation", ROTATIONS, default="positive_x")]
    gravity, gdir = _gravity(top.p("gravity"), path)
    materials = _materials(top.p("materials", default={}), path)
    if kind == "laval":
        for k in ("beam_theory", "disks"):
            if k in data:
                raise top.err(
                    f"key {k!r} is not used by type = 'laval' models (did you mean 'disk'?)"
                    if k == "disks"
                    else f"key {k!r} is not used by type = 'laval' models",
                    k,
                )
        return _laval(top, materials, name=name, rotation=rotation, gravity=gravity, gdir=gdir)
    for k in ("disk", "damping"):
        if k in data:
            raise top.err(
                f"key {k!r} is only used by type = 'laval' models"
                + (" (did you mean [[disks]]?)" if k == "disk" else ""),
                k,
            )
    theory = top.choice("beam_theory", BEAM_THEORY_NAMES)
    shaft = top.p("shaft", required=True)
    if not isinstance(shaft, list):
        raise top.err("expected an array of tables [[shaft]]", "shaft")
    secs = [_section(t, f"shaft[{i}]", path, materials, theory) for i, t in enumerate(shaft)]
    if not secs:
        raise top.err("at least one [[shaft]] section is required", "shaft")
    total = sum(s.length for s in secs)
    node_x = Rotor(tuple(secs)).node_x
    disks = tuple(
        _disk(t, f"disks[{i}]", path, materials, node_x)
        for i, t in enumerate(_list_of_tables(data.get("disks"), "disks", path))
    )
    bearings_raw = top.p("bearings", default=[])
    if not isinstance(bearings_raw, list):
        raise top.err("expected an array of tables [[bearings]]", "bearings")
    bearings = tuple(
        _bearing(t, f"bearings[{i}]", path, node_x) for i, t in enumerate(bearings_raw)
    )
    probes = tuple(
        _probe(t, f"probes[{i}]", path, total)
        for i, t in enumerate(_list_of_tables(data.get("probes"), "probes", path))
    )
    _unique([p.name for p in probes], "probes", path)
    return Rotor(
        sections=tuple(secs),
        disks=disks,
        bearings=bearings,
        probes=probes,
        beam_theory=theory,
        rotation_sign=rotation,
        gravity=gravity,
        gravity_direction_deg=gdir,
        name=name,
    )


def _unique(names: list[str], key: str, path: Path) -> None:
    seen = set()
    for i, n in enumerate(names):
        if n in seen:
            raise ModelFileError(f"duplicate name {n!r}", path=path, key=f"{key}[{i}].name")
        seen.add(n)


def _gravity(data: Any, path: Path) -> tuple[float, float]:
    if data is None:
        return 0.0, 90.0
    t = _table(
        data,
        "gravity",
        path,
        quantities={"acceleration": "acceleration", "direction": "angle"},
        plain={},
    )
    return t.q("acceleration", nonneg=True, required=True), t.q("direction", default=90.0)


def _materials(data: Any, path: Path) -> dict[str, Material]:
    if not isinstance(data, dict):
        raise ModelFileError(
            "expected a table of materials [materials.<name>]", path=path, key="materials"
        )
    out = {}
    for mname, mdata in data.items():
        t = _table(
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


def _material_ref(
    t: TomlTable, materials: dict[str, Material], *, required: bool = True
) -> Material | None:
    mname = t.p("material", required=required)
    if mname is None:
        return None
    if mname not in materials:
        close = difflib.get_close_matches(mname, list(materials), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise t.err(f"unknown material {mname!r}{hint}; defined: {sorted(materials)}", "material")
    return materials[mname]


def _cross_section(data: Any, key: str, path: Path, nu: float, theory: str = "") -> secmod.Section:
    t = _table(
        data,
        key,
        path,
        quantities=_SECTION_QUANT,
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


def _section(
    data: Any, key: str, path: Path, materials: dict[str, Material], theory: str
) -> ShaftSection:
    t = _table(
        data,
        key,
        path,
        quantities={"length": "length", "beta": "angle"},
        plain={"material": str, "n_elements": int, "section": dict, "name": str},
    )
    mat = _material_ref(t, materials)
    length = t.q("length", positive=True, required=True)
    ne = t.p("n_elements", required=True)
    if ne < 1:
        raise t.err(f"n_elements must be an integer >= 1, got {ne!r}", "n_elements")
    sec = _cross_section(t.p("section", required=True), f"{key}.section", path, mat.nu, theory)
    return ShaftSection(length, ne, sec, mat, t.q("beta", default=0.0))


def _on_node(t: TomlTable, x: float, node_x: np.ndarray, what: str) -> None:
    raw = t.raw_keys["position"]
    if x < -1e-9 or x > node_x[-1] + 1e-9:
        raise t.err(
            f"{what} at {t.data[raw]!r} is outside the shaft (0 to {node_x[-1]:.6g} m)", raw
        )
    i = int(np.argmin(np.abs(node_x - x)))
    if abs(node_x[i] - x) > 1e-9:
        raise t.err(
            f"{what} at {x:.6g} m is not on a node; nearest nodes at {node_x[max(i - 1, 0)]:.6g}, {node_x[i]:.6g}, "
            f"{node_x[min(i + 1, len(node_x) - 1)]:.6g} m (put a section boundary there or change n_elements)",
            raw,
        )


def _disk(
    data: Any, key: str, path: Path, materials: dict[str, Material], node_x: np.ndarray
) -> Disk:
    t = _table(
        data,
        key,
        path,
        quantities={
            "position": "length",
            "mass": "mass",
            "J_p": "inertia",
            "J_t": "inertia",
            "J_eta": "inertia",
            "J_zeta": "inertia",
            "outer_radius": "length",
            "inner_radius": "length",
            "thickness": "length",
            "beta": "angle",
            "unbalance": "mass_eccentricity",
            "unbalance_phase": "angle",
        },
        plain={"name": str, "material": str},
    )
    x = t.q("position", required=True)
    _on_node(t, x, node_x, "disk")
    geometric = t.has("outer_radius") or t.has("thickness") or "material" in t.data
    if geometric:
        for b in ("mass", "J_p", "J_t", "J_eta", "J_zeta"):
            if t.has(b):
                raise t.err(
                    f"{t.raw_keys[b]!r} conflicts with a geometric disk (material, outer_radius, thickness)",
                    t.raw_keys[b],
                )
        mat = _material_ref(t, materials)
        ro = t.q("outer_radius", positive=True, required=True)
        ri = t.q("inner_radius", default=0.0, nonneg=True)
        if ri >= ro:
            raise t.err(
                "inner radius must be smaller than the outer radius", t.raw_keys["inner_radius"]
            )
        m, jp, jt = geometric_disk(
            rho=mat.rho,
            outer_radius=ro,
            thickness=t.q("thickness", positive=True, required=True),
            inner_radius=ri,
        )
        je = jz = jt
    else:
        m = t.q("mass", positive=True, required=True)
        jp = t.q("J_p", default=0.0, nonneg=True)
        if t.has("J_t") and (t.has("J_eta") or t.has("J_zeta")):
            raise t.err(
                "give J_t (circular disk) or J_eta and J_zeta (non-circular), not both",
                t.raw_keys["J_t"],
            )
        if t.has("J_eta") != t.has("J_zeta"):
            missing = "J_zeta" if t.has("J_eta") else "J_eta"
            raise t.err(
                f"missing {missing}_kg_m2 (a non-circular disk needs both J_eta and J_zeta)",
                missing,
            )
        if t.has("J_eta"):
            je, jz = (
                t.q("J_eta", nonneg=True, required=True),
                t.q("J_zeta", nonneg=True, required=True),
            )
        else:
            je = jz = t.q("J_t", default=0.0, nonneg=True)
    return Disk(
        position=x,
        mass=m,
        J_p=jp,
        J_eta=je,
        J_zeta=jz,
        beta_deg=t.q("beta", default=0.0),
        unbalance=t.q("unbalance", default=0.0, nonneg=True),
        unbalance_phase_deg=t.q("unbalance_phase", default=0.0),
        name=t.p("name", default=key),
    )


_BEARING_K = ("k_yy", "k_yz", "k_zy", "k_zz")
_BEARING_D = ("d_yy", "d_yz", "d_zy", "d_zz")


def _bearing(data: Any, key: str, path: Path, node_x: np.ndarray) -> Bearing:
    quant = (
        {"position": "length"}
        | {k: "stiffness" for k in _BEARING_K}
        | {d: "damping" for d in _BEARING_D}
    )
    t = _table(data, key, path, quantities=quant, plain={"name": str, "rigid": bool})
    x = t.q("position", required=True)
    _on_node(t, x, node_x, "bearing")
    rigid = t.p("rigid", default=False)
    coeffs = [b for b in (*_BEARING_K, *_BEARING_D) if t.has(b)]
    if rigid and coeffs:
        raise t.err(
            f"a rigid bearing takes no stiffness/damping ({t.raw_keys[coeffs[0]]!r}); rigid is a constraint",
            t.raw_keys[coeffs[0]],
        )
    if not rigid and not coeffs:
        raise t.err(
            "give rigid = true or the stiffness k_yy_N_per_m, k_zz_N_per_m ... of the bearing"
        )
    k = np.array(
        [
            [t.q("k_yy", default=0.0), t.q("k_yz", default=0.0)],
            [t.q("k_zy", default=0.0), t.q("k_zz", default=0.0)],
        ]
    )
    d = np.array(
        [
            [t.q("d_yy", default=0.0), t.q("d_yz", default=0.0)],
            [t.q("d_zy", default=0.0), t.q("d_zz", default=0.0)],
        ]
    )
    for b in ("k_yy", "k_zz", "d_yy", "d_zz"):
        if t.has(b) and t.values[b] < 0:
            raise t.err(
                f"direct coefficient must be >= 0, got {t.data[t.raw_keys[b]]!r}", t.raw_keys[b]
            )
    return Bearing(position=x, k=k, d=d, rigid=rigid, name=t.p("name", default=key))


def _probe(data: Any, key: str, path: Path, total: float) -> Probe:
    t = _table(
        data,
        key,
        path,
        quantities={"position": "length", "direction": "angle"},
        plain={"name": str},
    )
    name = t.p("name", required=True)
    x = t.q("position", required=True)
    if x < -1e-9 or x > total + 1e-9:
        raise t.err(
            f"probe at {t.data[t.raw_keys['position']]!r} is outside the shaft (0 to {total:.6g} m)",
            t.raw_keys["position"],
        )
    return Probe(name, x, t.q("direction", required=True))


def _laval(
    top: TomlTable,
    materials: dict[str, Material],
    *,
    name: str,
    rotation: int,
    gravity: float,
    gdir: float,
) -> LavalRotor:
    path = top.path
    if "disk" not in top.data:
        raise top.err("type = 'laval' needs a [disk] table", "disk")
    disk = _table(
        top.data["disk"],
        "disk",
        path,
        quantities={"mass": "mass", "unbalance": "mass_eccentricity", "unbalance_phase": "angle"},
        plain={"name": str},
    )
    mass = disk.q("mass", positive=True, required=True)
    shaft_data = top.data.get("shaft")
    if not isinstance(shaft_data, dict):
        raise top.err("type = 'laval' needs a [shaft] table (not [[shaft]])", "shaft")
    sh = _table(
        shaft_data,
        "shaft",
        path,
        quantities={
            "k_eta": "stiffness",
            "k_zeta": "stiffness",
            "length": "length",
            "E": "modulus",
            "I_eta": "area_moment",
            "I_zeta": "area_moment",
        },
        plain={"material": str, "section": dict},
    )
    length = sh.q("length", default=0.0, positive=True) if sh.has("length") else 0.0
    if sh.has("k_eta") or sh.has("k_zeta"):
        for b in ("E", "I_eta", "I_zeta"):
            if sh.has(b):
                raise sh.err(
                    f"{sh.raw_keys[b]!r} conflicts with explicit k_eta/k_zeta", sh.raw_keys[b]
                )
        k_eta, k_zeta = (
            sh.q("k_eta", positive=True, required=True),
            sh.q("k_zeta", positive=True, required=True),
        )
    else:
        if not length:
            raise sh.err(
                "give k_eta_N_per_m and k_zeta_N_per_m, or the shaft geometry (length_m with E or material, and I_eta/I_zeta or a section)",
                "length",
            )
        mat = _material_ref(sh, materials, required=False)
        if mat is not None and sh.has("E"):
            raise sh.err("give either material or E, not both", sh.raw_keys["E"])
        E = mat.E if mat is not None else sh.q("E", positive=True, required=True)
        if "section" in sh.data:
            if sh.has("I_eta") or sh.has("I_zeta"):
                raise sh.err("give either a section or I_eta/I_zeta, not both", "section")
            nu = mat.nu if mat is not None else 0.3
            sec = _cross_section(sh.p("section"), "shaft.section", path, nu)
            i_eta, i_zeta = sec.I_eta, sec.I_zeta
        else:
            i_eta, i_zeta = (
                sh.q("I_eta", positive=True, required=True),
                sh.q("I_zeta", positive=True, required=True),
            )
        # central disk, simply supported massless shaft: k = 48 E I / L^3 (eq. 3.4)
        k_eta, k_zeta = 48.0 * E * i_zeta / length**3, 48.0 * E * i_eta / length**3
    b_data = top.data.get("bearings")
    if b_data is None:
        raise top.err(
            "type = 'laval' needs a [bearings] table (rigid = true, or k_y_N_per_m and k_z_N_per_m)",
            "bearings",
        )
    if not isinstance(b_data, dict):
        raise top.err(
            "type = 'laval' takes one [bearings] table (two identical bearings)", "bearings"
        )
    bt = _table(
        b_data,
        "bearings",
        path,
        quantities={"k_y": "stiffness", "k_z": "stiffness"},
        plain={"rigid": bool},
    )
    rigid = bt.p("rigid", default=False)
    if rigid and (bt.has("k_y") or bt.has("k_z")):
        raise bt.err(
            "a rigid bearing takes no stiffness; rigid is a constraint",
            bt.raw_keys.get("k_y") or bt.raw_keys.get("k_z"),
        )
    k_yb = k_zb = None
    if not rigid:
        k_yb, k_zb = (
            bt.q("k_y", positive=True, required=True),
            bt.q("k_z", positive=True, required=True),
        )
    dt = _table(
        top.data.get("damping", {}),
        "damping",
        path,
        quantities={
            "external": "damping",
            "external_y": "damping",
            "external_z": "damping",
            "internal": "damping",
        },
        plain={},
    )
    if dt.has("external") and (dt.has("external_y") or dt.has("external_z")):
        raise dt.err("give external or external_y/external_z, not both", dt.raw_keys["external"])
    d_ext = dt.q("external", default=0.0, nonneg=True)
    d_y = dt.q("external_y", default=d_ext, nonneg=True)
    d_z = dt.q("external_z", default=d_ext, nonneg=True)
    d_int = dt.q("internal", default=0.0, nonneg=True)
    if d_int and not rigid:
        raise dt.err(
            "internal damping is modelled for rigid bearings only", dt.raw_keys["internal"]
        )
    probes = []
    for i, p in enumerate(_list_of_tables(top.data.get("probes"), "probes", path)):
        pt = _table(p, f"probes[{i}]", path, quantities={"direction": "angle"}, plain={"name": str})
        probes.append(LavalProbe(pt.p("name", required=True), pt.q("direction", required=True)))
    _unique([p.name for p in probes], "probes", path)
    return LavalRotor(
        mass=mass,
        k_eta_s=k_eta,
        k_zeta_s=k_zeta,
        k_yb=k_yb,
        k_zb=k_zb,
        d_ext_y=d_y,
        d_ext_z=d_z,
        d_int=d_int,
        unbalance=disk.q("unbalance", default=0.0, nonneg=True),
        unbalance_phase_deg=disk.q("unbalance_phase", default=0.0),
        gravity=gravity,
        gravity_direction_deg=gdir,
        rotation_sign=rotation,
        probes=tuple(probes),
        shaft_length=length,
        name=name,
    )
