"""Jacobian of model updating's feature residuals from solves next to each feature.

A test log's residuals (:mod:`rotorlab.correlate.update`) depend on the model only through
the predicted resonance speeds and unstable-range edges that are paired with observations.
A finite-difference Jacobian column by a full prediction re-solves the whole speed sweep
(stability on the dense grid, every response, every refinement) to learn how those few
numbers move. Here each feature is estimated from a few solves at fixed speeds next to
its base value instead, the same speeds for the base model and for each perturbed model
(so that their difference is consistent):

* a resonance: ``1/|X|^2`` of the order at the probe (:func:`rotorlab.solve.response_sweep`)
  at the base peak and one window either side; its parabola's vertex (exact at the pole of
  an undamped model: ``1/|X|^2`` is quadratic in the speed there);
* an edge: the growth rate ``g`` (:func:`rotorlab.solve.stability` on two speeds one and
  two windows inside the range) with the local law ``g = c |speed - edge|**a``, ``a``
  fitted at the base (1 for a damped crossing, 1/2 at an undamped tongue edge).

Three solves per resonance and two per edge and column, against a full prediction's
hundreds. The perturbed model is assembled once per column and its system shared by every feature.
A feature that leaves its window (or a window that holds no single edge) makes that column
fall back to the full evaluation (:class:`LocalJacobian` counts them). The columns are
``d residual / d x`` for the parameters scaled to [0, 1]: ``-(f(x + h e_j) - f(x)) / (h s)``
for a residual ``(measured - f) / s``; residuals that do not depend on the model (unpaired
observations: bounded penalties) have zero derivative.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotorlab.units import RPM_TO_RAD_S


@dataclass(frozen=True)
class Feature:
    """One model feature a residual depends on: ``kind`` ``"peak"`` (probe, order) or
    ``"lo"``/``"hi"`` (an unstable-range edge), its base value [rpm]."""

    kind: str
    speed_rpm: float
    probe: str = ""
    order: int = 0


@dataclass
class LocalJacobian:
    """Local re-location of features and the Jacobian columns from it (see module doc).

    Attributes
    ----------
    n_columns
        Columns computed locally.
    n_fallbacks
        Columns that needed a full evaluation (a feature left its window).
    n_solves
        Single-speed solves spent.
    """

    stiffness: str | None
    method: str
    harmonics: Any
    window_rpm: float = 0.05
    n_columns: int = 0
    n_fallbacks: int = 0
    n_solves: int = 0

    def locate(
        self, system: Any, features: Sequence[Feature], shape: list[float] | None = None
    ) -> np.ndarray | None:
        """Each feature's estimate in ``system`` from solves at fixed speeds next to it
        [rpm]; ``None`` when one left its window.

        ``shape`` holds each edge's growth exponent: filled at the base (``[]``), used as
        given for a perturbed model.
        """
        base = shape is not None and not shape
        shape = [] if shape is None else shape
        out = np.empty(len(features))
        k = 0
        for i, f in enumerate(features):
            if f.kind in ("lo", "hi"):
                v = self._edge(system, f, shape, k, base)
                k += 1
            else:
                v = self._peak(system, f)
            if v is None:
                return None
            out[i] = v
        return out

    def _edge(self, system: Any, f: Feature, shape: list[float], k: int, base: bool):
        """Edge from the growth rate ``g`` at two speeds inside the range, 1 and 2 windows
        from the base edge ``e0``: ``g = c |speed - e|**a`` (``a`` = 1 at a crossing of a
        damped system, 1/2 at a tongue edge of an undamped one; fitted at the base with
        the edge at ``e0``, then kept) gives ``e`` from the two values."""
        from rotorlab.solve import stability

        w = self.window_rpm
        sign = 1.0 if f.kind == "lo" else -1.0  # the range lies above a lower edge
        s1, s2 = f.speed_rpm + sign * w, f.speed_rpm + sign * 2 * w
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            st = stability(
                system,
                np.sort(np.array([s1, s2])) * RPM_TO_RAD_S,
                method=self.method,
                harmonics=self.harmonics,
                by_mode_ranges=False,
            )
        self.n_solves += 2
        g = np.asarray(st.max_growth, dtype=float)
        g1, g2 = (g[0], g[1]) if sign > 0 else (g[1], g[0])
        if not (g1 > 0 and g2 > g1):
            return None  # not both inside the range, or not growing into it
        if base:
            a = math.log(g2 / g1) / math.log(2.0)
            if not 0.2 < a < 2.0:
                return None
            shape.append(a)
        a = shape[k]
        rho = (g1 / g2) ** (1.0 / a)  # = (s1 - e) / (s2 - e)
        return float((s1 - rho * s2) / (1.0 - rho))

    def _peak(self, system: Any, f: Feature) -> float | None:
        """Peak from ``1/|X|^2`` at three speeds (centre and +- one window): a parabola
        in the speed next to a resonance (exactly so at an undamped pole); its vertex."""
        from rotorlab.solve import response_sweep

        load = "gravity" if f.order % 2 == 0 and "gravity" in system.loads else "unbalance"
        w = self.window_rpm
        s = f.speed_rpm + np.array([-w, 0.0, w])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = response_sweep(
                system,
                s * RPM_TO_RAD_S,
                load=load,
                method=self.method,
                harmonics=self.harmonics,
                refine_peaks=False,
                flag_unstable=False,
            )
        self.n_solves += 3
        x = r.probe_orders.get(f.probe, {}).get(f.order)
        if x is None or not np.all(np.abs(x) > 0):
            return None
        y = 1.0 / np.abs(np.asarray(x)) ** 2
        curv = y[0] - 2 * y[1] + y[2]
        if not curv > 0:
            return None
        v = f.speed_rpm + 0.5 * w * (y[0] - y[2]) / curv
        if not abs(v - f.speed_rpm) < w:
            return None  # the peak left the window
        return float(v)

    def columns(
        self,
        x: np.ndarray,
        features: Sequence[Feature],
        rows: np.ndarray,
        scale: np.ndarray,
        system_at: Callable[[np.ndarray], Any],
        full_column: Callable[[np.ndarray, int, float], np.ndarray],
        n_residuals: int,
        *,
        step: float = 1e-5,
        full_step: float = 1e-3,
    ) -> np.ndarray:
        """The Jacobian ``d r / d x`` (``n_residuals`` x ``len(x)``).

        Parameters
        ----------
        x
            Scaled parameters in [0, 1].
        features, rows, scale
            Residual ``rows[k]`` is ``(measured - features[k]) / scale[k]``; the other
            residuals do not depend on the model.
        system_at
            Assembled system for scaled parameters.
        full_column
            ``full_column(x, j, h)``: the finite-difference column by full evaluations
            (the fallback).
        step
            Forward step of the local columns in scaled units (backwards at the upper
            bound). The local estimates are smooth in the parameters (fixed speeds, no
            iteration to a tolerance), so the step can be small: 1e-5 of the range moves
            a feature by thousandths of an rpm, well inside the window.
        full_step
            Step of a fallback column (full evaluations refine features to ``rpm_tol``
            only, so they need a step that moves them by much more).
        """
        n = len(x)
        jac = np.zeros((n_residuals, n))
        if not features:
            return jac
        shape: list[float] = []
        base = self.locate(system_at(x), features, shape)
        for j in range(n):
            h = step if x[j] + step <= 1.0 else -step
            xj = np.array(x, dtype=float)
            xj[j] += h
            vals = None if base is None else self.locate(system_at(xj), features, shape)
            if vals is None:
                self.n_fallbacks += 1
                jac[:, j] = full_column(x, j, full_step if x[j] + full_step <= 1.0 else -full_step)
                continue
            self.n_columns += 1
            jac[rows, j] = -(vals - base) / h / scale
        return jac
