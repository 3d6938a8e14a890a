"""Plots: files are written (atomically), axes carry units and conventions, import is lazy."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model.laval_closed import LavalClosedForm, laval_system
from rotorlab.solve.campbell_diagram import campbell
from rotorlab.solve.constant import eigen_constant
from rotorlab.solve.response import response_sweep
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
        LavalClosedForm.from_beam(**F1), eccentricity=1e-3, unbalance_phase=0.7, g=9.81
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
    line = next(ln for ax in fig.axes for ln in ax.lines if ln.get_label() == "disk_z 1X")
    assert line.get_ydata() == pytest.approx(2e6 * np.abs(res.probe_orders["disk_z"][1]))
    fig = plot_response(res, amplitude="m_0pk", orders=[1])
    assert "m 0-pk" in fig.axes[0].get_ylabel()
    line = next(ln for ax in fig.axes for ln in ax.lines if ln.get_label() == "disk_z 1X")
    assert line.get_ydata() == pytest.approx(np.abs(res.probe_orders["disk_z"][1]))
    assert save_response(res, tmp_path / "r.png").read_bytes()[:8] == PNG
    with pytest.raises(ValueError):
        plot_response(res, amplitude="inch")


def test_response_bode_defaults(system, speeds, tmp_path):
    from rotorlab.viz.plots import RESPONSE_FLOOR, plot_response

    # F.1 Laval rotor (non-circular shaft), unbalance + gravity: 1X and 2X per probe (Bode:
    # amplitude over phase) and the 0X static offset in its own panel. The axis floor is
    # RESPONSE_FLOOR x the typical level; phase is drawn exactly where the amplitude is above
    # it. Before, all 0X..15X of both probes shared one log axis reaching 1e-12 µm.
    res = response_sweep(system, speeds[1:], load="both")
    fig = plot_response(res)
    assert len(fig.axes) == 6  # 2 probes x (amplitude, phase, offset)
    amp_ax = [ax for ax in fig.axes if "amplitude" in ax.get_ylabel()]
    ph_ax = [ax for ax in fig.axes if "phase lag" in ax.get_ylabel()]
    off_ax = [ax for ax in fig.axes if "static offset" in ax.get_ylabel()]
    assert len(amp_ax) == len(ph_ax) == len(off_ax) == 2
    for ax, pax, p in zip(amp_ax, ph_ax, ("disk_y", "disk_z"), strict=True):
        assert [ln.get_label() for ln in ax.lines] == [f"{p} 1X", f"{p} 2X"]
        a = [2e6 * np.abs(res.probe_orders[p][m]) for m in (1, 2)]
        floor = RESPONSE_FLOOR * np.median(np.maximum(*a))
        assert ax.get_ylim()[0] == pytest.approx(floor)
        for amp, line in zip(a, pax.lines, strict=True):
            y = line.get_ydata()
            x = line.get_xdata()
            keep = np.isfinite(x)  # NaN separators at the 360/0 wraps
            np.testing.assert_array_equal(np.isfinite(y[keep]), amp >= floor)
            assert np.nanmax(np.abs(np.diff(y))) < 180.0  # no vertical strokes at the wraps
    # the static offset panel: the signed offset in µm, as computed
    z0 = next(ln for ln in off_ax[1].lines if ln.get_label() == "disk_z 0X static offset")
    assert z0.get_ydata() == pytest.approx(1e6 * res.probe_orders["disk_z"][0].real)
    # unbalance only: no offset panel; explicit orders
    res_u = response_sweep(system, speeds[1:], load="unbalance")
    assert len(plot_response(res_u).axes) == 4
    fig = plot_response(res_u, orders=[1], probes=["disk_z"])
    assert [ln.get_label() for ln in fig.axes[0].lines] == ["disk_z 1X"]
    with pytest.raises(ValueError, match="orders"):
        plot_response(res_u, orders=[40])


def test_cli_response_orders(tmp_path, capsys):
    from rotorlab.cli import main

    out = tmp_path / "r.png"
    argv = ["response", str(MODELS / "laval2dof_aniso.toml"), "--rpm", "100:1400:100"]
    assert main([*argv, "--load", "both", "--orders", "1,3", "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main([*argv, "--orders", "1,x", "--plot", str(out)])
    assert e.value.code == 2 and "--orders '1,x'" in capsys.readouterr().err
    assert main([*argv, "--orders", "1,99", "--plot", str(tmp_path / "s.png")]) == 2
    assert "orders [99] not in the response" in capsys.readouterr().err
    assert not (tmp_path / "s.png").exists()


def test_mode_shape(system, tmp_path):
    from rotorlab.viz.plots import plot_mode_shape, save_figure

    e = eigen_constant(system, 50.0)
    fig = plot_mode_shape(system, e, 0)
    assert "x [m]" in fig.axes[0].get_xlabel()
    assert save_figure(fig, tmp_path / "m.png").read_bytes()[:8] == PNG


def test_import_does_not_load_matplotlib():
    code = "import sys, rotorlab.viz.plots, rotorlab.solve.campbell_diagram, rotorlab.solve.response; assert 'matplotlib' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# --- unstable-range shading -------------------------------------------------------------

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
STEP_RPM = 10.0


@pytest.fixture(scope="module")
def laval2dof():
    from rotorlab.model import load_model
    from rotorlab.solve.grid import resolve_system

    system = resolve_system(load_model(MODELS / "laval2dof_rigid.toml"))
    w = np.arange(0.0, 1500.0 + 0.5 * STEP_RPM, STEP_RPM) * RPM_TO_RAD_S
    return system, w, campbell(system, w)


def _spans(ax):
    out = []
    for p in ax.patches:
        x0, x1 = sorted(p.get_x() + np.array([0.0, p.get_width()]))
        out.append((x0, x1))
    return out


def test_unstable_spans_match_refined_stability_edges(laval2dof, tmp_path):
    from rotorlab.solve.stability_ranges import stability
    from rotorlab.viz.plots import plot_campbell, plot_damping, save_campbell, unstable_ranges_rpm

    system, w, res = laval2dof
    # independent reference: root-refined edges (brentq to 0.05 rpm) of the stability module;
    # for this anisotropic Laval rotor they are the two critical speeds, ~829 and ~977 rpm
    ref = stability(system, w, rpm_tol=0.05)
    ((lo, hi),) = [(a * 30 / np.pi, b * 30 / np.pi) for a, b in ref.unstable_ranges_rad_s]
    assert 820 < lo < 840 and 965 < hi < 985
    for fig in (plot_campbell(res), plot_damping(res)):
        ax = fig.axes[0]
        spans = _spans(ax)
        assert len(spans) == 1
        # grid spans end half a step beyond the outermost unstable grid speeds, so each edge
        # is within STEP/2 of the true edge (plus the 0.05 rpm refinement tolerance)
        assert spans[0][0] == pytest.approx(lo, abs=STEP_RPM / 2 + 0.05)
        assert spans[0][1] == pytest.approx(hi, abs=STEP_RPM / 2 + 0.05)
        assert "unstable" in [t.get_text() for t in ax.get_legend().get_texts()]
        assert "rpm" in ax.get_xlabel()
    # a StabilityResult's refined edges are drawn as they are (tolerance: float round-off)
    fig = plot_campbell(res, unstable=ref)
    assert _spans(fig.axes[0])[0] == pytest.approx((lo, hi), abs=1e-9)
    assert unstable_ranges_rpm([(1.0, 2.0)]) == [(1.0, 2.0)]
    assert save_campbell(res, tmp_path / "c.png", unstable=ref).read_bytes()[:8] == PNG


def test_excitation_lines_labelled(laval2dof):
    from rotorlab.viz.plots import plot_campbell

    _, w, res = laval2dof
    ax = plot_campbell(res).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "1X excitation" in labels and "2X excitation" in labels
    two = next(ln for ln in ax.lines if ln.get_label() == "2X excitation")
    assert two.get_ydata() == pytest.approx(2.0 * w)  # rad/s axis: 2 * Omega


def test_no_spans_when_damped(tmp_path):
    from rotorlab.viz.plots import plot_campbell, plot_damping

    # F.1 Laval rotor with 50 N s/m external damping: max Re(Lambda) ~ -4 1/s on 0-1500 rpm,
    # stable everywhere, so nothing may be shaded (the 0.5 N s/m case above has one range)
    p = dict(F1, damping=50.0)
    sys_d = laval_system(LavalClosedForm.from_beam(**p), eccentricity=1e-3, g=9.81)
    res = campbell(sys_d, np.arange(0, 1500.1, 50) * RPM_TO_RAD_S)
    assert np.nanmax(res.growth_rates) < 0
    assert _spans(plot_campbell(res).axes[0]) == []
    assert _spans(plot_damping(res).axes[0]) == []


def test_cli_plot_shades_unstable_range(tmp_path, monkeypatch):
    from rotorlab.cli import main

    calls = []
    import rotorlab.viz.plots as plots

    real = plots.save_campbell

    def spy(result, path, **kw):
        calls.append(plots.unstable_ranges_rpm(kw.get("unstable") or result))
        return real(result, path, **kw)

    monkeypatch.setattr(plots, "save_campbell", spy)
    out = tmp_path / "c.png"
    argv = ["campbell", str(MODELS / "laval2dof_rigid.toml"), "--rpm", "0:1500:10"]
    assert main([*argv, "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG
    ((lo, hi),) = calls[0]
    assert 820 < lo < 840 and 965 < hi < 985  # refined edges ~829/~977 rpm, +- 5 rpm grid
