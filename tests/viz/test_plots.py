"""Plots: files are written (atomically), axes carry units and conventions, import is lazy."""

import subprocess
import sys

import numpy as np
import pytest

from rotorlab.solve.laval_closed import LavalParameters, laval_system
from rotorlab.solve.modal import eigen_constant
from rotorlab.solve.sweep import campbell, response_sweep
from rotorlab.units import RPM_TO_RAD_S

F1 = dict(
    youngs_modulus=2.1e11,
    i_eta=1.4082e-10,
    i_zeta=1.9576e-10,
    length=0.446,
    mass=2.125,
    damping=0.5,
)
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def system():
    return laval_system(
        LavalParameters.from_beam(**F1), eccentricity=1e-3, unbalance_phase=0.7, g=9.81
    )


@pytest.fixture(scope="module")
def speeds():
    return np.arange(0, 1500.1, 50) * RPM_TO_RAD_S


def test_campbell_and_damping(system, speeds, tmp_path):
    from rotorlab.viz.plots import plot_campbell, save_campbell

    res = campbell(system, speeds)
    fig = plot_campbell(res)
    ax = fig.axes[0]
    assert "rpm" in ax.get_xlabel() and "rad/s" in ax.get_ylabel()
    # one line per positive branch (whirl segments) plus the 1X, 2X order lines
    ydata = [line.get_ydata() for line in ax.lines]
    assert any(len(y) == len(speeds) and np.allclose(y, speeds) for y in ydata)  # 1X line in rad/s
    out = save_campbell(res, tmp_path / "c.png")
    assert out.read_bytes()[:8] == PNG
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png"]


def test_response_labels(system, speeds, tmp_path):
    from rotorlab.viz.plots import plot_response, save_response

    res = response_sweep(system, speeds[1:], load="both")
    fig = plot_response(res)
    assert "µm pk-pk" in fig.axes[0].get_ylabel()
    assert "phase lag" in fig.axes[1].get_ylabel()
    # the plotted 1X amplitude is 2|X| in µm (pk-pk of the 0-pk complex amplitude)
    line = next(ln for ln in fig.axes[0].lines if ln.get_label() == "disk_z 1X")
    assert line.get_ydata() == pytest.approx(2e6 * np.abs(res.probe_orders["disk_z"][1]))
    fig = plot_response(res, amplitude="m_0pk", orders=[1])
    assert "m 0-pk" in fig.axes[0].get_ylabel()
    line = next(ln for ln in fig.axes[0].lines if ln.get_label() == "disk_z 1X")
    assert line.get_ydata() == pytest.approx(np.abs(res.probe_orders["disk_z"][1]))
    assert save_response(res, tmp_path / "r.png").read_bytes()[:8] == PNG
    with pytest.raises(ValueError):
        plot_response(res, amplitude="inch")


def test_mode_shape(system, tmp_path):
    from rotorlab.viz.plots import plot_mode_shape, save_figure

    e = eigen_constant(system, 50.0)
    fig = plot_mode_shape(system, e, 0)
    assert "x [m]" in fig.axes[0].get_xlabel()
    assert save_figure(fig, tmp_path / "m.png").read_bytes()[:8] == PNG


def test_import_does_not_load_matplotlib():
    code = "import sys, rotorlab.viz.plots, rotorlab.solve.sweep; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
