"""Write a :class:`~rotorlab.io.recording.Recording` as rotorlab's .mat export (v5 or v7.3).

The layout is specified in docs/matlab-files.md ("rotorlab-mat 1"). Samples are written in the
recording's declared unit, as float64, so write -> read is bit-exact; times are written both
as int64 nanoseconds (exact, used by rotorlab) and as double seconds (for MATLAB users).

- v5 (``version="5"``): :func:`scipy.io.savemat`, zlib-compressed like MATLAB's default
  ``-v7``; every probe array is held in memory once while writing, and a single variable
  must stay below 2 GiB (a limit of the v5 format).
- v7.3 (``version="7.3"``): :mod:`h5py`, a valid MATLAB 7.3 file: 512-byte user block with the
  MATLAB header text, ``MATLAB_class`` attributes, column-major (transposed) storage, structs as
  groups with ``MATLAB_fields``. Probe arrays are streamed in blocks (bounded memory), chunked
  and deflate-compressed so later window reads touch only the chunks they need.

Both write to a temporary file next to the target and rename it on success (atomic).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.fileutil import atomic_path, atomic_write
from rotorlab.io.backend import NS_PER_S
from rotorlab.io.matlab.layout import LAYOUT_MARKER, RESERVED, is_valid_matlab_name

if TYPE_CHECKING:
    from rotorlab.io.recording import Recording

#: Samples per block when streaming a probe into a v7.3 file.
WRITE_BLOCK = 1 << 20
#: HDF5 chunk length (samples) of probe arrays in v7.3 files.
CHUNK = 1 << 16
#: Largest variable a v5 file can hold (the element size is a 32-bit field).
V5_VARIABLE_LIMIT = 2**31


# --------------------------------------------------------------------------- content


def _check_names(rec: Recording, path: Path) -> None:
    for name, info in rec.probes.items():
        if not is_valid_matlab_name(name) or name in RESERVED:
            raise RecordingError(
                f"probe name {name!r} cannot be a variable of rotorlab's .mat layout; expected "
                "a MATLAB identifier (letter, then letters/digits/_; <= 63 chars) that is not "
                f"one of the reserved names {sorted(RESERVED)}",
                path=path,
                key=name,
            )
        if info.sample_rate_hz is None:
            raise RecordingError(
                "timestamped probe (no uniform sample rate) cannot be written to rotorlab's "
                ".mat layout; expected uniformly sampled probes (segments allowed)",
                path=path,
                key=name,
            )


def _small_content(rec: Recording) -> dict[str, Any]:
    """Everything but the probe sample arrays, as nested dicts of numpy values."""
    names = list(rec.probes)
    first = rec.probes[names[0]] if names else None
    fs = first.sample_rate_hz if first else float("nan")
    t0_ns = first.t0_ns if first else 0
    out: dict[str, Any] = {
        "rotorlab_layout": LAYOUT_MARKER,
        "fs": np.array([[float(fs)]]),
        "t0_ns": np.array([[t0_ns]], dtype=np.int64),
        "t0": np.array([[t0_ns / NS_PER_S]]),
    }
    units: dict[str, Any] = {}
    probes: dict[str, Any] = {}
    for name, info in rec.probes.items():
        units[name] = info.unit
        p: dict[str, Any] = {
            "direction_deg": np.array([[float(info.direction_deg)]]),
            "axial_position_m": np.array([[float(info.axial_position_m)]]),
        }
        if info.sensor:
            p["sensor"] = str(info.sensor)
        if info.sample_rate_hz != fs:
            p["fs"] = np.array([[float(info.sample_rate_hz)]])
        if info.t0_ns != t0_ns:
            p["t0_ns"] = np.array([[info.t0_ns]], dtype=np.int64)
        segs = rec.segments(name)
        if len(segs) > 1:
            p["segment_start"] = np.array([[s.start] for s in segs], dtype=np.int64)
            p["segment_t0_ns"] = np.array([[s.t0_ns] for s in segs], dtype=np.int64)
        probes[name] = p
    tacho = rec.tacho_times_ns()
    if tacho is not None:
        out["tacho_times_ns"] = np.asarray(tacho, dtype=np.int64).reshape(-1, 1)
        out["tacho_times"] = (np.asarray(tacho, dtype=np.float64) / NS_PER_S).reshape(-1, 1)
        units["tacho_times"] = "s"
    if rec.speed_info is not None:
        sp = rec.speed_info
        out["rpm"] = np.asarray(rec.read_speed_raw(), dtype=np.float64).reshape(-1, 1)
        out["rpm_fs"] = np.array([[float(sp.sample_rate_hz)]])
        out["rpm_t0_ns"] = np.array([[sp.t0_ns]], dtype=np.int64)
        units["rpm"] = sp.unit
    out["units"] = units
    out["probes"] = probes
    meta = rec.metadata
    m: dict[str, Any] = {}
    for key in ("rig", "rotor_model", "rotation_sense", "notes"):
        value = getattr(meta, key)
        if value is not None:
            m[key] = str(value)
    if meta.gravity_direction_deg is not None:
        m["gravity_direction_deg"] = np.array([[float(meta.gravity_direction_deg)]])
    if meta.dwell_setpoints_rpm is not None:
        m["dwell_setpoints_rpm"] = np.array(
            [[float(v)] for v in meta.dwell_setpoints_rpm], dtype=np.float64
        ).reshape(-1, 1)
    extra = {k: v for k, v in (meta.extra or {}).items() if k not in ("mat_version", "mat_layout")}
    if extra:
        m["extra_json"] = json.dumps(extra, sort_keys=True, default=str)
    if m:
        out["meta"] = m
    return out


# --------------------------------------------------------------------------- v5


def _write_v5(rec: Recording, path: Path, compress: bool) -> None:
    from scipy.io import savemat

    for name, info in rec.probes.items():
        if info.n_samples * 8 >= V5_VARIABLE_LIMIT:
            raise RecordingError(
                f"probe has {info.n_samples} samples ({info.n_samples * 8} bytes); a MATLAB v5 "
                f"variable must stay below {V5_VARIABLE_LIMIT} bytes; expected a shorter "
                "recording - write version='7.3' instead",
                path=path,
                key=name,
            )
    content = _small_content(rec)
    for name in rec.probes:
        content[name] = np.asarray(rec.read_raw(name), dtype=np.float64).reshape(-1, 1)
    with atomic_write(path, "wb") as f:
        savemat(f, content, do_compression=compress, oned_as="column", format="5")


# --------------------------------------------------------------------------- v7.3


def _v73_header() -> bytes:
    stamp = time.strftime("%a %b %d %H:%M:%S %Y", time.gmtime())
    text = f"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: {stamp} HDF5 schema 1.00 ."
    head = text.encode("ascii").ljust(116, b" ")
    head += b"\x00" * 8  # subsystem data offset: none
    head += b"\x00\x02" + b"IM"  # version 0x0200, little-endian indicator
    return head.ljust(512, b"\x00")


def _set_class(obj, mclass: str) -> None:
    obj.attrs.create("MATLAB_class", np.bytes_(mclass))


def _write_empty(group, name: str, mclass: str, dims: tuple[int, int]) -> None:
    ds = group.create_dataset(name, data=np.array(dims, dtype=np.uint64))
    _set_class(ds, mclass)
    ds.attrs.create("MATLAB_empty", np.uint8(1))


def _write_value(group, name: str, value: Any, compress: bool) -> None:
    import h5py

    if isinstance(value, dict):
        sub = group.create_group(name)
        _set_class(sub, "struct")
        vlen = h5py.vlen_dtype(np.dtype("S1"))
        fields = np.empty(len(value), dtype=object)
        for i, key in enumerate(value):
            fields[i] = np.frombuffer(key.encode("ascii"), dtype="S1")
        sub.attrs.create("MATLAB_fields", fields, dtype=vlen)
        for key, item in value.items():
            _write_value(sub, key, item, compress)
        return
    if isinstance(value, str):
        codes = np.frombuffer(value.encode("utf-16-le"), dtype="<u2")
        if codes.size == 0:
            _write_empty(group, name, "char", (1, 0))
            return
        ds = group.create_dataset(name, data=codes.reshape(-1, 1))  # MATLAB 1xN -> h5 (N, 1)
        _set_class(ds, "char")
        ds.attrs.create("MATLAB_int_decode", np.int32(2))
        return
    arr = np.asarray(value)
    mclass = {"float64": "double", "int64": "int64"}.get(arr.dtype.name)
    if mclass is None:
        raise TypeError(f"cannot write {arr.dtype} to a v7.3 file")
    mat_shape = arr.shape if arr.ndim == 2 else (arr.size, 1)
    if arr.size == 0:
        _write_empty(group, name, mclass, (int(mat_shape[0]), int(mat_shape[1])))
        return
    data = np.ascontiguousarray(arr.reshape(mat_shape).T)
    opts: dict[str, Any] = {}
    if compress and data.size > 1024:
        opts = {"compression": "gzip", "compression_opts": 1, "shuffle": True}
    ds = group.create_dataset(name, data=data, **opts)
    _set_class(ds, mclass)


def _write_probe_v73(f, rec: Recording, name: str, compress: bool) -> None:
    n = rec.probes[name].n_samples
    if n == 0:
        _write_empty(f, name, "double", (0, 1))
        return
    opts: dict[str, Any] = {"chunks": (1, min(n, CHUNK))}
    if compress:
        opts.update(compression="gzip", compression_opts=1, shuffle=True)
    ds = f.create_dataset(name, shape=(1, n), dtype="<f8", **opts)  # MATLAB N x 1
    _set_class(ds, "double")
    for a in range(0, n, WRITE_BLOCK):
        b = min(a + WRITE_BLOCK, n)
        ds[0, a:b] = np.asarray(rec.read_raw(name, start=a, stop=b), dtype=np.float64)


def _write_v73(rec: Recording, path: Path, compress: bool) -> None:
    import h5py

    content = _small_content(rec)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w", userblock_size=512) as f:
            for key, value in content.items():
                _write_value(f, key, value, compress)
            for name in rec.probes:
                _write_probe_v73(f, rec, name, compress)
        with open(tmp, "r+b") as fh:
            fh.write(_v73_header())


# --------------------------------------------------------------------------- public


def write_mat(
    recording: Recording,
    path: str | Path,
    *,
    version: str = "5",
    compress: bool = True,
) -> Path:
    """Write a recording as rotorlab's .mat export layout.

    Parameters
    ----------
    recording
        The recording (any format; samples are written in its declared units, bit-exact).
    path
        Output .mat file; written atomically (temporary file, then rename).
    version
        ``"5"`` (scipy.io.savemat; MATLAB ``-v7`` compatible) or ``"7.3"`` (HDF5 via h5py).
    compress
        zlib/deflate compression (lossless).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    RecordingError
        A probe name is not a legal MATLAB variable name or collides with a reserved name,
        or a probe is timestamped (the layout needs uniform sampling).
    """
    path = Path(path)
    if not recording.probes:
        raise RecordingError("recording has no probes; nothing to write", path=path)
    _check_names(recording, path)
    if version in ("5", "v5", "7"):
        _write_v5(recording, path, compress)
    elif version in ("7.3", "v7.3", "v73"):
        _write_v73(recording, path, compress)
    else:
        raise ValueError(f"unknown .mat version {version!r}; expected '5' or '7.3'")
    return path


def write_recording(recording: Recording, path: str | Path, **options: Any) -> Path:
    """Registry entry of format ``"mat"``: :func:`write_mat` with ``version``/``compress``.

    ``version`` defaults to ``"5"``; pass ``version="7.3"`` for recordings with variables
    over 2 GiB or when truly lazy window reads of the written file matter.
    """
    version = str(options.pop("version", "5"))
    compress = bool(options.pop("compress", True))
    if options:
        raise TypeError(f"unknown .mat writer options {sorted(options)}")
    return write_mat(recording, path, version=version, compress=compress)


def write_recording_v73(recording: Recording, path: str | Path, **options: Any) -> Path:
    """Registry entry of format ``"mat-v73"``: :func:`write_mat` with ``version="7.3"``."""
    options["version"] = "7.3"
    return write_recording(recording, path, **options)


# --------------------------------------------------------------------------- dwell folder


def _dwell_backend(rec: Recording, k: int, pulses, speed, setpoint: float | None):
    import dataclasses

    from rotorlab.io.backend import ArrayBackend, RecordingMetadata

    probes = {}
    for name, info in rec.probes.items():
        seg = rec.segments(name)[k]
        samples = np.asarray(rec.read_raw(name, start=seg.start, stop=seg.stop), dtype=np.float64)
        probes[name] = (
            dataclasses.replace(info, n_samples=seg.n_samples, t0_ns=seg.t0_ns, t0_s=0.0),
            samples,
        )
    meta = rec.metadata.to_dict()
    meta["dwell_setpoints_rpm"] = None if setpoint is None else [setpoint]
    return ArrayBackend(
        probes, tacho_ns=pulses, speed=speed, metadata=RecordingMetadata.from_dict(meta)
    )


def write_mat_folder(
    recording: Recording,
    folder: str | Path,
    *,
    version: str = "5",
    compress: bool = True,
    name: str = "dwell_{index:03d}_{rpm:g}rpm.mat",
) -> Path:
    """Write a stepped recording as a folder of one-file-per-dwell .mat files.

    Each segment (dwell) becomes one file in rotorlab's layout with its absolute start time,
    its keyphasor pulses (pulses between two dwells go with the earlier one, so none is lost)
    and its slice of the speed channel, so :func:`rotorlab.io.read_recording` on the folder
    gives back the same samples, segments, pulses and speed. The folder is written next to the
    target under a temporary name and renamed at the end (atomic); an existing non-empty
    folder is never overwritten.

    Parameters
    ----------
    recording
        A recording whose probes share one segment layout.
    folder
        Output folder (must not exist, or be empty).
    version, compress
        As for :func:`write_mat`.
    name
        File name template; fields ``index`` (0-based) and ``rpm`` (the dwell set-point, or
        NaN if the metadata has none).

    Returns
    -------
    Path
        The folder.
    """
    import os
    import shutil
    import tempfile

    from rotorlab.io.backend import ProbeInfo

    folder = Path(folder)
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise RecordingError(
            "output folder exists and is not empty; expected a new or empty folder "
            "(existing files are never overwritten)",
            path=folder,
        )
    if not recording.probes:
        raise RecordingError("recording has no probes; nothing to write", path=folder)
    _check_names(recording, folder)
    names = list(recording.probes)
    layout = [(s.start, s.n_samples, s.t0_ns) for s in recording.segments(names[0])]
    for other in names[1:]:
        if [(s.start, s.n_samples, s.t0_ns) for s in recording.segments(other)] != layout:
            raise RecordingError(
                f"probe segments differ from those of {names[0]!r}; expected one dwell layout "
                "shared by all probes to split the recording into dwell files",
                path=folder,
                key=other,
            )
    setpoints = recording.metadata.dwell_setpoints_rpm
    if setpoints is not None and len(setpoints) != len(layout):
        raise RecordingError(
            f"recording has {len(layout)} segments but {len(setpoints)} dwell set-points; "
            "expected one set-point per segment (or none)",
            path=folder,
            key="dwell_setpoints_rpm",
        )
    seg_t0 = np.array([t for _, _, t in layout], dtype=np.int64)
    tacho = recording.tacho_times_ns()
    owner = None
    if tacho is not None:
        owner = np.clip(np.searchsorted(seg_t0, tacho, side="right") - 1, 0, len(layout) - 1)
    sp = recording.speed_info
    sp_cut = None
    if sp is not None:
        sp_times = sp.t0_ns + np.round(np.arange(sp.n_samples) * (NS_PER_S / sp.sample_rate_hz))
        sp_cut = np.searchsorted(sp_times, seg_t0, side="left")
        sp_cut[0] = 0
        sp_cut = np.append(sp_cut, sp.n_samples)
        sp_values = np.asarray(recording.read_speed_raw(), dtype=np.float64)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for k in range(len(layout)):
            rpm = float("nan") if setpoints is None else float(setpoints[k])
            pulses = None if tacho is None else tacho[owner == k]
            speed = None
            if sp is not None:
                a, b = int(sp_cut[k]), int(sp_cut[k + 1])
                t0 = sp.t0_ns + round(a * NS_PER_S / sp.sample_rate_hz)
                speed = (
                    ProbeInfo(
                        sp.name,
                        sp.unit,
                        sp.direction_deg,
                        sp.axial_position_m,
                        sp.sample_rate_hz,
                        b - a,
                        0.0,
                        sp.sensor,
                        t0,
                    ),
                    sp_values[a:b],
                )
            from rotorlab.io.recording import Recording as _Recording

            part = _Recording(
                _dwell_backend(recording, k, pulses, speed, None if setpoints is None else rpm)
            )
            write_mat(part, tmp / name.format(index=k, rpm=rpm), version=version, compress=compress)
        if folder.exists():
            folder.rmdir()
        os.replace(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return folder


def write_recording_folder(recording: Recording, path: str | Path, **options: Any) -> Path:
    """Registry entry for writing format ``"mat-folder"``: :func:`write_mat_folder`."""
    return write_mat_folder(recording, path, **options)
