"""MATLAB .mat files: version detection, truncation checks and the variable-store interface.

A *store* (:class:`MatStore`) gives uniform, read-only access to the variables of one .mat file,
whatever its version: names, shapes and classes without loading data, struct fields, scalars,
strings and windows of vectors. :mod:`rotorlab.io.matlab.v5` implements it with :mod:`scipy.io`
(v4 and v5/v7 files), :mod:`rotorlab.io.matlab.v73` with :mod:`h5py` (v7.3 files, which are HDF5);
:func:`rotorlab.io.matlab.backend.open_store` picks one by the header's version.
Nested struct fields are addressed with dotted paths, e.g. ``"probes.y.direction_deg"``.

This module imports only numpy and the standard library; scipy and h5py are imported by the
store modules when a file is opened.
"""

from __future__ import annotations

import struct
import zlib
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rotorlab.errors import RecordingError

#: Version labels used across the .mat modules.
MAT_V4 = "4"
MAT_V5 = "5"
MAT_V73 = "7.3"

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_V5_HEADER_BYTES = 128
_V73_USERBLOCK_BYTES = 512
# v5 data-element types (MATLAB "MAT-File Format", table 1-1).
_MI_INT8 = 1
_MI_MATRIX = 14
_MI_COMPRESSED = 15


@dataclass(frozen=True)
class MatHeader:
    """What the first bytes of a .mat file say.

    Attributes
    ----------
    version
        ``"4"``, ``"5"`` (v5, v6 and v7 share this layout) or ``"7.3"`` (HDF5).
    text
        The descriptive header text (empty for v4, which has none).
    size_bytes
        File size in bytes.
    """

    version: str
    text: str
    size_bytes: int


@dataclass(frozen=True)
class MatVarInfo:
    """Name, MATLAB shape and MATLAB class of one variable, known without loading its data."""

    name: str
    shape: tuple[int, ...]
    mclass: str

    def describe(self) -> str:
        """``"y (20000x1 double)"``: the form used in error messages and summaries."""
        dims = "x".join(str(d) for d in self.shape) if self.shape else "?"
        return f"{self.name} ({dims} {self.mclass})"


def read_mat_header(path: str | Path) -> MatHeader:
    """Detect the .mat version from the file header, without parsing any variable.

    Parameters
    ----------
    path
        The .mat file.

    Returns
    -------
    MatHeader

    Raises
    ------
    RecordingError
        Empty file, a file shorter than a header, or bytes that are not a MATLAB header.
    """
    from scipy.io.matlab import matfile_version

    path = Path(path)
    size = path.stat().st_size
    if size == 0:
        raise RecordingError(
            "empty file (0 bytes); expected a MATLAB .mat file starting with a 128-byte header",
            path=path,
            offset=0,
        )
    with open(path, "rb") as f:
        head = f.read(_V73_USERBLOCK_BYTES + len(_HDF5_SIGNATURE))
    text = head[:116].split(b"\x00", 1)[0].decode("latin-1").rstrip()
    if text.startswith("MATLAB 7.3 MAT-file") or (
        head[_V73_USERBLOCK_BYTES:].startswith(_HDF5_SIGNATURE) and text.startswith("MATLAB")
    ):
        if not head[_V73_USERBLOCK_BYTES:].startswith(_HDF5_SIGNATURE):
            raise RecordingError(
                f"header says {text[:40]!r} but no HDF5 signature at byte 512; expected a "
                "MATLAB 7.3 file (HDF5 with a 512-byte user block) - truncated or corrupt",
                path=path,
                offset=_V73_USERBLOCK_BYTES,
            )
        return MatHeader(MAT_V73, text, size)
    if text.startswith("MATLAB") and size < _V5_HEADER_BYTES:
        raise RecordingError(
            f"file is {size} bytes, shorter than the 128-byte MATLAB v5 header; truncated",
            path=path,
            offset=size,
        )
    try:
        major, _minor = matfile_version(str(path))
    except Exception as exc:  # scipy raises MatReadError / ValueError / IndexError on junk
        raise RecordingError(
            f"not a MATLAB .mat file: it starts with {head[:16]!r} ({size} bytes); expected a "
            "v4 header, a v5/v7 128-byte header beginning 'MATLAB' or a v7.3 (HDF5) file",
            path=path,
            offset=0,
        ) from exc
    if major == 0:
        return MatHeader(MAT_V4, "", size)
    if major == 1:
        return MatHeader(MAT_V5, text, size)
    return MatHeader(MAT_V73, text, size)


def _v5_name_from_matrix(payload: bytes) -> str | None:
    """Variable name from the start of a (decompressed) miMATRIX element, if readable."""
    try:
        # tag(8) + array flags sub-element(16) + dimensions sub-element(8 + padded dims)
        pos = 8 + 16
        dtype_dims, nbytes_dims = struct.unpack_from("<II", payload, pos)
        if dtype_dims >> 16:  # small data element format
            pos += 8
        else:
            pos += 8 + nbytes_dims + (-nbytes_dims % 8)
        word = struct.unpack_from("<I", payload, pos)[0]
        if word >> 16:  # small element: 2-byte length, 2-byte type, 4 bytes data
            n = word >> 16
            return payload[pos + 4 : pos + 4 + n].decode("latin-1")
        n = struct.unpack_from("<I", payload, pos + 4)[0]
        return payload[pos + 8 : pos + 8 + n].decode("latin-1")
    except (struct.error, UnicodeDecodeError):
        return None


def check_v5_complete(path: str | Path) -> None:
    """Walk the top-level data-element tags of a v5 file and fail if one runs past the end.

    scipy reads the variable list of a truncated file happily and only fails when the data
    is loaded, with ``OSError: could not read bytes``. This walk reads 8 bytes per variable (and
    decompresses at most a few hundred bytes of a compressed one to recover its name), so the
    error can name the variable, its byte offset and how many bytes were expected.

    Raises
    ------
    RecordingError
        A variable's element extends past the end of the file.
    """
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as f:
        endian = "<"
        f.seek(126)
        if f.read(2) == b"MI":
            endian = ">"
        pos = _V5_HEADER_BYTES
        index = 0
        while pos + 8 <= size:
            f.seek(pos)
            mdtype, nbytes = struct.unpack(endian + "II", f.read(8))
            if mdtype >> 16:  # small data element at top level (not a variable)
                pos += 8
                continue
            end = pos + 8 + nbytes
            if mdtype == _MI_MATRIX:
                end += -nbytes % 8
            if pos + 8 + nbytes > size:
                head = f.read(min(nbytes, 4096))
                name = None
                if mdtype == _MI_COMPRESSED:
                    try:
                        name = _v5_name_from_matrix(zlib.decompressobj().decompress(head, 512))
                    except zlib.error:
                        name = None
                elif mdtype == _MI_MATRIX:
                    name = _v5_name_from_matrix(struct.pack(endian + "II", mdtype, nbytes) + head)
                label = name if name else f"variable #{index + 1}"
                raise RecordingError(
                    f"truncated: variable {label!r} starts at byte {pos} and declares "
                    f"{nbytes} bytes of data, but the file ends at byte {size} "
                    f"({pos + 8 + nbytes - size} bytes missing); expected a complete "
                    "MATLAB v5 data element",
                    path=path,
                    key=label,
                    offset=pos,
                )
            pos = end
            index += 1
        if pos != size and pos + 8 > size and pos < size:
            raise RecordingError(
                f"truncated: {size - pos} stray bytes after the last complete variable; "
                "expected an 8-byte data-element tag",
                path=path,
                offset=pos,
            )


def split_path(name: str) -> list[str]:
    """``"probes.y.unit"`` -> ``["probes", "y", "unit"]``."""
    return [part for part in name.split(".") if part]


class MatStore(ABC):
    """Read-only access to the variables of one .mat file (any version).

    Paths are dotted: a top-level variable ``"y"`` or a struct field ``"units.y"``.
    Vectors are MATLAB arrays with at most one non-singleton dimension; MATLAB N x 1 and
    1 x N both read as a 1-D numpy array of length N.
    """

    #: The .mat file.
    path: Path
    #: ``"4"``, ``"5"`` or ``"7.3"``.
    version: str

    @abstractmethod
    def variables(self) -> list[MatVarInfo]:
        """Top-level variables (name, MATLAB shape, class), without loading data."""

    @abstractmethod
    def info(self, name: str) -> MatVarInfo | None:
        """Shape and class of a (dotted) variable, or None if it does not exist."""

    @abstractmethod
    def fields(self, name: str) -> list[str]:
        """Field names of a struct variable, in file order."""

    @abstractmethod
    def read_array(self, name: str) -> np.ndarray:
        """Whole numeric array in MATLAB's shape (rows x cols), native dtype."""

    @abstractmethod
    def read_string(self, name: str) -> str:
        """A char variable as a Python string."""

    @abstractmethod
    def read_vector(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Samples ``[start, stop)`` of a vector variable as a 1-D array (native dtype)."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the file."""

    def drop_cache(self) -> None:  # noqa: B027 - optional hook
        """Forget loaded data (v5 stores cache whole variables); the store stays usable."""

    # -- helpers shared by the implementations --------------------------------------------

    def exists(self, name: str) -> bool:
        """True if the dotted variable exists."""
        return self.info(name) is not None

    def require(self, name: str, *, expected: str) -> MatVarInfo:
        """Info of a variable that must exist; error listing what the file has otherwise."""
        info = self.info(name)
        if info is None:
            raise RecordingError(
                f"variable {name!r} not found; expected {expected}. Variables in the file: "
                + describe_variables(self.variables()),
                path=self.path,
                key=name,
            )
        return info

    def vector_length(self, name: str) -> int:
        """Length N of a vector variable (error naming it if it is not a vector)."""
        info = self.require(name, expected="a vector")
        non_single = [d for d in info.shape if d != 1]
        if len(non_single) > 1:
            raise RecordingError(
                f"variable is {info.describe()}; expected a vector (N x 1 or 1 x N)",
                path=self.path,
                key=name,
            )
        if info.mclass in ("struct", "cell", "char"):
            raise RecordingError(
                f"variable is {info.describe()}; expected a numeric vector",
                path=self.path,
                key=name,
            )
        return int(np.prod(info.shape)) if info.shape else 0

    def read_scalar(self, name: str) -> float:
        """A numeric 1 x 1 variable as a float (error naming it otherwise)."""
        info = self.require(name, expected="a numeric scalar")
        if info.mclass in ("struct", "cell", "char") or int(np.prod(info.shape)) != 1:
            raise RecordingError(
                f"variable is {info.describe()}; expected a numeric 1x1 scalar",
                path=self.path,
                key=name,
            )
        return float(np.asarray(self.read_array(name)).reshape(-1)[0])

    def read_int_scalar(self, name: str) -> int:
        """A numeric 1 x 1 integer variable as a Python int (exact for int64)."""
        info = self.require(name, expected="an integer scalar")
        value = np.asarray(self.read_array(name)).reshape(-1)
        if value.size != 1:
            raise RecordingError(
                f"variable is {info.describe()}; expected a 1x1 integer",
                path=self.path,
                key=name,
            )
        if value.dtype.kind in "iu":
            return int(value[0])
        as_float = float(value[0])
        if not np.isfinite(as_float) or as_float != round(as_float):
            raise RecordingError(
                f"value {as_float!r} is not an integer; expected an integer count (ns)",
                path=self.path,
                key=name,
            )
        return int(as_float)


def describe_variables(infos: list[MatVarInfo]) -> str:
    """``"y (10x1 double), units (1x1 struct)"``, or ``"(none)"``."""
    return ", ".join(i.describe() for i in infos) if infos else "(none)"
