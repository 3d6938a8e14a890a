"""Stability charts of the Laval rotor with non-circular shaft on anisotropic bearings.

Thesis §4.1.2, figures 4.10-4.14: stability over shaft non-circularity ``mu_s``,
bearing anisotropy ``mu_b`` and speed ratio ``Omega / omega_av`` for mean-stiffness
ratios ``k0b / k0s`` (10, 1, 0.1) and damping ratios ``D``.

Dimensionless model (any m, k0s give the same chart): ``m = 1``, ``k0s = 1`` so
``omega_av = sqrt(k0s / m) = 1``; shaft ``k_eta = 1 + mu_s``, ``k_zeta = 1 - mu_s``
(``mu_s = (k_eta - k_zeta) / (k_eta + k_zeta)``, eq. 4.5); bearings (thesis eq. 4.20)
``k0b = k_yb + k_zb`` (mean of the two-bearing totals), ``mu_b = (k_yb - k_zb) / (k_yb + k_zb)``,
so each bearing has ``k_yb = k0b (1 + mu_b) / 2``, ``k_zb = k0b (1 - mu_b) / 2``; external
damping at the disk ``d = 2 D m omega_av`` (eq. 4.16). The growth rate stored is
``max Re(lambda) / omega_av`` by the chosen Hill criterion.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import ConvergenceWarning, RotorlabError
from rotorlab.fileutil import atomic_path, atomic_write

_AXES = ("stiffness_ratio", "damping", "mu_b", "mu_s", "speed_ratio")


@dataclass
class ChartResult:
    """Growth rates over the chart grid.

    Attributes
    ----------
    stiffness_ratio, damping, mu_b, mu_s, speed_ratio
        Grid axes: ``k0b / k0s``, damping ratio D, bearing anisotropy, shaft
        non-circularity, ``Omega / omega_av``.
    growth
        ``max Re(lambda) / omega_av``, shape
        ``(n_stiffness_ratio, n_damping, n_mu_b, n_mu_s, n_speed_ratio)``.
    not_converged
        Same shape, True where Hill's truncation did not reach its tolerance.
    info
        Model and method (``stiffness``, ``criterion``, ``harmonics``, ``growth_tol``).
    """

    stiffness_ratio: np.ndarray
    damping: np.ndarray
    mu_b: np.ndarray
    mu_s: np.ndarray
    speed_ratio: np.ndarray
    growth: np.ndarray
    not_converged: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def unstable(self) -> np.ndarray:
        """Boolean array: growth above ``info["growth_tol"]``."""
        return self.growth > float(self.info.get("growth_tol", 1e-8))

    def to_dataframe(self):
        """Long table, one row per grid point (columns with units/dimensionless names)."""
        import pandas as pd

        grids = np.meshgrid(*(getattr(self, a) for a in _AXES), indexing="ij")
        return pd.DataFrame(
            {
                "k0b_over_k0s": grids[0].ravel(),
                "damping_ratio": grids[1].ravel(),
                "mu_b": grids[2].ravel(),
                "mu_s": grids[3].ravel(),
                "speed_ratio": grids[4].ravel(),
                "growth_over_omega_av": self.growth.ravel(),
                "unstable": self.unstable.ravel(),
                "converged": ~self.not_converged.ravel(),
            }
        )

    def save(self, path: str | Path) -> Path:
        """Write ``.npz`` (arrays + info) or ``.csv`` (long table), atomically.

        The CSV's first line is its header; each :attr:`info` item is a constant column
        (``stiffness``, ``criterion``, ``harmonics``, ``growth_tol``, ``frame``), so
        ``pandas.read_csv(path)`` and spreadsheets read it as is.
        """
        path = Path(path)
        if path.suffix == ".npz":
            with atomic_path(path) as tmp:
                np.savez(
                    tmp,
                    **{a: getattr(self, a) for a in _AXES},
                    growth=self.growth,
                    not_converged=self.not_converged,
                    info=np.array(repr(sorted(self.info.items()))),
                )
        elif path.suffix == ".csv":
            df = self.to_dataframe()
            for k, v in sorted(self.info.items()):  # first line is the header: info as columns
                df[k if k not in df.columns else f"info_{k}"] = v
            with atomic_write(path, "w", newline="") as f:
                df.to_csv(f, index=False)
        else:
            raise RotorlabError("chart output must end in .csv or .npz", path=path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> ChartResult:
        """Read a chart written by :meth:`save` as ``.npz``."""
        import ast

        with np.load(path, allow_pickle=False) as z:
            info = dict(ast.literal_eval(str(z["info"])))
            return cls(
                **{a: z[a] for a in _AXES},
                growth=z["growth"],
                not_converged=z["not_converged"],
                info=info,
            )


def chart_system(
    stiffness_ratio: float, damping: float, mu_b: float, mu_s: float, *, stiffness: str = "exact"
):
    """The dimensionless fixed-frame Laval system of one chart point (see module docstring)."""
    from rotorlab.model.laval_periodic import LavalParameters, laval_periodic_system

    if not 0.0 <= mu_s < 1.0 or not -1.0 < mu_b < 1.0:
        raise ValueError(f"need 0 <= mu_s < 1 and -1 < mu_b < 1, got mu_s={mu_s}, mu_b={mu_b}")
    k0b = float(stiffness_ratio)
    p = LavalParameters(
        mass_kg=1.0,
        k_eta_s=1.0 + mu_s,
        k_zeta_s=1.0 - mu_s,
        k_yb=0.5 * k0b * (1.0 + mu_b),
        k_zb=0.5 * k0b * (1.0 - mu_b),
        damping=2.0 * damping,
        name="chart",
    )
    return laval_periodic_system(p, frame="fixed", stiffness=stiffness)


def _chart_task(task: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Growth over the speed ratios for one (ratio, D, mu_b, mu_s) point (module level: picklable)."""
    from rotorlab.solve.hill import eigen_hill

    ratio, damp, mub, mus, speeds, stiffness, harmonics, criterion = task
    sysm = chart_system(ratio, damp, mub, mus, stiffness=stiffness)
    g = np.empty(len(speeds))
    nc = np.zeros(len(speeds), dtype=bool)
    prev = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for i, w in enumerate(speeds):
            e = eigen_hill(sysm, float(w), harmonics=harmonics, criterion=criterion, previous=prev)
            g[i] = e.max_growth
            nc[i] = not e.info["converged"]
            prev = e
    return g, nc


def compute_chart(
    *,
    mu_s: Sequence[float],
    mu_b: Sequence[float],
    speed_ratio: Sequence[float],
    stiffness_ratio: Sequence[float] = (10.0, 1.0, 0.1),
    damping: Sequence[float] = (0.0,),
    stiffness: str = "exact",
    harmonics: int | str = "auto",
    criterion: str = "basic",
    growth_tol: float = 1e-8,
    executor: Any = None,
    progress: bool = False,
    batches: int = 20,
) -> ChartResult:
    """Compute a stability chart (figures 4.10-4.14 style).

    Parameters
    ----------
    mu_s, mu_b, speed_ratio
        Grid of shaft non-circularity (0 <= mu_s < 1), bearing anisotropy
        (-1 < mu_b < 1) and speed ratio Omega / omega_av (> 0).
    stiffness_ratio
        Mean stiffness ratios ``k0b / k0s``.
    damping
        Damping ratios D (external, at the disk).
    stiffness
        ``"exact"`` (default) or ``"linearized"`` (the thesis' charts).
    harmonics, criterion
        Hill options (see :func:`rotorlab.solve.hill.eigen_hill`).
    growth_tol
        ``growth / omega_av`` above which a point counts as unstable.
    executor
        Object with ``.map(fn, iterable)`` (see :mod:`rotorlab.parallel`); default serial.
    progress
        Show a tqdm progress bar on stderr.
    batches
        Number of executor calls the work is split into (progress granularity).

    Returns
    -------
    ChartResult
    """
    axes = [
        np.asarray(v, dtype=float).ravel()
        for v in (stiffness_ratio, damping, mu_b, mu_s, speed_ratio)
    ]
    if any(a.size == 0 for a in axes):
        raise ValueError("every chart axis needs at least one value")
    if np.any(axes[4] <= 0):
        raise ValueError("speed ratios must be > 0")
    if np.any(axes[0] <= 0) or np.any(axes[1] < 0):
        raise ValueError("stiffness ratios must be > 0 and damping ratios >= 0")
    speeds = axes[4]
    tasks = [
        (float(r), float(d), float(b), float(s), speeds, stiffness, harmonics, criterion)
        for r in axes[0]
        for d in axes[1]
        for b in axes[2]
        for s in axes[3]
    ]
    for t in tasks[:1]:
        chart_system(*t[:4], stiffness=stiffness)  # validate early, in this process
    if executor is None:
        from rotorlab.parallel import SerialExecutor

        executor = SerialExecutor()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), unit="point", desc="chart", leave=False)
    results: list[tuple[np.ndarray, np.ndarray]] = []
    step = max(1, math.ceil(len(tasks) / max(1, batches)))
    try:
        for i in range(0, len(tasks), step):
            part = executor.map(_chart_task, tasks[i : i + step])
            results.extend(part)
            if bar is not None:
                bar.update(len(part))
    finally:
        if bar is not None:
            bar.close()
    shape = tuple(a.size for a in axes)
    growth = np.array([g for g, _ in results]).reshape(shape)
    nc = np.array([n for _, n in results]).reshape(shape)
    return ChartResult(
        *axes,
        growth=growth,
        not_converged=nc,
        info={
            "stiffness": stiffness,
            "criterion": criterion,
            "harmonics": harmonics,
            "growth_tol": growth_tol,
            "frame": "fixed",
        },
    )
