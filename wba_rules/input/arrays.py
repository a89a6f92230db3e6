"""Plain array formats: XYZ text (``x y z [r g b]`` per line) and numpy ``.npy``."""

from __future__ import annotations

import io

import numpy as np

from wba_rules.errors import CloudError

__all__ = ["read_xyz", "read_npy"]


def _split_columns(table: np.ndarray, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    if table.shape[-1] not in (3, 6):
        raise CloudError(f"expected 3 columns (x y z) or 6 (x y z r g b), found {table.shape[-1]}", source=source)
    flat = table.reshape(-1, table.shape[-1]).astype(np.float64)
    points = flat[:, :3].copy()
    colors = None
    if flat.shape[1] == 6:
        colors = flat[:, 3:6].copy()
        if np.nanmax(colors, initial=0.0) > 1.0:  # 0-255 integers rather than 0-1 floats
            colors /= 255.0
        colors = np.clip(np.nan_to_num(colors), 0.0, 1.0)
    return points, colors


def read_xyz(path: str, raw: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Whitespace- or comma-separated text; ``#`` starts a comment."""
    text = raw.decode("utf-8", errors="replace").replace(",", " ")
    if not text.strip():
        return np.zeros((0, 3)), None
    try:
        table = np.loadtxt(io.StringIO(text), comments="#", ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise CloudError(f"not an XYZ file: {str(exc).splitlines()[0]}", source=path) from None
    return _split_columns(table, path)


def read_npy(path: str, raw: bytes) -> tuple[np.ndarray, np.ndarray | None, tuple[int, int] | None]:
    """An ``(N, 3|6)`` or organized ``(H, W, 3|6)`` real array; returns the image shape if organized."""
    try:
        array = np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise CloudError(f"not a readable .npy array: {exc}", source=path) from None
    if array.dtype.kind not in "fiu" or array.ndim not in (2, 3):
        raise CloudError(f"expected a real (N, 3) or (H, W, 3) array, got {array.dtype} {array.shape}", source=path)
    points, colors = _split_columns(array, path)
    shape = (array.shape[0], array.shape[1]) if array.ndim == 3 else None
    return points, colors, shape
