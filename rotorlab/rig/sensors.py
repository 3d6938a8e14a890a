"""The rig's measurement chain: laser probe imperfections, disk runout, keyphasor.

Every imperfection is optional (off by default) and is written to the recording's
metadata (``extra["rig"]["sensors"]`` / ``["keyphasor"]``) by :func:`rotorlab.rig.simulate`.

Probe chain, in this order (what a laser sensor and its A/D converter do):

1. the disk-centre displacement along the probe direction from the integration,
   plus the **runout** of the measured surface (slow-roll 1X/2X ...): a geometry error
   turning with the rotor, seen by a probe at direction ``theta_p`` as
   ``sum_n a_n cos(n (theta_p - s psi - alpha_n))`` (``s`` the rotation sign, ``psi``
   the rotor angle, ``alpha_n`` the angle of the n-th lobe from the rotor reference
   ``eta``): for n = 1 a surface eccentricity ``a_1`` at angle ``alpha_1``;
2. the **sensor bandwidth**: a causal Butterworth low-pass of order ``bandwidth_order``
   and corner ``bandwidth_hz``, run continuously at the integration rate (so it also
   acts as anti-alias filter before sampling);
3. white Gaussian **noise** of ``noise_rms_m`` at the logger sample rate;
4. the **measuring range** ``range_m = (low, high)``: the output saturates there
   (clipping is a stated imperfection, and rotorlab's tracker flags it);
5. **quantisation** to multiples of ``lsb_m`` (rounded in the file's unit).

Keyphasor: one pulse per revolution when ``psi`` passes ``2 pi k`` (the rotor reference
passes the mark, docs/conventions.md), timing **jitter** (Gaussian, ``jitter_s`` rms) and
random **dropouts** (each pulse lost with probability ``dropout_probability``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class RunoutOrder:
    """One runout order: ``amplitude_m`` (0-peak) at ``angle_deg`` from the rotor reference."""

    order: int
    amplitude_m: float
    angle_deg: float = 0.0


@dataclass(frozen=True)
class SensorModel:
    """Imperfections of the displacement probes (all off by default; see module docstring).

    Attributes
    ----------
    noise_rms_m
        White noise standard deviation [m].
    lsb_m
        Quantisation step [m] (0: none).
    range_m
        Measuring range ``(low, high)`` [m] (``None``: unlimited).
    bandwidth_hz
        -3 dB corner of the sensor's low-pass [Hz] (``None``: ideal).
    bandwidth_order
        Butterworth order of that low-pass.
    runout
        Runout orders of the measured surface.
    """

    noise_rms_m: float = 0.0
    lsb_m: float = 0.0
    range_m: tuple[float, float] | None = None
    bandwidth_hz: float | None = None
    bandwidth_order: int = 2
    runout: tuple[RunoutOrder, ...] = ()

    def __post_init__(self) -> None:
        if self.noise_rms_m < 0 or self.lsb_m < 0:
            raise ValueError("noise_rms_m and lsb_m must be >= 0")
        if self.range_m is not None and not self.range_m[0] < self.range_m[1]:
            raise ValueError(f"range_m must be (low, high) with low < high, got {self.range_m}")
        if self.bandwidth_hz is not None and not self.bandwidth_hz > 0:
            raise ValueError("bandwidth_hz must be > 0")
        if self.bandwidth_order < 1:
            raise ValueError("bandwidth_order must be >= 1")
        for r in self.runout:
            if r.order < 1 or r.amplitude_m < 0:
                raise ValueError(f"runout order must be >= 1 with amplitude >= 0, got {r}")

    def to_dict(self) -> dict:
        """JSON-ready description (SI units in the key names)."""
        d = asdict(self)
        d["range_m"] = None if self.range_m is None else list(self.range_m)
        d["runout"] = [asdict(r) for r in self.runout]
        return d


@dataclass(frozen=True)
class KeyphasorModel:
    """Keyphasor imperfections: ``jitter_s`` rms timing noise, ``dropout_probability`` per pulse."""

    jitter_s: float = 0.0
    dropout_probability: float = 0.0

    def __post_init__(self) -> None:
        if self.jitter_s < 0 or not 0.0 <= self.dropout_probability < 1.0:
            raise ValueError("jitter_s must be >= 0 and dropout_probability in [0, 1)")

    def to_dict(self) -> dict:
        """JSON-ready description."""
        return asdict(self)


def runout_signal(
    psi: np.ndarray, *, direction_deg: float, rotation_sign: int, runout: tuple[RunoutOrder, ...]
) -> np.ndarray:
    """Runout seen by a probe at ``direction_deg`` at rotor angles ``psi`` [m]."""
    out = np.zeros_like(np.asarray(psi, dtype=float))
    th = math.radians(direction_deg)
    for r in runout:
        if r.amplitude_m:
            out += r.amplitude_m * np.cos(
                r.order * (th - rotation_sign * psi - math.radians(r.angle_deg))
            )
    return out


class BandwidthFilter:
    """Causal Butterworth low-pass run chunk by chunk (state carried between chunks)."""

    def __init__(self, sensor: SensorModel, rate_hz: float, n_channels: int) -> None:
        self.sos = None
        if sensor.bandwidth_hz is not None:
            from scipy.signal import butter, sosfilt_zi

            if sensor.bandwidth_hz >= 0.5 * rate_hz:
                raise ValueError(
                    f"sensor bandwidth {sensor.bandwidth_hz} Hz must be below half the "
                    f"integration rate {rate_hz:g} Hz"
                )
            self.sos = butter(sensor.bandwidth_order, sensor.bandwidth_hz, fs=rate_hz, output="sos")
            self.zi0 = sosfilt_zi(self.sos)
            self.zi = None
            self.n = n_channels

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Filter ``x`` of shape ``(n_channels, n_samples)``; the first call starts at rest
        on the first sample (no start-up transient from a zero initial state)."""
        if self.sos is None:
            return x
        from scipy.signal import sosfilt

        if self.zi is None:
            self.zi = self.zi0[None, :, :] * x[:, 0][:, None, None]
            self.zi = np.moveaxis(self.zi, 0, 1)  # (sections, channels, 2)
        y, self.zi = sosfilt(self.sos, x, axis=1, zi=self.zi)
        return y


def finish_samples(
    x_m: np.ndarray, sensor: SensorModel, rng: np.random.Generator, *, unit_factor: float
) -> np.ndarray:
    """Noise, range and quantisation applied to sampled probe values; returns file units.

    Parameters
    ----------
    x_m
        Sampled (band-limited) displacement [m].
    sensor
        The sensor model.
    rng
        Random generator (consumed only when noise is on).
    unit_factor
        Metres per file unit (1e-3 for ``"mm"``).
    """
    x = np.array(x_m, dtype=float)
    if sensor.noise_rms_m:
        x = x + sensor.noise_rms_m * rng.standard_normal(x.shape)
    if sensor.range_m is not None:
        x = np.clip(x, sensor.range_m[0], sensor.range_m[1])
    x = x / unit_factor
    if sensor.lsb_m:
        lsb = sensor.lsb_m / unit_factor
        x = np.round(x / lsb) * lsb
    return x


def keyphasor_pulses(
    times_s: np.ndarray,
    keyphasor: KeyphasorModel,
    rng_jitter: np.random.Generator,
    rng_dropout: np.random.Generator,
) -> np.ndarray:
    """Pulse times after jitter and dropouts (sorted); one generator for each, so the
    first k pulses do not depend on how many follow."""
    t = np.asarray(times_s, dtype=float)
    if keyphasor.jitter_s:
        t = t + keyphasor.jitter_s * rng_jitter.standard_normal(t.shape)
    if keyphasor.dropout_probability:
        t = t[rng_dropout.random(t.shape) >= keyphasor.dropout_probability]
    return np.sort(t)
