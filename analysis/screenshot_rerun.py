"""Render a saved rotorlab .rrd in the real Rerun viewer, headless, and write a PNG.

Usage::

    python3 analysis/screenshot_rerun.py VIEW.rrd OUT.png [--time S] [--size 1920x1080]

Needs a Vulkan driver: on Debian, ``apt-get install mesa-vulkan-drivers`` (Mesa's
lavapipe software rasterizer; the GL backend does not work headless). The script sets
``WGPU_BACKEND=vulkan`` and points ``VK_ICD_FILENAMES`` at lavapipe's ICD file when the
caller has not set them, starts the viewer shipped with rerun-sdk with ``--headless``
through ``rerun.Viewer.spawn``, opens the file, waits until it has loaded, moves the time
cursor (default: the middle of the recording's ``time`` timeline, i.e. some dwell of a
run-up), saves the screenshot and quits the viewer. It prints what each view reported
(a view that failed to visualize something says so) and exits 1 if the PNG is missing.

To make the view to shoot from the bundled sample::

    python3 -m rotorlab view --recording recordings/sample_runup.mcap \\
        --model analysis/models/laval2dof_aniso.toml --save /tmp/sample.rrd
"""

from __future__ import annotations

import argparse
import glob
import os
import socket
import sys
import time
from pathlib import Path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _env() -> None:
    os.environ.setdefault("WGPU_BACKEND", "vulkan")
    if "VK_ICD_FILENAMES" not in os.environ:
        icd = sorted(glob.glob("/usr/share/vulkan/icd.d/lvp_icd.*.json"))
        if icd:
            os.environ["VK_ICD_FILENAMES"] = icd[0]


def screenshot(
    rrd: Path,
    png: Path,
    *,
    time_s: float | None = None,
    size: str = "1920x1080",
    timeout_s: float = 120.0,
) -> list[str]:
    """Shoot ``rrd`` into ``png``; returns the view reports (one line per view)."""
    import rerun as rr

    _env()
    viewer = rr.Viewer.spawn(
        headless=True,
        port=_free_port(),
        hide_welcome_screen=True,
        extra_args=["--window-size", size],
    )
    try:
        viewer.open(str(rrd.resolve()))
        t_end = time.monotonic() + timeout_s
        state = viewer.get_state()
        while state.loading or not state.recordings:
            if time.monotonic() > t_end:
                raise TimeoutError(f"{rrd}: still loading after {timeout_s:.0f} s")
            time.sleep(0.5)
            state = viewer.get_state()
        if time_s is None:
            time_s = _middle_time(rrd)
        if time_s is not None:
            viewer.set_time("time", duration=time_s, play_state="paused")
        time.sleep(2.0)  # let the software rasterizer paint the new time
        png.parent.mkdir(parents=True, exist_ok=True)
        viewer.save_screenshot(str(png.resolve()))
        state = viewer.get_state()
        return [f"{v}" for v in state.views]
    finally:
        viewer.quit()


def _middle_time(rrd: Path) -> float | None:
    """A time [s] in the middle of the speed trace (the ``/speed/rpm`` entity)."""
    import rerun as rr

    store = rr.chunk.RrdReader(rrd).store()
    times = []
    for chunk in store.stream():
        if chunk.entity_path == "/speed/rpm" and "time" in chunk.timeline_names:
            col = chunk.to_record_batch().column("time")
            times.append(col.cast("int64").to_numpy())
    if not times:
        return None
    import numpy as np

    t = np.sort(np.concatenate(times)) / 1e9
    return float(t[int(0.55 * (t.size - 1))])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rrd", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--time", type=float, help="time cursor [s] (default: mid speed trace)")
    ap.add_argument("--size", default="1920x1080", help="window size in points, WxH")
    args = ap.parse_args()
    if not args.rrd.is_file():
        print(f"{args.rrd}: no such file", file=sys.stderr)
        return 2
    reports = screenshot(args.rrd, args.png, time_s=args.time, size=args.size)
    for r in reports:
        print(r)
    if not args.png.is_file():
        print(f"{args.png}: the viewer wrote no screenshot", file=sys.stderr)
        return 1
    print(f"wrote {args.png} ({args.png.stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
