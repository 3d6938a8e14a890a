"""A folder of one-file-per-dwell .mat files as one stepped recording (format ``"mat-folder"``).

Rigs like the thesis' one (§4.3) save one MATLAB file per dwell speed. Each file becomes one
*segment* of every probe: samples are concatenated in file order with explicit segment
boundaries (:class:`~rotorlab.io.recording.SampleRun`), never joined by invented samples.

- Speed set-point of each file: from the file name by a user regex with a named group ``rpm``
  (``pattern=r"run_(?P<rpm>\\d+)rpm\\.mat"``), from a variable (``speed_variable="rpm_set"``:
  a scalar, or a vector whose median is taken), or, for files in rotorlab's export layout,
  from ``meta.dwell_setpoints_rpm``.
- Order: ``"time"`` (by each file's start time ``t0``/``t0_ns``; the default when every file
  has a distinct one), ``"speed"`` (ascending set-point; the default otherwise) or ``"name"``.
  Files with start times can only be laid out in time order.
- Time: files that carry absolute start times keep them (the pauses between dwells are
  gaps between segments); files without any start time are placed end to end and a warning
  says so (the real pauses are unknown).
- Every entry of the folder must be a .mat file; anything else is an error naming it, unless
  it matches an ``ignore`` glob, in which case it is skipped and listed in the warnings.

Each file is read as by the single-file reader (rotorlab's layout or the same explicit
mapping for every file); all files must have the same probes, units and sample rates.
Keyphasor pulses of all files are concatenated; per-file speed channels are joined when they
continue each other in time (as :func:`rotorlab.io.matlab.writer.write_mat_folder` writes them).
"""

from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import MappingError, RecordingError
from rotorlab.io.backend import (
    NS_PER_S,
    ProbeInfo,
    RecordingBackend,
    RecordingMetadata,
    SampleRun,
    window_sorted,
)
from rotorlab.io.mapping import read_mapping
from rotorlab.io.matlab.backend import MatFileBackend, check_monotonic, open_store
from rotorlab.io.matlab.layout import MatMapping, resolve_layout

_ORDERS = ("speed", "time", "name")


@dataclass(frozen=True)
class DwellFile:
    """One file of the folder, as placed in the stepped recording."""

    path: Path
    setpoint_rpm: float
    speed_source: str
    #: Shift (ns) added to the file's own times to place it in the recording.
    shift_ns: int
    #: Start index of the file's samples within each probe.
    start: dict[str, int]


def _folder_options(mapping: Any, options: dict[str, Any]) -> dict[str, Any]:
    """Options from the mapping's ``[folder]`` table, overridden by keyword options."""
    merged: dict[str, Any] = {}
    src = None if isinstance(mapping, MatMapping) else read_mapping(mapping)
    if src is not None:
        merged.update(src.section("mat").get("folder") or src.data.get("folder") or {})
    merged.update({k: v for k, v in options.items() if v is not None})
    unknown = set(merged) - {"pattern", "speed_variable", "order", "ignore"}
    if unknown:
        raise MappingError(
            f"unknown folder options {sorted(unknown)}; expected pattern, speed_variable, "
            "order, ignore",
            key="folder",
        )
    return merged


def _strip_folder(mapping: Any, *, where: str) -> MatMapping | None:
    """The per-file variable mapping (``None``: rotorlab's layout), without ``[folder]``."""
    if mapping is None or isinstance(mapping, MatMapping):
        return mapping
    src = read_mapping(mapping, where=where)
    inner = src.section("mat")
    inner.pop("folder", None)
    return MatMapping.from_dict(inner, where=src.where) if inner.get("probes") else None


def _list_files(folder: Path, ignore: list[str]) -> tuple[list[Path], list[str]]:
    files: list[Path] = []
    skipped: list[str] = []
    for entry in sorted(folder.iterdir()):
        if any(fnmatch.fnmatch(entry.name, pat) for pat in ignore):
            skipped.append(entry.name)
            continue
        if entry.is_dir() or entry.suffix.lower() != ".mat":
            what = "a folder" if entry.is_dir() else f"a {entry.suffix or 'suffix-less'} file"
            raise RecordingError(
                f"{entry.name!r} in the dwell folder is {what}; expected only .mat files "
                "(one per dwell). Remove it or pass ignore=['<glob>'] (folder.ignore in the "
                "mapping) to skip it",
                path=entry,
                key=entry.name,
            )
        files.append(entry)
    if not files:
        raise RecordingError(
            "no .mat files in the folder; expected one .mat file per dwell speed",
            path=folder,
        )
    return files, skipped


def _setpoint(
    path: Path, backend: MatFileBackend, pattern: re.Pattern | None, speed_variable: str | None
) -> tuple[float, str]:
    if pattern is not None:
        m = pattern.fullmatch(path.name)
        if m is None:
            raise RecordingError(
                f"file name does not match the speed pattern '{pattern.pattern}'; expected "
                "every .mat file name in the folder to match it (named group 'rpm')",
                path=path,
                key=path.name,
            )
        try:
            return float(m.group("rpm")), f"file name ({pattern.pattern})"
        except (IndexError, ValueError) as exc:
            raise MappingError(
                f"pattern {pattern.pattern!r} matched but group 'rpm' is missing or not a "
                f"number ({exc}); expected a named group (?P<rpm>...) capturing the speed",
                path=path,
                key="folder.pattern",
            ) from exc
    store = backend.store
    if speed_variable is not None:
        info = store.require(speed_variable, expected="the dwell speed (rpm) as a scalar or vector")
        values = store.read_array(speed_variable).reshape(-1)
        if values.size == 0 or not np.all(np.isfinite(values)):
            raise RecordingError(
                f"speed variable is {info.describe()} with no finite value; expected the "
                "dwell speed in rpm",
                path=path,
                key=speed_variable,
            )
        return float(np.median(values)), f"variable {speed_variable}"
    dwell = backend.metadata().dwell_setpoints_rpm
    if dwell is not None and len(dwell) == 1:
        return float(dwell[0]), "variable meta.dwell_setpoints_rpm"
    raise RecordingError(
        "cannot tell this file's dwell speed; expected pattern= (regex on the file name with "
        "group 'rpm'), speed_variable= (a variable in rpm), or a single "
        "meta.dwell_setpoints_rpm value in the file",
        path=path,
        key="meta.dwell_setpoints_rpm",
    )


class MatFolderBackend(RecordingBackend):
    """A folder of dwell .mat files as one stepped recording (see module docstring)."""

    format_name = "mat-folder"

    def __init__(
        self,
        folder: str | Path,
        *,
        mapping: Any = None,
        pattern: str | None = None,
        speed_variable: str | None = None,
        order: str | None = None,
        ignore: str | list[str] | None = None,
        version: str | None = None,
    ) -> None:
        self.folder = Path(folder)
        opts = _folder_options(
            mapping,
            {
                "pattern": pattern,
                "speed_variable": speed_variable,
                "order": order,
                "ignore": ignore,
            },
        )
        order = opts.get("order")
        if order is not None and order not in _ORDERS:
            raise MappingError(
                f"unknown order {order!r}; expected one of {_ORDERS}", path=self.folder, key="order"
            )
        ignore_list = opts.get("ignore") or []
        ignore_list = [ignore_list] if isinstance(ignore_list, str) else list(ignore_list)
        regex = None
        if opts.get("pattern"):
            try:
                regex = re.compile(opts["pattern"])
            except re.error as exc:
                raise MappingError(
                    f"speed pattern {opts['pattern']!r} is not a valid regex ({exc})",
                    path=self.folder,
                    key="folder.pattern",
                ) from exc
        file_mapping = _strip_folder(mapping, where=str(self.folder))
        files, skipped = _list_files(self.folder, ignore_list)
        self._warnings = [f"skipped {name!r} (matches ignore pattern)" for name in skipped]
        self._files: list[MatFileBackend] = []
        try:
            entries = []
            for path in files:
                store = open_store(path, version=version)
                self._files.append(MatFileBackend(store, resolve_layout(store, file_mapping)))
                rpm, source = _setpoint(path, self._files[-1], regex, opts.get("speed_variable"))
                entries.append((rpm, source, self._files[-1]))
            self._build(entries, order)
            for b in self._files:  # layouts are resolved: free what opening loaded
                b.store.drop_cache()
        except BaseException:
            self.close()
            raise

    # -- assembly ---------------------------------------------------------------------------

    def _build(self, entries: list[tuple[float, str, MatFileBackend]], order: str) -> None:
        ref = entries[0][2]
        ref_infos = ref.probe_infos()
        for _, _, b in entries[1:]:
            infos = b.probe_infos()
            if set(infos) != set(ref_infos):
                raise RecordingError(
                    f"probes {sorted(infos)} differ from {sorted(ref_infos)} in "
                    f"{ref.store.path.name}; expected the same probes in every dwell file",
                    path=b.store.path,
                    key=sorted(set(infos) ^ set(ref_infos))[0],
                )
            for name, info in infos.items():
                r = ref_infos[name]
                if (info.unit, info.sample_rate_hz) != (r.unit, r.sample_rate_hz):
                    raise RecordingError(
                        f"probe {name!r} is {info.unit} at {info.sample_rate_hz} Hz here but "
                        f"{r.unit} at {r.sample_rate_hz} Hz in {ref.store.path.name}; expected "
                        "one unit and sample rate per probe across the folder (no resampling)",
                        path=b.store.path,
                        key=name,
                    )
        first_probe = next(iter(ref_infos))
        starts_ns = [b.probe_infos()[first_probe].t0_ns for _, _, b in entries]
        absolute = len(set(starts_ns)) == len(entries)
        if order == "time" and not absolute:
            same = sorted(
                b.store.path.name
                for (_, _, b), t in zip(entries, starts_ns, strict=True)
                if starts_ns.count(t) > 1
            )
            raise RecordingError(
                "order='time' needs a distinct start time (t0 or t0_ns) in every file; "
                f"files {same} share the start time {starts_ns[0]} ns",
                path=self.folder,
                key="t0_ns",
            )
        if order is None:
            order = "time" if absolute and len(entries) > 1 else "speed"
        if order == "speed":
            entries.sort(key=lambda e: (e[0], e[2].store.path.name))
        elif order == "time":
            entries.sort(key=lambda e: e[2].probe_infos()[first_probe].t0_ns)
        if absolute and order != "time":
            t = [e[2].probe_infos()[first_probe].t0_ns for e in entries]
            k = next((i for i in range(1, len(t)) if t[i] < t[i - 1]), None)
            if k is not None:
                raise RecordingError(
                    f"order={order!r} puts {entries[k][2].store.path.name} (t0 {t[k]} ns) after "
                    f"{entries[k - 1][2].store.path.name} (t0 {t[k - 1]} ns), but the files carry "
                    "start times and a recording's time runs forward; expected order='time' "
                    "(the default for files with distinct start times)",
                    path=entries[k][2].store.path,
                    key="t0_ns",
                )
        if not absolute:
            self._warnings.append(
                "dwell files carry no distinct start times (t0/t0_ns): dwells placed end to "
                "end in the chosen order; the real pauses between them are unknown"
            )
        self._dwells: list[DwellFile] = []
        self._order = order
        cursor = {name: 0 for name in ref_infos}
        end_ns = None
        tacho_parts: list[np.ndarray] = []
        self._segments: dict[str, list[SampleRun]] = {name: [] for name in ref_infos}
        for rpm, source, b in entries:
            infos = b.probe_infos()
            first_t0 = min(i.t0_ns for i in infos.values())
            shift = 0 if absolute or end_ns is None else end_ns - first_t0
            if absolute and end_ns is not None and first_t0 < end_ns:
                raise RecordingError(
                    f"dwell starts at {first_t0} ns, before the previous file ends at {end_ns} "
                    "ns; expected non-overlapping dwell files in the chosen order",
                    path=b.store.path,
                    key="t0_ns",
                )
            starts = {}
            for name, info in infos.items():
                starts[name] = cursor[name]
                self._segments[name].append(
                    SampleRun(cursor[name], info.n_samples, info.t0_ns + shift)
                )
                cursor[name] += info.n_samples
            file_end = max(
                i.t0_ns + shift + round(i.n_samples * NS_PER_S / i.sample_rate_hz)
                for i in infos.values()
            )
            end_ns = file_end if end_ns is None else max(end_ns, file_end)
            tacho = b.tacho_times_ns()
            if tacho is not None:
                tacho_parts.append(tacho + shift)
            self._dwells.append(DwellFile(b.store.path, rpm, source, shift, starts))
        self._backends = [b for _, _, b in entries]
        self._tacho = None
        if tacho_parts:
            if len(tacho_parts) != len(entries):
                self._warnings.append(
                    f"keyphasor times in {len(tacho_parts)} of {len(entries)} dwell files only"
                )
            self._tacho = np.concatenate(tacho_parts)
            check_monotonic(
                self._tacho, path=self.folder, key="tacho_times (across files)", unit="ns"
            )
        self._speed, self._speed_starts = self._join_speed()
        self._infos = {
            name: ProbeInfo(
                name=name,
                unit=r.unit,
                direction_deg=r.direction_deg,
                axial_position_m=r.axial_position_m,
                sample_rate_hz=r.sample_rate_hz,
                n_samples=cursor[name],
                t0_s=self._segments[name][0].t0_ns / NS_PER_S,
                sensor=r.sensor,
                t0_ns=self._segments[name][0].t0_ns,
            )
            for name, r in ref_infos.items()
        }
        self._active: int | None = None

    def _join_speed(self) -> tuple[ProbeInfo | None, list[int]]:
        """One speed channel if every file has one and they follow each other without gaps."""
        infos = [b.speed_info() for b in self._backends]
        if all(i is None for i in infos):
            return None, []
        why = None
        if any(i is None for i in infos):
            why = "only some dwell files have one"
        elif len({(i.unit, i.sample_rate_hz) for i in infos}) > 1:
            why = "units or sample rates differ between files"
        else:
            fs = infos[0].sample_rate_hz
            for k in range(1, len(infos)):
                prev = infos[k - 1].t0_ns + self._dwells[k - 1].shift_ns
                end = prev + infos[k - 1].n_samples * NS_PER_S / fs
                start = infos[k].t0_ns + self._dwells[k].shift_ns
                if abs(start - end) > 0.01 * NS_PER_S / fs:
                    why = f"{self._dwells[k].path.name} does not continue the previous one"
                    break
        if why is not None:
            self._warnings.append(
                f"per-file speed channels not joined ({why}; a speed channel cannot carry gaps); "
                "the dwell set-points are in the metadata"
            )
            return None, []
        starts = [0]
        for i in infos:
            starts.append(starts[-1] + i.n_samples)
        first = infos[0]
        t0 = first.t0_ns + self._dwells[0].shift_ns
        joined = ProbeInfo(
            name=first.name,
            unit=first.unit,
            direction_deg=first.direction_deg,
            axial_position_m=first.axial_position_m,
            sample_rate_hz=first.sample_rate_hz,
            n_samples=starts[-1],
            t0_s=t0 / NS_PER_S,
            sensor=first.sensor,
            t0_ns=t0,
        )
        return joined, starts

    # -- RecordingBackend -------------------------------------------------------------------

    def speed_info(self) -> ProbeInfo | None:
        return self._speed

    def read_speed(self, start: int, stop: int) -> np.ndarray:
        if self._speed is None:
            raise RecordingError("no joined speed channel", path=self.folder, key="rpm")
        parts = []
        for k, b in enumerate(self._backends):
            lo, hi = max(start, self._speed_starts[k]), min(stop, self._speed_starts[k + 1])
            if lo < hi:
                off = self._speed_starts[k]
                parts.append(b.read_speed(lo - off, hi - off))
        return np.concatenate(parts) if parts else np.zeros(0)

    def probe_infos(self) -> dict[str, ProbeInfo]:
        return dict(self._infos)

    def segments(self, probe: str) -> list[SampleRun] | None:
        return list(self._segments[probe])

    def read_samples(self, probe: str, start: int, stop: int) -> np.ndarray:
        parts = []
        for k, seg in enumerate(self._segments[probe]):
            lo, hi = max(start, seg.start), min(stop, seg.stop)
            if lo >= hi:
                continue
            if self._active is not None and self._active != k:
                self._backends[self._active].store.drop_cache()  # bounded memory for v5 files
            self._active = k
            parts.append(self._backends[k].read_samples(probe, lo - seg.start, hi - seg.start))
        if not parts:
            return np.zeros(0)
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def tacho_times_ns(self, t_start_ns=None, t_stop_ns=None):
        if self._tacho is None:
            return None
        return window_sorted(self._tacho, t_start_ns, t_stop_ns)

    def metadata(self) -> RecordingMetadata:
        base = self._backends[0].metadata().to_dict()
        extra = dict(base.get("extra") or {})
        extra["segments"] = self.segment_table()
        extra["dwell_order"] = self._order
        base["extra"] = extra
        base["dwell_setpoints_rpm"] = [d.setpoint_rpm for d in self._dwells]
        return RecordingMetadata.from_dict(base)

    def segment_table(self) -> list[dict[str, Any]]:
        """One row per dwell file: file, set-point, where it came from, sample range, start."""
        first = next(iter(self._segments))
        rows = []
        for k, d in enumerate(self._dwells):
            seg = self._segments[first][k]
            rows.append(
                {
                    "file": d.path.name,
                    "setpoint_rpm": d.setpoint_rpm,
                    "speed_source": d.speed_source,
                    "start_sample": seg.start,
                    "n_samples": seg.n_samples,
                    "t0_ns": seg.t0_ns,
                }
            )
        return rows

    def warnings(self) -> list[str]:
        out = list(self._warnings)
        for b in self._backends:
            out.extend(w for w in b.warnings() if w not in out and "v5 file" not in w)
        if any(b.store.version in ("4", "5") for b in self._backends):
            out.append(
                "v5 dwell files: a file's probe samples are loaded whole on first read "
                "(one file at a time)"
            )
        return out

    @property
    def sources(self) -> list[Path]:
        return [d.path for d in self._dwells] if hasattr(self, "_dwells") else [self.folder]

    def close(self) -> None:
        for b in getattr(self, "_files", []):
            b.close()


def open_backend(
    path: str | Path,
    *,
    mapping: Any = None,
    recover: bool = False,
    pattern: str | None = None,
    speed_variable: str | None = None,
    order: str | None = None,
    ignore: str | list[str] | None = None,
    version: str | None = None,
) -> MatFolderBackend:
    """Registry entry of format ``"mat-folder"``.

    Parameters
    ----------
    path
        The folder (files are never modified).
    mapping
        Variable mapping applied to every file (TOML path or dict; its ``[folder]`` table may
        give ``pattern``, ``speed_variable``, ``order``, ``ignore``), or ``None`` for rotorlab's
        export layout.
    recover
        Accepted for registry compatibility; damaged files are errors.
    pattern
        Regex matched against each whole file name; group ``rpm`` is the dwell speed.
    speed_variable
        Variable holding the dwell speed in rpm (scalar, or vector: median).
    order
        ``"time"``, ``"speed"`` or ``"name"``; default ``"time"`` when every file has a
        distinct start time, else ``"speed"``.
    ignore
        Glob(s) of folder entries to skip (reported in the warnings).
    version
        Force ``"5"`` or ``"7.3"`` for every file.
    """
    return MatFolderBackend(
        path,
        mapping=mapping,
        pattern=pattern,
        speed_variable=speed_variable,
        order=order,
        ignore=ignore,
        version=version,
    )
