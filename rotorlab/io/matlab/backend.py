"""The recording backend for one .mat file (v4, v5/v7 or v7.3), in rotorlab's layout or mapped.

This is the one place that chooses a store by version (:func:`open_store`): the v5 store
(:mod:`rotorlab.io.matlab.v5`) and the v7.3 store (:mod:`rotorlab.io.matlab.v73`) each read
only their own version. The registry entry points of formats ``"mat"``, ``"mat-v5"`` and
``"mat-v73"`` are :func:`open_backend`, :func:`open_backend_v5` and :func:`open_backend_v73`.

Open with :func:`open_mat` (or through :func:`rotorlab.io.read_recording`, format ``"mat"``,
``"mat-v5"`` or ``"mat-v73"``). Opening reads only the header, the variable list and the small
variables (units, sample rate, probe metadata, keyphasor times); probe samples are read on
demand: windows of a v7.3 variable are HDF5 hyperslab reads, a v5 variable is loaded once on
first use and cached (scipy cannot read part of a v5 variable).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.io.backend import (
    NS_PER_S,
    ProbeInfo,
    RecordingBackend,
    RecordingMetadata,
    SampleRun,
    window_sorted,
)
from rotorlab.io.matlab.layout import MatLayout, MatMapping, resolve_layout, tacho_to_ns
from rotorlab.io.matlab.stores import MAT_V4, MAT_V5, MAT_V73, MatHeader, MatStore, read_mat_header


def check_monotonic(times_ns: np.ndarray, *, path: Path, key: str, unit: str) -> None:
    """Pulse times must increase strictly; error names the first offending index."""
    if times_ns.size < 2:
        return
    bad = np.flatnonzero(np.diff(times_ns) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        kind = "duplicate" if times_ns[i] == times_ns[i - 1] else "decreasing"
        scale = {"s": 1e-9, "ms": 1e-6, "us": 1e-3}.get(unit, 1.0)
        raise RecordingError(
            f"keyphasor times not strictly increasing ({kind}): element {i} is "
            f"{float(times_ns[i]) * scale:.9g} {unit} after element {i - 1} = "
            f"{float(times_ns[i - 1]) * scale:.9g} {unit} ({bad.size} such steps); expected strictly "
            "increasing once-per-revolution pulse times",
            path=path,
            key=key,
            offset=i,
            offset_unit="element",
        )


def open_store(
    path: str | Path, *, version: str | None = None, header: MatHeader | None = None
) -> MatStore:
    """Open a .mat file with the store matching its version.

    Parameters
    ----------
    path
        The .mat file.
    version
        Force ``"5"`` (scipy path, also v4) or ``"7.3"`` (h5py path); default: from the header.
        Forcing the v5 path on a v7.3 file is an error that says to use the v7.3 reader.
    header
        An already-read header (saves reading it again).
    """
    path = Path(path)
    header = header or read_mat_header(path)
    want = version or header.version
    if want in (MAT_V4, MAT_V5):
        if header.version == MAT_V73:
            raise RecordingError(
                f"this is a MATLAB 7.3 file (HDF5; header text {header.text!r}), which the "
                "v5 reader (scipy.io.loadmat) cannot read; expected a v4/v5/v7 MAT-file. "
                "Use the v7.3 reader: format='mat' (auto-detect) or format='mat-v73'",
                path=path,
                offset=0,
            )
        from rotorlab.io.matlab.v5 import V5Store

        return V5Store(path, header)
    if want == MAT_V73:
        if header.version != MAT_V73:
            raise RecordingError(
                f"this is a MATLAB v{header.version} file (header text {header.text!r}), not "
                "HDF5; expected a MATLAB 7.3 file. Use format='mat' (auto-detect) or 'mat-v5'",
                path=path,
                offset=0,
            )
        from rotorlab.io.matlab.v73 import V73Store

        return V73Store(path, header)
    raise ValueError(f"unknown .mat version {want!r}; expected '4', '5' or '7.3'")


class MatFileBackend(RecordingBackend):
    """One .mat file as a :class:`~rotorlab.io.recording.RecordingBackend`.

    Parameters
    ----------
    store
        The opened variable store (v5 or v7.3).
    layout
        Resolved probe layout (rotorlab's export layout or an explicit mapping).
    """

    format_name = "mat"

    def __init__(self, store: MatStore, layout: MatLayout) -> None:
        self.store = store
        self.layout = layout
        self.format_name = "mat-v73" if store.version == "7.3" else "mat-v5"
        path = store.path
        self._infos: dict[str, ProbeInfo] = {}
        self._segments: dict[str, list[SampleRun]] = {}
        self._warnings: list[str] = []
        lengths: dict[str, int] = {}
        for name, spec in layout.probes.items():
            n = store.vector_length(spec.variable)
            cls = store.info(spec.variable).mclass
            if cls not in ("double", "single") and not cls.startswith(("int", "uint")):
                raise RecordingError(
                    f"probe {name!r} variable is {store.info(spec.variable).describe()}; "
                    "expected a numeric (double) vector",
                    path=path,
                    key=spec.variable,
                )
            lengths[name] = n
            self._infos[name] = ProbeInfo(
                name=name,
                unit=spec.unit,
                direction_deg=spec.direction_deg,
                axial_position_m=spec.axial_position_m,
                sample_rate_hz=spec.sample_rate_hz,
                n_samples=n,
                t0_s=spec.t0_ns / NS_PER_S,
                sensor=spec.sensor,
                t0_ns=spec.t0_ns,
            )
            if spec.segment_starts:
                stops = list(spec.segment_starts[1:]) + [n]
                if any(b < a for a, b in zip(spec.segment_starts, stops, strict=True)):
                    raise RecordingError(
                        f"segment starts {list(spec.segment_starts)} are not increasing "
                        f"within 0..{n}; expected sorted segment start indices",
                        path=path,
                        key=f"probes.{name}.segment_start",
                    )
                self._segments[name] = [
                    SampleRun(a, b - a, t)
                    for a, b, t in zip(spec.segment_starts, stops, spec.segment_t0_ns, strict=True)
                ]
        if layout.source == "rotorlab" and len(set(lengths.values())) > 1:
            shared = [n for n, s in layout.probes.items() if not store.exists(f"probes.{n}.fs")]
            if len({lengths[n] for n in shared}) > 1:
                desc = ", ".join(f"{layout.probes[n].variable} has {lengths[n]}" for n in shared)
                first = shared[0]
                odd = next(n for n in shared if lengths[n] != lengths[first])
                raise RecordingError(
                    f"probe arrays sharing 'fs' and 't0' have different lengths ({desc} "
                    "samples); expected equal lengths (samples k of all probes are "
                    "simultaneous). Use probes.<name>.fs / t0_ns for probes on other clocks",
                    path=path,
                    key=layout.probes[odd].variable,
                    offset=min(lengths[first], lengths[odd]),
                    offset_unit="sample",
                )
        self._tacho: np.ndarray | None = None
        if layout.tacho is not None:
            raw = store.read_vector(layout.tacho.variable)
            ns = tacho_to_ns(raw, layout.tacho.unit) + layout.tacho.offset_ns
            check_monotonic(ns, path=path, key=layout.tacho.variable, unit=layout.tacho.unit)
            self._tacho = ns
        self._speed: ProbeInfo | None = None
        if layout.speed is not None:
            sp = layout.speed
            self._speed = ProbeInfo(
                name="speed",
                unit=sp.unit,
                direction_deg=float("nan"),
                axial_position_m=float("nan"),
                sample_rate_hz=sp.sample_rate_hz,
                n_samples=store.vector_length(sp.variable),
                t0_s=sp.t0_ns / NS_PER_S,
                t0_ns=sp.t0_ns,
            )
        if store.version == "5" or store.version == "4":
            self._warnings.append(
                f"{path.name}: MATLAB v{store.version} file - a probe's samples are loaded "
                "whole on first read (scipy cannot read part of a v5 variable)"
            )

    # -- RecordingBackend -------------------------------------------------------------------

    def probe_infos(self) -> dict[str, ProbeInfo]:
        return dict(self._infos)

    def read_samples(self, probe: str, start: int, stop: int) -> np.ndarray:
        spec = self.layout.probes[probe]
        return np.asarray(self.store.read_vector(spec.variable, start, stop), dtype=np.float64)

    def segments(self, probe: str) -> list[SampleRun] | None:
        return self._segments.get(probe)

    def tacho_times_ns(self, t_start_ns=None, t_stop_ns=None):
        if self._tacho is None:
            return None
        return window_sorted(self._tacho, t_start_ns, t_stop_ns)

    def speed_info(self) -> ProbeInfo | None:
        return self._speed

    def read_speed(self, start: int, stop: int) -> np.ndarray:
        if self.layout.speed is None:
            raise RecordingError("no speed channel", path=self.store.path, key="rpm")
        return np.asarray(
            self.store.read_vector(self.layout.speed.variable, start, stop), dtype=np.float64
        )

    def metadata(self) -> RecordingMetadata:
        meta = dict(self.layout.metadata)
        extra = dict(meta.pop("extra", {}) or {})
        extra["mat_version"] = self.store.version  # this file's, not an earlier source's
        extra["mat_layout"] = self.layout.source
        return RecordingMetadata.from_dict({**meta, "extra": extra})

    def warnings(self) -> list[str]:
        return list(self._warnings)

    @property
    def sources(self) -> list[Path]:
        return [self.store.path]

    def close(self) -> None:
        self.store.close()


def open_mat_backend(
    path: str | Path, *, version: str | None = None, mapping: Any = None
) -> MatFileBackend:
    """Open one .mat file as a backend.

    Parameters
    ----------
    path
        The .mat file (never modified).
    version
        ``None`` (detect from the header), ``"5"`` (force the scipy path) or ``"7.3"``.
    mapping
        ``None`` for rotorlab's export layout, else a :class:`MatMapping`, a dict or a TOML path.
    """
    mat_mapping = MatMapping.load(mapping)
    store = open_store(path, version=version)
    try:
        layout = resolve_layout(store, mat_mapping)
        return MatFileBackend(store, layout)
    except BaseException:
        store.close()
        raise


def open_mat(path: str | Path, *, version: str | None = None, mapping: Any = None):
    """Open one .mat file as a :class:`~rotorlab.io.recording.Recording`.

    Parameters
    ----------
    path
        The .mat file (never modified).
    version
        ``None`` (detect), ``"5"`` or ``"7.3"`` to force a reader.
    mapping
        Explicit variable mapping (see docs/matlab-files.md), or ``None``.

    Returns
    -------
    Recording
    """
    from rotorlab.io.recording import Recording

    backend = open_mat_backend(path, version=version, mapping=mapping)
    try:
        return Recording(backend)
    except BaseException:
        backend.close()
        raise


def open_backend(
    path: str | Path,
    *,
    mapping=None,
    recover: bool = False,
    version: str | None = None,
    **options,
):
    """Registry entry of format ``"mat"``: open any .mat file, version from the header.

    Parameters
    ----------
    path
        The .mat file (never modified).
    mapping
        Explicit variable mapping (TOML path, dict or MatMapping) or ``None`` for rotorlab's
        export layout.
    recover
        Accepted for registry compatibility; a damaged .mat file is always an error.
    version
        Force a reader: ``"5"`` (scipy; also reads v4) or ``"7.3"`` (h5py). Default: detect.
    **options
        Unknown options are an error.
    """
    if options:
        raise TypeError(f"unknown .mat reader options {sorted(options)}")
    return open_mat_backend(path, version=version, mapping=mapping)


def open_backend_v5(path: str | Path, *, mapping=None, recover: bool = False, **options):
    """Registry entry of format ``"mat-v5"``: force the scipy (v4/v5/v7) reader."""
    return open_backend(path, mapping=mapping, recover=recover, version="5", **options)


def open_backend_v73(path: str | Path, *, mapping=None, recover: bool = False, **options):
    """Registry entry of format ``"mat-v73"``: force the h5py (MATLAB 7.3) reader."""
    return open_backend(path, mapping=mapping, recover=recover, version="7.3", **options)
