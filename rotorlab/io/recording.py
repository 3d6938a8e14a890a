"""The :class:`Recording`: one measured run, whatever file format it came from.

A :class:`Recording` wraps a format-specific :class:`RecordingBackend`. Backends
speak the file's language (sample indices, the file's declared unit, the file's
clock in integer nanoseconds); the Recording speaks SI (metres, rad/s, seconds).

Time
----
All times in seconds are **relative to** :attr:`Recording.start_ns`, the earliest
time stamp of any probe, keyphasor pulse or speed sample in the file's own clock
(often Unix epoch nanoseconds). Internally, times are kept as int64 nanoseconds so
an hour-long recording loses no precision.

Sample runs
-----------
A probe's samples are uniformly spaced within a :class:`~rotorlab.io.backend.SampleRun`
(:meth:`Recording.segments` lists them). A recording made of several dwells stored
separately (e.g. one MATLAB file per dwell, or an MCAP file with gaps between sample
blocks) has several runs per probe; samples are
never fabricated across a gap. :meth:`Recording.iter_blocks` never yields a block
that straddles a segment boundary.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.io.backend import (
    NS_PER_S,
    ArrayBackend,
    ProbeInfo,
    RecordingBackend,
    RecordingMetadata,
    SampleRun,
    first_at_or_after,
    index_uniform,
    intersect_spans,
    s_to_ns,
    window_sorted,
)
from rotorlab.units import LENGTH_UNITS, SPEED_UNITS

__all__ = ["Block", "Recording", "Signal"]


@dataclass
class Signal:
    """Samples of one channel over a time window, in SI units.

    Attributes
    ----------
    name
        Channel name.
    t0_s
        Time of the first sample, seconds relative to the recording start.
    sample_rate_hz
        Nominal uniform sample rate (``None`` for a timestamped channel).
    samples
        float64 samples in :attr:`unit`.
    unit
        ``"m"`` for probes, ``"rad/s"`` for speed.
    times_s
        Explicit sample times (seconds, relative) when the window is not uniformly
        spaced (timestamped channel, or a window spanning a segment gap); else ``None``.
    breaks
        Sample offsets within :attr:`samples` where a new segment starts (gaps).
    """

    name: str
    t0_s: float
    sample_rate_hz: float | None
    samples: np.ndarray
    unit: str = "m"
    times_s: np.ndarray | None = None
    breaks: tuple[int, ...] = ()

    def times(self) -> np.ndarray:
        """Sample times in seconds relative to the recording start."""
        if self.times_s is not None:
            return self.times_s
        return self.t0_s + np.arange(self.samples.size) / float(self.sample_rate_hz)

    def __len__(self) -> int:
        return int(self.samples.size)


@dataclass
class Block:
    """One block of :meth:`Recording.iter_blocks`: aligned samples of several probes.

    Attributes
    ----------
    t0_s
        Time of the block's first sample, seconds relative to the recording start.
    sample_rate_hz
        Common sample rate of the probes (``None`` if timestamped).
    samples
        Probe name -> float64 samples in metres (all the same length).
    times_s
        Explicit times for timestamped probes, else ``None``.
    segment
        Index of the segment the block belongs to.
    start
        Sample index (within the probe) of the block's first sample.
    """

    t0_s: float
    sample_rate_hz: float | None
    samples: dict[str, np.ndarray]
    times_s: np.ndarray | None = None
    segment: int = 0
    start: int = 0

    @property
    def n_samples(self) -> int:
        """Number of samples per probe in this block."""
        return int(next(iter(self.samples.values())).size) if self.samples else 0

    def times(self) -> np.ndarray:
        """Sample times in seconds relative to the recording start."""
        if self.times_s is not None:
            return self.times_s
        return self.t0_s + np.arange(self.n_samples) / float(self.sample_rate_hz)


class Recording:
    """One measured run: probes, speed reference and metadata, in SI units.

    Open one with :func:`rotorlab.io.read_recording` or build one in memory with
    :meth:`from_arrays`. Use as a context manager to close the file.

    Examples
    --------
    >>> import numpy as np
    >>> rec = Recording.from_arrays(probes={"disk_y": (np.zeros(100), 1000.0, 0.0, 0.2)})
    >>> rec.read("disk_y", t_start=0.01, t_stop=0.02).samples.size
    10
    """

    def __init__(self, backend: RecordingBackend) -> None:
        self.backend = backend
        src = backend.sources
        self._where = str(src[0]) if src else "<memory>"
        raw = backend.probe_infos()
        self._factor: dict[str, float] = {}
        for name, info in raw.items():
            self._factor[name] = self._check_length_unit(name, info.unit)
        speed = backend.speed_info()
        self._speed_factor = None
        if speed is not None:
            self._speed_factor = self._check_speed_unit(speed.name, speed.unit)
        starts = [i.t0_ns for i in raw.values() if i.n_samples > 0]
        if speed is not None and speed.n_samples > 0:
            starts.append(speed.t0_ns)
        tacho = backend.tacho_times_ns()
        self._tacho_ns = None if tacho is None else np.asarray(tacho, dtype=np.int64)
        if self._tacho_ns is not None and self._tacho_ns.size:
            starts.append(int(self._tacho_ns[0]))
        #: Earliest time stamp in the file (int ns, file clock); relative times start here.
        self.start_ns: int = int(min(starts)) if starts else 0
        self._probes = {
            n: dataclasses.replace(i, t0_s=(i.t0_ns - self.start_ns) / NS_PER_S)
            for n, i in raw.items()
        }
        self._speed_info = (
            None
            if speed is None
            else dataclasses.replace(speed, t0_s=(speed.t0_ns - self.start_ns) / NS_PER_S)
        )
        self._segments: dict[str, list[SampleRun]] = {}

    # -- construction ------------------------------------------------------------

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
    ) -> Recording:
        """Build an in-memory recording.

        Parameters
        ----------
        probes
            ``{name: (samples, sample_rate_hz, direction_deg, axial_position_m)}``, or
            ``{name: {"samples": ..., "sample_rate_hz": ..., "direction_deg": ...,
            "axial_position_m": ..., "unit": "m", "sensor": None, "t0_s": 0.0}}``.
            Samples are in ``unit`` (metres by default).
        tacho_times_s
            Keyphasor pulse times, seconds (same clock as ``t0_s``).
        speed_rpm
            ``(samples_rpm, sample_rate_hz)`` of a speed channel starting at ``t0_s``.
        metadata
            :class:`RecordingMetadata` or its dict form.
        t0_s
            Default time of the first sample of each probe, seconds.
        unit
            Default declared unit of the samples.
        """
        return cls(
            ArrayBackend.from_arrays(
                probes,
                tacho_times_s=tacho_times_s,
                speed_rpm=speed_rpm,
                metadata=metadata,
                t0_s=t0_s,
                unit=unit,
            )
        )

    # -- properties ---------------------------------------------------------------

    @property
    def probes(self) -> dict[str, ProbeInfo]:
        """Probe name -> :class:`ProbeInfo` (``t0_s`` relative to :attr:`start_ns`)."""
        return dict(self._probes)

    @property
    def metadata(self) -> RecordingMetadata:
        """Descriptive metadata."""
        return self.backend.metadata()

    @property
    def sources(self) -> list[Path]:
        """File(s) the recording was read from (empty for in-memory recordings)."""
        return self.backend.sources

    @property
    def format_name(self) -> str:
        """Registry name of the backend's format."""
        return self.backend.format_name

    @property
    def has_tacho(self) -> bool:
        """True if the recording has keyphasor pulses."""
        return self._tacho_ns is not None and self._tacho_ns.size > 0

    @property
    def has_speed(self) -> bool:
        """True if the recording has a speed channel."""
        return self._speed_info is not None and self._speed_info.n_samples > 0

    @property
    def speed_info(self) -> ProbeInfo | None:
        """The speed channel's :class:`ProbeInfo` (file unit), if any."""
        return self._speed_info

    @property
    def duration_s(self) -> float:
        """From :attr:`start_ns` to the end of the last probe sample (or last pulse), s."""
        end = 0.0
        for name, info in self._probes.items():
            if info.n_samples == 0:
                continue
            seg = self.segments(name)[-1]
            if info.sample_rate_hz:
                t_end = (seg.t0_ns - self.start_ns) / NS_PER_S + seg.n_samples / info.sample_rate_hz
            else:
                last = self.backend.read_times_ns(name, info.n_samples - 1, info.n_samples)
                t_end = (int(last[0]) - self.start_ns) / NS_PER_S
            end = max(end, t_end)
        if self.has_tacho:
            end = max(end, (int(self._tacho_ns[-1]) - self.start_ns) / NS_PER_S)
        return end

    def segments(self, probe: str) -> list[SampleRun]:
        """Uniform segments of ``probe`` (one for a gap-free probe)."""
        self._check_probe(probe)
        if probe not in self._segments:
            segs = self.backend.segments(probe)
            info = self._probes[probe]
            if segs is None:
                segs = [SampleRun(0, info.n_samples, info.t0_ns)]
            self._segments[probe] = list(segs)
        return self._segments[probe]

    def sample_spans(self, probes: Sequence[str] | None = None) -> np.ndarray:
        """Time spans ``(S, 2)`` [s] where every one of ``probes`` (default: all) has samples.

        A uniform segment covers ``[t_first, t_first + n / fs)``; segments that follow each
        other within half a sample period (e.g. one file per dwell, end to end) are one
        span. Timestamped probes cover their first to last sample. The result is the
        intersection over the probes, sorted; the complement is the recording's pauses
        (no probe sample), where nothing may be inferred from the samples.
        """
        names = list(self._probes) if probes is None else list(probes)
        spans: np.ndarray | None = None
        for name in names:
            self._check_probe(name)
            info = self._probes[name]
            if info.n_samples == 0:
                return np.empty((0, 2))
            fs = info.sample_rate_hz
            if not fs:
                t = self.backend.read_times_ns(name, 0, info.n_samples)
                own = np.array([[t[0], t[-1]]], dtype=float)
                own = (own - self.start_ns) / NS_PER_S
            else:
                rows: list[list[float]] = []
                for seg in self.segments(name):
                    if seg.n_samples == 0:
                        continue
                    a = (seg.t0_ns - self.start_ns) / NS_PER_S
                    b = a + seg.n_samples / fs
                    if rows and a - rows[-1][1] < 0.5 / fs:
                        rows[-1][1] = max(rows[-1][1], b)
                    else:
                        rows.append([a, b])
                own = np.asarray(rows, dtype=float).reshape(-1, 2)
            spans = own if spans is None else intersect_spans(spans, own)
        return np.empty((0, 2)) if spans is None else spans

    # -- reading ------------------------------------------------------------------

    def sample_time(self, probe: str, index: int) -> float:
        """Time of sample ``index`` of ``probe``, seconds relative to :attr:`start_ns`.

        Parameters
        ----------
        probe
            Probe name.
        index
            Sample index within the probe, ``0 <= index < n_samples``.

        Raises
        ------
        RecordingError
            If the probe is unknown or the index outside the probe's samples.
        """
        self._check_probe(probe)
        n = self._probes[probe].n_samples
        if not 0 <= index < n:
            raise RecordingError(
                f"sample index {index} outside 0..{n - 1} of probe {probe!r}",
                path=self._where,
                key=probe,
                offset=index,
                offset_unit="sample",
            )
        return float(self._signal(probe, index, index + 1, np.zeros(1)).times()[0])

    def index_range(
        self, probe: str, *, t_start: float | None = None, t_stop: float | None = None
    ) -> tuple[int, int]:
        """Sample index range ``[start, stop)`` of the samples with ``t_start <= t < t_stop``."""
        self._check_probe(probe)
        info = self._probes[probe]
        n = info.n_samples
        if t_start is None and t_stop is None:
            return 0, n
        a_ns = None if t_start is None else self.start_ns + s_to_ns(t_start)
        b_ns = None if t_stop is None else self.start_ns + s_to_ns(t_stop)
        if info.sample_rate_hz is None:
            times = self.backend.read_times_ns(probe, 0, n)
            a = 0 if a_ns is None else int(np.searchsorted(times, a_ns, "left"))
            b = n if b_ns is None else int(np.searchsorted(times, b_ns, "left"))
            return a, max(a, b)
        fs = info.sample_rate_hz
        a, b = n, n
        segs = self.segments(probe)
        a = 0 if a_ns is None else first_at_or_after(segs, fs, a_ns, n)
        b = n if b_ns is None else first_at_or_after(segs, fs, b_ns, n)
        return a, max(a, b)

    def read_raw(self, probe: str, *, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Samples by index in the file's declared unit (bit-exact copy of the file's values)."""
        self._check_probe(probe)
        n = self._probes[probe].n_samples
        stop = n if stop is None else min(stop, n)
        start = max(0, min(start, stop))
        return self.backend.read_samples(probe, start, stop)

    def read(
        self, probe: str, *, t_start: float | None = None, t_stop: float | None = None
    ) -> Signal:
        """Samples of one probe with ``t_start <= t < t_stop`` (seconds), in metres."""
        a, b = self.index_range(probe, t_start=t_start, t_stop=t_stop)
        raw = self.backend.read_samples(probe, a, b)
        return self._signal(probe, a, b, self._to_si(probe, raw))

    def read_many(
        self,
        probes: Sequence[str] | None = None,
        *,
        t_start: float | None = None,
        t_stop: float | None = None,
    ) -> dict[str, Signal]:
        """:meth:`read` for several probes (all by default)."""
        names = list(self._probes) if probes is None else list(probes)
        return {p: self.read(p, t_start=t_start, t_stop=t_stop) for p in names}

    def iter_blocks(
        self,
        probes: Sequence[str] | None = None,
        *,
        block_s: float = 1.0,
        t_start: float | None = None,
        t_stop: float | None = None,
    ) -> Iterator[Block]:
        """Stream aligned blocks of several probes in bounded memory.

        All selected probes must share the sample rate and segment layout (they are
        never resampled). Blocks hold about ``block_s`` seconds and never straddle a
        segment boundary.

        Raises
        ------
        RecordingError
            If the probes have different sample rates, lengths or start times.
        """
        names = list(self._probes) if probes is None else list(probes)
        if not names:
            return
        ref = self._check_aligned(names)
        a, b = self.index_range(ref, t_start=t_start, t_stop=t_stop)
        info = self._probes[ref]
        fs = info.sample_rate_hz
        block = max(1, int(round(block_s * (fs if fs else 1000.0))))
        segs = self.segments(ref) if fs else [SampleRun(0, info.n_samples, info.t0_ns)]
        for k, seg in enumerate(segs):
            lo, hi = max(a, seg.start), min(b, seg.stop)
            if lo >= hi:
                continue
            pos = lo
            for chunk in self.backend.iter_samples_many(names, lo, hi, block):
                m = next(iter(chunk.values())).size
                samples = {p: self._to_si(p, v) for p, v in chunk.items()}
                if fs:
                    t0_ns = seg.t0_ns + round((pos - seg.start) * NS_PER_S / fs)
                    yield Block((t0_ns - self.start_ns) / NS_PER_S, fs, samples, None, k, pos)
                else:
                    t = self.backend.read_times_ns(ref, pos, pos + m)
                    rel = (t - self.start_ns) / NS_PER_S
                    yield Block(float(rel[0]) if m else 0.0, None, samples, rel, k, pos)
                pos += m

    def tacho_times(
        self, *, t_start: float | None = None, t_stop: float | None = None
    ) -> np.ndarray | None:
        """Keyphasor pulse times in ``[t_start, t_stop)``, seconds relative; ``None`` if absent."""
        if self._tacho_ns is None:
            return None
        a = None if t_start is None else self.start_ns + s_to_ns(t_start)
        b = None if t_stop is None else self.start_ns + s_to_ns(t_stop)
        sel = window_sorted(self._tacho_ns, a, b)
        return (sel - self.start_ns).astype(np.float64) / NS_PER_S

    def tacho_times_ns(self) -> np.ndarray | None:
        """All keyphasor pulse times as int64 ns in the file clock (for writers)."""
        return None if self._tacho_ns is None else self._tacho_ns.copy()

    def speed(self, *, t_start: float | None = None, t_stop: float | None = None) -> Signal | None:
        """The speed channel in rad/s over ``[t_start, t_stop)``, or ``None`` if absent."""
        info = self._speed_info
        if info is None:
            return None
        fs = info.sample_rate_hz
        n = info.n_samples
        a = 0 if t_start is None else index_uniform(t_start - info.t0_s, fs, n)
        b = n if t_stop is None else index_uniform(t_stop - info.t0_s, fs, n)
        raw = self.backend.read_speed(a, max(a, b))
        return Signal(info.name, info.t0_s + a / fs, fs, raw * self._speed_factor, unit="rad/s")

    def read_speed_raw(self, *, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Speed channel samples by index in the file's unit (for writers)."""
        info = self._speed_info
        if info is None:
            raise RecordingError("recording has no speed channel", path=self._where, key="speed")
        stop = info.n_samples if stop is None else min(stop, info.n_samples)
        return self.backend.read_speed(start, stop)

    def summary(self, *, scan: bool = False) -> Any:
        """Summarise the recording (see :class:`rotorlab.io.summary.RecordingSummary`).

        Parameters
        ----------
        scan
            Also stream every sample once (bounded memory) to report NaN runs.
        """
        from rotorlab.io.summary import summarize

        return summarize(self, scan=scan)

    def close(self) -> None:
        """Close the underlying file(s)."""
        self.backend.close()

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"Recording({self._where!r}, probes={list(self._probes)}, "
            f"duration_s={self.duration_s:.3f}, tacho={self.has_tacho}, speed={self.has_speed})"
        )

    # -- helpers ------------------------------------------------------------------

    def _check_probe(self, probe: str) -> None:
        if probe not in self._probes:
            raise RecordingError(
                f"no probe {probe!r}; the recording has probes {sorted(self._probes)}",
                path=self._where,
                key=probe,
            )

    def _check_length_unit(self, name: str, unit: str | None) -> float:
        if not unit:
            raise RecordingError(
                f"channel has no unit; expected one of {sorted(LENGTH_UNITS)}",
                path=self._where,
                key=name,
            )
        if unit not in LENGTH_UNITS:
            raise RecordingError(
                f"unknown unit {unit!r}; expected one of {sorted(LENGTH_UNITS)}",
                path=self._where,
                key=name,
            )
        return LENGTH_UNITS[unit]

    def _check_speed_unit(self, name: str, unit: str | None) -> float:
        if not unit or unit not in SPEED_UNITS:
            raise RecordingError(
                f"speed channel unit {unit!r} is missing or unknown; expected one of "
                f"{sorted(SPEED_UNITS)}",
                path=self._where,
                key=name,
            )
        return SPEED_UNITS[unit]

    def _to_si(self, probe: str, raw: np.ndarray) -> np.ndarray:
        f = self._factor[probe]
        out = np.asarray(raw, dtype=np.float64)
        if f == 1.0:
            return out
        if self.backend.returns_new_arrays and out is raw and out.flags.writeable:
            return np.multiply(out, f, out=out)  # no second window-sized allocation
        return out * f

    def _signal(self, probe: str, a: int, b: int, samples: np.ndarray) -> Signal:
        info = self._probes[probe]
        fs = info.sample_rate_hz
        if fs is None:
            t = (self.backend.read_times_ns(probe, a, b) - self.start_ns) / NS_PER_S
            return Signal(probe, float(t[0]) if t.size else 0.0, None, samples, "m", t)
        segs = [s for s in self.segments(probe) if s.stop > a and s.start < b]
        if not segs:
            return Signal(probe, info.t0_s + a / fs, fs, samples)
        t0 = (segs[0].t0_ns - self.start_ns) / NS_PER_S + (a - segs[0].start) / fs
        if len(segs) == 1:
            return Signal(probe, t0, fs, samples)
        times = np.empty(b - a)
        breaks = []
        for s in segs:
            lo, hi = max(a, s.start), min(b, s.stop)
            times[lo - a : hi - a] = (s.t0_ns - self.start_ns) / NS_PER_S + (
                np.arange(lo, hi) - s.start
            ) / fs
            if lo > a:
                breaks.append(lo - a)
        return Signal(probe, t0, fs, samples, "m", times, tuple(breaks))

    def _check_aligned(self, names: Sequence[str]) -> str:
        for p in names:
            self._check_probe(p)
        ref = names[0]
        r = self._probes[ref]
        for p in names[1:]:
            i = self._probes[p]
            same = (
                i.sample_rate_hz == r.sample_rate_hz
                and i.n_samples == r.n_samples
                and abs(i.t0_ns - r.t0_ns) * (r.sample_rate_hz or 1.0) < 0.5 * NS_PER_S
            )
            if same and r.sample_rate_hz:
                same = [(s.start, s.n_samples) for s in self.segments(p)] == [
                    (s.start, s.n_samples) for s in self.segments(ref)
                ]
            if not same:
                raise RecordingError(
                    f"probes {ref!r} ({r.sample_rate_hz} Hz, {r.n_samples} samples, t0 "
                    f"{r.t0_s:.6f} s) and {p!r} ({i.sample_rate_hz} Hz, {i.n_samples} samples, "
                    f"t0 {i.t0_s:.6f} s) are not aligned; iter_blocks never resamples: "
                    "expected equal sample rates and layout (stream them separately)",
                    path=self._where,
                    key=p,
                )
        return ref
