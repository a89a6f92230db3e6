"""Operations on (N, 3) point arrays done column by column, with the results of the plain expressions.

NumPy runs an operation over an array's last axis as an inner loop per row: on (N, 3) points, a
reduction over the rows (``points.min(axis=0)``), a norm per row or a vector subtracted from each row
calls that loop N times with three elements each. Done on the columns, the loop runs three times
over N. Measured on 270,000 points (NumPy 2.4): ``min(axis=0)`` 11 ms against 0.6, ``norm(axis=1)``
7.3 against 1.4, ``points - vector`` 4.0 against 1.5. Each function gives the same numbers to the bit
as the expression it replaces: a minimum is exact, and the sums are taken in the same order.

Selecting rows is slow the same way: ``points[indices]`` and ``points[mask]`` copy a row at a time
through NumPy's general indexing, where ``np.take`` and ``np.compress`` copy blocks. Measured on
128,000 points: 10,000 rows by index 0.70 ms against 0.09, a mask keeping 70% 3.2 ms against 0.7
(and 0.77 against 0.28 for a mask over a vector). :func:`take_rows` is that selection.
"""

from __future__ import annotations

import numpy as np

__all__ = ["column_min", "column_max", "row_norms", "minus", "outer", "scaled", "divided", "take_rows"]


def column_min(a: np.ndarray) -> np.ndarray:
    """``a.min(axis=0)`` of a 2-D array (ValueError when it has no rows)."""
    return np.array([a[:, k].min() for k in range(a.shape[1])], dtype=a.dtype)


def column_max(a: np.ndarray) -> np.ndarray:
    """``a.max(axis=0)`` of a 2-D array (ValueError when it has no rows)."""
    return np.array([a[:, k].max() for k in range(a.shape[1])], dtype=a.dtype)


def row_norms(a: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(a, axis=1)`` of a 2-D float array: the squares summed left to right, as NumPy's
    reduction over a row does."""
    total = np.square(a[:, 0])
    for k in range(1, a.shape[1]):
        total += np.square(a[:, k])
    return np.sqrt(total, out=total)


def minus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` for a 2-D array ``a`` and a vector ``b`` (one value per column), as a new C-ordered array."""
    b = np.asarray(b)
    out = np.empty(a.shape, dtype=np.result_type(a, b))
    for k in range(a.shape[1]):
        np.subtract(a[:, k], b[k], out=out[:, k])
    return out


def outer(s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``s[:, None] * v`` (``np.outer(s, v)``) for a vector ``s`` of N values and ``v`` of one per column."""
    v = np.asarray(v)
    out = np.empty((len(s), len(v)), dtype=np.result_type(s, v))
    for k in range(len(v)):
        np.multiply(s, v[k], out=out[:, k])
    return out


def scaled(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``a * s[:, None]``: each row of a 2-D array times its value of ``s``."""
    out = np.empty(a.shape, dtype=np.result_type(a, s))
    for k in range(a.shape[1]):
        np.multiply(a[:, k], s, out=out[:, k])
    return out


def divided(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``a / s[:, None]``: each row of a 2-D array divided by its value of ``s``."""
    out = np.empty(a.shape, dtype=np.result_type(a, s, np.float64))
    for k in range(a.shape[1]):
        np.divide(a[:, k], s, out=out[:, k])
    return out


def take_rows(a: np.ndarray, which: np.ndarray) -> np.ndarray:
    """``a[which]`` for a boolean mask or integer indices ``which`` of ``a``'s first axis, as a new array.

    A mask must have one value per row (IndexError otherwise, as for ``a[which]``); negative indices count
    from the end and an index out of range is an IndexError, as they are in ``a[which]``.
    """
    which = np.asarray(which)
    if which.dtype == bool:
        if which.shape != a.shape[:1]:
            raise IndexError(f"a mask of shape {which.shape} for an array of {len(a)} rows")
        return np.compress(which, a, axis=0)
    if which.dtype.kind not in "iu":
        return a[which]  # NumPy's own error for anything else
    return np.take(a, which, axis=0)
