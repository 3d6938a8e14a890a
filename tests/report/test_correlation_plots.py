"""The correlation figures as a reader sees them: axis limits, phase unwrapping, markers
by flag, clipped polar radius, one Bode figure per probe and order."""

from __future__ import annotations

import numpy as np
import pytest

from rotorlab.ordertrack import OrderTrack
from rotorlab.viz import bode_plots as cp
from rotorlab.viz.correlation_plots import correlation_figures


def test_phase_window_keeps_points_off_the_wrap_edge():
    # lags near 0/360 (just below and above the keyphasor) would flip between the top and
    # the bottom of a [0, 360) panel; the window moves so that they sit inside it
    meas = np.array([0.75, 1.7, 359.5, 90.0, 180.0])
    pred = np.array([359.999, 0.0, 180.0])
    w = cp.phase_window(meas, pred)
    assert -180.0 <= w <= 0.0
    wrapped = cp.wrap_phase(np.r_[meas, pred], w)
    assert np.all((wrapped - w > 20.0) & (w + 360.0 - wrapped > 20.0))
    # a wrapped value differs from the original by whole turns only
    np.testing.assert_allclose(np.mod(wrapped - np.r_[meas, pred] + 1e-9, 360.0), 1e-9, atol=1e-6)
    # data well inside [0, 360) keep the usual window
    assert cp.phase_window(np.array([60.0, 120.0, 300.0])) == 0.0


def test_wrap_jumps_are_not_drawn_across_the_panel():
    x, y = cp._break_wraps(np.array([1.0, 2.0, 3.0]), np.array([350.0, 10.0, 20.0]))
    assert np.isnan(y[1]) and np.isnan(x[1]) and y.size == 4


def test_amplitude_limits_keep_every_measured_point_and_five_decades_at_most():
    meas = [np.array([2.0, 50.0, 400.0])]
    pred = [np.array([0.0, 1e-12, 3.0, 4e6])]  # exact zero, numerical dust, undamped peak
    lo, hi, pmax = cp._amplitude_limits(meas, pred)
    assert lo <= 2.0 / 1.6 * 1.000001 and hi >= 400.0 * 1.6 * 0.999999
    assert hi / lo <= 1e5 * 1.0001
    assert hi == pytest.approx(30 * 400.0)  # the undamped peak leaves the top ...
    assert pmax == 4e6  # ... and is reported, not hidden


def _track(source, rpm, amp, phase, flags=None, probe="disk_y", order=1, extra=None):
    n = len(rpm)
    return OrderTrack(
        source=source,
        label=source,
        speed_rpm=np.asarray(rpm, float),
        probe=np.full(n, probe, dtype=object),
        order=np.full(n, order),
        amplitude_m=np.asarray(amp, float),
        phase_deg=np.asarray(phase, float),
        flags=np.asarray(flags if flags is not None else [""] * n, dtype=object),
        extra=extra or {},
    )


def test_bode_markers_by_flag_and_log_axis_floor():
    rpm = np.array([100.0, 200.0, 300.0, 400.0])
    meas = _track(
        "measured", rpm, [1e-6, 2e-6, 8e-6, 3e-6], [1, 5, 90, 170], ["", "clipped", "", "unstable"]
    )
    pred = _track("model", np.linspace(100, 400, 31), np.r_[0.0, np.full(30, 2e-6)], np.zeros(31))
    fig = cp.plot_bode(meas, pred, probe="disk_y", order=1)
    ax_a = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax_a.get_lines()}
    assert lines["measured (clipped)"].get_marker() == "x"
    assert lines["measured (unstable)"].get_marker() == "^"
    np.testing.assert_allclose(lines["measured (clipped)"].get_ydata(), [4.0])  # um pk-pk
    lo, hi = ax_a.get_ylim()
    assert ax_a.get_yscale() == "log"
    assert lo <= 2.0 / 1.6 + 1e-9 and hi >= 16.0 / 1.6 and hi / lo <= 1e5 * 1.001
    assert "µm pk-pk" in ax_a.get_ylabel()
    assert "phase lag" in fig.axes[1].get_ylabel()
    ax_p = fig.axes[1]
    assert ax_p.yaxis_inverted()  # lag increases downward (Bently)
    lo_p, hi_p = sorted(ax_p.get_ylim())
    assert hi_p - lo_p == pytest.approx(360.0)  # one turn


def test_polar_radius_clipped_to_measured_when_prediction_explodes():
    rpm = np.array([100.0, 200.0, 300.0])
    meas = _track("measured", rpm, [1e-6, 2e-6, 3e-6], [10, 40, 80])
    pred = _track("model", rpm, [1e-6, 1.0, 3e-6], [10, 90, 170])
    fig = cp.plot_polar(meas, pred, probe="disk_y")
    ax = fig.axes[0]
    assert ax.get_rmax() == pytest.approx(1.5 * 6.0)
    assert any("clipped" in t.get_text() for t in ax.texts)


def test_figure_set_of_a_result(make_result):
    specs = correlation_figures(make_result())
    names = [s.name for s in specs]
    assert names == [
        "bode_disk_y_1X.png",
        "bode_disk_y_2X.png",
        "bode_disk_z_1X.png",
        "bode_disk_z_2X.png",
        "polar_disk_y_1X.png",
        "polar_disk_z_1X.png",
        "campbell.png",
        "ranges.png",
        "update.png",
    ]
    # every cartesian figure labels its speed/ratio axis with a unit, every y label too
    for s in specs:
        axes = [ax for ax in s.figure.axes if ax.name != "polar" and ax.axison]
        if not axes:
            continue
        assert any("[" in ax.get_xlabel() for ax in axes), s.name
        for ax in axes:
            assert not ax.get_ylabel() or "[" in ax.get_ylabel(), (s.name, ax.get_ylabel())
    ranges = next(s for s in specs if s.name == "ranges.png").figure.axes[0]
    assert [t.get_text() for t in ranges.get_yticklabels()] == [
        "measured only",
        "Δlo -10, Δhi +40 rpm, J=0.50",
    ]
