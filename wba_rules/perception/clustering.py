"""Euclidean clustering as connected components of an occupancy grid.

Open3D's DBSCAN took 1.4 s of a 5 s extraction on a 200k-point synthetic scene (14 calls);
this takes a few milliseconds per call. Points are binned in cubes of edge ``eps_m``; two
occupied cubes that touch (26-neighbourhood) are connected when the boxes bounding their points
come within ``eps_m`` of each other. Points closer than ``eps_m`` always share a cluster (their
boxes are no farther apart than they are). Touching cubes alone hold points up to
``2 * sqrt(3) * eps_m`` apart, and linked as cubes they joined whatever faced each other across
a gap the grid happened to straddle: on the NYU frame a box's side and the face of a pillar
behind it, flush in one plane 8 cm apart, were one cluster with some seeds and two with others.
The boxes leave single linkage's clusters along a line of points, whatever the grid's offset.
Exact single linkage (a k-d tree's pairs within ``eps_m``) took 10 to 16 times as long.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from wba_rules._columns import column_max, column_min, minus, take_rows
from wba_rules.perception.voxels import grid_keys, key_groups

__all__ = ["euclidean_clusters"]

# Half of the 26 neighbour offsets: each touching pair is found once.
_FORWARD = np.array([o for o in itertools.product((-1, 0, 1), repeat=3) if o > (0, 0, 0)], dtype=np.int64)
# All 27: a cube and those around it.
AROUND = np.array(list(itertools.product((-1, 0, 1), repeat=3)), dtype=np.int64)
# Cubes from which their keys are looked up once each (fewer: finding the distinct ones costs more than it saves).
_DISTINCT_FROM = 1000


def euclidean_clusters(points: np.ndarray, eps_m: float, level: np.ndarray | None = None) -> np.ndarray:
    """Cluster labels ``(N,)`` int64, numbered 0.. by decreasing size (ties by first point).

    ``level`` (N,) lets the distance grow point by point: a point of level L is binned in
    cubes of ``eps_m * 2**L`` (the working cells of :mod:`wba_rules.perception.cells`, 2**L
    voxels wide, are as much farther apart). A cube touches the cubes of its own level around
    it and the cubes of any coarser level around the one it lies in, when their points' boxes come within the
    larger of the two distances.
    """
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    level = np.zeros(len(points), dtype=np.int64) if level is None else np.asarray(level, dtype=np.int64)
    # cube coordinates at the finest size; a coarser cube's are these halved (floor) per level
    fine = np.floor(minus(points, column_min(points)) / eps_m).astype(np.int64)
    cells = (fine >> level[:, None]) + 1
    dims = column_max(fine) + 3
    keys = grid_keys(cells, dims, level)
    # one stable sort gives the cubes (numbered in the keys' order, as np.unique would) and the points of each
    order, point_cell, starts = key_groups(keys)
    unique_keys = keys[order[starts[:-1]]]
    cell_level, rest = np.divmod(unique_keys, dims[0] * dims[1] * dims[2])
    low, high = _bounds(points, order, starts[:-1])
    reach = eps_m * 2.0 ** cell_level.astype(np.float64)
    # a key is linear in the coordinates: a neighbour's is the cube's plus the offset's (the margin of one cube
    # keeps every neighbour's coordinates inside the grid)
    strides = np.array([dims[1] * dims[2], dims[2], 1], dtype=np.int64)
    rows, cols = [], []

    def link(at: np.ndarray, keys_at: np.ndarray, offsets: np.ndarray, shared: bool = False) -> None:
        """Link the cubes ``at`` to the cubes at ``offsets`` from the keys ``keys_at`` (one per cube of ``at``;
        ``shared``: cubes may share a key, the coarser cube they lie in).

        Each distinct key is looked up once, when there are many: the cubes of a finer level that lie in one
        coarser cube share its neighbours, and on a floor seen to 6 m thousands of them did the same 27 lookups.
        """
        by_key = None
        if shared and len(keys_at) > _DISTINCT_FROM:
            by_key, _, starts = key_groups(keys_at)  # the cubes key by key, and where each key's run starts
            first, count = starts[:-1], np.diff(starts)
            keys_at = keys_at[by_key[first]]
        # offset by offset: each a sorted run of keys, which the binary search walks in order
        neighbour_keys = (keys_at[None, :] + (offsets @ strides)[:, None]).ravel()
        position = np.minimum(np.searchsorted(unique_keys, neighbour_keys), len(unique_keys) - 1)
        found = np.flatnonzero(unique_keys[position] == neighbour_keys)
        key_of, b = found % max(len(keys_at), 1), position[found]
        if by_key is None:
            a = at[key_of]
        else:  # every cube of at whose key has that neighbour
            repeat = count[key_of]
            within = np.arange(int(repeat.sum())) - np.repeat(np.cumsum(repeat) - repeat, repeat)
            a, b = at[by_key[np.repeat(first[key_of], repeat) + within]], np.repeat(b, repeat)
        # touching cubes hold points up to 2 sqrt(3) of their edge apart: only those whose points' boxes come
        # within the distance are linked (a pair of points that close always is)
        gap = np.maximum(np.maximum(low[b] - high[a], low[a] - high[b]), 0.0)
        near = np.einsum("ij,ij->i", gap, gap) <= np.maximum(reach[a], reach[b]) ** 2
        rows.append(a[near])
        cols.append(b[near])

    present = np.unique(cell_level)
    for value in present:
        at = np.flatnonzero(cell_level == value)
        link(at, unique_keys[at], _FORWARD)
        xyz = np.stack(np.unravel_index(rest[at], tuple(dims)), axis=1)
        for coarser in present[present > value]:  # a level no cube has links nothing
            # the cube of the coarser level this one lies in (coordinates shifted by the 1 of the margin)
            inside = ((xyz - 1) >> (coarser - int(value))) + 1
            link(at, grid_keys(inside, dims, coarser), AROUND, shared=True)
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


def _bounds(points: np.ndarray, order: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The corners (cells, 3) of the box bounding each cell's points: ``order`` lists the points cell by cell,
    and each cell's start in it is in ``starts``."""
    ordered = take_rows(points, order)
    return np.minimum.reduceat(ordered, starts, axis=0), np.maximum.reduceat(ordered, starts, axis=0)
