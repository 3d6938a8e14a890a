"""Synchronous order estimation over an integer number of revolutions (dwells).

Signal model (design.md §3)::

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
    """Columns ``1`` (if order 0 requested) then ``cos(n theta), sin(n theta)`` per order n >= 1."""
    cols = []
    pos = [n for n in orders if n > 0]
    if 0 in orders:
        cols.append(np.ones_like(theta))
    if pos:
        e1 = np.exp(1j * theta)
        en = np.ones_like(e1)
        nmax = max(pos)
        for n in range(1, nmax + 1):
            en = en * e1
            if n in pos:
                cols.append(en.real)
                cols.append(en.imag)
    return np.column_stack(cols)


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
    X = x[:, None] if single else x
    N, P = X.shape
    A = design_matrix(np.asarray(theta, dtype=float), orders)
    p = A.shape[1]
    if N <= p:
        raise ValueError(f"{N} samples cannot determine {p} order coefficients")
    G = A.T @ A
    cf = cho_factor(G)
    beta = cho_solve(cf, A.T @ X)  # (p, P)
    resid = X - A @ beta
    rss = np.einsum("ij,ij->j", resid, resid)
    s2 = rss / (N - p)
    Ginv = cho_solve(cf, np.eye(p))
    # Map coefficients to orders.
    K = len(orders)
    cx = np.zeros((P, K), dtype=complex)
    amp = np.zeros((P, K))
    ph = np.full((P, K), np.nan)
    amp_sd = np.zeros((P, K))
    ph_sd = np.full((P, K), np.nan)
    col = {}
    c = 0
    if 0 in orders:
        col[0] = c
        c += 1
    for n in sorted(n for n in orders if n > 0):
        col[n] = c
        c += 2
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
    if n_revolutions is None:
        th = np.asarray(theta)
        n_revolutions = int(np.floor((th.max() - th.min()) / TWO_PI + 0.5)) if th.size else 0
    fit = OrderFit(
        orders=orders,
        complex_m=cx,
        amplitude_m=amp,
        phase_deg=ph,
        amplitude_std_m=amp_sd,
        phase_std_deg=ph_sd,
        residual_rms_m=np.sqrt(rss / N),
        n_samples=int(N),
        n_revolutions=int(n_revolutions),
    )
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
