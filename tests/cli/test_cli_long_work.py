"""The CLI's long-running paths: progress, warnings, Ctrl-C, resource guards, tongue cost.

Subprocess runs of ``python -m rotorlab ...`` from the repository root (``cli``/``cli_tty``
fixtures fail on a Python traceback), small grids so that the corpus stays fast.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
LAVAL2 = "analysis/models/laval2dof_rigid.toml"
ANISO2 = "analysis/models/laval2dof_aniso.toml"
FE = "analysis/models/laval_aniso.toml"


# ------------------------------------------------------------------ progress


@pytest.mark.parametrize("command", ["campbell", "stability", "response"])
def test_progress_bar_on_a_terminal_only(cli, cli_tty, command):
    args = (command, LAVAL2, "--rpm", "0:1500:100")
    code, out, err = cli_tty(*args)
    assert code == 0
    assert f"{command}:" in err and "speed" in err and "%|" in err  # the tqdm bar
    code, out, err = cli_tty(*args, "--quiet")
    assert code == 0 and "%|" not in err
    p = cli(*args)  # stderr is a pipe: no bar
    assert p.returncode == 0 and p.stderr == ""


# ------------------------------------------------------------------ warnings


def test_convergence_warnings_become_one_cli_line_in_rpm(cli):
    # Hill with auto U does not converge below ~1 rpm on this model (U stops at 40)
    p = cli("stability", ANISO2, "--rpm", "0.2:1:0.2")
    assert p.returncode == 0
    lines = p.stderr.splitlines()
    assert len(lines) == 1, p.stderr
    line = lines[0]
    assert line.startswith("rotorlab stability: warning: Hill truncation not converged")
    assert "at 5 speeds: 0.2, 0.4, 0.6, 0.8, 1.0 rpm" in line
    assert "ConvergenceWarning" not in line and ".py:" not in line and "rad/s" not in line


def test_worker_warnings_reach_the_parent(cli):
    # the same warnings, raised in worker processes, are summarised by the parent too
    p = cli("stability", ANISO2, "--rpm", "0.2:1:0.2", "--jobs", "2")
    assert p.returncode == 0
    assert p.stderr.count("\n") == 1 and "at 5 speeds" in p.stderr


def test_library_still_raises_the_warnings():
    from rotorlab.errors import ConvergenceWarning
    from rotorlab.model import load_model
    from rotorlab.solve.stability_ranges import stability

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        stability(load_model(ROOT / ANISO2), [0.2 * np.pi / 30, 0.4 * np.pi / 30])
    cw = [w.message for w in caught if issubclass(w.category, ConvergenceWarning)]
    assert cw and cw[0].speed_rad_s == pytest.approx(0.2 * np.pi / 30)
    assert cw[0].what.startswith("Hill truncation not converged")


# ------------------------------------------------------------------ Ctrl-C


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie waiting for its (re)parent counts as gone
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("group", [False, True], ids=["kill-parent", "terminal-ctrl-c"])
def test_ctrl_c_stops_workers_at_once_and_exits_130(group):
    # a ~6000-speed Hill sweep on 2 worker processes (tens of seconds); interrupt it. A
    # terminal's Ctrl-C signals the whole process group (the workers too): group=True
    p = subprocess.Popen(
        [sys.executable, "-m", "rotorlab", "stability", ANISO2, "--rpm", "1:1500:0.25"]
        + ["--jobs", "2", "--quiet"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=group,
    )
    deadline = time.monotonic() + 30
    workers: list[int] = []
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = [
            c
            for c in _children(p.pid)
            if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text(errors="replace")
        ]
    assert len(workers) == 2, "the sweep did not start its workers"
    time.sleep(1.0)  # the workers are busy
    assert p.poll() is None
    t0 = time.monotonic()
    if group:
        os.killpg(p.pid, signal.SIGINT)
    else:
        p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=20)
    elapsed = time.monotonic() - t0
    assert p.returncode == 130
    assert elapsed < 5.0  # was 10-25 s: the pool waited for the running tasks
    assert err.splitlines() == ["rotorlab stability: interrupted"] and "Traceback" not in err
    time.sleep(0.5)
    assert not [w for w in workers if _alive(w)]  # no orphaned worker keeps computing


# ------------------------------------------------------------------ grid guard


def test_huge_grid_is_refused_before_allocating(cli):
    t0 = time.monotonic()
    p = cli("stability", LAVAL2, "--rpm", "0:1e9:1", timeout=30)
    assert p.returncode == 2
    assert "1,000,000,001 speeds" in p.stderr and "limit of 10,000" in p.stderr
    assert "--max-speeds" in p.stderr
    assert time.monotonic() - t0 < 20  # no 8 GB array was built


def test_max_speeds_overrides_the_limit(cli):
    p = cli("campbell", LAVAL2, "--rpm", "0:300:100", "--max-speeds", "3", "--json")
    assert p.returncode == 2 and "4 speeds, more than the limit of 3" in p.stderr
    p = cli("campbell", LAVAL2, "--rpm", "0:300:100", "--max-speeds", "4", "--json")
    assert p.returncode == 0 and json.loads(p.stdout)["speed_rpm"] == [0, 100, 200, 300]


def test_help_documents_the_limit_and_the_tongue_cost(cli):
    p = cli("stability", "--help")
    assert p.returncode == 0
    text = " ".join(p.stdout.split())
    assert "--max-speeds N" in text and "10,000" in text
    assert "--tongue-budget" in text and "times the sweep" in text


# ------------------------------------------------------------------ floquet on FE


def test_floquet_on_fe_model_is_refused_with_a_pointer(cli):
    t0 = time.monotonic()
    p = cli("campbell", FE, "--rpm", "0:1500:10", "--method", "floquet")
    assert p.returncode == 2
    assert "--method hill" in p.stderr and "reduce_modes" in p.stderr
    assert time.monotonic() - t0 < 30  # refused up front, not after minutes


# ------------------------------------------------------------------ tongues


def test_tongue_search_costs_a_small_multiple_of_the_sweep():
    """The tongue search stays within its budget and still finds the 391.81 rpm tongue.

    F.1 Laval rotor (2 DOF, exact stiffness, undamped) on a 25 rpm grid: the search used
    2920 Hill evaluations (33 s) before the budget, dominated by hundreds of multiplier
    collisions below 100 rpm; with budget 3 it works from the top speed down and stops
    below ~200 rpm with a warning naming the speed.
    """
    from rotorlab.errors import ConvergenceWarning
    from rotorlab.model import load_model
    from rotorlab.solve import tongues
    from rotorlab.solve.grid import eigen_grid, resolve_system

    system = resolve_system(load_model(ROOT / ANISO2))
    w = np.arange(25.0, 1500.0 + 1e-9, 25.0) * np.pi / 30
    eigs = eigen_grid("hill", system, {"harmonics": "auto"}, w, None)
    calls = [0]
    real = tongues.eigen_hill

    def counted(*a, **k):
        calls[0] += 1
        return real(*a, **k)

    tongues.eigen_hill = counted
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = tongues.narrow_unstable_ranges(
                system, w, eigs, growth_tol=1e-7, xtol=1e-5, harmonics="auto", budget=3.0
            )
    finally:
        tongues.eigen_hill = real
    rpm = [(lo * 30 / np.pi, hi * 30 / np.pi) for lo, hi in out]
    assert any(lo == pytest.approx(391.814, abs=5e-3) and 0 < hi - lo < 0.01 for lo, hi in rpm)
    assert calls[0] < 800  # 2920 without the budget
    stop = [m.message for m in caught if issubclass(m.category, ConvergenceWarning)]
    assert stop and "tongue search stopped at its cost limit" in str(stop[-1])
    assert stop[-1].speed_rad_s > 0


def test_tongue_ranges_printed_with_digits_that_show_their_width(cli):
    p = cli("stability", ANISO2, "--rpm", "380:400:10", "--tongues")
    assert p.returncode == 0
    row = next(ln for ln in p.stdout.splitlines() if ln.strip().startswith("391.8"))
    lo, hi = row.split()
    assert lo != hi and 0 < float(hi) - float(lo) < 0.01  # was "391.81  391.81"


def test_warning_summary_groups_kinds_and_lists_speeds_in_rpm():
    import io

    from rotorlab.cli._feedback import Feedback
    from rotorlab.errors import ConvergenceWarning

    err = io.StringIO()
    with Feedback("campbell", total=10, stream=err):
        for rpm in range(100, 1100, 100):  # 10 speeds of one kind
            warnings.warn(
                ConvergenceWarning(
                    f"Hill truncation not converged at U=10 at {rpm} rpm",
                    what="Hill truncation not converged (U=10)",
                    speed_rad_s=rpm * np.pi / 30,
                ),
                stacklevel=2,
            )
        for _ in range(2):  # another kind, twice
            warnings.warn(
                ConvergenceWarning("floquet x", what="Floquet not converged", speed_rad_s=1.0),
                stacklevel=2,
            )
        warnings.warn(RuntimeWarning("overflow in exp"), stacklevel=2)  # once: as it is
        warnings.warn(
            DeprecationWarning("internal"), stacklevel=2
        )  # hidden, as by Python's defaults
    lines = err.getvalue().splitlines()
    assert lines == [
        "rotorlab campbell: warning: Hill truncation not converged (U=10) at 10 speeds: "
        "100.0, 200.0, 300.0, ... between 100.0 and 1000.0 rpm",
        "rotorlab campbell: warning: Floquet not converged at 1 speed: 9.5 rpm",
        "rotorlab campbell: warning: overflow in exp",
    ]
