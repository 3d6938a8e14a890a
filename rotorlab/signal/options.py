"""Options of the order-tracking driver (:func:`rotorlab.signal.track.track`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from rotorlab.signal.flags import FlagOptions

__all__ = ["TrackOptions"]


@dataclass
class TrackOptions:
    """Options of :func:`rotorlab.signal.track.track` (docs/order-tracking.md).

    Attributes
    ----------
    orders
        Orders to estimate (0 = static offset).
    slow_roll_rpm
        Subtract the order vectors of the dwell nearest this speed (``None``: no).
    probes
        Probes to track (``None``: all).
    max_window_s
        A dwell is fitted over at most its last ``max_window_s`` seconds.
    min_rpm
        Segments slower than this (mean rpm) are not tracked.
    ramps, ramp_window_s, samples_per_rev, revs_per_block, ramp_overlap
        Computed order tracking of the ramps (:mod:`rotorlab.signal.angle`).
    nonsync_revs
        Revolutions at the end of a dwell whose residual gives the non-synchronous
        spectrum.
    sync_orders_max
        Highest synchronous order tested in the residual (and added to the fit).
    prefetch
        Read the next window in a worker thread while the current one is processed.
    spectra, spectrum_resolution_hz, spectrum_max_s
        Per-dwell amplitude and full spectra (waterfall).
    setpoint_tol_rpm
        A metadata set-point without a dwell within ``max(tol, 1 %)`` is a ``no_data`` row.
    tacholess_rpm_range
        ``(low, high)`` rpm band of the 1X line when the file has no speed reference.
    flags
        Flag thresholds (:class:`~rotorlab.signal.flags.FlagOptions`).
    segment
        Keyword options of :func:`~rotorlab.signal.segment.segment_speed`.
    """

    orders: tuple[int, ...] = (0, 1, 2)
    slow_roll_rpm: float | None = None
    probes: tuple[str, ...] | None = None
    max_window_s: float = 60.0
    min_rpm: float = 30.0
    ramps: bool = True
    ramp_window_s: float = 5.0
    samples_per_rev: int = 32
    revs_per_block: int = 8
    ramp_overlap: float = 0.5
    nonsync_revs: int = 32
    sync_orders_max: int = 64
    prefetch: bool = True
    spectra: bool = False
    spectrum_resolution_hz: float = 0.5
    spectrum_max_s: float = 16.0
    setpoint_tol_rpm: float = 10.0
    tacholess_rpm_range: tuple[float, float] | None = None
    flags: FlagOptions = field(default_factory=FlagOptions)
    segment: dict[str, float] = field(default_factory=dict)
