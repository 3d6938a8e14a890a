"""Speed profile of a rig run: shaft speed Omega(t) and rotor angle psi(t) in closed form.

A profile is a sequence of pieces, each with a closed form, so the rotor angle
``psi(t) = integral of Omega`` is exact (no quadrature error) during acceleration:

* ``constant``: ``Omega = W0``, ``psi = psi0 + W0 (t - t0)`` (dwells, pauses);
* ``linear``: ``Omega = W0 + a (t - t0)``, ``psi = psi0 + W0 dt + a dt^2 / 2`` (ramps);
* ``coast``: ``Omega' = -Omega / tau - a`` (windage / viscous drag with time constant
  ``tau`` plus a constant friction deceleration ``a``):
  ``Omega = (W0 + a tau) e^{-dt/tau} - a tau``,
  ``psi = psi0 + (W0 + a tau) tau (1 - e^{-dt/tau}) - a tau dt``.

Speeds are rad/s, angles rad, times s (the schedule file speaks rpm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Piece:
    """One closed-form piece of the speed profile (see the module docstring)."""

    kind: str  # "constant" | "linear" | "coast"
    t0: float
    t1: float
    psi0: float
    w0: float
    accel: float = 0.0  # linear: d Omega/dt [rad/s^2]; coast: constant friction deceleration
    tau: float = math.inf  # coast: time constant [s]

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(psi, Omega, Omega')`` at times ``t`` inside the piece."""
        dt = np.asarray(t, dtype=float) - self.t0
        if self.kind == "constant":
            return self.psi0 + self.w0 * dt, np.full_like(dt, self.w0), np.zeros_like(dt)
        if self.kind == "linear" or (self.kind == "coast" and math.isinf(self.tau)):
            a = self.accel if self.kind == "linear" else -self.accel
            return (
                self.psi0 + self.w0 * dt + 0.5 * a * dt * dt,
                self.w0 + a * dt,
                np.full_like(dt, a),
            )
        tau, a = self.tau, self.accel
        b = self.w0 + a * tau
        e = np.exp(-dt / tau)
        w = b * e - a * tau
        return self.psi0 + b * tau * (1.0 - e) - a * tau * dt, w, -w / tau - a

    @property
    def w1(self) -> float:
        """Speed at the end of the piece [rad/s]."""
        return float(self.at(np.array([self.t1]))[1][0])

    @property
    def psi1(self) -> float:
        """Rotor angle at the end of the piece [rad]."""
        return float(self.at(np.array([self.t1]))[0][0])


@dataclass(frozen=True)
class Window:
    """A time span in which the logger records.

    Attributes
    ----------
    t_start_s, t_stop_s
        Span [s] (samples at ``t_start_s <= t < t_stop_s`` on the logger grid).
    kind
        ``"dwell"``, ``"ramp"`` or ``"coast"``.
    setpoint_rpm
        Dwell set-point [rpm] (``None`` for ramps and coast-downs).
    """

    t_start_s: float
    t_stop_s: float
    kind: str
    setpoint_rpm: float | None = None


@dataclass
class SpeedProfile:
    """Piecewise closed-form speed profile plus the logger's recording windows."""

    pieces: list[Piece] = field(default_factory=list)
    windows: list[Window] = field(default_factory=list)
    pauses: list[tuple[float, float]] = field(default_factory=list)

    def logged_spans(self, mode: str) -> list[tuple[float, float]]:
        """Spans [s] in which the logger runs.

        ``"windows"``: only the recording windows (dwell records, logged ramps and
        coast-downs). ``"continuous"``: from the start of the first window to the end of
        the last one, stopped only during pauses.
        """
        if mode == "windows":
            return [(w.t_start_s, w.t_stop_s) for w in self.windows]
        if mode != "continuous":
            raise ValueError(f"logger mode must be 'windows' or 'continuous', got {mode!r}")
        if not self.windows:
            return []
        a, b = self.windows[0].t_start_s, self.windows[-1].t_stop_s
        spans = []
        for p0, p1 in self.pauses:
            if p1 <= a or p0 >= b:
                continue
            if p0 > a:
                spans.append((a, p0))
            a = max(a, p1)
        if b > a:
            spans.append((a, b))
        return spans

    @property
    def t_end(self) -> float:
        """End of the profile [s]."""
        return self.pieces[-1].t1 if self.pieces else 0.0

    @property
    def max_speed_rad_s(self) -> float:
        """Highest speed of the profile [rad/s]."""
        return max((max(p.w0, p.w1) for p in self.pieces), default=0.0)

    def _append(self, piece: Piece) -> None:
        if piece.t1 > piece.t0:
            self.pieces.append(piece)

    def _state(self, start_rad_s: float) -> tuple[float, float, float]:
        if not self.pieces:
            return 0.0, 0.0, start_rad_s
        p = self.pieces[-1]
        return p.t1, p.psi1, p.w1

    def hold(self, duration_s: float, *, start_rad_s: float = 0.0) -> tuple[float, float]:
        """Append a constant-speed piece; returns its ``(t0, t1)``."""
        t, psi, w = self._state(start_rad_s)
        self._append(Piece("constant", t, t + duration_s, psi, w))
        return t, t + duration_s

    def ramp(
        self, to_rad_s: float, rate_rad_s2: float, *, start_rad_s: float = 0.0
    ) -> tuple[float, float]:
        """Append a constant-acceleration ramp to ``to_rad_s``; returns its ``(t0, t1)``."""
        t, psi, w = self._state(start_rad_s)
        dur = abs(to_rad_s - w) / rate_rad_s2
        a = math.copysign(rate_rad_s2, to_rad_s - w)
        self._append(Piece("linear", t, t + dur, psi, w, accel=a))
        return t, t + dur

    def coast(
        self, to_rad_s: float, *, tau_s: float, decel_rad_s2: float, start_rad_s: float = 0.0
    ) -> tuple[float, float]:
        """Append a coast-down to ``to_rad_s`` (drag time constant ``tau_s``, friction
        deceleration ``decel_rad_s2``); returns its ``(t0, t1)``."""
        t, psi, w = self._state(start_rad_s)
        if math.isinf(tau_s):
            dur = (w - to_rad_s) / decel_rad_s2
        else:
            dur = tau_s * math.log((w + decel_rad_s2 * tau_s) / (to_rad_s + decel_rad_s2 * tau_s))
        self._append(Piece("coast", t, t + dur, psi, w, accel=decel_rad_s2, tau=tau_s))
        return t, t + dur

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(psi [rad], Omega [rad/s], Omega' [rad/s^2])`` at times ``t`` (any shape).

        Before the first piece and after the last the profile is held constant.
        """
        t = np.asarray(t, dtype=float)
        flat = t.reshape(-1)
        psi = np.empty_like(flat)
        w = np.empty_like(flat)
        dw = np.empty_like(flat)
        starts = np.array([p.t0 for p in self.pieces])
        idx = np.clip(np.searchsorted(starts, flat, side="right") - 1, 0, len(self.pieces) - 1)
        for i in np.unique(idx):
            sel = idx == i
            p = self.pieces[i]
            tt = np.clip(flat[sel], p.t0, None)
            a, b, c = p.at(tt)
            late = flat[sel] > p.t1
            if np.any(late):  # past the end of the profile: hold the final speed
                a = np.where(late, p.psi1 + p.w1 * (flat[sel] - p.t1), a)
                b = np.where(late, p.w1, b)
                c = np.where(late, 0.0, c)
            psi[sel], w[sel], dw[sel] = a, b, c
        return psi.reshape(t.shape), w.reshape(t.shape), dw.reshape(t.shape)

    def angle_crossings(self, t_start: float, t_stop: float, mark_rad: float = 0.0) -> np.ndarray:
        """Times in ``[t_start, t_stop)`` at which ``psi = mark + 2 pi k`` (keyphasor pulses).

        Found on a grid of 64 points per revolution and refined by Newton steps on
        the closed-form angle (converged to < 1e-12 s).
        """
        psi_a = float(self.at(np.array([t_start]))[0][0])
        psi_b = float(self.at(np.array([t_stop]))[0][0])
        k0 = math.ceil((psi_a - mark_rad) / (2 * math.pi))
        k1 = math.floor((psi_b - mark_rad) / (2 * math.pi) - 1e-15)
        if k1 < k0:
            return np.zeros(0)
        target = mark_rad + 2 * math.pi * np.arange(k0, k1 + 1)
        n = max(64, int(64 * (psi_b - psi_a) / (2 * math.pi)) + 2)
        tg = np.linspace(t_start, t_stop, n)
        pg = self.at(tg)[0]
        pg = np.maximum.accumulate(pg)
        tk = np.interp(target, pg, tg)
        for _ in range(6):
            p, w, _ = self.at(tk)
            step = np.where(w > 0, (p - target) / np.where(w > 0, w, 1.0), 0.0)
            tk = np.clip(tk - step, t_start, t_stop)
            if np.max(np.abs(step), initial=0.0) < 1e-13:
                break
        return tk[(tk >= t_start) & (tk < t_stop)]
