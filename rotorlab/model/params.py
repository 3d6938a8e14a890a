"""Model parameters named by their key path in the model file (for model updating).

A key path names one number of a model file (docs/model-format.md) the way it is written:

* tables and keys joined by dots: ``bearings.k_y_N_per_m``, ``shaft.I_eta_m4``,
  ``damping.external_N_s_per_m``, ``disk.unbalance_kg_m`` (``type = "laval"`` files);
* entries of an array of tables by index or by their ``name``: ``bearings[0].k_yy_N_per_m``,
  ``bearings[left].k_yy_N_per_m`` (same as ``bearings.left.k_yy_N_per_m``), or all of them at
  once with ``[*]`` (``bearings[*].k_yy_N_per_m`` ties every bearing to one value);
* inline tables like any table: ``shaft[0].section.flat_distance_m``,
  ``materials.steel.E_Pa``.

Values stay in the unit the key names (the suffix, e.g. ``N_per_m``). A key that is not in
the file but valid for it (e.g. ``damping.external_N_s_per_m`` of a Laval file without a
``[damping]`` table) starts at 0. Unknown or non-numeric keys raise
:class:`ParameterKeyError` naming the key and listing the closest valid ones.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rotorlab.errors import ModelFileError, RotorlabError

_SEG = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[[^\]]+\])*)$")


class ParameterKeyError(RotorlabError):
    """A model parameter key path does not exist in the model file or is not numeric."""


@dataclass(frozen=True)
class ParameterRef:
    """A resolved key path: the leaf locations it sets (several for ``[*]``).

    Attributes
    ----------
    key
        The key path as given.
    locations
        Tuples of dict keys / list indices from the file's top table to the leaf.
    initial
        The current value (in the key's unit); 0 for an absent key.
    unit
        The key's unit suffix (e.g. ``"N_per_m"``), ``""`` if dimensionless.
    present
        False when the key is not written in the file (it is added when set).
    """

    key: str
    locations: tuple[tuple[Any, ...], ...]
    initial: float
    unit: str
    present: bool


def numeric_keys(data: dict[str, Any]) -> list[str]:
    """Every numeric key path of a parsed model file (arrays by index and, when the entries
    have names, by name)."""
    out: list[str] = []

    def walk(node: Any, prefix: str) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{prefix}.{k}" if prefix else k)
        elif isinstance(node, list) and node and all(isinstance(x, dict) for x in node):
            for i, x in enumerate(node):
                walk(x, f"{prefix}[{i}]")
                name = x.get("name")
                if isinstance(name, str):
                    walk(x, f"{prefix}[{name}]")
        elif isinstance(node, int | float) and not isinstance(node, bool):
            out.append(prefix)

    walk(data, "")
    return out


def _unit_of(leaf: str) -> str:
    from rotorlab.model.modelfile_tables import UNITS

    best = ""
    for units in UNITS.values():
        for u in units:
            if leaf.endswith("_" + u) and len(u) > len(best):
                best = u
    return best


def _parse(key: str) -> list[tuple[str, list[str]]]:
    segs = []
    for part in key.split("."):
        m = _SEG.match(part.strip())
        if m is None:
            raise ParameterKeyError(
                "malformed key path segment "
                f"{part!r}; expected name, name[index], name[entry name] or name[*]",
                key=key,
            )
        segs.append((m.group(1), re.findall(r"\[([^\]]+)\]", m.group(2))))
    return segs


def _close(key: str, data: dict[str, Any]) -> str:
    valid = numeric_keys(data)
    close = difflib.get_close_matches(key, valid, n=5, cutoff=0.4)
    if not close:
        close = valid[:12]
    return ", ".join(close) if close else "(the file has no numeric keys)"


def resolve(data: dict[str, Any], key: str, *, path: str | Path | None = None) -> ParameterRef:
    """Resolve ``key`` in a parsed model file.

    Raises
    ------
    ParameterKeyError
        Unknown path, an index out of range, an entry name that does not exist, a
        non-numeric value; the message lists the closest valid keys.
    """
    segs = _parse(key)

    def fail(msg: str) -> ParameterKeyError:
        return ParameterKeyError(
            f"{msg}; close valid keys: {_close(key, data)}", path=path, key=key
        )

    locs: list[tuple[tuple[Any, ...], Any]] = [((), data)]
    flat: list[str | tuple[str]] = []
    for name, idx in segs:
        flat.append(name)
        flat.extend((i,) for i in idx)
    last = len(flat) - 1
    present = True
    for n, step in enumerate(flat):
        nxt = []
        for loc, node in locs:
            if isinstance(step, tuple):  # [index], [name] or [*]
                sel = step[0].strip()
                if not isinstance(node, list):
                    raise fail(f"{'.'.join(map(str, loc)) or 'top'} is not an array of tables")
                if sel == "*":
                    nxt += [((*loc, i), x) for i, x in enumerate(node)]
                elif re.fullmatch(r"-?\d+", sel):
                    i = int(sel)
                    if not -len(node) <= i < len(node):
                        raise fail(f"index {i} out of range (the array has {len(node)} entries)")
                    nxt.append(((*loc, i % len(node)), node[i]))
                else:
                    hits = [
                        i
                        for i, x in enumerate(node)
                        if isinstance(x, dict) and x.get("name") == sel
                    ]
                    if not hits:
                        names = [x.get("name") for x in node if isinstance(x, dict)]
                        raise fail(f"no entry named {sel!r} (names: {names})")
                    nxt += [((*loc, i), node[i]) for i in hits]
                continue
            if isinstance(node, list):  # dotted entry name: bearings.left
                hits = [
                    i for i, x in enumerate(node) if isinstance(x, dict) and x.get("name") == step
                ]
                if hits:
                    nxt += [((*loc, i), node[i]) for i in hits]
                    continue
                raise fail(
                    f"{step!r} is not an entry of the array {loc[-1] if loc else ''!r}; "
                    "use [index], [name] or [*]"
                )
            if not isinstance(node, dict):
                raise fail(f"{'.'.join(map(str, loc))} is a value, not a table")
            if step not in node:
                if n == last:
                    present = False
                    nxt.append(((*loc, step), None))
                    continue
                if n == last - 1 and not isinstance(flat[-1], tuple):
                    present = False  # a missing table holding the leaf: created when set
                    nxt.append(((*loc, step), {}))
                    continue
                raise fail(f"no table {step!r}")
            nxt.append(((*loc, step), node[step]))
        locs = nxt
    values = []
    for _loc, v in locs:
        if v is None:
            values.append(0.0)
        elif isinstance(v, bool) or not isinstance(v, int | float):
            raise fail(f"the value at {key!r} is not a number ({type(v).__name__} {v!r})")
        else:
            values.append(float(v))
    if isinstance(flat[-1], tuple):
        raise fail("a key path must end with a key, not an array index")
    if len(set(values)) > 1:
        raise ParameterKeyError(
            f"the entries selected by [*] differ ({values}); update them one by one",
            path=path,
            key=key,
        )
    ref = ParameterRef(
        key=key,
        locations=tuple(loc for loc, _ in locs),
        initial=values[0],
        unit=_unit_of(str(flat[-1])),
        present=present,
    )
    if not present:  # the format must accept the key: try it
        from rotorlab.model.modelfile import model_from_data

        try:
            model_from_data(set_values(data, {ref: 0.0}), path or "<model>")
        except ModelFileError as exc:
            raise ParameterKeyError(
                f"not a key of this model file ({exc.reason}); close valid keys: {_close(key, data)}",
                path=path,
                key=key,
            ) from None
    return ref


def set_values(data: dict[str, Any], values: dict[ParameterRef, float]) -> dict[str, Any]:
    """A deep copy of ``data`` with each referenced leaf set (missing tables created)."""
    out = copy.deepcopy(data)
    for ref, v in values.items():
        for loc in ref.locations:
            node = out
            for step in loc[:-1]:
                if isinstance(node, dict) and step not in node:
                    node[step] = {}
                node = node[step]
            node[loc[-1]] = float(v)
    return out


# ------------------------------------------------------------------ TOML text


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else '"' + k.replace('"', '\\"') + '"'


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dump_toml(data: dict[str, Any], *, header: str = "") -> str:
    """TOML text of a parsed model file (tables, arrays of tables, inline values)."""
    lines = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []

    def is_table_array(v: Any) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)

    def emit(table: dict[str, Any], prefix: str) -> None:
        scalars = {
            k: v for k, v in table.items() if not isinstance(v, dict) and not is_table_array(v)
        }
        # sub-tables without nested tables inside are written as [a.b] sections
        for k, v in scalars.items():
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in table.items():
            name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
            if isinstance(v, dict):
                lines.append("")
                lines.append(f"[{name}]")
                emit(v, name)
            elif is_table_array(v):
                for x in v:
                    lines.append("")
                    lines.append(f"[[{name}]]")
                    emit_entry(x, name)

    def emit_entry(entry: dict[str, Any], name: str) -> None:
        # inside an array entry, nested dicts are written inline (e.g. section = {...})
        for k, v in entry.items():
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        del name

    emit(data, "")
    return "\n".join(lines).strip("\n") + "\n"
