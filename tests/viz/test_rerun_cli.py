"""``rotorlab view`` / ``rerun_view``: opening the viewer (``--spawn``) and bad input.

No display is needed: the viewer process and rerun's spawn are replaced by recorders, so
the tests check what rotorlab hands to them (the saved file, the blueprint, the stream
content) and what the user is told when the viewer cannot open. A small recording
(2 probes at 0/90 deg, 2 kHz, 6 s at 600 rpm with 1X + 2X) is written to MCAP with
rotorlab's writer so that the CLI reads a real file.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")

FS = 2000.0
RPM = 600.0
ROOT = Path(__file__).resolve().parents[2]


def _recording(*, tacho: bool = True):
    from rotorlab.io import Recording

    t = np.arange(int(6.0 * FS)) / FS
    theta = 2 * np.pi * RPM / 60.0 * t
    rng = np.random.default_rng(3)
    probes = {}
    for k, (p, d) in enumerate((("disk_y", 0.0), ("disk_z", 90.0))):
        x = 8.0 * np.cos(theta - 0.5 - k) + 2.0 * np.cos(2 * theta - 1.0)
        probes[p] = (x + 0.05 * rng.standard_normal(t.size), FS, d, 0.2)
    pulses = np.arange(0.0, t[-1], 60.0 / RPM)
    return Recording.from_arrays(
        probes,
        tacho_times_s=pulses if tacho else None,
        speed_rpm=None if tacho else (np.full(t.size, RPM), FS),
        unit="um",
    )


@pytest.fixture(scope="module")
def mcap(tmp_path_factory):
    from rotorlab.io import write_recording

    d = tmp_path_factory.mktemp("rec")
    write_recording(_recording(), d / "run.mcap")
    write_recording(_recording(tacho=False), d / "no_tacho.mcap")
    return d


def _entities(path: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    for chunk in rr.chunk.RrdReader(path).store().stream():
        out.setdefault(chunk.entity_path, []).append(chunk)
    return out


def _notes(path: Path) -> str:
    for chunk in _entities(path)["/notes"]:
        rb = chunk.to_record_batch()
        if "TextDocument:text" in rb.schema.names:
            return str(rb.column("TextDocument:text").flatten()[0])
    raise AssertionError("no /notes text")


def _n_samples(chunks, *, series: int = 1) -> int:
    """Scalars on ``time`` over ``chunks``, per series (``series`` scalars per row)."""
    n = 0
    for ch in chunks:
        rb = ch.to_record_batch()
        if "Scalars:scalars" in rb.schema.names and "time" in rb.schema.names:
            n += len(rb.column("Scalars:scalars").flatten())
    assert n % series == 0
    return n // series


@pytest.fixture
def display(monkeypatch):
    monkeypatch.setenv("DISPLAY", ":0")


class _Viewer:
    """Stands in for ``subprocess.Popen`` of the viewer: records the call and checks that
    the file it is given is complete (readable, every raw sample in it) at that moment."""

    calls: list = []
    exit_code: int | None = None  # None: still running after the watch time
    message = ""

    def __init__(self, args, **kw):
        path = Path(args[-1])
        n = _n_samples(_entities(path)["/signals"], series=2)  # disk_y and disk_z
        type(self).calls.append((list(args), kw, n))
        if self.message:
            kw["stderr"].write(self.message.encode())
            kw["stderr"].flush()

    def wait(self, timeout=None):
        if self.exit_code is None:
            raise subprocess.TimeoutExpired("rerun", timeout)
        return self.exit_code


def test_spawn_after_save_opens_the_saved_file(tmp_path, monkeypatch, display):
    """--save + --spawn: the viewer shipped with rerun-sdk (``python -m rerun FILE``) is
    started detached on the written file, once the file holds every sample."""
    from rotorlab.viz import rerun_spawn, rerun_view

    monkeypatch.setattr(_Viewer, "calls", [])
    monkeypatch.setattr(rerun_spawn.subprocess, "Popen", _Viewer)
    rec = _recording()
    out = rerun_view(recording=rec, save=tmp_path / "v.rrd", spawn=True)
    assert out == tmp_path / "v.rrd"
    ((args, kw, n),) = _Viewer.calls
    assert args == [sys.executable, "-m", "rerun", str(out)]
    assert kw["start_new_session"] is True and kw["stdin"] == subprocess.DEVNULL
    assert n == rec.probes["disk_y"].n_samples


def test_spawn_viewer_failing_at_once_is_reported(tmp_path, monkeypatch, display):
    """A viewer that exits with an error within the watch time (here: no X server) gives a
    RotorlabError with its message; the written file stays."""
    from rotorlab.errors import RotorlabError
    from rotorlab.viz import rerun_spawn, rerun_view

    monkeypatch.setattr(_Viewer, "calls", [])
    monkeypatch.setattr(_Viewer, "exit_code", 1)
    monkeypatch.setattr(
        _Viewer, "message", "INFO starting\nError: winit EventLoopError: Failed to open X server\n"
    )
    monkeypatch.setattr(rerun_spawn.subprocess, "Popen", _Viewer)
    with pytest.raises(RotorlabError, match="exited with status 1.*Failed to open X server"):
        rerun_view(recording=_recording(), save=tmp_path / "v.rrd", spawn=True)
    assert _n_samples(_entities(tmp_path / "v.rrd")["/signals"], series=2) > 0


def test_spawn_without_save_streams_the_view(tmp_path, monkeypatch, display):
    """--spawn alone: rerun's spawn is called with the default blueprint before anything is
    logged, and the stream carries the same content as a saved file (here the spawned
    viewer is replaced by a file sink)."""
    from rotorlab.viz import rerun_view

    calls = []

    def spawn(self, *, default_blueprint=None, **kw):
        calls.append(default_blueprint)
        self.save(tmp_path / "streamed.rrd", default_blueprint=default_blueprint)

    monkeypatch.setattr(rr.RecordingStream, "spawn", spawn)
    rec = _recording()
    assert rerun_view(recording=rec, spawn=True) is None
    assert len(calls) == 1 and calls[0] is not None
    reader = rr.chunk.RrdReader(tmp_path / "streamed.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    data = _entities(tmp_path / "streamed.rrd")
    for p in ("disk_y", "disk_z"):  # the two series of /signals (one shared clock)
        assert _n_samples(data["/signals"], series=2) == rec.probes[p].n_samples
    assert "/signals/filtered" in data  # the 1X/2X waveforms of both probes
    assert "/window/orbit/1X" in data and "/notes" in data


def test_spawn_stream_to_a_viewer_that_never_came_up(monkeypatch, display):
    """The SDK's gRPC client failing on flush (the viewer did not start) is a RotorlabError."""
    from rotorlab.errors import RotorlabError
    from rotorlab.viz import rerun_view

    def flush(self, *a, **kw):
        raise RuntimeError("gRPC has been unable to connect for 6s")

    monkeypatch.setattr(rr.RecordingStream, "spawn", lambda self, **kw: None)
    monkeypatch.setattr(rr.RecordingStream, "flush", flush)
    with pytest.raises(RotorlabError, match="could not stream to the Rerun viewer.*unable"):
        rerun_view(recording=_recording(), spawn=True)


def test_spawn_without_display_is_a_message(mcap, tmp_path, monkeypatch, capsys):
    """No X11/Wayland: a one-line error before any work (no viewer started, no file)."""
    from rotorlab.cli import main

    for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(v, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")

    def never(*a, **kw):
        raise AssertionError("the viewer must not be started")

    monkeypatch.setattr(rr.RecordingStream, "spawn", never)
    monkeypatch.setattr(subprocess, "Popen", never)
    assert main(["view", "--recording", str(mcap / "run.mcap"), "--spawn"]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "rerun FILE.rrd" in err and "Traceback" not in err
    out = tmp_path / "v.rrd"
    assert main(["view", "--recording", str(mcap / "run.mcap"), "--save", str(out), "--spawn"]) == 2
    assert "no display" in capsys.readouterr().err
    assert not out.exists()


def test_cli_recording_without_keyphasor_states_the_omission(mcap, tmp_path, capsys):
    """A recording with a speed channel but no keyphasor: the view is written (exit 0) with
    the raw traces, and the notes say why there are no 1X/2X waveforms and raw orbits."""
    from rotorlab.cli import main

    out = tmp_path / "v.rrd"
    assert main(["view", "--recording", str(mcap / "no_tacho.mcap"), "--save", str(out)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    data = _entities(out)
    assert _n_samples(data["/signals"], series=2) == int(6.0 * FS)  # disk_y, disk_z
    assert "/signals/filtered" not in data and "/signals/disk_y/1X" not in data
    notes = _notes(out)
    left_out = notes.split("### left out")[1]
    assert "no keyphasor" in left_out and "1X/2X filtered waveforms" in left_out


def test_cli_model_with_unmatched_probes_states_the_omission(mcap, tmp_path, capsys):
    """A model file whose probes match none of the recording's (other names, directions
    45 deg off): exit 0, no predicted curves, and the notes carry predict's reason."""
    from rotorlab.cli import main

    text = (ROOT / "analysis" / "models" / "laval2dof_aniso.toml").read_text()
    text = text.replace(
        'name = "disk_y"\ndirection_deg = 0.0', 'name = "brg_a"\ndirection_deg = 45.0'
    )
    text = text.replace(
        'name = "disk_z"\ndirection_deg = 90.0', 'name = "brg_b"\ndirection_deg = 135.0'
    )
    assert "brg_a" in text and "brg_b" in text
    model = tmp_path / "other_probes.toml"
    model.write_text(text)
    out = tmp_path / "v.rrd"
    args = ["view", "--recording", str(mcap / "run.mcap"), "--model", str(model)]
    assert main([*args, "--save", str(out)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    assert not any("/predicted/" in e for e in _entities(out))
    left_out = _notes(out).split("### left out")[1]
    assert "predicted curves" in left_out and "no common probe" in left_out
    assert "brg_a" in left_out and "disk_y" in left_out


@pytest.mark.parametrize(
    ("target", "message"),
    [("dir.rrd", "is a directory"), ("v.txt", "ending in .rrd"), ("file/v.rrd", "cannot write")],
)
def test_cli_bad_output_paths(mcap, tmp_path, capsys, target, message):
    """An output that is a directory, not .rrd, or under a regular file: exit 2 with a
    one-line error naming the path; nothing is written, the blocking file is untouched."""
    from rotorlab.cli import main

    (tmp_path / "dir.rrd").mkdir()
    (tmp_path / "file").write_text("x")
    out = tmp_path / target
    assert main(["view", "--recording", str(mcap / "run.mcap"), "--save", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(out) in err and "Traceback" not in err
    assert (tmp_path / "file").read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.rrd", "file"]
    assert not any((tmp_path / "dir.rrd").iterdir())
