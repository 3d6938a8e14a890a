"""``rotorlab chart`` end to end (in-process)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from rotorlab.cli import main


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_chart_csv_and_plot(tmp_path, capsys):
    out, png = tmp_path / "c.csv", tmp_path / "c.png"
    rc = main(
        [
            "chart",
            "--mu-s",
            "0.2",
            "--mu-b",
            "0",
            "--speed-ratio",
            "0.8:1.2:0.02",
            "--stiffness-ratio",
            "10",
            "--out",
            str(out),
            "--plot",
            str(png),
            "--quiet",
        ]
    )
    assert rc == 0
    df = pd.read_csv(out)  # the first line is the header
    assert {"speed_ratio", "mu_s", "mu_b", "growth_over_omega_av", "unstable"} <= set(df.columns)
    # isotropic bearings: unstable exactly between the series natural frequencies (eq. 3.23),
    # sqrt(10*0.8/10.8) = 0.8607 .. sqrt(10*1.2/11.2) = 1.0351; grid points 2e-3 from an edge are skipped
    lo, hi = math.sqrt(8 / 10.8), math.sqrt(12 / 11.2)
    W = df["speed_ratio"].to_numpy()
    far = (np.abs(W - lo) > 2e-3) & (np.abs(W - hi) > 2e-3)
    np.testing.assert_array_equal(df["unstable"].to_numpy()[far], ((W > lo) & (W < hi))[far])
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
    text = capsys.readouterr().out
    assert "unstable_fraction" in text and "wrote" in text


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_chart_npz_linearized_with_workers(tmp_path):
    from rotorlab.solve.chart import ChartResult

    out = tmp_path / "c.npz"
    rc = main(
        [
            "chart",
            "--mu-s",
            "0.1,0.3",
            "--mu-b",
            "0.5",
            "--speed-ratio",
            "0.5:1.5:0.25",
            "--stiffness-ratio",
            "1",
            "--stiffness",
            "linearized",
            "--harmonics",
            "2",
            "--criterion",
            "max_real",
            "--workers",
            "2",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert rc == 0
    res = ChartResult.load(out)
    assert res.growth.shape == (1, 1, 1, 2, 5)
    assert res.info["stiffness"] == "linearized" and res.info["criterion"] == "max_real"


def test_chart_bad_options(tmp_path, capsys):
    assert main(["chart", "--harmonics", "many", "--quiet"]) == 2
    assert "--harmonics" in capsys.readouterr().err
    assert main(["chart", "--out", str(tmp_path / "x.txt"), "--quiet"]) == 2
    assert ".csv or .npz" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # argparse usage error
        main(["chart", "--mu-s", "0.5:0.1:0.1"])
    assert exc.value.code == 2
    assert "START:STOP:STEP" in capsys.readouterr().err


@pytest.mark.slow  # 2 s on a loaded 2-core machine
def test_chart_on_a_dask_scheduler_matches_serial(tmp_path):
    # --dask-scheduler ADDRESS: a real (in-process, 1 worker) distributed cluster; the chart
    # must be identical to the serial one
    import distributed

    from rotorlab.solve.chart import ChartResult

    args = [
        "chart",
        "--mu-s",
        "0.2",
        "--mu-b",
        "0.5",
        "--speed-ratio",
        "0.6:1.4:0.2",
        "--stiffness-ratio",
        "1",
        "--quiet",
    ]
    rc = main([*args, "--out", str(tmp_path / "serial.npz")])
    assert rc == 0
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        rc = main(
            [
                *args,
                "--dask-scheduler",
                cluster.scheduler_address,
                "--out",
                str(tmp_path / "dask.npz"),
            ]
        )
    assert rc == 0
    a = ChartResult.load(tmp_path / "serial.npz")
    b = ChartResult.load(tmp_path / "dask.npz")
    np.testing.assert_array_equal(a.growth, b.growth)
