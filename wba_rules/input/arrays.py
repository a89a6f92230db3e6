"""Plain array formats: XYZ text (``x y z [r g b]`` per line) and numpy ``.npy``."""

from __future__ import annotations

import io
import tokenize
import warnings

import numpy as np

from wba_rules.errors import CloudError

__all__ = ["read_xyz", "read_npy"]

# What numpy's .npy header parser (ast.literal_eval, and tokenize for a Python 2 header)
# raises on a damaged header.
_NPY_ERRORS = (ValueError, TypeError, SyntaxError, tokenize.TokenError, OSError, EOFError, RecursionError)


def _first_line(exc: Exception) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def _split_columns(table: np.ndarray, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    if table.shape[-1] not in (3, 6):
        raise CloudError(f"expected 3 columns (x y z) or 6 (x y z r g b), found {table.shape[-1]}", source=source)
    with np.errstate(invalid="ignore"):  # widening a signalling NaN sets the flag; NaN is dropped later
        flat = table.reshape(-1, table.shape[-1]).astype(np.float64)
    points = flat[:, :3].copy()
    colors = None
    if flat.shape[1] == 6:
        colors = flat[:, 3:6].copy()
        if np.nanmax(colors, initial=0.0) > 1.0:  # 0-255 integers rather than 0-1 floats
            colors /= 255.0
    return points, colors


def read_xyz(path: str, raw: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Whitespace- or comma-separated text; ``#`` starts a comment."""
    text = raw.decode("utf-8", errors="replace").replace(",", " ")
    # Comments are stripped here: np.loadtxt warns (rather than returns nothing) on a file of
    # comments only.
    rows = [line.partition("#")[0] for line in text.splitlines()]
    rows = [row for row in rows if row.strip()]
    if not rows:
        return np.zeros((0, 3)), None
    try:
        table = np.loadtxt(rows, ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise CloudError(f"not an XYZ file: {_first_line(exc)}", source=path) from None
    return _split_columns(table, path)


def _npy_header(raw: bytes, path: str) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    stream = io.BytesIO(raw)
    try:
        version = np.lib.format.read_magic(stream)
        read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                       else np.lib.format.read_array_header_2_0)
        with warnings.catch_warnings():
            # A header written by Python 2 parses after extra filtering, with a UserWarning to
            # save the file again: advice for its author, not a fault in it.
            warnings.simplefilter("ignore", UserWarning)
            shape, fortran_order, dtype = read_header(stream)
    except _NPY_ERRORS as exc:
        raise CloudError(f"not a readable .npy array: {_first_line(exc)}", source=path) from None
    return shape, fortran_order, dtype, stream.tell()


def read_npy(path: str, raw: bytes) -> tuple[np.ndarray, np.ndarray | None, tuple[int, int] | None]:
    """An ``(N, 3|6)`` or organized ``(H, W, 3|6)`` real array; returns the image shape if organized."""
    # Decoded from the header here rather than by np.load, which allocates the array the
    # header declares before finding that the file is too short for it.
    shape, fortran_order, dtype, offset = _npy_header(raw, path)
    if dtype.kind not in "fiu" or len(shape) not in (2, 3):
        raise CloudError(f"expected a real (N, 3) or (H, W, 3) array, got {dtype} {shape}", source=path)
    count = int(np.prod(shape, dtype=object))
    if len(raw) - offset < count * dtype.itemsize:
        raise CloudError(f"truncated: the header declares a {dtype} array of shape {shape} "
                         f"({count * dtype.itemsize} bytes) but {len(raw) - offset} bytes follow", source=path)
    array = np.frombuffer(raw, dtype=dtype, count=count, offset=offset).reshape(
        shape, order="F" if fortran_order else "C")
    points, colors = _split_columns(array, path)
    shape = (array.shape[0], array.shape[1]) if array.ndim == 3 else None
    return points, colors, shape
