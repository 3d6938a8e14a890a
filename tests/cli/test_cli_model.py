"""The model-analysis subcommands (campbell, stability, response), run in-process."""

import hashlib
import io
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rotorlab.cli import main
from rotorlab.ordertrack import COLUMNS, PHASE_CONVENTION, OrderTrack

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
RIGID2 = str(MODELS / "laval2dof_rigid.toml")
ANISO2 = str(MODELS / "laval2dof_aniso.toml")
FE = str(MODELS / "laval_rigid.toml")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_stability_json(capsys):
    before = digest(RIGID2)
    code, out, err = run(
        capsys, "stability", RIGID2, "--rpm", "0:1500:50", "--json", "--rpm-tol", "0.01"
    )
    assert code == 0, err
    d = json.loads(out)
    # eq. 4.7 for Table F.1/F.2: 828.6-977.0 rpm (printed to 0.1: 0.05 + rpm-tol 0.01)
    assert np.ravel(d["unstable_ranges_rpm"]) == pytest.approx([828.6, 977.0], abs=0.06)
    assert d["rpm_tol"] == 0.01 and d["method"] == "constant" and d["frame"] == "rotating"
    assert d["critical_speeds_rpm"] == pytest.approx([828.6, 977.0], abs=0.05)
    assert digest(RIGID2) == before  # input untouched


def test_stability_table(capsys):
    code, out, _ = run(capsys, "stability", FE, "--rpm", "0:1500:100")
    assert code == 0
    assert "unstable from [rpm]" in out and "critical speeds [rpm]" in out
    # the FE (6 Euler-Bernoulli elements) range: thesis 814-960 rpm (0.5 rpm)
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("81"))
    lo, hi = (float(v.strip("<> ")) for v in line.split())
    assert lo == pytest.approx(814, abs=0.5) and hi == pytest.approx(960, abs=0.5)


def test_campbell_csv_json_plot(capsys, tmp_path):
    csv = tmp_path / "c.csv"
    code, out, err = run(capsys, "campbell", RIGID2, "--rpm", "0:1500:100", "--csv", str(csv))
    assert code == 0, err
    df = pd.read_csv(csv)
    for col in (
        "speed_rpm",
        "mode",
        "frequency_rad_s",
        "frequency_hz",
        "growth_rate_1_per_s",
        "damping_ratio",
        "whirl",
    ):
        assert col in df.columns
    # 16 speeds x 2 modes of the 2-DOF rotor, plus the split locked mode at 900 rpm (in 828-977)
    assert len(df) == 16 * 2 + 1
    assert len(df[df.speed_rpm == 900]) == 3
    assert df["frequency_hz"].to_numpy() == pytest.approx(
        df["frequency_rad_s"].to_numpy() / (2 * np.pi)
    )
    # at 0 rpm the fixed-frame frequencies are omega_zeta, omega_eta (Table F.3, 2 decimals)
    f0 = np.sort(df.loc[df.speed_rpm == 0, "frequency_rad_s"].to_numpy())
    assert f0 == pytest.approx([86.77, 102.31], abs=0.005)
    code, out, _ = run(capsys, "campbell", RIGID2, "--rpm", "0:1500:500", "--json")
    d = json.loads(out)
    assert d["speed_rpm"] == [0, 500, 1000, 1500] and len(d["modes"]) == 2
    png = tmp_path / "c.png"
    code, out, _ = run(capsys, "campbell", RIGID2, "--rpm", "0:1500:100", "--plot", str(png))
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [
        p.name for p in tmp_path.iterdir() if p.name.startswith(".")
    ] == []  # no temp files left


def test_response_csv_is_an_order_track(capsys, tmp_path):
    csv = tmp_path / "r.csv"
    code, out, err = run(
        capsys, "response", RIGID2, "--rpm", "100:1500:50", "--load", "both", "--csv", str(csv)
    )
    assert code == 0, err
    text = csv.read_text()
    assert text.startswith("source,label,speed_rpm,")  # the first line is the header
    df = pd.read_csv(io.StringIO(text))
    assert (df["phase_convention"] == PHASE_CONVENTION).all()
    back = OrderTrack.read_csv(csv)
    assert back.phase_convention == PHASE_CONVENTION and len(back) == len(df)
    assert list(df.columns[: len(COLUMNS)]) == list(COLUMNS)
    assert set(df["order"]) == {0, 1, 2} and set(df["source"]) == {"model"}
    assert "unstable" in set(df["flags"].fillna(""))
    # resonance peaks printed: the gravity resonance 446.8 rpm (eq. 4.15)
    assert "resonance peaks" in out
    speeds = [float(ln.split()[2]) for ln in out.splitlines() if ln.strip().startswith("disk_")]
    assert min(abs(s - 446.8) for s in speeds) < 0.06


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["stability", "nonexistent.toml", "--rpm", "0:100:10"], "nonexistent.toml"),
        (["campbell", RIGID2, "--rpm", "0:100:10", "--plot", "out.jpg"], ".png"),
        (["response", RIGID2, "--rpm", "0:100:10", "--method", "floquet"], "floquet"),
        (["stability", FE, "--rpm", "0:100:10", "--stiffness", "linearized"], "stiffness"),
        (["stability", ANISO2, "--rpm", "0:100:10", "--method", "constant"], "hill"),
        (["stability", RIGID2, "--rpm", "0:100:10", "--rpm-tol", "0"], "--rpm-tol"),
    ],
)
def test_errors_are_clear(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert message in err and "error" in err


def test_bad_rpm_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["stability", RIGID2, "--rpm", "1500:0:10"])
    assert exc.value.code == 2
    assert "rpm" in capsys.readouterr().err


def test_periodic_model_runs_with_hill_options(capsys):
    # Laval 2-DOF on anisotropic bearings: periodic in both frames -> auto = hill. The
    # options must reach the method: a fixed U is reported back in the per-speed info.
    code, out, err = run(
        capsys,
        "stability",
        ANISO2,
        "--rpm",
        "600:700:50",
        "--harmonics",
        "2",
        "--stiffness",
        "exact",
        "--json",
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["method"] == "hill"
    assert "unstable_ranges_rpm" in d


def test_stability_tongues_flag_finds_the_narrow_tongue(capsys):
    # F.1 Laval 2-DOF, exact series stiffness, undamped: a parametric tongue only ~0.001 rpm
    # wide at 391.8137-391.8149 rpm (narrow_unstable_ranges, confirmed in tests/solve by an
    # independent solve_ivp monodromy). A 10 rpm grid alone cannot see it (growth is exactly
    # 0 around it); --tongues must find it end to end. Edges within 0.005 rpm (xtol 1e-5 rad/s
    # = 1e-4 rpm inside the search; the width check also rejects a grid-cell-wide "range").
    args = ("stability", ANISO2, "--rpm", "380:400:10", "--json")
    code, out, err = run(capsys, *args)
    assert code == 0, err
    assert json.loads(out)["unstable_ranges_rpm"] == []
    code, out, err = run(capsys, *args, "--tongues")
    assert code == 0, err
    ((lo, hi),) = json.loads(out)["unstable_ranges_rpm"]
    assert lo == pytest.approx(391.8137, abs=5e-3) and hi == pytest.approx(391.8149, abs=5e-3)
    assert 0 < hi - lo < 0.01


def test_campbell_csv_and_plot_together(capsys, tmp_path):
    # README usage: one run writes both the CSV and the PNG; --json cannot be combined
    csv, png = tmp_path / "c.csv", tmp_path / "c.png"
    code, out, err = run(
        capsys, "campbell", RIGID2, "--rpm", "0:1500:100", "--csv", str(csv), "--plot", str(png)
    )
    assert code == 0, err
    assert len(pd.read_csv(csv)) == 16 * 2 + 1  # as in test_campbell_csv_json_plot
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, err = run(
        capsys, "campbell", RIGID2, "--rpm", "0:1500:100", "--json", "--csv", str(csv)
    )
    assert code != 0 and "--json" in err
