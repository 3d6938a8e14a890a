"""The shared TOML table validator: the options that differ between its users."""

import math

import pytest

from rotorlab.errors import ModelFileError
from rotorlab.tomltable import ANY, TomlTable

UNITS = {"length": {"m": 1.0, "mm": 1e-3}, "time": {"s": 1.0}}


def _t(data, **kw):
    kw.setdefault("quantities", {"length": "length", "settle": "time"})
    kw.setdefault("plain", {"name": str})
    return TomlTable(data, "tab", "f.toml", error=ModelFileError, units=UNITS, **kw)


def test_quantities_convert_to_si_and_name_the_key_as_written():
    t = _t({"length_mm": 250, "name": "a"})
    assert t.q("length", required=True) == pytest.approx(0.25)  # 250 mm = 0.25 m
    assert t.raw_keys == {"length": "length_mm"} and t.p("name") == "a"
    with pytest.raises(ModelFileError, match=r"f\.toml \[tab\.length_mm\]: must be > 0, got -1"):
        _t({"length_mm": -1}).q("length", positive=True)


def test_absent_quantity_default_or_required_is_explicit():
    t = _t({})
    assert t.q("length") is None and t.q("length", default=2.0) == 2.0
    with pytest.raises(
        ModelFileError, match=r"\[tab\.length\]: missing required value length_m or"
    ):
        t.q("length", required=True)
    with pytest.raises(ModelFileError, match="missing required key"):
        t.choice("name", {"a"})  # no default: required
    assert t.choice("name", {"a", "b"}, default="b") == "b"


def test_lists_only_when_allowed():
    with pytest.raises(ModelFileError, match=r"\[tab\.length_m\]: expected a number, got list"):
        _t({"length_m": [1, 2]})
    t = _t({"length_m": [1, 2]}, lists=True)
    assert t.qlist("length", length=2) == [1.0, 2.0]
    with pytest.raises(ModelFileError, match="expected a list of 3 numbers"):
        t.qlist("length", length=3)
    with pytest.raises(ModelFileError, match=r"\[tab\.length_m\[1\]\]: expected a finite number"):
        _t({"length_m": [1, math.inf]}, lists=True)


def test_unknown_key_hint_modes():
    names = r"valid keys: \['name', 'length', 'settle'\]"
    with pytest.raises(ModelFileError, match=names):
        _t({"zzz": 1})
    keys = r"valid keys: \['length_m', 'length_mm', 'name', 'settle_s'\]"
    with pytest.raises(ModelFileError, match=keys):
        _t({"zzz": 1}, hint="keys")
    with pytest.raises(ModelFileError, match="did you mean 'settle_s'"):
        _t({"settle_ss": 1})
    with pytest.raises(ModelFileError, match="missing unit: write the value with a unit suffix"):
        _t({"length": 1})
    with pytest.raises(
        ModelFileError, match=r"'length' given twice \(as 'length_m' and 'length_mm'\)"
    ):
        _t({"length_m": 1, "length_mm": 1})


def test_plain_numbers_text_and_intervals():
    t = TomlTable(
        {"speed_rpm": "fast", "band_rpm": [3, 1], "note": 5, "u_rpm": -1},
        "r[0]",
        "log.toml",
        error=ModelFileError,
        plain=dict.fromkeys(["speed_rpm", "band_rpm", "note", "u_rpm"], ANY),
    )
    with pytest.raises(
        ModelFileError, match=r"\[r\[0\]\.speed_rpm\]: expected a finite number, got 'fast'"
    ):
        t.number("speed_rpm")
    with pytest.raises(ModelFileError, match=r"must be >= 0, got -1"):
        t.number("u_rpm", nonneg=True)
    with pytest.raises(ModelFileError, match=r"range runs backwards or is empty: \[3, 1\] rpm"):
        t.interval("band_rpm", unit="rpm")
    with pytest.raises(ModelFileError, match="expected a string, got 5"):
        t.text("note")
    with pytest.raises(ModelFileError, match=r"^log\.toml \[r\[0\]\]: whole table$"):
        raise t.err("whole table")
