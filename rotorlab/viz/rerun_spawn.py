"""Opening the viewer shipped with rerun-sdk on a written .rrd (``spawn=True``).

The viewer needs a window: on Linux/BSD without X11 or Wayland it cannot start, which is
said before any work is done (:func:`viewer_display_problem`); a viewer that exits with an
error at once (no GPU driver, say) is reported with its message (:func:`spawn_file`).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from rotorlab.errors import RotorlabError


def viewer_display_problem() -> str | None:
    """Why the viewer cannot open a window here (Linux/BSD without X11 or Wayland), or None."""
    if sys.platform.startswith(("win", "darwin")):
        return None
    if any(os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")):
        return None
    return "no display (neither DISPLAY nor WAYLAND_DISPLAY/WAYLAND_SOCKET is set)"


#: How long to watch a spawned viewer for an immediate failure [s].
SPAWN_WATCH_S = 1.5


def spawn_file(path: Path) -> None:
    """Open the viewer shipped with rerun-sdk on the written file, detached; a viewer
    that exits with an error at once (no GPU driver, no display) is reported."""
    log = tempfile.NamedTemporaryFile(prefix="rotorlab-rerun-viewer-", suffix=".log", delete=False)
    proc = subprocess.Popen(
        [sys.executable, "-m", "rerun", str(path)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=log,
        start_new_session=True,
    )
    log.close()
    try:
        code = proc.wait(timeout=SPAWN_WATCH_S)
    except subprocess.TimeoutExpired:
        return  # running: the viewer's window is up (its messages go to the log file)
    if code != 0:
        text = Path(log.name).read_text(errors="replace").strip().splitlines()
        last = [ln for ln in text if "Error" in ln or "error" in ln][-1:] or text[-1:]
        raise RotorlabError(
            f"the Rerun viewer exited with status {code} at once "
            f"({last[0].strip() if last else 'no message'}; log: {log.name}); the recording "
            f"is written: open it with `rerun {path}`"
        )
