"""Speed reference of a recording: pulse times, speed trace and where they come from.

In order of preference (docs/order-tracking.md, "Speed reference"): keyphasor pulses
(cleaned, :func:`~rotorlab.signal.keyphasor.clean_pulses`); a speed channel (pulses
integrated from it); dwell set-points with the probe segments (one segment per dwell
file), refined from the 1X line; the 1X line alone in a given rpm band. Everything but
the keyphasor has no angular mark: phases are relative to an arbitrary origin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.signal.keyphasor import (
    PulseRepair,
    SpeedTrace,
    clean_pulses,
    pulses_from_speed,
    speed_from_pulses,
    tacholess_speed,
)
from rotorlab.signal.segment import Segment

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Recording

__all__ = ["SpeedReference", "speed_reference"]

TWO_PI = 2.0 * np.pi


@dataclass
class SpeedReference:
    """Pulse times and speed of a recording.

    Attributes
    ----------
    pulses_s
        One time per revolution (s), increasing; the shaft angle is 0 at each.
    speed
        Speed trace derived from the pulses.
    source
        ``"keyphasor"``, ``"speed_channel"``, ``"setpoint"`` or ``"tacholess"``.
    repair
        What the keyphasor cleaner repaired (``None`` for the other sources).
    segments
        Constant-speed dwells when the speed comes from the probe segments (set-points
        or tacho-less); ``None`` when the speed trace is to be segmented.
    notes
        What the reference is and what was repaired, for the track's notes.
    """

    pulses_s: np.ndarray
    speed: SpeedTrace
    source: str
    repair: PulseRepair | None = None
    segments: list[Segment] | None = None
    notes: tuple[str, ...] = ()

    @property
    def tacholess(self) -> bool:
        """True when the phases have no angular mark (every source but the keyphasor)."""
        return self.source != "keyphasor"

    @property
    def gap_times_s(self) -> np.ndarray:
        """Midpoints of the gaps of the pulse train (no speed or angle across them)."""
        r = self.repair
        if r is None or not r.n_gaps:
            return np.empty(0)
        return 0.5 * (self.pulses_s[r.gap_after] + self.pulses_s[r.gap_after + 1])


def speed_reference(
    recording: Recording,
    probes: Sequence[str],
    *,
    sample_spans_s: np.ndarray,
    tacholess_rpm_range: tuple[float, float] | None = None,
    max_window_s: float = 60.0,
) -> SpeedReference:
    """The best speed reference the recording offers (module docstring).

    Parameters
    ----------
    recording
        The recording.
    probes
        Tracked probes; the first one gives the 1X line without a keyphasor or speed
        channel.
    sample_spans_s
        ``(n, 2)`` spans where every tracked probe has samples
        (:meth:`~rotorlab.io.Recording.sample_spans`): the keyphasor cleaner inserts or
        removes no pulses across the pauses between them.
    tacholess_rpm_range
        ``(low, high)`` rpm band of the 1X line when the file has no speed reference
        and no set-points matching the probe segments.
    max_window_s
        The 1X line of a segment is searched in at most its first ``max_window_s``.

    Returns
    -------
    SpeedReference

    Raises
    ------
    RecordingError
        If there is no keyphasor, no speed channel, no matching set-points and no
        ``tacholess_rpm_range``.
    """
    rec = recording
    spans = sample_spans_s
    if rec.has_tacho:
        raw = rec.tacho_times()
        pauses = np.column_stack([spans[:-1, 1], spans[1:, 0]])
        pulses, repair = clean_pulses(raw, key="/tacho", sample_gaps_s=pauses)
        speed = speed_from_pulses(pulses, gap_after=repair.gap_after)
        notes = (repair.summary(),) if repair.repaired else ()
        return SpeedReference(pulses, speed, "keyphasor", repair=repair, notes=notes)
    if rec.has_speed:
        sig = rec.speed()
        pulses = pulses_from_speed(sig.times(), sig.samples)
        speed = speed_from_pulses(pulses)
        speed.source = "speed_channel"
        note = (
            "no keyphasor: angle integrated from the speed channel; phases have no mark (tacholess)"
        )
        return SpeedReference(pulses, speed, "speed_channel", notes=(note,))
    # No speed reference in the file: per-segment constant speed from the 1X line.
    where = str(rec.sources[0]) if rec.sources else "<memory>"
    ref = probes[0]
    info = rec.probes[ref]
    segs = rec.segments(ref)
    setp = rec.metadata.dwell_setpoints_rpm
    use_set = setp is not None and len(setp) == len(segs)
    if not use_set and tacholess_rpm_range is None:
        raise RecordingError(
            "no keyphasor, no speed channel and no dwell set-points matching the probe segments; "
            "expected /tacho or /speed, meta.dwell_setpoints_rpm, or a tacho-less rpm range "
            "(--tacholess-rpm LOW:HIGH)",
            path=where,
            key="/tacho",
        )
    fs = info.sample_rate_hz
    all_p, tt, ww, out = [], [], [], []
    for k, s in enumerate(segs):
        t0 = (s.t0_ns - rec.start_ns) / 1e9
        t1 = t0 + s.n_samples / fs
        sig = rec.read(ref, t_start=t0, t_stop=min(t1, t0 + max_window_s))
        if use_set:
            lo, hi = 0.95 * setp[k], 1.05 * setp[k]
        else:
            lo, hi = tacholess_rpm_range
        w = tacholess_speed(sig.samples, fs, rpm_min=lo, rpm_max=hi)
        n = int(np.floor((t1 - t0) * w / TWO_PI))
        p = t0 + np.arange(n + 1) * TWO_PI / w
        all_p.append(p)
        tt.append(0.5 * (p[1:] + p[:-1]))
        ww.append(np.full(n, w))
        nrev = float(n)
        rpm = w * 60.0 / TWO_PI
        out.append(Segment("dwell", float(p[0]), float(p[-1]), rpm, 0.0, rpm, rpm, nrev, 0.0, 0.0))
    src = "setpoint" if use_set else "tacholess"
    note = (
        f"no keyphasor or speed channel: constant speed per segment from the 1X line "
        f"({'within 5 % of the set-points' if use_set else 'in the given rpm range'}); "
        "phases have no mark (tacholess)"
    )
    speed = SpeedTrace(np.concatenate(tt), np.concatenate(ww), src)
    return SpeedReference(np.concatenate(all_p), speed, src, segments=out, notes=(note,))
