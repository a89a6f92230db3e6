"""A voxel grid that remembers which input points fell into each voxel."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix

from wba_rules._columns import column_max, column_min, divided, minus

__all__ = ["VoxelGrid", "voxelize", "group_points", "grid_keys", "key_groups"]

# Keys below this many times their count are grouped by a counting sort.
_COUNTING_SPAN = 1


@dataclass(frozen=True, eq=False)
class VoxelGrid:
    """Voxel centroids and the map from voxels back to the points averaged into them.

    Attributes
    ----------
    centers : (V, 3) float64 array
        Mean of the points in each occupied voxel.
    point_voxel : (N,) int64 array
        The voxel of each input point.
    """

    centers: np.ndarray
    point_voxel: np.ndarray
    _order: np.ndarray
    _starts: np.ndarray

    def points_of(self, voxels: np.ndarray) -> np.ndarray:
        """Sorted input-point indices of all points in ``voxels``."""
        voxels = np.asarray(voxels, dtype=np.int64)
        starts, stops = self._starts[voxels], self._starts[voxels + 1]
        lengths = stops - starts
        # Concatenate the ranges [start, stop) without a Python loop.
        offsets = np.repeat(starts - np.cumsum(lengths) + lengths, lengths)
        positions = offsets + np.arange(lengths.sum())
        return np.sort(self._order[positions])

    @property
    def sizes(self) -> np.ndarray:
        """The number of input points in each voxel."""
        return np.diff(self._starts)

    def draw(self, voxels: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Input points drawn from each of ``voxels`` (K,), one per uniform number in ``u`` (K, M) in [0, 1)."""
        starts = self._starts[voxels]
        counts = self._starts[voxels + 1] - starts
        return self._order[starts[:, None] + (u * counts[:, None]).astype(np.int64)]


def voxelize(points: np.ndarray, voxel_size_m: float) -> VoxelGrid:
    """Average ``(N, 3)`` points on a grid of ``voxel_size_m`` cubes."""
    cells = np.floor(minus(points, column_min(points)) / voxel_size_m).astype(np.int64)
    dims = column_max(cells) + 1
    if float(np.prod(dims.astype(np.float64))) < 2.0**62:
        keys = grid_keys(cells, dims)
        return group_points(points, keys)
    # a grid too large for one int64 key (a huge extent at a fine voxel size)
    _, point_voxel, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    point_voxel = point_voxel.reshape(-1)
    order = np.argsort(point_voxel, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)])
    centers = np.column_stack([np.bincount(point_voxel, weights=points[:, k]) for k in range(3)]) / counts[:, None]
    return VoxelGrid(centers, point_voxel, order, starts)


def grid_keys(cells: np.ndarray, dims, first: np.ndarray | int | None = None) -> np.ndarray:
    """The row-major int64 key of each of the (N, 3) integer ``cells`` of a grid ``dims`` cells wide; with ``first``,
    of the cells of several such grids one after another (a level per cell): ``first`` is the most significant."""
    key = cells[:, 0] if first is None else first * dims[0] + cells[:, 0]
    return (key * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]


def group_points(points: np.ndarray, keys: np.ndarray) -> VoxelGrid:
    """The points grouped by an int64 key each, groups numbered in the keys' order, as means."""
    order, point_voxel, starts = key_groups(keys)
    counts = np.diff(starts)
    centers = divided(np.column_stack([np.bincount(point_voxel, weights=points[:, k]) for k in range(3)]), counts)
    return VoxelGrid(centers, point_voxel, order, starts)


def key_groups(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The keys' stable order, each key's group (numbered by key, as np.unique would) and where each group
    starts in that order (and the end)."""
    if len(keys) and keys.min() >= 0 and keys.max() < _COUNTING_SPAN * len(keys):
        # keys from a small range: a counting sort (the row-wise order of a sparse matrix's entries,
        # which keeps each row's entries in the order given), several times faster than a stable sort
        span = int(keys.max()) + 1
        rows = csr_matrix((np.ones(len(keys), dtype=np.int8), (keys, np.arange(len(keys)))), shape=(span, len(keys)))
        order = rows.indices.astype(np.int64)
        occupied = np.diff(rows.indptr) > 0
        point_voxel = (np.cumsum(occupied) - 1)[keys]
        return order, point_voxel, np.append(rows.indptr[:-1][occupied], len(keys)).astype(np.int64)
    # one stable sort gives the groups and the points of each
    order = np.argsort(keys, kind="stable")
    ordered = keys[order]
    new_voxel = np.empty(len(keys), dtype=bool)
    new_voxel[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=new_voxel[1:])
    point_voxel = np.empty(len(keys), dtype=np.int64)
    point_voxel[order] = np.cumsum(new_voxel) - 1
    return order, point_voxel, np.append(np.flatnonzero(new_voxel), len(keys))
