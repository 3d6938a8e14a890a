"""Generate the bad-input .mat corpus under tests/data/bad/ (deterministic).

Run ``python tests/data/make_bad_mat.py`` (or through tests/data/make_bad_inputs.py, which
calls :func:`make_bad_mat`). Every case is a small file (or folder) with one defect; the
tests in tests/io/test_mat_bad.py check the error each one produces. Header time stamps are
replaced by a fixed text so regenerating gives identical bytes.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np

FS = 1000.0
N = 1000
_FIXED_V5 = b"MATLAB 5.0 MAT-file, Platform: rotorlab test corpus, Created on: fixed"
_FIXED_V73 = (
    b"MATLAB 7.3 MAT-file, Platform: rotorlab test corpus, Created on: fixed HDF5 schema 1.00 ."
)


def _fix_header(path: Path, text: bytes) -> None:
    with open(path, "r+b") as f:
        f.write(text.ljust(116, b" "))


def _signals(n: int = N, rpm: float = 600.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 1X whirl (y cos, z sin) at ``rpm`` in mm, and its keyphasor times in s."""
    t = np.arange(n) / FS
    w = 2 * np.pi * rpm / 60.0
    y = 0.05 * np.cos(w * t)
    z = 0.04 * np.sin(w * t)
    tacho = np.arange(0.0, n / FS, 60.0 / rpm)
    return y, z, tacho


def layout_dict(n: int = N, rpm: float = 600.0) -> dict:
    """Variables of a valid file in rotorlab's export layout ("rotorlab-mat 1")."""
    y, z, tacho = _signals(n, rpm)
    return {
        "rotorlab_layout": "rotorlab-mat 1",
        "fs": FS,
        "t0": 0.0,
        "y": y.reshape(-1, 1),
        "z": z.reshape(-1, 1),
        "tacho_times": tacho.reshape(-1, 1),
        "units": {"y": "mm", "z": "mm", "tacho_times": "s"},
        "meta": {"rig": "bad-input corpus", "dwell_setpoints_rpm": float(rpm)},
    }


def save_v5(path: Path, content: dict, *, compress: bool = True) -> Path:
    """savemat + fixed header text (deterministic bytes)."""
    from scipy.io import savemat

    savemat(path, content, do_compression=compress, oned_as="column")
    _fix_header(path, _FIXED_V5)
    return path


def save_v73(path: Path, content: dict) -> Path:
    """A MATLAB 7.3 file of ``content`` through rotorlab's v7.3 writer, fixed header text."""
    from rotorlab.io import Recording
    from rotorlab.io.matlab.writer import write_mat

    rec = Recording.from_arrays(
        probes={
            k: {
                "samples": content[k],
                "sample_rate_hz": content["fs"],
                "unit": "mm",
                "direction_deg": {"y": 0.0, "z": 90.0}[k],
                "axial_position_m": 0.0,
            }
            for k in ("y", "z")
        },
        tacho_times_s=np.asarray(content["tacho_times"]).reshape(-1),
    )
    write_mat(rec, path, version="7.3")
    _fix_header(path, _FIXED_V73)
    return path


def make_bad_mat(out_dir: str | Path) -> list[Path]:
    """Write every bad .mat case into ``out_dir`` (files ``mat_*.mat``, folders ``mat_*/``).

    Returns
    -------
    list of Path
        The files and folders written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    made: list[Path] = []

    # empty file
    p = out / "mat_empty.mat"
    p.write_bytes(b"")
    made.append(p)

    # truncated: a valid compressed v5 file cut in the middle of variable 'y'
    full = save_v5(out / "_full.mat", layout_dict())
    raw = full.read_bytes()
    full.unlink()
    p = out / "mat_truncated.mat"
    offsets = _v5_element_offsets(raw)
    names = list(layout_dict().keys())
    k = names.index("y")
    start, end = offsets[k]
    p.write_bytes(raw[: start + (end - start) // 2])
    made.append(p)

    # a v7.3 file (valid) - the test hands it to the v5 reader
    made.append(save_v73(out / "mat_v73_for_v5_path.mat", layout_dict()))

    # the same v7.3 file cut in half (HDF5 superblock declares more bytes than there are)
    raw73 = made[-1].read_bytes()
    p = out / "mat_v73_truncated.mat"
    p.write_bytes(raw73[: len(raw73) // 2])
    made.append(p)

    # foreign variables, none of rotorlab's layout (and none of a mapping's)
    y, z, tacho = _signals()
    made.append(
        save_v5(
            out / "mat_no_mapped_vars.mat",
            {"ch1": y.reshape(-1, 1), "ch2": z.reshape(-1, 1), "Fs": FS, "kp_ms": tacho * 1e3},
        )
    )

    # unknown unit in the units struct
    c = layout_dict()
    c["units"]["z"] = "inch"
    made.append(save_v5(out / "mat_unknown_unit.mat", c))

    # missing unit for one probe
    c = layout_dict()
    del c["units"]["z"]
    made.append(save_v5(out / "mat_missing_unit.mat", c))

    # y and z of different lengths (both share fs and t0)
    c = layout_dict()
    c["z"] = c["z"][:-1]
    made.append(save_v5(out / "mat_length_mismatch.mat", c))

    # a NaN run in y at samples 300..349 (laser dropout)
    c = layout_dict()
    c["y"] = c["y"].copy()
    c["y"][300:350] = np.nan
    made.append(save_v5(out / "mat_nan_run.mat", c))

    # keyphasor times going backwards at element 5
    c = layout_dict()
    t = c["tacho_times"].copy()
    t[5, 0] = t[3, 0]
    c["tacho_times"] = t
    made.append(save_v5(out / "mat_tacho_nonmonotonic.mat", c))

    # not a MAT-file at all (text with a .mat suffix)
    p = out / "mat_not_a_mat.mat"
    p.write_bytes(b"time,y,z\n0.000,0.1,0.2\n" * 8)
    made.append(p)

    # dwell folder with a stray non-.mat file
    d = _fresh_dir(out / "mat_folder_stray_file")
    for rpm in (600.0, 650.0):
        save_v5(d / f"run_{int(rpm):04d}rpm.mat", layout_dict(rpm=rpm))
    (d / "notes.txt").write_text("rig log: bearing temperature 31 C\n")
    made.append(d)

    # dwell folder where one file name does not match the speed pattern
    d = _fresh_dir(out / "mat_folder_pattern_mismatch")
    for name, rpm in (
        ("run_0600rpm.mat", 600.0),
        ("run_0650rpm.mat", 650.0),
        ("run_700.mat", 700.0),
    ):
        save_v5(d / name, layout_dict(rpm=rpm))
    made.append(d)
    return made


def _fresh_dir(path: Path) -> Path:
    if path.exists():
        shutil.rmtree(path)
    path.mkdir(parents=True)
    return path


def _v5_element_offsets(raw: bytes) -> list[tuple[int, int]]:
    """(start, end) byte ranges of the top-level data elements of a v5 file."""
    import struct

    pos, out = 128, []
    while pos + 8 <= len(raw):
        _mdtype, nbytes = struct.unpack_from("<II", raw, pos)
        end = pos + 8 + nbytes
        out.append((pos, end))
        pos = end
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "bad"
    for path in make_bad_mat(target):
        print(path)
