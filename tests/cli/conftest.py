"""Fixtures: run ``python -m rotorlab ...`` in a subprocess from the repository root, as a user would."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "analysis" / "models"
RECORDING = ROOT / "recordings" / "sample_runup.mcap"


def _rotorlab(*args: str, timeout: float = 60, **kw) -> subprocess.CompletedProcess:
    """Run the CLI; asserts that neither stream shows a Python traceback."""
    p = subprocess.run(
        [sys.executable, "-m", "rotorlab", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )
    assert "Traceback" not in p.stderr and "Traceback" not in p.stdout, p.stderr
    return p


def _rotorlab_on_tty(*args: str, timeout: float = 60) -> tuple[int, str, str]:
    """Run the CLI with stderr on a pseudo-terminal (a person watching); (code, out, err)."""
    import pty

    master, slave = pty.openpty()
    import fcntl
    import struct
    import termios

    # a terminal of 24 x 100 characters (a new pty has size 0 x 0: tqdm would draw nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    p = subprocess.Popen(
        [sys.executable, "-m", "rotorlab", *map(str, args)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=slave,
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    out = p.stdout.read().decode()
    p.stdout.close()
    code = p.wait(timeout=timeout)
    err = b"".join(chunks).decode(errors="replace")
    assert "Traceback" not in err and "Traceback" not in out, err
    return code, out, err


@pytest.fixture
def cli():
    """``cli(*args, timeout=60)`` -> CompletedProcess (text); fails on a traceback."""
    return _rotorlab


@pytest.fixture
def cli_tty():
    """``cli_tty(*args)`` -> (code, stdout, stderr-as-seen-on-a-terminal)."""
    return _rotorlab_on_tty


@pytest.fixture(scope="session")
def resonant_mcap(tmp_path_factory) -> Path:
    """A stepped run-up (2 probes, 2 kHz, 12 dwells 700-1250 rpm, 50 nm noise) whose 1X has one
    clear, unflagged resonance near 950 rpm (single-DOF, zeta 0.05): for tests of the
    resonance lines, independent of the bundled sample (whose 1X peaks sit next to clipped
    dwells and are not reported)."""
    import numpy as np

    from rotorlab.io import Recording, write_recording

    fs, rng = 2000.0, np.random.default_rng(7)
    ys, zs, pulses, t0 = [], [], [], 0.0
    for rpm in np.linspace(700.0, 1250.0, 12):
        t = np.arange(int(4.0 * fs)) / fs
        r = rpm / 950.0
        x = 20e-6 * r**2 / (1 - r**2 + 2j * 0.05 * r) * np.exp(1j * rpm / 60 * 2 * np.pi * t)
        ys.append(x.real + rng.normal(0, 5e-8, t.size))
        zs.append((-1j * x).real + rng.normal(0, 5e-8, t.size))
        pulses.append(t0 + np.arange(0.0, 4.0, 60.0 / rpm))
        t0 += 4.0
    rec = Recording.from_arrays(
        probes={
            "disk_y": (np.concatenate(ys), fs, 0.0, 0.2),
            "disk_z": (np.concatenate(zs), fs, 90.0, 0.2),
        },
        tacho_times_s=np.concatenate(pulses),
    )
    path = tmp_path_factory.mktemp("resonant") / "resonant.mcap"
    write_recording(rec, path)
    return path
