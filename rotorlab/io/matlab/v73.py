"""MATLAB 7.3 .mat files (HDF5 with a 512-byte user block) through :mod:`h5py`, truly lazy.

How MATLAB lays a v7.3 file out (and what this reader relies on):

- every variable is an HDF5 dataset (arrays) or group (structs) at the root, with an
  attribute ``MATLAB_class`` (``double``, ``int64``, ``char``, ``logical``, ``struct``,
  ``cell`` ...);
- storage is column-major, so the HDF5 shape is MATLAB's shape reversed: a MATLAB N x 1
  column vector is an HDF5 dataset of shape (1, N), a 1 x N row vector one of shape (N, 1);
- ``char`` arrays are ``uint16`` (UTF-16 code units, ``MATLAB_int_decode = 2``);
- struct fields are the group's members; ``MATLAB_fields`` (variable-length strings) lists
  them in MATLAB's order;
- cell arrays are datasets of object references into the hidden group ``#refs#``;
- empty arrays carry ``MATLAB_empty = 1`` and store their dimensions as data.

A window ``[start, stop)`` of a vector is one HDF5 hyperslab read of the non-singleton axis:
only the chunks covering the window are read and decompressed.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.io.matlab.stores import MatHeader, MatStore, MatVarInfo, read_mat_header, split_path

_HIDDEN = ("#refs#", "#subsystem#")


def _attr_text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("ascii", "replace")
    if isinstance(value, np.ndarray) and value.dtype.kind == "S":
        return b"".join(value.reshape(-1)).decode("ascii", "replace")
    return str(value)


class V73Store(MatStore):
    """Variables of a MATLAB 7.3 file, read lazily with h5py."""

    def __init__(self, path: str | Path, header: MatHeader | None = None) -> None:
        import h5py

        self.path = Path(path)
        self.header = header or read_mat_header(self.path)
        self.version = self.header.version
        try:
            self._file = h5py.File(self.path, "r")
        except OSError as exc:
            m = re.search(r"eof = (\d+).*stored_eof = (\d+)", str(exc))
            if m:  # HDF5 addresses count from the superblock at byte 512
                have, want = int(m.group(1)) + 512, int(m.group(2)) + 512
                raise RecordingError(
                    f"truncated: the file ends at byte {have} but its HDF5 superblock "
                    f"declares {want} bytes ({want - have} bytes missing); expected a "
                    "complete MATLAB 7.3 file",
                    path=self.path,
                    offset=have,
                ) from exc
            raise RecordingError(
                f"HDF5 layer cannot open the file ({exc}); expected a complete MATLAB 7.3 "
                "file (HDF5 after a 512-byte user block) - corrupt?",
                path=self.path,
                offset=512,
            ) from exc

    # -- navigation -------------------------------------------------------------------------

    def _node(self, name: str):
        node = self._file
        for part in split_path(name):
            import h5py

            if not isinstance(node, h5py.Group) or part not in node or part in _HIDDEN:
                return None
            node = node[part]
        return None if node is self._file else node

    def _class(self, node) -> str:
        import h5py

        if "MATLAB_class" in node.attrs:
            return _attr_text(node.attrs["MATLAB_class"])
        return "struct" if isinstance(node, h5py.Group) else node.dtype.name

    def _info(self, name: str, node) -> MatVarInfo:
        import h5py

        if isinstance(node, h5py.Group):
            return MatVarInfo(name, (1, 1), self._class(node))
        if int(np.asarray(node.attrs.get("MATLAB_empty", 0)).reshape(-1)[0]):
            return MatVarInfo(name, (0, 0), self._class(node))
        return MatVarInfo(name, tuple(int(d) for d in reversed(node.shape)), self._class(node))

    def variables(self) -> list[MatVarInfo]:
        return [self._info(k, self._file[k]) for k in self._file.keys() if k not in _HIDDEN]

    def info(self, name: str) -> MatVarInfo | None:
        node = self._node(name)
        return None if node is None else self._info(name, node)

    def fields(self, name: str) -> list[str]:
        import h5py

        node = self._node(name)
        if not isinstance(node, h5py.Group):
            info = self.info(name)
            raise RecordingError(
                f"expected a struct; found {info.describe() if info else 'no such variable'}",
                path=self.path,
                key=name,
            )
        if "MATLAB_fields" in node.attrs:
            return [_attr_text(f) for f in node.attrs["MATLAB_fields"]]
        return list(node.keys())

    def _dataset(self, name: str, expected: str):
        import h5py

        node = self._node(name)
        if node is None:
            self.require(name, expected=expected)
        if not isinstance(node, h5py.Dataset):
            raise RecordingError(
                f"variable is {self.info(name).describe()}; expected {expected}",
                path=self.path,
                key=name,
            )
        return node

    # -- data -------------------------------------------------------------------------------

    def read_array(self, name: str) -> np.ndarray:
        ds = self._dataset(name, "a numeric array")
        cls = self._class(ds)
        if cls in ("char", "cell", "struct") or ds.dtype.kind not in "fiub":
            raise RecordingError(
                f"variable is {self.info(name).describe()}; expected a numeric array",
                path=self.path,
                key=name,
            )
        if int(np.asarray(ds.attrs.get("MATLAB_empty", 0)).reshape(-1)[0]):
            return np.zeros((0, 0))
        value = np.asarray(ds[()])
        if cls == "logical":
            value = value.astype(bool)
        return value.T

    def read_string(self, name: str) -> str:
        """A char array (rows joined by newlines) or a cell array of char (items joined)."""
        ds = self._dataset(name, "a char array")
        return self._text(ds, name)

    def _text(self, ds, name: str) -> str:
        cls = self._class(ds)
        if cls == "cell":  # object references into #refs#, MATLAB column-major order
            if int(np.asarray(ds.attrs.get("MATLAB_empty", 0)).reshape(-1)[0]):
                return ""
            return "\n".join(self._text(self._file[ref], name) for ref in ds[()].reshape(-1))
        if cls != "char":
            raise RecordingError(
                f"variable is {self.info(name).describe()}; expected a char array (text) "
                "or a cell array of char",
                path=self.path,
                key=name,
            )
        if int(np.asarray(ds.attrs.get("MATLAB_empty", 0)).reshape(-1)[0]):
            return ""
        rows = np.asarray(ds[()]).T  # MATLAB rows x cols of UTF-16 code units
        return "\n".join(
            np.ascontiguousarray(r, dtype="<u2").tobytes().decode("utf-16-le") for r in rows
        )

    def read_vector(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        n = self.vector_length(name)
        stop = n if stop is None else min(stop, n)
        start = max(0, min(start, stop))
        ds = self._dataset(name, "a numeric vector")
        if n == 0 or start == stop:
            return np.zeros(0, dtype=ds.dtype)
        if ds.ndim == 1:
            return ds[start:stop]
        if ds.ndim == 2 and ds.shape[0] == 1:
            return ds[0, start:stop]
        if ds.ndim == 2:
            return ds[start:stop, 0]
        return np.asarray(ds[()]).reshape(-1)[start:stop]

    def close(self) -> None:
        try:
            self._file.close()
        except Exception:  # already closed
            pass
