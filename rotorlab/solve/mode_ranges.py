"""Unstable ranges of each growing mode over a speed grid (shared by the full and the
reduced stability sweeps)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.optimize

from rotorlab.solve.speed_results import SpeedEigen


def folded_eigenvalues(lam: np.ndarray) -> np.ndarray:
    """Eigenvalues as ``Re + j|Im|``, conjugate duplicates removed (any method's set)."""
    f = lam.real + 1j * np.abs(lam.imag)
    f = f[np.lexsort((f.imag, f.real))]
    keep = [0] if f.size else []
    for i in range(1, f.size):
        if abs(f[i] - f[keep[-1]]) > 1e-9 * max(1.0, abs(f[i])):
            keep.append(i)
    return f[keep]


def mode_ranges(
    w: np.ndarray,
    eigs: list[SpeedEigen],
    kth_growth: Callable[[float, int], float],
    thr: float,
    xtol: float,
    known_edges: dict[int, float] | None = None,
) -> list[dict[str, Any]]:
    """Unstable ranges of each growing mode (ranges of different modes may overlap).

    The growing eigenvalues (``Re > thr``; conjugates folded to ``Im >= 0``) are chained from grid point
    to grid point by continuity of the eigenvalue (linear extrapolation, linear
    assignment). Where their number changes between two grid points, the edge is
    the root of the k-th largest growth rate (:func:`scipy.optimize.brentq`), so
    each chain's ends are refined without having to follow mode shapes through
    the eigenvalue collisions at the range edges. ``kth_growth(om, k)`` is the k-th largest
    growth rate at ``om`` minus ``thr`` (the function whose roots are the edges).
    """

    def growing(e: SpeedEigen) -> np.ndarray:
        lam = folded_eigenvalues(np.asarray(e.eigenvalues))
        return lam[lam.real > thr]

    sets = [growing(e) for e in eigs]
    chains: list[dict[str, Any]] = []
    active: list[dict[str, Any]] = []
    for s_, cur in enumerate(sets):
        still: list[dict[str, Any]] = []
        used: set[int] = set()
        if active and cur.size:
            pred = []
            for ch in active:
                h = ch["hist"]
                if len(h) >= 2 and s_ >= 2:
                    slope = (h[-1] - h[-2]) / (w[s_ - 1] - w[s_ - 2])
                    pred.append(h[-1] + slope * (w[s_] - w[s_ - 1]))
                else:
                    pred.append(h[-1])
            cost = np.abs(np.asarray(pred)[:, None] - cur[None, :])
            rows, cols = scipy.optimize.linear_sum_assignment(cost)
            for r, c in zip(rows, cols, strict=True):
                ch = active[r]
                ch["hist"].append(cur[c])
                ch["last"] = s_
                still.append(ch)
                used.add(int(c))
        chains.extend(ch for ch in active if ch not in still)
        active = still
        for c in range(cur.size):
            if c not in used:
                active.append({"first": s_, "last": s_, "hist": [cur[c]]})
    chains.extend(active)

    roots: dict[int, list[float]] = {}

    def edges_in(i: int) -> list[float]:
        if i not in roots:
            n0, n1 = sets[i].size, sets[i + 1].size
            if known_edges and i in known_edges and {n0, n1} == {0, 1}:
                # the only growing mode appears/disappears: the edge of the union range
                roots[i] = [known_edges[i]]
                return roots[i]
            found = []
            for k in range(min(n0, n1), max(n0, n1)):
                try:
                    found.append(
                        float(
                            scipy.optimize.brentq(kth_growth, w[i], w[i + 1], args=(k,), xtol=xtol)
                        )
                    )
                except ValueError:
                    found.append(float(0.5 * (w[i] + w[i + 1])))
            roots[i] = sorted(found)
        return roots[i]

    out: list[dict[str, Any]] = []
    for ch in chains:
        i0, i1 = ch["first"], ch["last"]
        lo = float(w[0])
        if i0 > 0:
            r = edges_in(i0 - 1)
            lo = r[0] if r else float(0.5 * (w[i0 - 1] + w[i0]))
        hi = float(w[-1])
        if i1 < w.size - 1:
            r = edges_in(i1)
            hi = r[-1] if r else float(0.5 * (w[i1] + w[i1 + 1]))
        out.append(
            {
                "range_rad_s": (lo, hi),
                "open_ends": (i0 == 0, i1 == w.size - 1),
                "max_growth_1_per_s": float(max(np.real(ch["hist"]))),
            }
        )
    out.sort(key=lambda d: d["range_rad_s"])
    return out
