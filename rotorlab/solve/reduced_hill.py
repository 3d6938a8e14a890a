"""Reduced Hill with full-order refinement: one speed of a fast periodic sweep.

The modal reduction of :mod:`rotorlab.solve.reduction` (Galerkin projection on the
lowest averaged modes plus attachment modes) finds *which* eigenvalues there are at a
speed: the reduced Hill matrix (size ``2 m (2U + 1)``, ``m`` a few modes) is solved
completely, the basic copies are the eigenvectors whose displacement energy lives in
harmonic block ``u = 0``, and the truncation ``U`` is raised until the watched
eigenvalues (``|lambda| <= cutoff``) change by less than ``tol`` from ``U`` to ``U + 1``
(the reduced model's own convergence, capped at ``u_max``).

Each watched eigenvalue is then *refined on the full model* by Newton's method on the
full second-order Hill operator at the same ``U``::

    Z(lambda)[u, v] = s_v^2 M_{u-v} + s_v C_{u-v} + K_{u-v},   s_v = lambda + j 2 v Omega,

(block-banded, ``n (2U + 1)`` unknowns: a banded LU per step instead of the dense
``2n(2U+1)`` eigenproblem), started from the expanded reduced eigenvector: the
inverse iteration ``y = Z^-1 Z' x``, ``lambda <- lambda - (w^H x)/(w^H y)``, which
converges quadratically. The result is the eigenvalue of the full truncated Hill
problem (the one dense full-order Hill computes), so the reduction's error is removed,
not only estimated; its size (the total Newton correction) and the last Newton step
(the remaining error) are reported in ``info``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse
from scipy.linalg.lapack import zgbtrf, zgbtrs

from rotorlab.model.system import PeriodicSystem
from rotorlab.solve.hill_eigenproblem import hill_eig, hill_eigenproblem
from rotorlab.solve.reduced_continuation import (
    continue_pairs,
)
from rotorlab.solve.reduced_truncation import (
    pad_blocks,
)
from rotorlab.solve.reduction import Reduction, reduce_system
from rotorlab.solve.speed_results import SpeedEigen

#: default number of retained averaged modes (plus attachment modes)
DEFAULT_MODES = 8
#: relative step below which a refined eigenvalue counts as converged
REFINE_TOL = 1e-10
#: refinement steps per LU (at most) ...
REFINE_STEPS = 8
#: ... while each step is at most this fraction of the previous one (else the LU is renewed)
REFINE_CONTRACTION = 0.1
#: ... and LU renewals at the current eigenvalue estimate when they did not converge
REFINE_RESTARTS = 4
#: the truncation check watches |lambda| <= WINDOW_FACTOR * 2 Omega (U + 1)
WINDOW_FACTOR = 2.0
#: relative size of the moved starts tried when a refinement stalls
EPS_REL = 1e-3


@dataclass
class ReducedHill:
    """Reduced model of a periodic system plus the full model it refines on.

    Attributes
    ----------
    system
        Full periodic system (fixed frame).
    reduction
        Its Galerkin reduction.
    cutoff_rad_s
        Watched range: eigenvalues with ``|lambda| <= cutoff_rad_s`` are converged in U,
        refined on the full model and reported (default: half the ``n_modes``-th Ritz
        frequency; modes near the truncation are not represented well enough to start
        Newton from).
    """

    system: PeriodicSystem
    reduction: Reduction
    cutoff_rad_s: float
    hamiltonian: bool = False
    _ops: dict = field(default_factory=dict, repr=False)
    _proj: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def build(
        cls,
        system: PeriodicSystem,
        *,
        n_modes: int = DEFAULT_MODES,
        cutoff_rad_s: float | None = None,
    ) -> ReducedHill:
        """Reduce ``system`` to ``n_modes`` averaged modes (plus attachment modes)."""
        n_modes = int(min(n_modes, system.ndof))
        red = reduce_system(system, n_modes)
        wk = np.sort(red.frequencies_rad_s)
        cut = 0.5 * float(wk[min(n_modes, wk.size) - 1]) if cutoff_rad_s is None else cutoff_rad_s
        return cls(
            system=system, reduction=red, cutoff_rad_s=float(cut), hamiltonian=_conservative(system)
        )

    # ---------------------------------------------------------------- reduced model

    def reduced_spectrum(
        self, omega: float, U: int, *, vectors: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Every eigenvalue (and eigenvector) of the reduced Hill matrix at truncation U."""
        A, B = hill_eigenproblem(self.reduction.system, omega, U)
        return hill_eig(A, B, U, vectors=vectors)

    def truncation_error(self, e: SpeedEigen, *, checked: list | None = None) -> float:
        """Full-order truncation check of a refined result at U.

        Each eigenpair inside the harmonic window ``|lambda| <= 4 Omega (U + 1)`` (the
        window of :func:`rotorlab.solve.hill.eigen_hill`'s test; at least the lowest
        eigenvalue) is refined again at U + 1 (its vector padded with zero blocks); the
        largest relative change is returned. ``checked``: a list that receives the refined
        pairs at U + 1 (per eigenvalue, None outside the window).
        """
        U = int(e.info["harmonics"])
        n = self.system.ndof
        blocks = e.info["blocks"]
        lam_all = np.asarray(e.eigenvalues)
        if lam_all.size == 0:
            return 0.0
        window = max(WINDOW_FACTOR * 2.0 * e.omega * (U + 1), float(np.min(np.abs(lam_all))))
        err = 0.0
        found: list = [None] * lam_all.size
        for a, lam in enumerate(lam_all):
            if abs(lam) > window:
                continue
            x = np.zeros((2 * U + 3, n), dtype=complex)
            x[1:-1] = blocks[:, :, a]
            lam1, x1, _, _ = self.refine(e.omega, U + 1, lam, x.reshape(-1))
            found[a] = (lam1, x1.reshape(2 * U + 3, n))
            err = max(err, abs(lam1 - lam) / max(abs(lam1), e.omega, 1e-300))
        if checked is not None:
            checked[:] = found
        return float(err)

    def eigen_converged(
        self,
        omega: float,
        start: int,
        *,
        tol: float,
        u_max: int,
        check: bool = True,
        refine: bool = False,
        guess: Callable[[complex], int] | None = None,
        checked: list | None = None,
    ) -> tuple[SpeedEigen, int]:
        """:meth:`eigen` at the smallest U >= ``start`` that passes the full-order
        truncation check (:meth:`truncation_error` <= ``tol``), capped at ``u_max``.

        Returns the result (``info["converged"]``, ``info["convergence_error"]``) and the
        U to start the next speed with (one lower when the check passed by a factor 100).
        With ``check=False`` the result at ``start`` is returned unchecked (``converged``
        None), refined on the full model only with ``refine=True`` (then at the per-eigenvalue
        truncations ``guess`` gives, see :meth:`eigen`). ``checked`` receives the last
        check's refined pairs at U + 1 (:meth:`truncation_error`).
        """
        U = int(min(max(start, 1), u_max))
        while True:
            if not check:
                e = self.eigen(omega, U, refine=refine, guess=guess)
                e.info["converged"], e.info["convergence_error"] = None, None
                return e, U
            e = self.eigen(omega, U, refine=True)
            err = self.truncation_error(e, checked=checked)
            if err <= tol or U >= u_max:
                break
            U += 1
        e.info["converged"], e.info["convergence_error"] = bool(err <= tol), err
        nxt = max(1, U - 1) if err <= 1e-2 * tol else U
        return e, nxt

    # ---------------------------------------------------------------- full model

    def _pattern(self, U: int) -> dict:
        """Speed-independent structure of the full Hill operator at truncation U.

        The FE half-bandwidth ``b_fe`` of the coefficient matrices (over every term) makes
        the operator banded with ``hmax n + b_fe`` in harmonic-major order (``u n + i``) and
        ``b_fe nb + hmax`` in DOF-major order (``i nb + u``); the banded LU uses the
        narrower one. Held: that order, the LAPACK band-storage positions and the CSR
        structure of the stacked ``[A2; A1; A0]`` of every entry of the blocks
        ``(u, v = u - k)`` inside the FE band.
        """
        key = ("pattern", int(U))
        pat = self._ops.get(key)
        if pat is not None:
            return pat
        sysm = self.system
        n = sysm.ndof
        terms = [a for pm in (sysm.M, sysm.C, sysm.K) for a in pm.terms.values()]
        hsys = max((pm.max_harmonic for pm in (sysm.M, sysm.C, sysm.K)), default=0)
        hmax = min(hsys, 2 * U)
        nb = 2 * U + 1
        N = n * nb
        b_fe = 0
        for a in terms:
            i, j = np.nonzero(a)
            if i.size:
                b_fe = max(b_fe, int(np.max(np.abs(i - j))))
        bw_h, bw_d = hmax * n + b_fe, b_fe * nb + hmax
        idx = np.arange(N)
        if bw_d < bw_h:
            bw = bw_d
            pos = (idx % n) * nb + idx // n  # original (u n + i) -> band index (i nb + u)
        else:
            bw, pos = bw_h, idx
        perm = np.empty(N, dtype=int)
        perm[pos] = idx
        ii, jj = np.nonzero(np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= b_fe)
        ks = np.arange(-hmax, hmax + 1)
        kv = [(k, v) for k in ks for v in range(nb) if 0 <= v + k < nb]
        k_of = np.array([k for k, _ in kv], dtype=int)
        v_of = np.array([v for _, v in kv], dtype=int)
        rows = ((v_of + k_of)[:, None] * n + ii[None, :]).ravel()
        cols = (v_of[:, None] * n + jj[None, :]).ravel()
        pr, pc = pos[rows], pos[cols]
        # into the band without its bw fill-in rows, (3, 2 bw + 1, N) raveled, q = 0, 1, 2
        core_flat = np.concatenate([(q * (2 * bw + 1) + bw + pr - pc) * N + pc for q in range(3)])
        # CSR of the stacked [A2; A1; A0] (3N x N) in the band order (the refinement
        # works on vectors in that order): entries q, then (pair, pattern) order
        r3 = np.concatenate([q * N + pr for q in range(3)])
        c3 = np.tile(pc, 3)
        order = np.lexsort((c3, r3))
        indptr = np.zeros(3 * N + 1, dtype=np.int32)
        np.cumsum(np.bincount(r3, minlength=3 * N), out=indptr[1:])
        pat = {
            "n": n,
            "nb": nb,
            "N": N,
            "bw": bw,
            "pos": pos,
            "perm": perm,
            "ii": ii,
            "jj": jj,
            "ks": ks,
            "k_index": k_of + hmax,
            "v_shift": (v_of - U).astype(float),
            "core_flat": core_flat,
            "order": order,
            "indices": c3[order].astype(np.int32),
            "indptr": indptr,
        }
        self._ops[key] = pat
        return pat

    def _operator(self, omega: float, U: int) -> dict:
        key = ("op", float(omega), int(U))
        op = self._ops.get(key)
        if op is not None:
            return op
        pat = self._pattern(U)
        N, bw, ii, jj = pat["N"], pat["bw"], pat["ii"], pat["jj"]
        mats = self._ops.get(("matrices", float(omega)))
        if mats is None:
            mats = self.system.matrices(omega)
        Mk, Ck, Kk = mats

        def gather(parts: dict) -> np.ndarray:
            out = np.zeros((pat["ks"].size, ii.size), dtype=complex)
            for a, k in enumerate(pat["ks"]):
                if int(k) in parts:
                    out[a] = parts[int(k)][ii, jj]
            return out

        # Z(lambda) = lambda^2 A2 + lambda A1 + A0 with block (u, v) = s_v^2 M_{u-v} +
        # s_v C_{u-v} + K_{u-v}, s_v = lambda + d_v, d_v = j 2 v Omega; LAPACK band storage
        # (bw extra rows of fill-in workspace) in the band order
        kx = pat["k_index"]
        m_, c_, k_ = gather(Mk)[kx], gather(Ck)[kx], gather(Kk)[kx]
        d = (2j * omega * pat["v_shift"])[:, None]
        vals = np.stack([m_, 2.0 * d * m_ + c_, d * d * m_ + d * c_ + k_]).reshape(3, -1)
        core = np.zeros(3 * (2 * bw + 1) * N, dtype=complex)
        core[pat["core_flat"]] = vals.ravel()
        core = core.reshape(3, -1)  # the band of A2, A1, A0 without the fill-in rows
        stacked = scipy.sparse.csr_matrix(
            (vals.ravel()[pat["order"]], pat["indices"], pat["indptr"]), shape=(3 * N, N)
        )  # [A2; A1; A0]
        op = {"A": stacked, "core": core, "bw": bw, "N": N, "perm": pat["perm"], "pos": pat["pos"]}
        # every truncation of the last two speeds is kept (per-eigenvalue truncations, the
        # check at U + 1, a continuation's previous speed)
        speeds = list(dict.fromkeys(k[1] for k in self._ops if k[0] != "pattern"))
        if float(omega) not in speeds and len(speeds) >= 2:
            for k in [k for k in self._ops if k[0] != "pattern" and k[1] == speeds[0]]:
                del self._ops[k]
        self._ops[key] = op
        self._ops[("matrices", float(omega))] = mats
        return op

    def refine(
        self, omega: float, U: int, lam0: complex, x0: np.ndarray, *, tol: float = REFINE_TOL
    ) -> tuple[complex, np.ndarray, float, float]:
        """Full-order eigenpair of the truncated Hill operator nearest ``(lam0, x0)``.

        Residual inverse iteration (Neumaier 1985) on ``Z(lambda) = lambda^2 A2 + lambda A1
        + A0``: a banded LU of ``Z(sigma)``, ``sigma = lam0``; each step solves the scalar
        quadratic ``u^H Z(lambda) x = 0`` (``u = Z(sigma)^-H w``) for ``lambda`` and corrects
        ``x <- x - Z(sigma)^-1 Z(lambda) x``. It converges linearly at a rate proportional
        to ``|sigma - lambda*|``; when a step is not below ``REFINE_CONTRACTION`` times the
        previous one, or after ``REFINE_STEPS`` steps, the LU is renewed at the current
        ``lambda`` (up to ``REFINE_RESTARTS`` times).

        ``x0``: full-DOF displacement blocks (``(2U + 1) n``). Returns the eigenvalue, its
        vector, the total relative correction and the last relative step.
        """
        op = self._operator(omega, U)
        scale = max(abs(lam0), omega, 1e-300)
        # a start half-way between two eigenvalues of the full operator (near an eigenvalue
        # collision, where the reduced model's edge of a tongue differs from the full
        # one's) converges slowly: then starts moved off by EPS_REL |lambda| are tried
        eps = EPS_REL * scale
        best = None
        for shift in (0.0, eps, 1j * eps, -1j * eps):
            res = self._iterate(op, complex(lam0) + shift, x0, scale, tol)
            if best is None or res[2] < best[2]:
                best = res
            if res[2] <= tol:
                break
        lam, x, step = best
        total = abs(lam - lam0) / scale
        return lam, x, float(total), float(step)

    @staticmethod
    def _iterate(op: dict, lam: complex, x0: np.ndarray, scale: float, tol: float):
        # every vector in the band order (x_band = x[perm]); back at the end (x = x_band[pos])
        bw, perm, pos, N = op["bw"], op["perm"], op["pos"], op["N"]
        A = op["A"]
        core = op["core"]
        x0 = x0[perm]
        w = x0 / np.linalg.norm(x0)
        x = x0 / np.vdot(w, x0)
        step = np.inf
        for _ in range(REFINE_RESTARTS + 1):
            sigma = lam
            zs = np.zeros((3 * bw + 1, N), dtype=complex)
            np.dot(np.array([sigma * sigma, sigma, 1.0]), core, out=zs[bw:].reshape(-1))
            lu, piv, info = zgbtrf(zs, bw, bw, overwrite_ab=1)
            if info != 0:  # exactly singular: sigma is an eigenvalue of the full operator
                return sigma, x[pos], 0.0
            u, _ = zgbtrs(lu, bw, bw, w, piv, trans=2)
            uc = u.conj()
            last = np.inf
            for _ in range(REFINE_STEPS):
                ax = (A @ x).reshape(3, N)  # A2 x, A1 x, A0 x
                a, b, c = ax @ uc
                disc = np.sqrt(b * b - 4.0 * a * c)
                r1, r2 = (-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)
                new = r1 if abs(r1 - lam) <= abs(r2 - lam) else r2
                step = abs(new - lam) / scale
                lam = complex(new)
                res = (lam * lam) * ax[0] + lam * ax[1] + ax[2]
                dx, _ = zgbtrs(lu, bw, bw, res, piv, overwrite_b=1)
                x = x - dx
                x = x / np.vdot(w, x)
                if step <= tol:
                    return lam, x[pos], float(step)
                if step > REFINE_CONTRACTION * last:  # slow: renew the LU at lambda
                    break
                # linear convergence at the rate step / last: what is left after this
                # step is about step^2 / last (the next step's size)
                if last < np.inf and step * step <= tol * last:
                    return lam, x[pos], float(step * step / last)
                last = step
        return lam, x[pos], float(step)

    # ---------------------------------------------------------------- one speed

    def eigen(
        self,
        omega: float,
        U: int,
        *,
        refine: bool = True,
        guess: Callable[[complex], int] | None = None,
    ) -> SpeedEigen:
        """Watched basic eigenvalues at ``omega`` and truncation ``U``, refined on the full model.

        Returns a :class:`SpeedEigen` in the format of :func:`rotorlab.solve.hill.eigen_hill`
        (fixed frame: ``info["harmonic_energy"]``, full-DOF ``modes`` of block u = 0), with
        ``info`` also holding ``reduction_error`` (largest relative Newton correction:
        the reduced model's error), ``refine_residual`` (largest last Newton step) and
        ``cutoff_margin`` (smallest relative distance of a basic reduced eigenvalue's
        modulus to the cutoff).

        ``guess`` (with ``refine``): the truncation ``U_m >= U`` at which each selected
        eigenvalue (given its reduced value) is refined (its start padded with zero
        blocks); the blocks are then padded to the largest ``U_m``, which becomes
        ``info["harmonics"]``, with ``info["mode_harmonics"]`` per eigenvalue and
        ``info["selection_harmonics"] = U``.
        """
        omega = float(omega)
        rs = self.reduction.system
        m = rs.ndof
        n = self.system.ndof
        nb = 2 * U + 1
        lam, vec = self.reduced_spectrum(omega, U)
        blocks = vec.reshape(nb, 2 * m, -1)[:, :m, :]
        e = np.sum(np.abs(blocks) ** 2, axis=1)  # (nb, K) modal-coordinate energies
        # basic: the copy living in u = 0; inside a parametric tongue two copies share the
        # energy (a tie within 10 %): both kept. Conjugates dropped (Im >= 0 suffices for
        # a real system), as are the eigenvalues above the watched range.
        sel = (e[U] >= 0.9 * np.max(e, axis=0)) & (lam.imag >= -1e-9 * np.abs(lam))
        basic = np.abs(lam[sel])
        margin = float(np.min(np.abs(basic / self.cutoff_rad_s - 1.0), initial=1.0))
        sel &= np.abs(lam) <= self.cutoff_rad_s
        idx = np.flatnonzero(sel)
        V = self.reduction.basis
        reduced = lam[idx]
        out = np.empty(idx.size, dtype=complex)
        um = np.full(idx.size, U, dtype=int)
        if refine and guess is not None:
            um = np.maximum(np.array([int(guess(lam[i])) for i in idx], dtype=int), U)
        ut = int(np.max(um, initial=U))
        full_blocks = np.zeros((2 * ut + 1, n, idx.size), dtype=complex)
        red_err = 0.0
        resid = 0.0
        for a, i in enumerate(idx):
            x0 = pad_blocks(blocks[:, :, i] @ V.T, int(um[a]))
            if refine:
                li, xi, tot, stp = self.refine(omega, int(um[a]), lam[i], x0.reshape(-1))
                red_err, resid = max(red_err, tot), max(resid, stp)
            else:
                li, xi = lam[i], x0
            out[a] = li
            full_blocks[:, :, a] = pad_blocks(xi.reshape(-1, n), ut)
        res = self.assemble(omega, ut, out, full_blocks, reduced=reduced, mode_harmonics=um)
        res.info["selection_harmonics"] = int(U)
        res.info.update(
            reduction_error=red_err,
            refine_residual=resid,
            refined=bool(refine),
            cutoff_margin=margin,
            continued=False,
        )
        return res

    def continued(
        self,
        omega: float,
        U: int,
        prev: SpeedEigen,
        before: SpeedEigen | None = None,
        *,
        boundary_limit: float | None = None,
        by_exponent: bool = False,
    ) -> SpeedEigen | None:
        """The refined eigenpairs of a neighbouring speed continued to ``omega`` (same U).

        Each eigenpair of ``prev`` (its value extrapolated linearly through ``before``
        when that has as many eigenvalues at the same U) is the start of the full-order
        refinement (:meth:`refine`) at ``omega``: no reduced eigenproblem. Returns None,
        so that the caller solves the reduced problem instead, when the continued set
        could differ from the one :meth:`eigen` selects: a refinement did not converge
        or moved by more than 30 % of the distance to the nearest other start or to the
        next harmonic copy (``2 Omega``), two of them met, an eigenvalue lies within 3 %
        of the cutoff (or did at ``prev``'s reduced solve: one may enter from above), or
        an eigenvector's second-largest harmonic block holds ``CONTINUE_TIE`` (:mod:`rotorlab.solve.reduced_continuation`) of the
        largest one's modal energy or more (another harmonic copy could be selected: near
        a parametric tongue, or for modes far above the harmonic window).

        ``U`` is the selection truncation (``info["selection_harmonics"]``); each eigenpair
        is refined at its own ``info["mode_harmonics"]``. With ``boundary_limit`` (or
        ``prev``'s per-eigenvalue ``info["mode_limit"]``), also
        None where a refined eigenvector holds more than that share of its energy in an
        outermost harmonic block (:func:`~rotorlab.solve.reduced_truncation.boundary_share`: it needs a larger truncation).
        ``by_exponent``: the set is one value per exponent, whichever harmonic copy
        (the per-eigenvalue truncation's sets): each refined eigenvector must keep a MAC
        of ``CONTINUE_MAC`` with its start (the same mode, not another exponent's copy)
        and move by less than 0.6 Omega; two values meeting is tested modulo
        ``j 2 Omega`` and conjugation (:func:`~rotorlab.solve.reduced_truncation.class_gaps`, including an eigenvalue's own
        conjugate: a tongue edge); harmonic-copy ties do not stop it.
        """
        return continue_pairs(
            self,
            omega,
            U,
            prev,
            before,
            boundary_limit=boundary_limit,
            by_exponent=by_exponent,
            refine_tol=REFINE_TOL,
        )

    def modal_projection(self) -> np.ndarray:
        """Pseudo-inverse of the reduction basis (full DOFs -> modal coordinates), cached."""
        if self._proj is None:
            self._proj = np.linalg.pinv(self.reduction.basis)
        return self._proj

    def assemble(
        self,
        omega: float,
        U: int,
        out: np.ndarray,
        full_blocks: np.ndarray,
        *,
        reduced: np.ndarray | None,
        mode_harmonics: np.ndarray | None = None,
        boundary: np.ndarray | None = None,
        per_value: dict[str, np.ndarray] | None = None,
    ) -> SpeedEigen:
        """A :class:`SpeedEigen` of the (refined) eigenpairs, sorted as :meth:`eigen`'s.

        ``full_blocks``: ``(2U + 1, n, k)`` displacement blocks (zero-padded beyond each
        eigenpair's own truncation ``mode_harmonics``, default ``U``); ``boundary``: each
        one's outermost-block energy share (``info["boundary_share"]``); ``per_value``:
        further per-eigenvalue arrays for ``info`` (sorted with the eigenvalues)."""
        en = np.sum(np.abs(full_blocks) ** 2, axis=1)
        tot_en = en.sum(axis=0)
        en = en / np.where(tot_en > 0, tot_en, 1.0)
        order = np.lexsort((out.real, np.abs(out.imag)))
        out, en, full_blocks = out[order], en[:, order], full_blocks[:, :, order]
        modes = full_blocks[U]
        dom = np.argmax(en, axis=0) if out.size else np.zeros(0, dtype=int)
        # a conservative system's exponents come in pairs lambda, -conj(lambda): near a
        # tongue edge the refinement may have found only the decaying member of a pair
        re = np.abs(out.real) if self.hamiltonian else out.real
        info = {
            "harmonics": int(U),
            "harmonic_energy": en,
            "dominant_modes": full_blocks[dom, :, np.arange(dom.size)].T,
            "blocks": full_blocks,
            "n_coordinates": int(self.reduction.system.ndof),
            "cutoff_rad_s": self.cutoff_rad_s,
            "mode_harmonics": (
                np.full(out.size, int(U), dtype=int)
                if mode_harmonics is None
                else np.asarray(mode_harmonics, dtype=int)[order]
            ),
        }
        if boundary is not None:
            info["boundary_share"] = np.asarray(boundary, dtype=float)[order]
        for k, v in (per_value or {}).items():
            info[k] = np.asarray(v)[order]
        if reduced is not None:
            info["reduced_eigenvalues"] = reduced[order]
        return SpeedEigen(
            omega=omega,
            eigenvalues=out,
            max_growth=float(np.max(re)) if out.size else -np.inf,
            modes=modes,
            method="hill-reduced",
            info=info,
        )


def _conservative(system: PeriodicSystem, rtol: float = 1e-12) -> bool:
    """True when every mass and stiffness term is symmetric and every velocity term
    skew-symmetric (gyroscopic only): the Floquet exponents are symmetric about the
    imaginary axis (a Hamiltonian system)."""

    def sym(pm, sign: float) -> bool:
        for a in pm.terms.values():
            scale = max(float(np.max(np.abs(a))), 1e-300)
            if float(np.max(np.abs(a - sign * a.T))) > rtol * scale:
                return False
        return True

    return sym(system.M, 1.0) and sym(system.K, 1.0) and sym(system.C, -1.0)
