"""Read and validate rotor model files (TOML), see ``docs/model-format.md``.

Every dimensional value carries its unit in the key name: ``length_m``,
``length_mm``, ``k_yy_N_per_m``, ``E_GPa`` ... A dimensional key without a unit suffix
is an error, as is an unknown key (the message suggests the closest valid one).
Every error is a :class:`rotorlab.errors.ModelFileError` naming the file and the key.
This module reads the file and the ``type = "fe"`` tables; ``type = "laval"`` is read by
:mod:`rotorlab.model.modelfile_laval`, the parts both share are in
:mod:`rotorlab.model.modelfile_tables`.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import ModelFileError
from rotorlab.model.elements_disk import geometric_disk
from rotorlab.model.laval import LavalRotor
from rotorlab.model.modelfile_laval import read_laval
from rotorlab.model.modelfile_tables import (
    BEAM_THEORY_NAMES,
    ROTATIONS,
    check_unique_names,
    list_of_tables,
    material_ref,
    model_table,
    read_cross_section,
    read_gravity,
    read_materials,
)
from rotorlab.model.rotor import Bearing, Disk, Material, Probe, Rotor, ShaftSection
from rotorlab.tomltable import TomlTable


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
    top = model_table(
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
    gravity, gdir = read_gravity(top.p("gravity"), path)
    materials = read_materials(top.p("materials", default={}), path)
    if kind == "laval":
        for k in ("beam_theory", "disks"):
            if k in data:
                raise top.err(
                    f"key {k!r} is not used by type = 'laval' models (did you mean 'disk'?)"
                    if k == "disks"
                    else f"key {k!r} is not used by type = 'laval' models",
                    k,
                )
        return read_laval(top, materials, name=name, rotation=rotation, gravity=gravity, gdir=gdir)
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
        for i, t in enumerate(list_of_tables(data.get("disks"), "disks", path))
    )
    bearings_raw = top.p("bearings", default=[])
    if not isinstance(bearings_raw, list):
        raise top.err("expected an array of tables [[bearings]]", "bearings")
    bearings = tuple(
        _bearing(t, f"bearings[{i}]", path, node_x) for i, t in enumerate(bearings_raw)
    )
    probes = tuple(
        _probe(t, f"probes[{i}]", path, total)
        for i, t in enumerate(list_of_tables(data.get("probes"), "probes", path))
    )
    check_unique_names([p.name for p in probes], "probes", path)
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


def _section(
    data: Any, key: str, path: Path, materials: dict[str, Material], theory: str
) -> ShaftSection:
    t = model_table(
        data,
        key,
        path,
        quantities={"length": "length", "beta": "angle"},
        plain={"material": str, "n_elements": int, "section": dict, "name": str},
    )
    mat = material_ref(t, materials)
    length = t.q("length", positive=True, required=True)
    ne = t.p("n_elements", required=True)
    if ne < 1:
        raise t.err(f"n_elements must be an integer >= 1, got {ne!r}", "n_elements")
    sec = read_cross_section(t.p("section", required=True), f"{key}.section", path, mat.nu, theory)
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
    t = model_table(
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
        mat = material_ref(t, materials)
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
    t = model_table(data, key, path, quantities=quant, plain={"name": str, "rigid": bool})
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
    t = model_table(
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
