"""Synchronous order estimation over an integer number of revolutions (dwells).

Signal model (docs/conventions.md)::

    x(t) = X0 + sum_n A_n cos(n theta(t) - phi_n) + residual

with the shaft angle ``theta`` interpolated linearly between keyphasor pulses
(``theta = 2 pi k`` at pulse ``k``). Writing ``A_n cos(n theta - phi_n) =
a_n cos(n theta) + b_n sin(n theta)`` makes the model linear in
``(X0, a_1, b_1, ...)``; it is fitted by least squares on the samples of whole
revolutions. Over whole revolutions the columns are (nearly) orthogonal, so the
estimate is leakage-free, and because theta follows the pulses it tolerates
slow speed variation inside the window.

The design matrix has only ``1 + 2 K`` columns with a Gram matrix close to
``diag(N, N/2, ...)`` (condition number ~2), so the normal equations are solved
with a Cholesky factorisation (``scipy.linalg.cho_solve``): the same solution
as ``numpy.linalg.lstsq`` to rounding, several times cheaper, and it shares
one factorisation among all probes of the window.

Uncertainty: with residual variance ``s^2 = RSS / (N - p)`` the coefficient
covariance is ``s^2 (A^T A)^{-1}``; amplitude and phase standard errors follow
by first-order propagation. This assumes a white residual; non-synchronous
content makes it optimistic (it is reported separately, see
:mod:`rotorlab.signal.nonsync`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rotorlab.ordertrack import PHASE_CONVENTION, phase_lag_deg

TWO_PI = 2.0 * np.pi


def shaft_angle(t_s: np.ndarray, pulse_times_s: np.ndarray) -> np.ndarray:
    """Shaft angle [rad] at times ``t_s``, linear between pulses, 0 at the first pulse.

    ``theta = 2 pi k`` at pulse ``k``; outside the pulse span the value is
    clamped (callers restrict samples to whole revolutions).
    """
    p = np.asarray(pulse_times_s, dtype=float)
    return np.interp(t_s, p, TWO_PI * np.arange(p.size))


def design_matrix(theta: np.ndarray, orders: Sequence[int]) -> np.ndarray:
    """Basis rows, shape ``(p, N)``: ``1`` (if order 0 is requested), then
    ``cos(n theta), sin(n theta)`` for each order ``n >= 1`` in ascending order.

    Only ``cos(theta)`` and ``sin(theta)`` are evaluated; higher orders follow from
    the Chebyshev recurrences ``c_{n+1} = 2 c_1 c_n - c_{n-1}``,
    ``s_{n+1} = 2 c_1 s_n - s_{n-1}`` (error growth ~n eps, negligible for the
    orders tracked).
    """
    pos = sorted(n for n in orders if n > 0)
    p = (1 if 0 in orders else 0) + 2 * len(pos)
    theta = np.asarray(theta, dtype=float)
    B = np.empty((p, theta.size))
    r = 0
    if 0 in orders:
        B[0] = 1.0
        r = 1
    if pos:
        c1, s1 = np.cos(theta), np.sin(theta)
        c_prev, s_prev = np.ones_like(theta), np.zeros_like(theta)
        c_n, s_n = c1, s1
        for n in range(1, pos[-1] + 1):
            if n > 1:
                c_next = 2.0 * c1 * c_n - c_prev
                s_next = 2.0 * c1 * s_n - s_prev
                c_prev, s_prev, c_n, s_n = c_n, s_n, c_next, s_next
            if n in pos:
                B[r] = c_n
                B[r + 1] = s_n
                r += 2
    return B


@dataclass
class OrderFit:
    """Least-squares order estimate of one window for one or more probes.

    Arrays are shaped ``(n_probes, n_orders)`` in the order of ``orders``.

    Attributes
    ----------
    orders
        Orders fitted (0 = static offset).
    complex_m
        ``X_n = A_n exp(-j phi_n)`` [m] (order 0: the signed offset, real).
    amplitude_m
        ``A_n`` 0-peak [m] (order 0: signed offset).
    phase_deg
        Phase lag ``phi_n`` [deg] (NaN for order 0); see ``phase_convention``.
    amplitude_std_m, phase_std_deg
        Standard errors from the LS covariance.
    residual_rms_m
        RMS of the residual per probe [m].
    n_samples, n_revolutions
        Samples and whole revolutions used.
    """

    orders: tuple[int, ...]
    complex_m: np.ndarray
    amplitude_m: np.ndarray
    phase_deg: np.ndarray
    amplitude_std_m: np.ndarray
    phase_std_deg: np.ndarray
    residual_rms_m: np.ndarray
    n_samples: int
    n_revolutions: int
    phase_convention: str = PHASE_CONVENTION

    def to_dataframe(self, probes: Sequence[str] | None = None):
        """One row per (probe, order): amplitude, phase lag and their standard errors."""
        import pandas as pd

        P, K = self.amplitude_m.shape
        names = list(probes) if probes is not None else [str(j) for j in range(P)]
        return pd.DataFrame(
            {
                "probe": np.repeat(names, K),
                "order": np.tile(np.asarray(self.orders), P),
                "amplitude_m": self.amplitude_m.ravel(),
                "phase_deg": self.phase_deg.ravel(),
                "amplitude_std_m": self.amplitude_std_m.ravel(),
                "phase_std_deg": self.phase_std_deg.ravel(),
                "n_revolutions": self.n_revolutions,
                "phase_convention": self.phase_convention,
            }
        )


def _columns(orders: Sequence[int]) -> dict[int, int]:
    """Row of each order in :func:`design_matrix` (order 0: its row; n >= 1: the cos row)."""
    col, c = {}, 0
    if 0 in orders:
        col[0] = c
        c += 1
    for n in sorted(n for n in orders if n > 0):
        col[n] = c
        c += 2
    return col


def _make_fit(beta, Ginv, rss, N, orders, n_revolutions) -> OrderFit:
    """Amplitudes, phase lags and their standard errors from LS coefficients (p, P)."""
    p, P = beta.shape
    s2 = rss / (N - p)
    K = len(orders)
    cx = np.zeros((P, K), dtype=complex)
    amp = np.zeros((P, K))
    ph = np.full((P, K), np.nan)
    amp_sd = np.zeros((P, K))
    ph_sd = np.full((P, K), np.nan)
    col = _columns(orders)
    for k, n in enumerate(orders):
        i = col[n]
        if n == 0:
            cx[:, k] = beta[i]
            amp[:, k] = beta[i]
            amp_sd[:, k] = np.sqrt(s2 * Ginv[i, i])
            continue
        a, b = beta[i], beta[i + 1]
        A_n = np.hypot(a, b)
        cx[:, k] = a - 1j * b
        amp[:, k] = A_n
        ph[:, k] = phase_lag_deg(a - 1j * b)
        C = Ginv[i : i + 2, i : i + 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            ja = np.stack([a / A_n, b / A_n])  # (2, P)
            jp = np.stack([-b / A_n**2, a / A_n**2])
        amp_sd[:, k] = np.sqrt(s2 * np.einsum("ip,ij,jp->p", ja, C, ja))
        ph_sd[:, k] = np.degrees(np.sqrt(s2 * np.einsum("ip,ij,jp->p", jp, C, jp)))
    return OrderFit(
        orders=tuple(orders),
        complex_m=cx,
        amplitude_m=amp,
        phase_deg=ph,
        amplitude_std_m=amp_sd,
        phase_std_deg=ph_sd,
        residual_rms_m=np.sqrt(rss / N),
        n_samples=int(N),
        n_revolutions=int(n_revolutions),
    )


def fit_orders(
    x: np.ndarray,
    theta: np.ndarray,
    *,
    orders: Sequence[int] = (0, 1, 2),
    n_revolutions: int | None = None,
    return_residual: bool = False,
) -> OrderFit | tuple[OrderFit, np.ndarray]:
    """Fit ``X0 + sum (a_n cos n theta + b_n sin n theta)`` to samples by least squares.

    Parameters
    ----------
    x
        Samples [m], shape ``(N,)`` or ``(N, P)`` for P probes sharing ``theta``.
    theta
        Shaft angle [rad] of each sample (e.g. :func:`shaft_angle`); the caller
        restricts samples to whole revolutions for a leakage-free estimate.
    orders
        Orders to fit (distinct, >= 0).
    n_revolutions
        Revolutions spanned (reported); default ``floor(ptp(theta) / 2 pi + 0.5)``.
    return_residual
        Also return the residual ``x - fit`` (same shape as ``x``).

    Returns
    -------
    OrderFit or (OrderFit, residual)
    """
    from scipy.linalg import cho_factor, cho_solve

    orders = tuple(int(n) for n in orders)
    if len(set(orders)) != len(orders) or min(orders) < 0:
        raise ValueError(f"orders must be distinct and >= 0, got {orders}")
    x = np.asarray(x, dtype=float)
    single = x.ndim == 1
    Xr = x[None, :] if single else x.T  # (P, N); C-contiguous when x is a transposed (P, N)
    P, N = Xr.shape
    B = design_matrix(theta, orders)  # (p, N)
    p = B.shape[0]
    if N <= p:
        raise ValueError(f"{N} samples cannot determine {p} order coefficients")
    G = B @ B.T
    cf = cho_factor(G)
    beta = cho_solve(cf, B @ Xr.T)  # (p, P)
    resid_r = Xr - beta.T @ B  # (P, N)
    rss = np.einsum("ij,ij->i", resid_r, resid_r)
    resid = resid_r.T  # (N, P) view
    if n_revolutions is None:
        th = np.asarray(theta)
        n_revolutions = int(np.floor((th.max() - th.min()) / TWO_PI + 0.5)) if th.size else 0
    fit = _make_fit(beta, cho_solve(cf, np.eye(p)), rss, N, orders, int(n_revolutions))
    if return_residual:
        return fit, (resid[:, 0] if single else resid)
    return fit


def per_revolution_rms(
    theta: np.ndarray, r: np.ndarray, t_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """RMS of ``r`` in each whole revolution (``floor(theta / 2 pi)``) and the revolution mid-times.

    Returns ``(t_mid_s, rms)``; ``r`` may be ``(N,)`` or ``(N, P)`` (rms then ``(R, P)``).
    """
    rev = np.floor(np.asarray(theta) / TWO_PI).astype(np.int64)
    rev -= rev.min()
    cnt = np.bincount(rev).astype(float)
    tm = np.bincount(rev, weights=t_s) / np.maximum(cnt, 1)
    r = np.asarray(r, dtype=float)
    if r.ndim == 1:
        ms = np.bincount(rev, weights=r * r) / np.maximum(cnt, 1)
    else:
        ms = np.stack([np.bincount(rev, weights=r[:, j] ** 2) for j in range(r.shape[1])], axis=1)
        ms /= np.maximum(cnt, 1)[:, None]
    keep = cnt > 0
    return tm[keep], np.sqrt(ms[keep])


@dataclass
class UniformFit:
    """Result of :func:`fit_orders_uniform`: the fit plus per-revolution residual statistics.

    Attributes
    ----------
    fit
        The :class:`OrderFit` of the whole window.
    rev_t_mid_s
        Mid-time of each revolution with statistics [s] (every ``rev_stride``-th).
    rev_rms_m
        ``(R', P)`` residual RMS of those revolutions (exact LS identity, no residual signal).
    rev_start
        ``(R + 1,)`` sample index (into the samples given) where each revolution starts.
    """

    fit: OrderFit
    rev_t_mid_s: np.ndarray
    rev_rms_m: np.ndarray
    rev_start: np.ndarray
    _x: list
    _beta: np.ndarray
    _phase: tuple
    _orders: tuple

    def residual(self, first_revolution: int = 0, probe: int | None = None) -> np.ndarray:
        """Residual ``(P, n)`` (or ``(n,)`` of one probe) from ``first_revolution`` to the end."""
        th0, b_k, n_k = self._phase
        R = n_k.size
        a, end = int(self.rev_start[first_revolution]), int(self.rev_start[-1])
        idx = range(len(self._x)) if probe is None else [probe]
        out = np.empty((len(idx), end - a))
        for k0, k1 in _chunks(n_k, first_revolution, R):
            lo, hi = int(self.rev_start[k0]), int(self.rev_start[k1])
            B = _basis(th0, b_k, n_k, k0, k1, self._orders)
            for i, j in enumerate(idx):
                out[i, lo - a : hi - a] = self._x[j][lo:hi] - self._beta[:, j] @ B
        return out[0] if probe is not None else out


#: Samples per processing chunk of :func:`fit_orders_uniform` (cache-sized; whole revolutions).
CHUNK_SAMPLES = 32768


def _chunks(n_k: np.ndarray, k_first: int, k_end: int):
    """Consecutive revolution ranges [k0, k1) of about CHUNK_SAMPLES samples each."""
    c = np.concatenate([[0], np.cumsum(n_k[k_first:k_end])])
    k0 = 0
    R = k_end - k_first
    while k0 < R:
        k1 = int(np.searchsorted(c, c[k0] + CHUNK_SAMPLES, side="right")) - 1
        k1 = min(max(k1, k0 + 1), R)
        yield k_first + k0, k_first + k1
        k0 = k1


def _phasor(th0, b_k, n_k, k0, k1) -> np.ndarray:
    """``exp(j theta)`` over revolutions [k0, k1): running product of ``exp(j b_k)``,
    restarted at the exact angle ``th0_k`` of each revolution start."""
    nk = n_k[k0:k1]
    fac = np.repeat(np.exp(1j * b_k[k0:k1]), nk)
    starts = np.concatenate([[0], np.cumsum(nk)[:-1]])
    th_last = th0[k0:k1] + b_k[k0:k1] * (nk - 1)
    fac[0] = np.exp(1j * th0[k0])
    if k1 - k0 > 1:
        fac[starts[1:]] = np.exp(1j * (th0[k0 + 1 : k1] - th_last[:-1]))
    return np.cumprod(fac, out=fac)


def _basis(th0, b_k, n_k, k0, k1, orders) -> np.ndarray:
    """Basis rows ``(p, n)`` of revolutions [k0, k1): angle th0_k + b_k i inside revolution k.

    ``exp(j theta)`` is a running product (``numpy.cumprod``) of the per-sample rotation
    ``exp(j b_k)``, restarted at the exact angle of each revolution start; orders n > 1
    follow by Chebyshev recurrences.
    """
    z = _phasor(th0, b_k, n_k, k0, k1)
    n = z.size
    pos = sorted(m for m in orders if m > 0)
    p = (1 if 0 in orders else 0) + 2 * len(pos)
    B = np.empty((p, n))
    r = 0
    if 0 in orders:
        B[0] = 1.0
        r = 1
    if pos:
        c1, s1 = z.real, z.imag
        c_prev, s_prev, c_n, s_n = None, None, c1, s1
        for m in range(1, pos[-1] + 1):
            if m > 1:
                cn = 2.0 * c1 * c_n - (1.0 if c_prev is None else c_prev)
                sn = 2.0 * c1 * s_n - (0.0 if s_prev is None else s_prev)
                c_prev, s_prev, c_n, s_n = c_n, s_n, cn, sn
            if m in pos:
                B[r] = c_n
                B[r + 1] = s_n
                r += 2
    return B


def fit_orders_uniform(
    x: np.ndarray,
    *,
    t0_s: float,
    sample_rate_hz: float,
    pulse_times_s: np.ndarray,
    orders: Sequence[int] = (0, 1, 2),
    rev_stride: int = 1,
) -> UniformFit:
    """:func:`fit_orders` for uniformly sampled probes and keyphasor pulses, without the residual.

    Same estimate as ``fit_orders(x, shaft_angle(t, pulses))`` on the samples of
    the whole revolutions ``pulses[0] <= t < pulses[-1]``, computed so that each
    sample is touched a few times only, in cache-sized chunks of whole revolutions:

    * inside revolution ``k`` the linearly interpolated angle advances by a
      constant ``2 pi / (fs T_k)`` per sample, so ``exp(j theta)`` is a running
      product of rotation factors (see ``_basis``);
    * the per-revolution Gram matrices ``G_k`` are geometric series in closed form;
      one small matrix product per revolution gives ``B x`` and ``x'x``; their sums
      are the normal equations, and the residual sum of squares of revolution ``k``
      is ``x'x - 2 beta' B x + beta' G_k beta`` (LS identity);
    * the residual signal is formed only on request (:meth:`UniformFit.residual`).

    Parameters
    ----------
    x
        Samples ``(P, N)`` (or ``(N,)``, or a list of P arrays of N samples) [m];
        sample ``i`` is at ``t0_s + i / sample_rate_hz``.
    t0_s, sample_rate_hz
        Time of the first sample and the sample rate.
    pulse_times_s
        Keyphasor pulse times [s] (``theta = 2 pi k`` at pulse ``k``), at least 2 inside the samples.
    orders
        Orders to fit.
    rev_stride
        Per-revolution statistics (``rev_t_mid_s``, ``rev_rms_m``) for every
        ``rev_stride``-th revolution only (the fit itself always uses every sample).
    """
    from scipy.linalg import cho_factor, cho_solve

    orders = tuple(int(n) for n in orders)
    if len(set(orders)) != len(orders) or min(orders) < 0:
        raise ValueError(f"orders must be distinct and >= 0, got {orders}")
    if isinstance(x, list | tuple):  # probes as separate 1-D arrays: no stacking copy
        X = [np.asarray(v, dtype=float) for v in x]
    else:
        X = list(np.atleast_2d(np.asarray(x, dtype=float)))
    P, N = len(X), X[0].size
    if any(v.size != N for v in X):
        raise ValueError("all probes need the same number of samples")
    fs = float(sample_rate_hz)
    p_t = np.asarray(pulse_times_s, dtype=float)
    s_k = np.clip(np.ceil((p_t - t0_s) * fs - 1e-9).astype(np.int64), 0, N)
    R = p_t.size - 1
    n_k = np.diff(s_k)
    if R < 1 or np.any(n_k <= 0):
        raise ValueError("every revolution needs at least one sample inside the window")
    T_k = np.diff(p_t)
    b_k = TWO_PI / (fs * T_k)
    th0 = TWO_PI * (np.arange(R) + (t0_s + s_k[:-1] / fs - p_t[:-1]) / T_k)
    p = (1 if 0 in orders else 0) + 2 * len({n for n in orders if n > 0})
    M = int(s_k[-1] - s_k[0])
    if M <= p:
        raise ValueError(f"{M} samples cannot determine {p} order coefficients")
    Gk = _gram_per_revolution(th0, b_k, n_k, orders)  # (R, p, p), closed form
    # revolutions that get per-revolution statistics
    stride = max(1, int(rev_stride))
    sel = np.zeros(R, dtype=bool)
    sel[::stride] = True
    BX = np.zeros((R, p, P))  # per-revolution B x (selected revolutions only)
    xx_k = np.zeros((R, P))
    rhs = np.zeros((p, P))
    xx = np.zeros(P)
    col = _columns(orders)
    pos = sorted(n for n in orders if n > 0)
    for k0, k1 in _chunks(n_k, 0, R):
        # exp(j n theta) for the orders present; their (cos, sin) pairs are the float64
        # view of the complex array, so x @ view gives both sums in one BLAS call
        z = _phasor(th0, b_k, n_k, k0, k1)
        powers = {}
        zn = None
        for n in range(1, (pos[-1] if pos else 0) + 1):
            zn = z if n == 1 else zn * z
            if n in col:
                powers[n] = zn.view(np.float64).reshape(-1, 2)
        off, end = int(s_k[k0]), int(s_k[k1])
        ks = np.flatnonzero(sel[k0:k1]) + k0
        for j in range(P):
            xs = X[j][off:end]
            if 0 in col:
                rhs[col[0], j] += xs.sum()
            for n, v in powers.items():
                cs = xs @ v  # (2,): sum x cos, sum x sin
                rhs[col[n], j] += cs[0]
                rhs[col[n] + 1, j] += cs[1]
            xx[j] += np.einsum("i,i->", xs, xs)  # not BLAS ddot (threads hurt on busy CPUs)
            for k in ks:
                lo, hi = int(s_k[k]) - off, int(s_k[k + 1]) - off
                xr = xs[lo:hi]
                if 0 in col:
                    BX[k, col[0], j] = xr.sum()
                for n, v in powers.items():
                    cs = xr @ v[lo:hi]
                    BX[k, col[n], j] = cs[0]
                    BX[k, col[n] + 1, j] = cs[1]
                xx_k[k, j] = np.einsum("i,i->", xr, xr)
    G = Gk.sum(axis=0)
    cf = cho_factor(G)
    beta = cho_solve(cf, rhs)  # (p, P)
    rss = np.maximum(xx - np.einsum("ip,ip->p", beta, rhs), 0.0)
    q1 = np.einsum("ip,kip->kp", beta, BX[sel])
    q2 = np.einsum("ip,kij,jp->kp", beta, Gk[sel], beta)
    rss_k = np.maximum(xx_k[sel] - 2.0 * q1 + q2, 0.0)
    fit = _make_fit(beta, cho_solve(cf, np.eye(p)), rss, M, orders, R)
    t_mid = t0_s + (s_k[:-1] + 0.5 * (n_k - 1)) / fs
    return UniformFit(
        fit=fit,
        rev_t_mid_s=t_mid[sel],
        rev_rms_m=np.sqrt(rss_k / n_k[sel, None]),
        rev_start=s_k,
        _x=X,
        _beta=beta,
        _phase=(th0, b_k, n_k),
        _orders=orders,
    )


def _gram_per_revolution(th0, b, n, orders) -> np.ndarray:
    """Closed-form ``sum_i B_r(theta_i) B_c(theta_i)`` per revolution, theta_i = th0 + b i, i < n."""
    pos = sorted(m for m in orders if m > 0)
    rows: list[tuple[str, int]] = ([("c", 0)] if 0 in orders else []) + [
        (kind, m) for m in pos for kind in ("c", "s")
    ]
    mmax = 2 * (pos[-1] if pos else 0)
    m = np.arange(mmax + 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.exp(1j * np.outer(b, m))  # (R, mmax+1)
        geo = (1.0 - q ** n[:, None]) / (1.0 - q)
    geo[:, 0] = n
    S = np.exp(1j * np.outer(th0, m)) * geo  # S[:, m] = sum exp(j m theta)

    def C(k):  # sum cos(k theta), k may be negative
        return S[:, abs(k)].real

    def Sn(k):  # sum sin(k theta)
        return np.sign(k) * S[:, abs(k)].imag

    R = th0.size
    G = np.empty((R, len(rows), len(rows)))
    for i, (ki, a) in enumerate(rows):
        for j, (kj, c) in enumerate(rows):
            if ki == "c" and kj == "c":
                v = 0.5 * (C(a - c) + C(a + c))
            elif ki == "s" and kj == "s":
                v = 0.5 * (C(a - c) - C(a + c))
            elif ki == "c":  # cos(a) sin(c)
                v = 0.5 * (Sn(a + c) - Sn(a - c))
            else:  # sin(a) cos(c)
                v = 0.5 * (Sn(a + c) + Sn(a - c))
            G[:, i, j] = v
    return G
