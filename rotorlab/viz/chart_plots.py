"""Plots of stability charts (:class:`rotorlab.solve.chart.ChartResult`), thesis fig. 4.10-4.14 style.

matplotlib is imported inside the functions; figures are built with the Figure API
(no pyplot, no backend switch), so the user's matplotlib backend is left alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def plot_chart(
    result: Any,
    path: str | Path | None = None,
    *,
    max_columns: int = 6,
    dpi: int = 120,
):
    """Unstable regions over (speed ratio, shaft non-circularity), one panel per case.

    Rows: every (k0b/k0s, damping ratio) pair; columns: bearing anisotropy ``mu_b``
    (at most ``max_columns`` values, evenly chosen). Unstable points are filled; the
    colour is the growth rate ``max Re(lambda) / omega_av``.

    Parameters
    ----------
    result
        A :class:`~rotorlab.solve.chart.ChartResult`.
    path
        If given, the figure is written there (PNG/SVG/PDF by suffix), atomically.
    max_columns
        Largest number of ``mu_b`` panels per row.
    dpi
        Resolution of raster output.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    nb = result.mu_b.size
    cols = np.unique(np.linspace(0, nb - 1, min(nb, max_columns)).round().astype(int))
    cases = [(i, j) for i in range(result.stiffness_ratio.size) for j in range(result.damping.size)]
    fig = Figure(
        figsize=(2.6 * len(cols) + 1.2, 2.3 * len(cases) + 0.8),
        layout="constrained",
    )
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(cases), len(cols), squeeze=False, sharex=True, sharey=True)
    g = np.where(result.unstable, result.growth, np.nan)
    vmax = float(np.nanmax(g)) if np.any(result.unstable) else 1.0
    mesh = None
    for r, (i, j) in enumerate(cases):
        for c, b in enumerate(cols):
            ax = axes[r, c]
            data = g[i, j, b]  # (mu_s, speed)
            if result.mu_s.size > 1 and result.speed_ratio.size > 1:
                mesh = ax.pcolormesh(
                    result.speed_ratio,
                    result.mu_s,
                    data,
                    shading="nearest",
                    cmap="Reds",
                    vmin=0.0,
                    vmax=vmax,
                )
            else:
                yy, xx = np.meshgrid(result.mu_s, result.speed_ratio, indexing="ij")
                mesh = ax.scatter(
                    xx.ravel(), yy.ravel(), c=data.ravel(), cmap="Reds", vmin=0.0, vmax=vmax, s=8
                )
            ax.set_title(
                f"k0b/k0s={result.stiffness_ratio[i]:g}, D={result.damping[j]:g}, μ_b={result.mu_b[b]:g}",
                fontsize=8,
            )
            if r == len(cases) - 1:
                ax.set_xlabel("speed ratio Ω/ω_av [-]")
            if c == 0:
                ax.set_ylabel("shaft non-circularity μ_s [-]")
    if mesh is not None:
        fig.colorbar(
            mesh,
            ax=axes,
            label="growth max Re(λ)/ω_av [-]",
            shrink=0.8,
        )
    fig.suptitle(
        f"Stability chart, Laval rotor ({result.info.get('stiffness', '?')} stiffness, "
        f"Hill criterion {result.info.get('criterion', '?')}); filled = unstable",
        fontsize=9,
    )
    if path is not None:
        from rotorlab.fileutil import atomic_path

        path = Path(path)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    return fig
