"""Campbell lines of periodic systems: Hill exponents tracked with their harmonic copies.

A Floquet exponent ``lambda`` of a ``pi / Omega``-periodic system is defined modulo
``j 2 Omega``: the free vibration of that mode contains the lines ``Im(lambda) + 2 u
Omega`` with displacement energies ``e_u`` (the Hill eigenvector's harmonic content,
``SpeedEigen.info["harmonic_energy"]``). Which copy a Hill solver reports as "basic"
may jump from one speed to the next (at low speed, near veering of two modes whose
lines are ``2 Omega`` apart), and a Campbell diagram drawn from the basic copies then
jumps too. The rule used here:

* every mode offers its copies whose line holds at least ``LINE_SHARE_MIN`` of its
  displacement energy (always at least its dominant line); lines at negative frequency
  are folded to ``|Im|`` (the same real motion);
* branches are continued by a linear assignment between the predicted value of each
  branch (linear extrapolation) and the offered copies (cost: distance to the nearest
  copy of a mode over that mode's distance to its nearest neighbour), so a branch keeps
  following one physical line whichever copy is basic; a new branch starts at the
  mode's dominant line;
* a branch that ends where a branch starting at the next speed continues it shifted by
  ``2 u Omega`` (``u = +-1, +-2``; unshifted it would not continue it) followed a copy
  of that mode ``u`` harmonics away from the mode's own line (at low speed, where the
  energy is spread, a new branch starts on whichever copy dominates): its points are
  moved to the copy the later branch follows and the two branches joined, latest
  hand-over first. The line is then drawn from the well-defined, high-speed side down
  to where it holds ``LINE_SHARE_MIN`` of the energy, not as a fragment ``2 Omega``
  below or above it (the exponents are unchanged: only which copy is shown);
* a point is *defined* (drawn) where its line holds at least ``LINE_SHARE_MIN`` of the
  mode's energy: at very low speed the modes of a non-circular shaft are spread over
  many lines (the frozen rotor's frequency changes with its angle) and no single line
  is drawn;
* the ``2 Omega`` sideband of a branch below ``2 Omega`` is the line ``2 Omega - f`` (the
  copy one harmonic below, folded; the thesis lists these as eigenvalues, Table 7.2);
  it is defined where that line holds at least ``SIDEBAND_SHARE_MIN`` of the energy.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

#: Share of a mode's displacement energy a line needs to be offered, tracked and drawn.
LINE_SHARE_MIN = 0.2
#: Share of the mode's energy the ``2 Omega`` sideband line needs to be drawn.
SIDEBAND_SHARE_MIN = 0.01
#: A branch continues only within this many rad/s per rad/s of speed step of its
#: prediction (sideband-like lines move at 2, mode veering and tongue edges measured
#: below 4 on the bundled models) ...
GATE_SLOPE = 6.0
#: ... plus this fraction of the predicted frequency.
GATE_REL = 0.02


def fold_with_energy(
    lam: np.ndarray, energy: np.ndarray, modes: np.ndarray | None, whirl: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Exponents folded to ``Im >= 0`` (conjugate duplicates removed), harmonic energies
    mirrored for the conjugated ones (``conj(lambda + j 2 u Omega) = conj(lambda) - j 2 u
    Omega``), modes conjugated with them."""
    neg = lam.imag < 0
    vals = np.where(neg, np.conj(lam), lam)
    en = np.where(neg[None, :], energy[::-1, :], energy)
    vecs = None if modes is None else np.where(neg[None, :], np.conj(modes), modes)
    order = np.lexsort((vals.real, vals.imag))
    keep: list[int] = []
    for i in order:
        if keep and abs(vals[i] - vals[keep[-1]]) <= 1e-9 * max(1.0, abs(vals[i])):
            continue
        keep.append(int(i))
    k = np.array(keep, dtype=int)
    return vals[k], en[:, k], None if vecs is None else vecs[:, k], whirl[k]


def _copies(
    lam: complex, en: np.ndarray, omega: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offered copies (folded values) of one mode, their shares and sideband blocks.

    The third array is the block index of each copy's ``2 Omega - f`` line: one below
    the copy (``u - 1``), or one above when the copy was folded (``Im < 0``).
    """
    U = (en.size - 1) // 2
    u = np.arange(-U, U + 1)
    ok = en >= LINE_SHARE_MIN
    ok[int(np.argmax(en))] = True
    c = lam + 2j * omega * u[ok]
    folded = c.imag < 0
    side = np.flatnonzero(ok) + np.where(folded, 1, -1)
    return np.where(folded, np.conj(c), c), en[ok], side


def track_lines(
    speeds: np.ndarray, vals: list[np.ndarray], energies: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Branches of displayed lines across speeds (rule in the module docstring).

    Parameters
    ----------
    speeds
        (S,) speeds [rad/s].
    vals
        Per speed, the (K,) folded exponents.
    energies
        Per speed, their (2U+1, K) harmonic energy fractions (U may vary).

    Returns
    -------
    idx, values, share, side_share
        (S, B) index into ``vals[s]`` (-1: absent), displayed values (NaN: absent), the
        displayed line's share of the mode's energy, and the share of its ``2 Omega - f``
        line (0 where there is no such block).

    Notes
    -----
    A branch is continued only by a copy within ``GATE_SLOPE`` speed steps (rad/s per
    rad/s) plus ``GATE_REL`` of its predicted value; otherwise it ends there and the
    unmatched line starts a new branch (no strokes across the diagram). Branches that
    hand over to a copy of themselves are then joined (:func:`_merge_copy_jumps`).
    """
    S = len(vals)
    cols: list[dict[int, tuple[int, complex, float, float]]] = []  # per branch: s -> entry
    for s in range(S):
        om = float(speeds[s])
        cands = [_copies(vals[s][k], energies[s][:, k], om) for k in range(len(vals[s]))]
        K = len(cands)
        live = []
        pred = []
        for b, col in enumerate(cols):
            if s - 1 not in col:
                continue
            p1 = col[s - 1][1]
            if s - 2 in col:
                h0 = speeds[s - 1] - speeds[s - 2]
                p1 = p1 + (p1 - col[s - 2][1]) / h0 * (speeds[s] - speeds[s - 1])
            live.append(b)
            pred.append(p1)
        matched: set[int] = set()
        if live and K:
            base = np.array([c[int(np.argmax(e))] for c, e, _ in cands])
            gap = np.abs(base[:, None] - base[None, :])
            gap[np.diag_indices_from(gap)] = np.inf
            near = gap.min(axis=1) if K > 1 else np.ones(K)
            scale = np.maximum(np.where(np.isfinite(near), near, 1.0), 1e-6 * np.abs(base) + 1e-9)
            cost = np.zeros((len(live), K))
            pick = np.zeros((len(live), K), dtype=int)
            dist = np.zeros((len(live), K))
            for r, p in enumerate(pred):
                for k, (c, _, _) in enumerate(cands):
                    d = np.abs(c - p)
                    j = int(np.argmin(d))
                    cost[r, k], pick[r, k], dist[r, k] = d[j] / scale[k], j, d[j]
            rows, kk = scipy.optimize.linear_sum_assignment(cost)
            step = float(speeds[s] - speeds[s - 1])
            for r, k in zip(rows, kk, strict=True):
                if dist[r, k] > GATE_SLOPE * step + GATE_REL * abs(pred[r]):
                    continue  # no line of this mode near the branch: the branch ends
                c, e, sb = cands[k]
                j = pick[r, k]
                cols[live[r]][s] = (
                    int(k),
                    c[j],
                    float(e[j]),
                    _side_share(energies[s][:, k], sb[j]),
                )
                matched.add(int(k))
        for k, (c, e, sb) in enumerate(cands):
            if k in matched:
                continue
            j = int(np.argmax(e))
            cols.append({s: (k, c[j], float(e[j]), _side_share(energies[s][:, k], sb[j]))})
    cols = _merge_copy_jumps(speeds, vals, energies, cols)
    B = len(cols)
    idx = -np.ones((S, B), dtype=int)
    out = np.full((S, B), complex(np.nan, np.nan))
    share = np.zeros((S, B))
    side = np.zeros((S, B))
    for b, col in enumerate(cols):
        for s, (k, v, sh, sd) in col.items():
            idx[s, b], out[s, b], share[s, b], side[s, b] = k, v, sh, sd
    return idx, out, share, side


def _merge_copy_jumps(
    speeds: np.ndarray, vals: list[np.ndarray], energies: list[np.ndarray], cols: list[dict]
) -> list[dict]:
    """Branches that hand over to a copy of themselves, merged (rule: module docstring).

    A branch ending at speed ``s - 1`` whose linear continuation, shifted by ``2 u
    Omega`` (``u != 0``, ``|u| <= 2``), lies within the gate of a branch starting at
    ``s`` (and unshifted does not) followed the mode's copy ``u`` harmonics away from
    its line: its points are moved to that copy (share and sideband share of the
    copy's line) and joined to the later branch. Latest hand-overs first, so chains
    of fragments join one by one.
    """
    cols = [dict(c) for c in cols]
    merged = True
    while merged:
        merged = False
        ends = sorted(range(len(cols)), key=lambda b: -max(cols[b]) if cols[b] else 0)
        starts: dict[int, list[int]] = {}
        for b, col in enumerate(cols):
            if col:
                starts.setdefault(min(col), []).append(b)
        for a in ends:
            col = cols[a]
            if not col:
                continue
            s1 = max(col)
            s = s1 + 1
            if s >= len(vals) or s not in starts:
                continue
            p = col[s1][1]
            if s1 - 1 in col:
                p = p + (p - col[s1 - 1][1]) / (speeds[s1] - speeds[s1 - 1]) * (
                    speeds[s] - speeds[s1]
                )
            om = float(speeds[s])
            gate = GATE_SLOPE * float(speeds[s] - speeds[s1]) + GATE_REL * abs(p)
            for b in starts[s]:
                if b == a:
                    continue
                f = cols[b][s][1].imag
                if abs(f - p.imag) <= gate:
                    continue  # a gap in one line, not a copy jump
                u = round((f - p.imag) / (2.0 * om))
                if not 1 <= abs(u) <= 2 or abs(f - p.imag - 2 * u * om) > gate:
                    continue
                moved = {
                    t: _shifted(vals[t], energies[t], float(speeds[t]), e, u)
                    for t, e in col.items()
                }
                if any(m is None for m in moved.values()):
                    continue
                cols[b].update(moved)
                cols[a] = {}
                merged = True
                break
            if merged:
                break
    return [c for c in cols if c]


def _shifted(vals: np.ndarray, energy: np.ndarray, omega: float, entry: tuple, u: int):
    """``entry`` (mode, value, share, sideband share) moved ``u`` harmonics up in
    frequency; None if that line would be at negative frequency or outside the blocks."""
    k, v = entry[0], entry[1]
    en = energy[:, k]
    U = (en.size - 1) // 2
    lam = vals[k]
    # the drawn line is lam + j 2 n Omega, or its conjugate (folded): find n
    n = round((v.imag - lam.imag) / (2.0 * omega))
    folded = not np.isclose(v, lam + 2j * omega * n, rtol=1e-9, atol=1e-12)
    if folded:
        n = round((-v.imag - lam.imag) / (2.0 * omega))
    n_new = n - u if folded else n + u
    if not -U <= n_new <= U:
        return None
    c = lam + 2j * omega * n_new
    if (c.imag < 0) != folded or c.imag == 0:
        return None
    block = n_new + U
    side = block + (1 if folded else -1)
    return (k, np.conj(c) if folded else c, float(en[block]), _side_share(en, side))


def _side_share(en: np.ndarray, block: int) -> float:
    return float(en[block]) if 0 <= block < en.size else 0.0


def campbell_lines(
    speeds: np.ndarray, eigs: list, whirls: list[np.ndarray], *, sidebands: bool = True
) -> dict:
    """Tracked lines of fixed-frame Hill results (``SpeedEigen`` with
    ``info["harmonic_energy"]``), with their sidebands: the arrays of a
    :class:`~rotorlab.solve.results.CampbellResult` (``eigenvalues``, ``whirl``, ``modes``,
    ``defined``) and the ``rule`` text."""
    w = np.asarray(speeds, dtype=float)
    folded = [
        fold_with_energy(
            np.asarray(e.eigenvalues), np.asarray(e.info["harmonic_energy"]), e.modes, wl
        )
        for e, wl in zip(eigs, whirls, strict=True)
    ]
    idx, lam, share, side_share = track_lines(w, [f[0] for f in folded], [f[1] for f in folded])
    S, B = idx.shape
    whirl = np.full((S, B), "", dtype=object)
    ndof = eigs[0].modes.shape[0] if all(e.modes is not None for e in eigs) else 0
    modes = np.full((S, ndof, B), complex(np.nan, np.nan)) if ndof else None
    for s, (_, _, vecs, wl) in enumerate(folded):
        for b in np.flatnonzero(idx[s] >= 0):
            whirl[s, b] = wl[idx[s, b]]
            if modes is not None:
                modes[s, :, b] = vecs[:, idx[s, b]]
    defined = np.isfinite(lam) & (share >= LINE_SHARE_MIN)
    if sidebands:
        two = 2.0 * w[:, None]
        below = np.isfinite(lam) & (lam.imag > 0) & (lam.imag < two) & (w[:, None] > 0)
        side = np.where(below, lam.real + 1j * (two - lam.imag), complex(np.nan, np.nan))
        keep = np.flatnonzero(np.any(below, axis=0))
        lam = np.concatenate([lam, side[:, keep]], axis=1)
        whirl = np.concatenate(
            [whirl, np.where(below[:, keep], "sideband", "").astype(object)], axis=1
        )
        defined = np.concatenate(
            [defined, below[:, keep] & (side_share[:, keep] >= SIDEBAND_SHARE_MIN)], axis=1
        )
        if modes is not None:
            modes = np.concatenate(
                [modes, np.full((S, ndof, keep.size), complex(np.nan, np.nan))], axis=2
            )
    return {
        "eigenvalues": lam,
        "whirl": whirl,
        "modes": modes,
        "defined": defined,
        "rule": "rotorlab.solve.lines (harmonic copies tracked, copy hand-overs joined; "
        f"share >= {LINE_SHARE_MIN} drawn, sidebands >= {SIDEBAND_SHARE_MIN})",
    }
