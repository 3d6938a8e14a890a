"""Backends: what a recording file format implements, and the records they exchange.

A :class:`RecordingBackend` speaks the file's language: sample indices, the file's declared
unit, the file's clock in integer nanoseconds. :class:`~rotorlab.io.recording.Recording`
wraps one and converts to SI. The records here (:class:`ProbeInfo`, :class:`SampleRun`,
:class:`RecordingMetadata`) and :func:`window_sorted` are shared by every format;
:class:`ArrayBackend` holds arrays in memory.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "NS_PER_S",
    "ArrayBackend",
    "ProbeInfo",
    "RecordingBackend",
    "RecordingMetadata",
    "SampleRun",
    "first_at_or_after",
    "index_uniform",
    "intersect_spans",
    "s_to_ns",
    "window_sorted",
]

NS_PER_S = 1_000_000_000


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class ProbeInfo:
    """Static description of one channel (probe or speed channel).

    Attributes
    ----------
    name
        Probe name, e.g. ``"disk_y"``.
    unit
        Unit as declared in the file (``"m"``, ``"mm"``, ``"um"``; ``"rpm"`` for speed).
    direction_deg
        Probe direction in the y-z plane: 0 = +y, 90 = +z (NaN for a speed channel).
    axial_position_m
        Axial position along the shaft, metres (NaN if not declared).
    sample_rate_hz
        Uniform sample rate, or ``None`` for a timestamped channel.
    n_samples
        Total number of samples over all segments.
    t0_s
        Time of the first sample, seconds relative to :attr:`Recording.start_ns`
        (a backend may put the file-clock value here; :class:`Recording` rebases it).
    sensor
        Sensor description, if declared.
    t0_ns
        Time of the first sample, integer nanoseconds in the file's clock.
    """

    name: str
    unit: str
    direction_deg: float
    axial_position_m: float
    sample_rate_hz: float | None
    n_samples: int
    t0_s: float
    sensor: str | None = None
    t0_ns: int = 0

    @property
    def duration_s(self) -> float:
        """Span from first sample to one period after the last (uniform), seconds."""
        if self.sample_rate_hz:
            return self.n_samples / self.sample_rate_hz
        return float("nan")


@dataclass(frozen=True)
class SampleRun:
    """A run of uniformly spaced samples of one probe.

    Attributes
    ----------
    start
        Index of the run's first sample within the probe.
    n_samples
        Number of samples in the run.
    t0_ns
        Time of the run's first sample, integer nanoseconds, file clock.
    """

    start: int
    n_samples: int
    t0_ns: int

    @property
    def stop(self) -> int:
        """Index one past the run's last sample."""
        return self.start + self.n_samples


@dataclass
class RecordingMetadata:
    """Descriptive metadata of a recording (MCAP metadata record ``rotorlab.recording``).

    Attributes
    ----------
    rig
        Test rig name.
    rotor_model
        Identifier of the rotor model the rig corresponds to (e.g. ``"laval_aniso"``).
    rotation_sense
        ``"positive_x"`` or ``"negative_x"`` (see docs/conventions.md), or ``None``.
    gravity_direction_deg
        Gravity direction in the y-z plane (0 = +y, 90 = +z), or ``None``.
    dwell_setpoints_rpm
        Dwell set-points of a stepped test, rpm, or ``None``.
    notes
        Free text.
    extra
        Further string-keyed values (kept as given; JSON-serialisable).
    """

    rig: str | None = None
    rotor_model: str | None = None
    rotation_sense: str | None = None
    gravity_direction_deg: float | None = None
    dwell_setpoints_rpm: tuple[float, ...] | None = None
    notes: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-serialisable dictionary (``None`` values kept)."""
        d = dataclasses.asdict(self)
        if self.dwell_setpoints_rpm is not None:
            d["dwell_setpoints_rpm"] = [float(v) for v in self.dwell_setpoints_rpm]
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RecordingMetadata:
        """Inverse of :meth:`to_dict`; unknown keys go to :attr:`extra`."""
        names = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k: v for k, v in data.items() if k in names and k != "extra"}
        extra = dict(data.get("extra") or {})
        extra.update({k: v for k, v in data.items() if k not in names})
        if kwargs.get("dwell_setpoints_rpm") is not None:
            kwargs["dwell_setpoints_rpm"] = tuple(float(v) for v in kwargs["dwell_setpoints_rpm"])
        if kwargs.get("gravity_direction_deg") is not None:
            kwargs["gravity_direction_deg"] = float(kwargs["gravity_direction_deg"])
        return cls(**kwargs, extra=extra)


# ------------------------------------------------------------------------ backend


class RecordingBackend(abc.ABC):
    """Format-specific access to a recording; implemented once per file format.

    Backends work in the file's terms: sample indices, the file's declared unit,
    int64 nanoseconds of the file's clock. They must read only what a call needs
    (a window of one probe must not decode the whole file) where the format allows.
    """

    #: Registry name of the format, e.g. ``"mcap"``.
    format_name: str = "?"

    #: ``read_samples`` returns a new array the caller may modify (the unit conversion
    #: then scales it in place instead of allocating a second array).
    returns_new_arrays: bool = False

    @abc.abstractmethod
    def probe_infos(self) -> dict[str, ProbeInfo]:
        """Probe name -> :class:`ProbeInfo` (without reading samples where possible)."""

    @abc.abstractmethod
    def read_samples(self, probe: str, start: int, stop: int) -> np.ndarray:
        """Samples ``[start, stop)`` of ``probe`` in the file's unit, as float64."""

    def iter_samples(self, probe: str, start: int, stop: int, block: int) -> Iterator[np.ndarray]:
        """Yield consecutive arrays of ``block`` samples (last shorter) of ``[start, stop)``.

        Backends override this when sequential reading is cheaper than windows.
        """
        for a in range(start, stop, block):
            yield self.read_samples(probe, a, min(a + block, stop))

    def iter_samples_many(
        self, probes: Sequence[str], start: int, stop: int, block: int
    ) -> Iterator[dict[str, np.ndarray]]:
        """Like :meth:`iter_samples` for several probes of equal layout at once."""
        its = {p: self.iter_samples(p, start, stop, block) for p in probes}
        for a in range(start, stop, block):
            del a
            yield {p: next(it) for p, it in its.items()}

    def segments(self, probe: str) -> list[SampleRun] | None:
        """Uniform segments of ``probe``; ``None`` means one segment from ``t0_ns``."""
        return None

    def read_times_ns(self, probe: str, start: int, stop: int) -> np.ndarray:
        """int64 sample times (file clock) of a timestamped probe (``sample_rate_hz=None``)."""
        raise NotImplementedError(f"{type(self).__name__} has no timestamped channels")

    def tacho_times_ns(
        self, t_start_ns: int | None = None, t_stop_ns: int | None = None
    ) -> np.ndarray | None:
        """Keyphasor pulse times (int64 ns, file clock) in ``[t_start_ns, t_stop_ns)``, or ``None``."""
        return None

    def speed_info(self) -> ProbeInfo | None:
        """The speed channel (unit ``rpm`` or another speed unit), if any."""
        return None

    def read_speed(self, start: int, stop: int) -> np.ndarray:
        """Speed samples ``[start, stop)`` in the speed channel's unit."""
        raise NotImplementedError(f"{type(self).__name__} has no speed channel")

    def metadata(self) -> RecordingMetadata:
        """Descriptive metadata (empty if the file has none)."""
        return RecordingMetadata()

    def warnings(self) -> list[str]:
        """Problems found while opening (reported in the summary, not fatal)."""
        return []

    @property
    def sources(self) -> list[Path]:
        """File(s) the recording was read from."""
        return []

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release file handles."""


class ArrayBackend(RecordingBackend):
    """In-memory backend (see :meth:`Recording.from_arrays`)."""

    format_name = "memory"

    def __init__(
        self,
        probes: dict[str, tuple[ProbeInfo, np.ndarray]],
        *,
        tacho_ns: np.ndarray | None = None,
        speed: tuple[ProbeInfo, np.ndarray] | None = None,
        metadata: RecordingMetadata | None = None,
        segments: dict[str, list[SampleRun]] | None = None,
    ) -> None:
        self._probes = probes
        self._tacho = None if tacho_ns is None else np.asarray(tacho_ns, dtype=np.int64)
        self._speed = speed
        self._meta = metadata or RecordingMetadata()
        self._segments = segments or {}

    @classmethod
    def from_arrays(
        cls,
        probes: Mapping[str, tuple | Mapping[str, Any]],
        *,
        tacho_times_s: np.ndarray | Sequence[float] | None = None,
        speed_rpm: tuple[np.ndarray, float] | None = None,
        metadata: RecordingMetadata | Mapping[str, Any] | None = None,
        t0_s: float = 0.0,
        unit: str = "m",
    ) -> ArrayBackend:
        """The backend of :meth:`rotorlab.io.Recording.from_arrays` (same parameters)."""
        table: dict[str, tuple[ProbeInfo, np.ndarray]] = {}
        for name, spec in probes.items():
            if isinstance(spec, Mapping):
                d = dict(spec)
                samples = d.pop("samples")
                fs = d.pop("sample_rate_hz")
                direction = d.pop("direction_deg", float("nan"))
                axial = d.pop("axial_position_m", float("nan"))
                u = d.pop("unit", unit)
                sensor = d.pop("sensor", None)
                p_t0 = d.pop("t0_s", t0_s)
                if d:
                    raise TypeError(f"probe {name!r}: unknown keys {sorted(d)}")
            else:
                samples, fs, direction, axial = spec
                u, sensor, p_t0 = unit, None, t0_s
            arr = np.ascontiguousarray(samples, dtype=np.float64).reshape(-1)
            t0_ns = s_to_ns(p_t0)
            info = ProbeInfo(
                name=name,
                unit=u,
                direction_deg=float(direction),
                axial_position_m=float(axial),
                sample_rate_hz=float(fs),
                n_samples=int(arr.size),
                t0_s=p_t0,
                sensor=sensor,
                t0_ns=t0_ns,
            )
            table[name] = (info, arr)
        tacho = None
        if tacho_times_s is not None:
            tacho = np.round(np.asarray(tacho_times_s, dtype=np.float64) * NS_PER_S).astype(
                np.int64
            )
        speed = None
        if speed_rpm is not None:
            vals, fs = speed_rpm
            vals = np.ascontiguousarray(vals, dtype=np.float64).reshape(-1)
            speed = (
                ProbeInfo(
                    "speed",
                    "rpm",
                    float("nan"),
                    float("nan"),
                    float(fs),
                    vals.size,
                    t0_s,
                    None,
                    s_to_ns(t0_s),
                ),
                vals,
            )
        if metadata is not None and not isinstance(metadata, RecordingMetadata):
            metadata = RecordingMetadata.from_dict(metadata)
        return cls(table, tacho_ns=tacho, speed=speed, metadata=metadata)

    def probe_infos(self) -> dict[str, ProbeInfo]:
        return {name: info for name, (info, _) in self._probes.items()}

    def read_samples(self, probe: str, start: int, stop: int) -> np.ndarray:
        return np.asarray(self._probes[probe][1][start:stop], dtype=np.float64)

    def segments(self, probe: str) -> list[SampleRun] | None:
        return self._segments.get(probe)

    def tacho_times_ns(self, t_start_ns=None, t_stop_ns=None):
        if self._tacho is None:
            return None
        return window_sorted(self._tacho, t_start_ns, t_stop_ns)

    def speed_info(self) -> ProbeInfo | None:
        return None if self._speed is None else self._speed[0]

    def read_speed(self, start: int, stop: int) -> np.ndarray:
        if self._speed is None:
            raise NotImplementedError("no speed channel")
        return np.asarray(self._speed[1][start:stop], dtype=np.float64)

    def metadata(self) -> RecordingMetadata:
        return self._meta


def window_sorted(
    times_ns: np.ndarray, t_start_ns: int | None, t_stop_ns: int | None
) -> np.ndarray:
    """The slice of sorted int64 ns times in [t_start_ns, t_stop_ns) (None: open end)."""
    a = 0 if t_start_ns is None else int(np.searchsorted(times_ns, t_start_ns, side="left"))
    b = times_ns.size if t_stop_ns is None else int(np.searchsorted(times_ns, t_stop_ns, "left"))
    return times_ns[a:b]


# ---------------------------------------------------------------------- recording


def s_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds (rounded)."""
    return int(round(float(t_s) * NS_PER_S))


def index_uniform(dt_s: float, fs: float, n: int) -> int:
    """First index k with k/fs >= dt_s (within 1e-6 sample), clipped to [0, n]."""
    k = math.ceil(dt_s * fs - 1e-6)
    return int(min(max(k, 0), n))


def intersect_spans(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection of two sorted lists of disjoint ``[start, stop)`` spans."""
    out = []
    i = j = 0
    while i < len(a) and j < len(b):
        lo, hi = max(a[i, 0], b[j, 0]), min(a[i, 1], b[j, 1])
        if hi > lo:
            out.append((lo, hi))
        if a[i, 1] < b[j, 1]:
            i += 1
        else:
            j += 1
    return np.asarray(out, dtype=float).reshape(-1, 2)


def first_at_or_after(segs: list[SampleRun], fs: float, t_ns: int, n: int) -> int:
    """First sample index whose time is >= t_ns over uniform segments."""
    for s in segs:
        end_ns = s.t0_ns + s.n_samples * NS_PER_S / fs
        if t_ns < end_ns - 1e-6 * NS_PER_S / fs:
            k = math.ceil((t_ns - s.t0_ns) * fs / NS_PER_S - 1e-6)
            return s.start + int(min(max(k, 0), s.n_samples))
    return n
