"""Reading .mat files not written by rotorlab: MATLAB-made v7.3 layout, mappings, v4, structs."""

import h5py
import numpy as np
import pytest
import scipy.io

from rotorlab.errors import MappingError
from rotorlab.io import read_recording
from rotorlab.io.matlab.backend import open_store
from rotorlab.io.mcap.mapping import load_mapping

FS = 2000.0


def _matlab_header(
    path, text=b"MATLAB 7.3 MAT-file, Platform: PCWIN64, Created on: x HDF5 schema 1.00 ."
):
    with open(path, "r+b") as f:
        f.write(text.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")


def _char(group, name, text):
    ds = group.create_dataset(name, data=np.array([[ord(c)] for c in text], dtype=np.uint16))
    ds.attrs["MATLAB_class"] = np.bytes_("char")
    ds.attrs["MATLAB_int_decode"] = np.int32(2)


def _double(group, name, matlab_array):
    """Store a MATLAB rows x cols double the way MATLAB does: transposed (column-major)."""
    ds = group.create_dataset(name, data=np.asarray(matlab_array, dtype=float).T)
    ds.attrs["MATLAB_class"] = np.bytes_("double")
    return ds


def test_hand_built_matlab_v73_file_column_and_row_vectors(tmp_path):
    """Built with raw h5py exactly as MATLAB lays out a v7.3 file (independent of our writer).

    y is a MATLAB 1000x1 column (HDF5 shape (1, 1000)), z a MATLAB 1x1000 row (HDF5 shape
    (1000, 1)); the struct has no MATLAB_fields attribute (older MATLAB releases omit it).
    """
    n = 1000
    y = np.sin(np.arange(n) * 0.01)
    z = np.cos(np.arange(n) * 0.01)
    path = tmp_path / "matlab.mat"
    with h5py.File(path, "w", userblock_size=512) as f:
        assert _double(f, "y", y.reshape(-1, 1)).shape == (1, n)
        assert _double(f, "z", z.reshape(1, -1)).shape == (n, 1)
        _double(f, "fs", [[FS]])
        units = f.create_group("units")
        units.attrs["MATLAB_class"] = np.bytes_("struct")
        _char(units, "y", "um")
        _char(units, "z", "um")
    _matlab_header(path)
    with read_recording(path) as rec:
        assert rec.format_name == "mat-v73"
        assert rec.probes["y"].n_samples == n and rec.probes["z"].n_samples == n
        assert (rec.probes["y"].direction_deg, rec.probes["z"].direction_deg) == (0.0, 90.0)
        np.testing.assert_array_equal(rec.read_raw("y", start=100, stop=200), y[100:200])
        np.testing.assert_array_equal(rec.read_raw("z", start=100, stop=200), z[100:200])
        # um -> m: factor 1e-6 exactly as rotorlab.units defines it
        np.testing.assert_array_equal(rec.read("z").samples, z * 1e-6)
    store = open_store(path)
    assert [v.describe() for v in store.variables()] == [
        "fs (1x1 double)",
        "units (1x1 struct)",
        "y (1000x1 double)",
        "z (1x1000 double)",
    ]
    assert store.fields("units") == ["y", "z"]
    store.close()


MAPPING_TOML = """
# one mapping file for MCAP and .mat: 'variable' keys for .mat, 'topic'/'field' for MCAP
[probes.disk_h]
variable = "data.ch1"
topic = "/laser/h"
field = "value"
unit = "mm"
direction_deg = 0
axial_position_m = 0.25
sample_rate_variable = "data.Fs"
sample_rate_hz = 2000

[probes.disk_v]
variable = "data.ch2"
topic = "/laser/v"
field = "value"
unit = "mm"
direction_deg = 90
axial_position_m = 0.25
sample_rate_variable = "data.Fs"
sample_rate_hz = 2000

[tacho]
variable = "data.kp_ms"
topic = "/kp"
unit = "ms"

[metadata]
rig = "customer rig"
"""


def _foreign_v5(path, n=4000, rpm=900.0):
    t = np.arange(n) / FS
    ch1 = 0.03 * np.cos(2 * np.pi * rpm / 60 * t)
    ch2 = 0.02 * np.sin(2 * np.pi * rpm / 60 * t)
    kp_ms = np.arange(0, n / FS * 1e3, 60e3 / rpm)  # exact multiples of 66.666... ms
    scipy.io.savemat(
        path,
        {"data": {"ch1": ch1[:, None], "ch2": ch2[:, None], "Fs": FS, "kp_ms": kp_ms[:, None]}},
    )
    return ch1, ch2, kp_ms


def test_mapping_toml_reads_nested_struct_and_is_shared_with_mcap(tmp_path):
    toml = tmp_path / "map.toml"
    toml.write_text(MAPPING_TOML)
    assert set(load_mapping(toml).probes) == {"disk_h", "disk_v"}  # the MCAP side accepts it too
    ch1, ch2, kp_ms = _foreign_v5(tmp_path / "rig.mat")
    with read_recording(tmp_path / "rig.mat", mapping=toml) as rec:
        assert sorted(rec.probes) == ["disk_h", "disk_v"]
        info = rec.probes["disk_v"]
        assert (info.unit, info.direction_deg, info.axial_position_m, info.sample_rate_hz) == (
            "mm",
            90.0,
            0.25,
            FS,
        )
        np.testing.assert_array_equal(rec.read("disk_h").samples, ch1 * 1e-3)
        # pulse times: ms -> ns rounds to the nearest ns (<= 0.5 ns = 5e-10 s off)
        np.testing.assert_allclose(rec.tacho_times(), kp_ms * 1e-3, rtol=0, atol=5e-10)
        assert rec.metadata.rig == "customer rig"
        # the keyphasor gives back the 900 rpm the signal was made with (0.5 ns rounding of
        # a 66.7 ms period: relative error < 1e-8)
        period = np.median(np.diff(rec.tacho_times()))
        assert abs(60.0 / period - 900.0) < 900.0 * 1e-8


def test_mapping_with_unit_from_a_variable_and_v4_file(tmp_path):
    """v4 files (no structs) are readable through a mapping; the unit may come from a char var."""
    n = 500
    y = np.linspace(-1, 1, n)
    path = tmp_path / "old.mat"
    scipy.io.savemat(path, {"y_lsr": y, "fs": 500.0, "yunit": "um"}, format="4")
    mapping = {
        "probes": {
            "y": {
                "variable": "y_lsr",
                "unit_key": "yunit",
                "direction_deg": 0,
                "sample_rate_variable": "fs",
            },
        }
    }
    with read_recording(path, mapping=mapping) as rec:
        assert rec.backend.store.version == "4"
        assert rec.probes["y"].unit == "um" and rec.probes["y"].sample_rate_hz == 500.0
        np.testing.assert_array_equal(rec.read_raw("y"), y)


def test_mapping_errors_name_the_mapping_key(tmp_path):
    path = tmp_path / "rig.mat"
    _foreign_v5(path)
    bad = {"probes": {"disk_h": {"variable": "data.ch1", "unit": "mm", "direction_deg": 0}}}
    with pytest.raises(MappingError, match=r"\[probes.disk_h.sample_rate_hz\].*expected"):
        read_recording(path, mapping=bad)
    bad = {
        "probes": {
            "disk_h": {
                "variable": "data.ch1",
                "unit": "inch",
                "direction_deg": 0,
                "sample_rate_hz": 10,
            }
        }
    }
    with pytest.raises(MappingError, match=r"\[probes.disk_h.unit\].*'inch'.*expected"):
        read_recording(path, mapping=bad)
    ok_probe = {"variable": "data.ch1", "unit": "mm", "direction_deg": 0, "sample_rate_hz": 10}
    with pytest.raises(MappingError, match=r"\[tacho.unit\].*expected"):
        read_recording(
            path, mapping={"probes": {"h": ok_probe}, "tacho": {"variable": "data.kp_ms"}}
        )


def test_v5_variable_is_loaded_once_and_cached(tmp_path, monkeypatch):
    """scipy cannot read part of a v5 variable: the first window loads it, later ones reuse it."""
    ch1, _, _ = _foreign_v5(tmp_path / "rig.mat")
    toml = tmp_path / "map.toml"
    toml.write_text(MAPPING_TOML)
    calls = []
    real = scipy.io.loadmat

    def counting(*a, **k):
        calls.append(k.get("variable_names"))
        return real(*a, **k)

    monkeypatch.setattr(scipy.io, "loadmat", counting)
    with read_recording(tmp_path / "rig.mat", mapping=toml) as rec:
        n_open = len(calls)
        for k in range(5):
            np.testing.assert_array_equal(
                rec.read_raw("disk_h", start=100 * k, stop=100 * k + 50),
                ch1[100 * k : 100 * k + 50],
            )
    assert len(calls) == n_open  # 'data' (one struct holding everything) was loaded at open
    assert all(c == ["data"] for c in calls)


def test_cell_array_of_text_in_meta_v73_and_v5(tmp_path):
    """meta.notes as a MATLAB cell {'line one'; 'line two'}: v7.3 object refs and v5 cells."""
    n = 100
    y = np.arange(n, dtype=float)
    p73 = tmp_path / "cell73.mat"
    with h5py.File(p73, "w", userblock_size=512) as f:
        _double(f, "y", y.reshape(-1, 1))
        _double(f, "fs", [[100.0]])
        units = f.create_group("units")
        units.attrs["MATLAB_class"] = np.bytes_("struct")
        _char(units, "y", "m")
        meta = f.create_group("meta")
        meta.attrs["MATLAB_class"] = np.bytes_("struct")
        refs = f.create_group("#refs#")
        _char(refs, "a", "line one")
        _char(refs, "b", "line two")
        cell = meta.create_dataset(
            "notes", data=np.array([[refs["a"].ref, refs["b"].ref]], dtype=h5py.ref_dtype)
        )  # HDF5 shape (1, 2) = MATLAB 2 x 1 cell
        cell.attrs["MATLAB_class"] = np.bytes_("cell")
    _matlab_header(p73)
    p5 = tmp_path / "cell5.mat"
    notes = np.empty((2, 1), dtype=object)
    notes[0, 0], notes[1, 0] = "line one", "line two"
    scipy.io.savemat(
        p5, {"y": y[:, None], "fs": 100.0, "units": {"y": "m"}, "meta": {"notes": notes}}
    )
    for path in (p73, p5):
        with read_recording(path) as rec:
            assert rec.metadata.notes == "line one\nline two", path.name
            np.testing.assert_array_equal(rec.read_raw("y"), y)


def test_tacho_time_unit_from_units_struct(tmp_path):
    """units.tacho_times = 'ms' is honoured; an unknown time unit is an error naming it."""
    y = np.zeros(1000)
    kp = np.array([0.0, 40.0, 80.0, 120.0])  # ms: 1500 rpm
    content = {
        "fs": 1000.0,
        "y": y[:, None],
        "tacho_times": kp[:, None],
        "units": {"y": "m", "tacho_times": "ms"},
    }
    scipy.io.savemat(tmp_path / "ms.mat", content)
    with read_recording(tmp_path / "ms.mat") as rec:
        np.testing.assert_array_equal(rec.tacho_times_ns(), (kp * 1e6).astype(np.int64))  # exact
    content["units"]["tacho_times"] = "min"
    scipy.io.savemat(tmp_path / "bad.mat", content)
    with pytest.raises(Exception, match=r"bad.mat \[units.tacho_times\].*'min'.*expected"):
        read_recording(tmp_path / "bad.mat")
