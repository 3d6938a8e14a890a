import numpy as np
import pytest

from rotorlab.ordertrack import OrderTrack, phase_lag_deg


def test_phase_lag_of_known_signal():
    # x(t) = A cos(w t - phi) = Re(A e^{-j phi} e^{j w t}) -> lag phi
    for phi in (0.0, 30.0, 179.0, 270.0, 359.0):
        x = 2.0 * np.exp(-1j * np.radians(phi))
        assert phase_lag_deg(x) == pytest.approx(phi % 360.0, abs=1e-12)


def test_phase_lag_is_below_360_for_tiny_angles():
    # np.mod(5.7e-16, 360) of a tiny negative lag rounds to 360.0; the convention is [0, 360)
    x = np.array([1.0 + 1e-17j, 1.0 - 1e-17j, 1.0 + 0j, -1.0 + 0j])
    p = phase_lag_deg(x)
    assert np.all((p >= 0.0) & (p < 360.0))
    assert p[0] == 0.0 and p[1] == pytest.approx(5.7e-16, abs=1e-16) and p[3] == 180.0
    assert isinstance(phase_lag_deg(1.0 + 1e-17j), float)


def test_phase_lag_matches_time_signal_peak():
    # the positive peak of Re(X e^{j theta}) occurs at theta = lag
    X = 1.3 * np.exp(1j * 0.7)
    theta = np.linspace(0, 2 * np.pi, 360001)
    peak = np.degrees(theta[np.argmax((X * np.exp(1j * theta)).real)])
    assert peak == pytest.approx(phase_lag_deg(X), abs=2e-3)


def test_roundtrip_dataframe_and_complex():
    X = np.array([1e-5 * np.exp(-1j * 0.3), 2e-6 * np.exp(1j * 2.0), -3e-4 + 0j])
    tr = OrderTrack.from_complex(
        source="model",
        label="t",
        speed_rpm=[100.0, 100.0, 100.0],
        probe=["disk_y", "disk_y", "disk_y"],
        order=[1, 2, 0],
        amplitude=X,
        extra={"n_revolutions": [np.nan, np.nan, np.nan]},
    )
    assert tr.amplitude_m[2] == pytest.approx(-3e-4)  # static offset keeps its sign
    assert np.isnan(tr.phase_deg[2])
    np.testing.assert_allclose(tr.complex_amplitude(), X, rtol=1e-12)
    back = OrderTrack.from_dataframe(tr.to_dataframe())
    np.testing.assert_allclose(back.complex_amplitude(), X, rtol=1e-12)
    assert list(back.select(order=1).probe) == ["disk_y"]


def test_bad_columns_rejected():
    with pytest.raises(ValueError, match="source"):
        OrderTrack("sim", "", [1.0], ["p"], [1], [1.0], [0.0], [""])
    with pytest.raises(ValueError, match="phase_deg"):
        OrderTrack("model", "", [1.0], ["p"], [1], [1.0], [0.0, 1.0], [""])


def test_csv_first_line_is_header_and_round_trips(tmp_path):
    import pandas as pd

    from rotorlab.ordertrack import COLUMNS, PHASE_CONVENTION

    x = np.array([1e-6 * np.exp(-1j * 0.3), 2e-6 * np.exp(-1j * 2.0), 3e-6])
    tr = OrderTrack.from_complex(
        source="model",
        label="m",
        speed_rpm=[100.0, 100.0, 100.0],
        probe=["a", "a", "a"],
        order=[1, 2, 0],
        amplitude=x,
        flags=["", "unstable", ""],
        extra={"n_revolutions": np.array([3, 3, 3])},
    )
    p = tmp_path / "t.csv"
    tr.to_csv(p)
    # plain pandas (and a spreadsheet import) read the header from line 1
    df = pd.read_csv(p)
    assert list(df.columns[: len(COLUMNS)]) == list(COLUMNS)
    assert list(df.columns[len(COLUMNS) :]) == ["n_revolutions", "phase_convention"]
    assert (df["phase_convention"] == PHASE_CONVENTION).all()
    back = OrderTrack.read_csv(p)
    np.testing.assert_allclose(back.complex_amplitude(), tr.complex_amplitude(), rtol=1e-12)
    assert list(back.flags) == ["", "unstable", ""] and back.phase_convention == PHASE_CONVENTION
    assert set(back.extra) == {"n_revolutions"}
    # a file of an earlier version (convention as a '#' first line) is still read
    old = tmp_path / "old.csv"
    old.write_text(f"# {PHASE_CONVENTION}\n" + tr.to_dataframe().to_csv(index=False))
    assert OrderTrack.read_csv(old).phase_convention == PHASE_CONVENTION
