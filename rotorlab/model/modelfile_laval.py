"""``type = "laval"`` model files: the tables of a Laval (Jeffcott) rotor, see
``docs/model-format.md``.
"""

from __future__ import annotations

from rotorlab.model.laval import LavalProbe, LavalRotor
from rotorlab.model.modelfile_tables import (
    check_unique_names,
    list_of_tables,
    material_ref,
    model_table,
    read_cross_section,
)
from rotorlab.model.rotor import Material
from rotorlab.tomltable import TomlTable


def read_laval(
    top: TomlTable,
    materials: dict[str, Material],
    *,
    name: str,
    rotation: int,
    gravity: float,
    gdir: float,
) -> LavalRotor:
    """The Laval rotor of a ``type = "laval"`` file from its top-level table ``top``.

    Reads ``[disk]``, ``[shaft]`` (explicit stiffnesses or geometry), ``[bearings]``,
    ``[damping]`` and ``[[probes]]``; ``materials``, ``name``, ``rotation`` and the gravity
    are read by the caller.
    """
    path = top.path
    if "disk" not in top.data:
        raise top.err("type = 'laval' needs a [disk] table", "disk")
    disk = model_table(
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
    sh = model_table(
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
        mat = material_ref(sh, materials, required=False)
        if mat is not None and sh.has("E"):
            raise sh.err("give either material or E, not both", sh.raw_keys["E"])
        E = mat.E if mat is not None else sh.q("E", positive=True, required=True)
        if "section" in sh.data:
            if sh.has("I_eta") or sh.has("I_zeta"):
                raise sh.err("give either a section or I_eta/I_zeta, not both", "section")
            nu = mat.nu if mat is not None else 0.3
            sec = read_cross_section(sh.p("section"), "shaft.section", path, nu)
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
    bt = model_table(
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
    dt = model_table(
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
    for i, p in enumerate(list_of_tables(top.data.get("probes"), "probes", path)):
        pt = model_table(
            p, f"probes[{i}]", path, quantities={"direction": "angle"}, plain={"name": str}
        )
        probes.append(LavalProbe(pt.p("name", required=True), pt.q("direction", required=True)))
    check_unique_names([p.name for p in probes], "probes", path)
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
