"""Pair measured and predicted features: resonances by order, probe/direction and speed;
unstable ranges by overlap (Jaccard) or, without overlap, by proximity.

Assignment is optimal (:func:`scipy.optimize.linear_sum_assignment`) within each order,
so one predicted feature pairs with at most one measured feature. Unpaired features are
returned with status ``"measured_only"`` / ``"predicted_only"``: they are findings.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rotorlab.correlate.result import RangePair, ResonancePair
from rotorlab.features import Resonance, UnstableRange

_BIG = 1e12


def _direction_ok(m: Resonance, p: Resonance, tol_deg: float) -> bool:
    if m.probe == "any":
        return True
    if m.probe == p.probe:
        return True
    if math.isfinite(m.direction_deg) and math.isfinite(p.direction_deg):
        return abs((m.direction_deg - p.direction_deg + 180.0) % 360.0 - 180.0) <= tol_deg
    return False


def merge_probes(resonances: Sequence[Resonance], *, tol_pct: float = 1.0) -> list[Resonance]:
    """One resonance per order and speed cluster (peaks of the same mode at several probes):
    within ``tol_pct`` of each other, the largest amplitude represents the cluster (its
    probe is kept; ``band_rpm`` spans the cluster's speeds when they differ)."""
    out: list[Resonance] = []
    for order in sorted({r.order for r in resonances}):
        rs = sorted((r for r in resonances if r.order == order), key=lambda r: r.speed_rpm)
        cluster: list[Resonance] = []
        for r in rs + [None]:
            if (
                r is not None
                and cluster
                and abs(r.speed_rpm - cluster[0].speed_rpm)
                <= (tol_pct / 100.0 * cluster[0].speed_rpm)
            ):
                cluster.append(r)
                continue
            if cluster:
                out.append(
                    max(
                        cluster,
                        key=lambda c: c.amplitude_m if not math.isnan(c.amplitude_m) else -1.0,
                    )
                )
            cluster = [r] if r is not None else []
    return sorted(out, key=lambda r: (r.speed_rpm, r.order))


def pair_resonances(
    measured: Sequence[Resonance],
    predicted: Sequence[Resonance],
    *,
    max_error_pct: float = 20.0,
    direction_tol_deg: float = 5.0,
    speed_range_rpm: tuple[float, float] | None = None,
    orders: Sequence[int] | None = None,
) -> list[ResonancePair]:
    """Pair resonances (same order; same probe, or direction within ``direction_tol_deg``;
    measured probe ``"any"`` pairs with every probe, the predicted peaks of one mode at
    several probes counting once: :func:`merge_probes`).

    Parameters
    ----------
    max_error_pct
        Farther than this (relative to predicted) is not a pair.
    speed_range_rpm
        Predicted resonances outside it are not reported as ``predicted_only``.
    orders
        Orders in which unpaired predicted resonances are findings (default: the orders
        of the measured resonances).

    Returns
    -------
    list[ResonancePair]
        Paired (``error_rpm = measured - predicted``, ``error_pct`` relative to
        predicted), then unpaired measured, then unpaired predicted; sorted by speed.
    """
    from scipy.optimize import linear_sum_assignment

    orders = sorted({r.order for r in measured}) if orders is None else list(orders)
    any_dir = any(m.probe == "any" for m in measured)
    cand = merge_probes(predicted) if any_dir else list(predicted)
    pairs: list[ResonancePair] = []
    used_p: set[int] = set()
    used_m: set[int] = set()
    for order in sorted({r.order for r in measured} | {r.order for r in cand}):
        mi = [i for i, r in enumerate(measured) if r.order == order]
        pi = [j for j, r in enumerate(cand) if r.order == order]
        if not mi or not pi:
            continue
        cost = np.full((len(mi), len(pi)), _BIG)
        for a, i in enumerate(mi):
            for b, j in enumerate(pi):
                m, p = measured[i], cand[j]
                if not _direction_ok(m, p, direction_tol_deg):
                    continue
                err = abs(m.speed_rpm - p.speed_rpm) / p.speed_rpm * 100.0
                if err <= max_error_pct:
                    cost[a, b] = err
        rows, cols = linear_sum_assignment(cost)
        for a, b in zip(rows, cols, strict=True):
            if cost[a, b] >= _BIG:
                continue
            m, p = measured[mi[a]], cand[pi[b]]
            used_m.add(mi[a])
            used_p.add(pi[b])
            e = m.speed_rpm - p.speed_rpm
            pairs.append(ResonancePair(m, p, e, 100.0 * e / p.speed_rpm, "paired"))
    for i, m in enumerate(measured):
        if i not in used_m:
            pairs.append(ResonancePair(m, None, math.nan, math.nan, "measured_only"))
    lo, hi = speed_range_rpm if speed_range_rpm is not None else (-math.inf, math.inf)
    for j, p in enumerate(cand):
        if j not in used_p and p.order in orders and lo <= p.speed_rpm <= hi:
            pairs.append(ResonancePair(None, p, math.nan, math.nan, "predicted_only"))

    def key(pr: ResonancePair) -> tuple:
        r = pr.measured or pr.predicted
        return (r.speed_rpm, r.order, pr.status)

    return sorted(pairs, key=key)


def jaccard(a: tuple[float, float], b: tuple[float, float]) -> float:
    """|a ∩ b| / |a ∪ b| of two speed intervals (0 when disjoint)."""
    inter = max(0.0, min(a[1], b[1]) - max(a[0], b[0]))
    union = max(a[1], b[1]) - min(a[0], b[0])
    return inter / union if union > 0 else 0.0


def pair_ranges(
    measured: Sequence[UnstableRange],
    predicted: Sequence[UnstableRange],
    *,
    speed_range_rpm: tuple[float, float] | None = None,
) -> list[RangePair]:
    """Pair unstable ranges: overlapping ranges by the largest Jaccard overlap; a range
    without overlap pairs with the nearest one when their gap is smaller than the wider
    range (edge errors then say by how much it missed, Jaccard is 0).

    ``lo_error_rpm``/``hi_error_rpm`` are measured minus predicted edges. Predicted ranges
    outside ``speed_range_rpm`` are not reported as ``predicted_only``.
    """
    from scipy.optimize import linear_sum_assignment

    pairs: list[RangePair] = []
    used_m: set[int] = set()
    used_p: set[int] = set()
    if measured and predicted:
        cost = np.full((len(measured), len(predicted)), _BIG)
        for i, m in enumerate(measured):
            for j, p in enumerate(predicted):
                jac = jaccard((m.lo_rpm, m.hi_rpm), (p.lo_rpm, p.hi_rpm))
                gap = max(p.lo_rpm - m.hi_rpm, m.lo_rpm - p.hi_rpm, 0.0)
                width = max(m.hi_rpm - m.lo_rpm, p.hi_rpm - p.lo_rpm)
                if jac > 0:
                    cost[i, j] = 1.0 - jac
                elif gap < width:
                    cost[i, j] = 1.0 + gap / width
        rows, cols = linear_sum_assignment(cost)
        for i, j in zip(rows, cols, strict=True):
            if cost[i, j] >= _BIG:
                continue
            m, p = measured[i], predicted[j]
            used_m.add(int(i))
            used_p.add(int(j))
            pairs.append(
                RangePair(
                    m,
                    p,
                    m.lo_rpm - p.lo_rpm,
                    m.hi_rpm - p.hi_rpm,
                    jaccard((m.lo_rpm, m.hi_rpm), (p.lo_rpm, p.hi_rpm)),
                    "paired",
                )
            )
    for i, m in enumerate(measured):
        if i not in used_m:
            pairs.append(RangePair(m, None, math.nan, math.nan, 0.0, "measured_only"))
    lo, hi = speed_range_rpm if speed_range_rpm is not None else (-math.inf, math.inf)
    for j, p in enumerate(predicted):
        if j not in used_p and p.hi_rpm >= lo and p.lo_rpm <= hi:
            pairs.append(RangePair(None, p, math.nan, math.nan, 0.0, "predicted_only"))
    return sorted(pairs, key=lambda pr: (pr.measured or pr.predicted).lo_rpm)


def edge_errors(pairs: Sequence[RangePair], *, include_open: bool = False) -> np.ndarray:
    """Edge errors [rpm] of the paired ranges (open edges left out unless asked)."""
    out = []
    for pr in pairs:
        if pr.status != "paired":
            continue
        m, p = pr.measured, pr.predicted
        if include_open or not (m.open_lo or p.open_lo):
            out.append(pr.lo_error_rpm)
        if include_open or not (m.open_hi or p.open_hi):
            out.append(pr.hi_error_rpm)
    return np.array(out, dtype=float)


def rms(x: np.ndarray) -> float:
    """Root mean square (NaN for no values)."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x**2))) if x.size else math.nan
