"""``plot_chart`` must leave the user's matplotlib state alone (Figure API, no pyplot)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest


@pytest.mark.slow  # 4 s on a loaded 2-core machine
def test_plot_chart_keeps_backend_and_pyplot_state(tmp_path):
    # Run in a fresh interpreter: the backend choice is process-global.
    code = textwrap.dedent(
        f"""
        import sys
        import matplotlib
        matplotlib.use("svg")
        from rotorlab.solve.chart import compute_chart
        from rotorlab.viz.chart_plots import plot_chart
        res = compute_chart(stiffness_ratio=[1.0], damping=[0.0], mu_b=[0.0, 0.3],
                            mu_s=[0.0, 0.2], speed_ratio=[0.6, 0.8, 1.0])
        fig = plot_chart(res, {str(tmp_path / "c.png")!r})
        print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    ).stdout.split()
    assert out == ["svg", "False"], out
    assert (tmp_path / "c.png").stat().st_size > 1000
