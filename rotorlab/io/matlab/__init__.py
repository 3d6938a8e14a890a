"""MATLAB .mat recordings: one file (v4, v5/v7, v7.3) or a folder of one-file-per-dwell files.

Modules: :mod:`~rotorlab.io.matlab.stores` (header, version, the store interface),
:mod:`~rotorlab.io.matlab.v5` (scipy.io store), :mod:`~rotorlab.io.matlab.v73` (h5py store),
:mod:`~rotorlab.io.matlab.layout` (rotorlab's export layout and explicit mappings),
:mod:`~rotorlab.io.matlab.backend` (version dispatch, one file as a backend),
:mod:`~rotorlab.io.matlab.folder` (dwell folders) and :mod:`~rotorlab.io.matlab.writer`.
Importing this package only registers the formats; scipy and h5py are imported when a file
is opened.
"""

from __future__ import annotations

from rotorlab.io.registry import register_format

register_format(
    "mat",
    reader="rotorlab.io.matlab.backend:open_backend",
    writer="rotorlab.io.matlab.writer:write_recording",
    suffixes=(".mat",),
    description="MATLAB .mat (v4/v5 via scipy.io, v7.3 via h5py; version from the header)",
)
register_format(
    "mat-folder",
    reader="rotorlab.io.matlab.folder:open_backend",
    writer="rotorlab.io.matlab.writer:write_mat_folder",
    directory=True,
    description="folder of one-file-per-dwell MATLAB .mat files",
)
register_format(
    "mat-v5",
    reader="rotorlab.io.matlab.backend:open_backend_v5",
    writer="rotorlab.io.matlab.writer:write_recording",
    description="MATLAB v4/v5/v7 .mat forced through scipy.io (no header detection)",
)
register_format(
    "mat-v73",
    reader="rotorlab.io.matlab.backend:open_backend_v73",
    writer="rotorlab.io.matlab.writer:write_recording_v73",
    description="MATLAB v7.3 (HDF5) .mat through h5py",
)
