"""Truth-signal generator for the order-tracking tests.

Everything here is explicit formulas, independent of rotorlab.signal:
a piecewise-linear speed profile rpm(t) has the exact shaft angle
theta(t) = integral of omega (piecewise quadratic), keyphasor pulses are the
exact roots of theta(t_k) = 2 pi k (closed-form quadratic roots), and probe
signals are X0 + sum A_n cos(n theta - phi_n) (+ noise, non-synchronous terms).
"""

from __future__ import annotations

import numpy as np
import pytest

TWO_PI = 2.0 * np.pi


class Profile:
    """Piecewise-linear speed profile through (knot_t [s], knot_rpm)."""

    def __init__(self, knot_t, knot_rpm):
        self.kt = np.asarray(knot_t, dtype=float)
        self.kw = np.asarray(knot_rpm, dtype=float) * TWO_PI / 60.0
        dt = np.diff(self.kt)
        self.alpha = np.diff(self.kw) / dt  # rad/s^2 per piece
        # exact angle at knots
        self.kth = np.concatenate([[0.0], np.cumsum(0.5 * (self.kw[1:] + self.kw[:-1]) * dt)])

    def _piece(self, t):
        return np.clip(np.searchsorted(self.kt, t, side="right") - 1, 0, self.kt.size - 2)

    def omega(self, t):
        i = self._piece(t)
        return self.kw[i] + self.alpha[i] * (t - self.kt[i])

    def rpm(self, t):
        return self.omega(t) * 60.0 / TWO_PI

    def theta(self, t):
        i = self._piece(t)
        tau = t - self.kt[i]
        return self.kth[i] + self.kw[i] * tau + 0.5 * self.alpha[i] * tau**2

    def pulses(self):
        """Exact times with theta = 2 pi k (roots of the piecewise quadratic)."""
        k = np.arange(int(np.floor(self.kth[-1] / TWO_PI)) + 1)
        target = TWO_PI * k
        i = np.clip(np.searchsorted(self.kth, target, side="right") - 1, 0, self.kt.size - 2)
        a, w, c = 0.5 * self.alpha[i], self.kw[i], self.kth[i] - target
        with np.errstate(invalid="ignore", divide="ignore"):
            # numerically stable root of a tau^2 + w tau + c = 0 (tau >= 0)
            tau_q = (-2.0 * c) / (w + np.sqrt(np.maximum(w * w - 4 * a * c, 0.0)))
        tau = np.where(np.abs(a) > 0, tau_q, -c / w)
        return self.kt[i] + tau

    def mean_rpm(self, t0, t1):
        """Exact mean speed over [t0, t1] (angle difference / time)."""
        return (self.theta(np.array(t1)) - self.theta(np.array(t0))) / (t1 - t0) * 60.0 / TWO_PI


class Synth:
    Profile = Profile

    @staticmethod
    def stepped(rpms, *, dwell_s, ramp_s, wobble_rpm=0.0, seed=0, lead_s=0.5):
        """Stepped test: start at rpms[0] for lead_s, then dwell/ramp alternation."""
        rng = np.random.default_rng(seed)
        kt, kr = [0.0], [rpms[0]]
        t = 0.0
        for j, r in enumerate(rpms):
            if j:
                t += ramp_s
                kt.append(t)
                kr.append(r)
            n_w = max(1, int(dwell_s / 0.5))
            for m in range(1, n_w + 1):
                kt.append(t + m * dwell_s / n_w)
                kr.append(r + (wobble_rpm * rng.uniform(-1, 1) if m < n_w else 0.0))
            t += dwell_s
        return Profile(kt, kr)

    @staticmethod
    def signal(t, theta, *, x0=0.0, comps=(), noise_rms=0.0, seed=1):
        """x0 + sum A cos(n theta - phi_deg) + white noise."""
        rng = np.random.default_rng(seed)
        x = np.full(t.shape, float(x0))
        for n, A, phi in comps:
            x += A * np.cos(n * theta - np.radians(phi))
        if noise_rms:
            x += rng.normal(0.0, noise_rms, t.size)
        return x

    @staticmethod
    def corrupt_pulses(p, *, missed=0.01, doubled=0.01, jitter_s=0.0, seed=2):
        """Drop a fraction, add spurious pulses inside random revolutions, add jitter."""
        rng = np.random.default_rng(seed)
        keep = rng.random(p.size) >= missed
        keep[:3] = True
        keep[-3:] = True
        extra_i = np.flatnonzero(rng.random(p.size - 1) < doubled)
        extra = p[extra_i] + rng.uniform(0.05, 0.95, extra_i.size) * np.diff(p)[extra_i]
        q = np.sort(np.concatenate([p[keep], extra]))
        if jitter_s:
            q = q + rng.normal(0.0, jitter_s, q.size)
        return q, int((~keep).sum()), int(extra_i.size)


@pytest.fixture
def synth():
    return Synth
