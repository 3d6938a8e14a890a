"""Campaigns: many recordings tracked on any executor, one summary row per recording."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorlab.io import Recording, write_recording
from rotorlab.parallel import get_executor
from rotorlab.signal.campaign import expand_recordings, track_many, write_table
from rotorlab.signal.track import TrackOptions

FS = 2000.0
RPMS = (700.0, 800.0, 860.0, 920.0, 980.0, 1040.0, 1100.0, 1200.0)  # small steps, as a rig steps


def _write_stepped(path, resonance_rpm, *, zeta=0.05):
    """Dwells of 4 s each, 1X of a single-DOF rotor resonating at ``resonance_rpm``."""
    rng = np.random.default_rng(int(resonance_rpm))
    ys, zs, pulses, t0 = [], [], [], 0.0
    for rpm in RPMS:
        n = int(4.0 * FS)
        t = t0 + np.arange(n) / FS
        w = rpm / 60.0 * 2 * np.pi
        r = rpm / resonance_rpm
        X = 20e-6 * r**2 / (1 - r**2 + 2j * zeta * r)
        ys.append((X * np.exp(1j * w * (t - t0))).real)
        zs.append((-1j * X * np.exp(1j * w * (t - t0))).real)
        pulses.append(t0 + np.arange(0.0, 4.0, 60.0 / rpm))
        t0 += 4.0
    rec = Recording.from_arrays(
        probes={
            "disk_y": (np.concatenate(ys) + rng.normal(0, 5e-8, 8 * int(4 * FS)), FS, 0.0, 0.2),
            "disk_z": (np.concatenate(zs) + rng.normal(0, 5e-8, 8 * int(4 * FS)), FS, 90.0, 0.2),
        },
        tacho_times_s=np.concatenate(pulses),
    )
    write_recording(rec, path)
    return path


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    for k, res in enumerate((880.0, 950.0, 1010.0)):
        _write_stepped(d / f"run{k}.mcap", res)
    (d / "broken.mcap").write_bytes(b"not an mcap file at all")
    (d / "notes.txt").write_text("ignored: not a recording")
    return d


def test_every_recording_tracked_and_errors_kept_as_rows(campaign):
    res = track_many([campaign], options=TrackOptions(ramps=False))
    table = res.summary_table()
    assert list(table.recording.map(lambda p: p.rsplit("/", 1)[-1])) == [
        "broken.mcap",
        "run0.mcap",
        "run1.mcap",
        "run2.mcap",
    ]
    broken = table.iloc[0]
    assert broken.status == "error" and "broken.mcap" in broken.error and "MCAP" in broken.error
    ok = table.iloc[1:]
    assert (ok.status == "ok").all() and (ok.n_dwells == len(RPMS)).all()
    # the 1X peak of each run is at its dwell nearest the resonance (880, 950, 1010 rpm)
    peaks = [float(s.split()[-1]) for s in ok.resonances_rpm.map(lambda t: t.split("; ")[0])]
    assert np.all(np.diff(peaks) > 0), peaks  # stiffer run, higher resonance
    tracks = res.to_dataframe()
    assert set(tracks.recording) == set(ok.recording)
    assert len(tracks) == ok.n_rows.sum()


@pytest.mark.slow  # 6 s on a loaded 2-core machine
def test_process_pool_and_dask_give_the_serial_result(campaign):
    import distributed

    opt = TrackOptions(ramps=False)
    serial = track_many([campaign], options=opt).to_dataframe()
    with get_executor(workers=2) as ex:
        pool = track_many([campaign], options=opt, executor=ex).to_dataframe()
    pd.testing.assert_frame_equal(pool, serial)
    with distributed.Client(
        processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None
    ) as client:
        dask = track_many([campaign], options=opt, executor=get_executor(dask_client=client))
    pd.testing.assert_frame_equal(dask.to_dataframe(), serial)
    assert dask.executor == "dask"


def test_tables_as_csv_and_parquet(campaign, tmp_path):
    res = track_many([campaign / "run0.mcap"], options=TrackOptions(ramps=False))
    written = res.write(tmp_path / "out", format="parquet")
    back = pd.read_parquet(written[1])
    pd.testing.assert_frame_equal(back, res.to_dataframe(), check_dtype=False)
    csv = res.write(tmp_path / "out_csv")
    assert pd.read_csv(csv[0]).recording.tolist() == [str(campaign / "run0.mcap")]
    with pytest.raises(ValueError, match=r"\.csv or \.parquet"):
        write_table(res.summary_table(), tmp_path / "x.xlsx")
    with pytest.raises(FileNotFoundError, match="parent folder"):
        res.write(tmp_path / "missing" / "out")


def test_folder_rules(tmp_path):
    dwell = tmp_path / "dwells"
    dwell.mkdir()
    (dwell / "a_300rpm.mat").write_bytes(b"")
    assert expand_recordings([dwell]) == [dwell]  # only .mat files: one stepped recording
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "x.txt").write_text("")
    with pytest.raises(ValueError, match="holds no recording"):
        expand_recordings([empty])
    with pytest.raises(FileNotFoundError, match="no such file or folder"):
        expand_recordings([tmp_path / "nope.mcap"])


@pytest.mark.slow  # 6 s on a loaded 2-core machine
def test_cli_campaign_summary_tracks_and_errors(campaign, tmp_path, capsys):
    from rotorlab.cli import main

    summary, tracks = tmp_path / "s.parquet", tmp_path / "t.csv"
    rc = main(
        ["track", str(campaign), "--no-ramps", "--summary", str(summary), "--tracks", str(tracks)]
    )
    out = capsys.readouterr()
    assert rc == 1  # one recording could not be read: the campaign reports it and goes on
    assert "3 of 4 recordings tracked" in out.out and "broken.mcap" in out.err
    table = pd.read_parquet(summary)
    assert list(table.status) == ["error", "ok", "ok", "ok"]
    assert pd.read_csv(tracks).recording.nunique() == 3
    # single-recording options are refused in campaign mode, and the reverse
    assert main(["track", str(campaign), "--csv", str(tmp_path / "x.csv")]) == 2
    assert "--summary and --tracks" in capsys.readouterr().err
    assert main(["track", str(campaign / "run0.mcap"), "--summary", str(tmp_path / "y.csv")]) == 2
    assert "apply to campaigns" in capsys.readouterr().err
    ok = [campaign / "run0.mcap", campaign / "run1.mcap"]
    assert main(["track", *map(str, ok), "--jobs", "2", "--no-ramps"]) == 0
    assert "2 of 2 recordings tracked (process)" in capsys.readouterr().out
