"""MATLAB v4 and v5/v7 .mat files through :mod:`scipy.io` (``whosmat``, ``loadmat``).

``scipy.io.whosmat`` lists names, shapes and classes by reading only the variable headers
(it decompresses each variable's first bytes), so listing and summarising need no sample data.
scipy cannot read part of a v5 variable: the first time any window of a variable is read,
the whole top-level variable is loaded once and cached for the lifetime of the store (one
recording). Memory for a v5 recording is therefore the size of the variables actually used;
convert long recordings to v7.3 or MCAP for truly lazy windows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rotorlab.errors import RecordingError
from rotorlab.io.matlab.stores import (
    MatHeader,
    MatStore,
    MatVarInfo,
    check_v5_complete,
    read_mat_header,
    split_path,
)

_KIND_CLASS = {"f": {4: "single", 8: "double"}, "b": {1: "logical"}}


def _numpy_class(value: np.ndarray) -> str:
    """MATLAB class name of an array as scipy returns it (struct_as_record=True)."""
    if value.dtype.names:
        return "struct"
    kind = value.dtype.kind
    if kind == "O":
        return "cell"
    if kind in "US":
        return "char"
    if kind == "c":
        return "double"
    if kind in "iu":
        return f"{'u' if kind == 'u' else ''}int{8 * value.dtype.itemsize}"
    return _KIND_CLASS.get(kind, {}).get(value.dtype.itemsize, value.dtype.name)


def _matlab_shape(value: np.ndarray) -> tuple[int, ...]:
    if value.dtype.kind == "U" and value.ndim == 1:  # chars_as_strings collapses the columns
        return (value.shape[0], max((len(s) for s in value), default=0))
    return tuple(int(d) for d in value.shape)


class V5Store(MatStore):
    """Variables of a v4 or v5/v7 .mat file (loaded per top-level variable, then cached)."""

    def __init__(self, path: str | Path, header: MatHeader | None = None) -> None:
        from scipy.io import whosmat

        self.path = Path(path)
        header = header or read_mat_header(self.path)
        self.version = header.version
        self.header = header
        if header.version == "5":
            check_v5_complete(self.path)
        try:
            listing = whosmat(str(self.path))
        except Exception as exc:
            raise RecordingError(
                f"cannot list the variables ({type(exc).__name__}: {exc}); expected a "
                f"readable MATLAB v{header.version} file",
                path=self.path,
                offset=0,
            ) from exc
        self._top = {
            name: MatVarInfo(name, tuple(int(d) for d in shape), cls)
            for name, shape, cls in listing
        }
        self._cache: dict[str, np.ndarray] = {}

    def variables(self) -> list[MatVarInfo]:
        return list(self._top.values())

    def _load_top(self, name: str) -> np.ndarray:
        if name not in self._cache:
            from scipy.io import loadmat

            try:
                data = loadmat(
                    str(self.path),
                    variable_names=[name],
                    squeeze_me=False,
                    struct_as_record=True,
                    chars_as_strings=True,
                )
            except Exception as exc:
                raise RecordingError(
                    f"cannot load the variable ({type(exc).__name__}: {exc}); expected a "
                    "complete MATLAB array",
                    path=self.path,
                    key=name,
                ) from exc
            if name not in data:
                raise RecordingError(
                    "variable listed by the header but not loadable; expected a MATLAB array",
                    path=self.path,
                    key=name,
                )
            self._cache[name] = data[name]
        return self._cache[name]

    def _resolve(self, name: str) -> np.ndarray | None:
        parts = split_path(name)
        if not parts or parts[0] not in self._top:
            return None
        value = self._load_top(parts[0])
        for part in parts[1:]:
            if not value.dtype.names or part not in value.dtype.names or value.size != 1:
                return None
            value = value.reshape(-1)[0][part]
        return value

    def info(self, name: str) -> MatVarInfo | None:
        parts = split_path(name)
        if len(parts) == 1:
            return self._top.get(parts[0])
        value = self._resolve(name)
        if value is None:
            return None
        return MatVarInfo(name, _matlab_shape(value), _numpy_class(value))

    def fields(self, name: str) -> list[str]:
        value = self._resolve(name)
        if value is None or not value.dtype.names:
            info = self.info(name)
            raise RecordingError(
                f"expected a struct; found {info.describe() if info else 'no such variable'}",
                path=self.path,
                key=name,
            )
        return list(value.dtype.names)

    def read_array(self, name: str) -> np.ndarray:
        value = self._resolve(name)
        if value is None:
            self.require(name, expected="a numeric array")
        if value.dtype.kind not in "fiub":
            raise RecordingError(
                f"variable is {self.info(name).describe()}; expected a numeric array",
                path=self.path,
                key=name,
            )
        return np.array(value, copy=True)

    def read_string(self, name: str) -> str:
        value = self._resolve(name)
        if value is None:
            self.require(name, expected="a char array")
        return self._text(value, name)

    def _text(self, value: np.ndarray, name: str) -> str:
        """Char rows joined by newlines; a cell array of char: items in MATLAB order."""
        if value.dtype.kind == "O":
            return "\n".join(
                self._text(np.asarray(item), name) for item in value.reshape(-1, order="F")
            )
        if value.dtype.kind not in "US":
            raise RecordingError(
                f"variable is {self.info(name).describe()}; expected a char array (text) "
                "or a cell array of char",
                path=self.path,
                key=name,
            )
        return "\n".join(str(s) for s in value.reshape(-1))

    def read_vector(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        n = self.vector_length(name)
        stop = n if stop is None else min(stop, n)
        start = max(0, min(start, stop))
        value = self._resolve(name)
        return np.array(value.reshape(-1)[start:stop], copy=True)

    def drop_cache(self) -> None:
        self._cache.clear()

    def close(self) -> None:
        self._cache.clear()
