"""Euclidean clustering as connected components of an occupancy grid.

Open3D's DBSCAN took 1.4 s of a 5 s extraction on a 200k-point synthetic scene (14 calls);
this takes a few milliseconds per call. Points are binned in cubes of edge ``eps_m``; two
occupied cubes that touch (26-neighbourhood) are connected. Points closer than ``eps_m``
always share a cluster; points farther than ``2 * sqrt(3) * eps_m`` are never joined directly.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["euclidean_clusters"]

# Half of the 26 neighbour offsets: each touching pair is found once.
_FORWARD = np.array([o for o in itertools.product((-1, 0, 1), repeat=3) if o > (0, 0, 0)], dtype=np.int64)


def euclidean_clusters(points: np.ndarray, eps_m: float) -> np.ndarray:
    """Cluster labels ``(N,)`` int64, numbered 0.. by decreasing size (ties by first point)."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    cells = np.floor((points - points.min(axis=0)) / eps_m).astype(np.int64) + 1
    dims = cells.max(axis=0) + 2
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    unique_keys, point_cell = np.unique(keys, return_inverse=True)
    point_cell = point_cell.reshape(-1)
    cell_xyz = np.stack(np.unravel_index(unique_keys, tuple(dims)), axis=1)
    rows, cols = [], []
    for offset in _FORWARD:
        neighbour = cell_xyz + offset
        neighbour_keys = (neighbour[:, 0] * dims[1] + neighbour[:, 1]) * dims[2] + neighbour[:, 2]
        position = np.searchsorted(unique_keys, neighbour_keys)
        position = np.minimum(position, len(unique_keys) - 1)
        found = unique_keys[position] == neighbour_keys
        rows.append(np.flatnonzero(found))
        cols.append(position[found])
    rows_all, cols_all = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows_all), dtype=np.int8), (rows_all, cols_all)),
                       shape=(len(unique_keys), len(unique_keys)))
    _, cell_label = connected_components(graph, directed=False)
    labels = cell_label[point_cell]
    # Renumber by size so that label 0 is the largest cluster, reproducibly.
    sizes = np.bincount(labels)
    first = np.full(len(sizes), len(labels))
    np.minimum.at(first, labels, np.arange(len(labels)))
    order = np.lexsort((first, -sizes))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[labels].astype(np.int64)
