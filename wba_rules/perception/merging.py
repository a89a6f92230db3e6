"""Fragments of one surface made one primitive again (issue 10, point 4).

Segment borders, the euclidean clustering of a model's inliers and the order of RANSAC's
rounds can cut one surface into pieces: a floor around the objects on it, a wall behind a
pole. Two pieces of the same shape are one surface when

* they share a model: their planes, axes or centres and radii agree within the fit
  thresholds, and most of the smaller piece lies within twice the distance threshold of the
  larger one's surface, and
* they touch: their closest points are within ``cluster_eps_m`` of each other (or within the
  inlier distance there, when the noise model makes it wider: the slabs of a quantised
  depth are a step apart), or the gap
  between them is hidden from the sensor: a point seen closer to the sensor lies on the line
  of sight to (nearly) every point of the gap, or nothing is seen behind it (a hole in the
  data). A gap the sensor sees through is empty space: two tables at one height with a
  passage between them stay two.

Merging is transitive (a union over the pairs), but a union must still be one surface: the
model refitted to both groups' points must hold most of them within twice the distance
threshold. Without that check, pieces a few centimetres apart chain into one group when the
noise model widens the thresholds at range: on the NYU frame a wardrobe's front, the wall
beside it and the wall behind it, 3 to 5 m away, became one plane with an rms of 25 cm. The
merged pieces are refitted as one primitive by the caller.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from wba_rules._columns import column_max, column_min, minus, take_rows
from wba_rules.perception.cells import Cells, link_m
from wba_rules.perception.clustering import AROUND
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import Model, inlier_distance, refit, residuals_of
from wba_rules.perception.voxels import grid_keys

__all__ = ["Piece", "absorb_edges", "merge_pieces"]

# A piece shares the other's model when this fraction of its points are the other model's inliers.
_SHARED = 0.8
# A group's refitted model leaves at most this fraction of its inlier distance as rms.
_GROUP_RMS = 0.5
# Points along a gap tested for occlusion, and the fraction that must be hidden.
_GAP_SAMPLES = 12
_HIDDEN = 0.9
# The lines of sight marched first (every fourth): enough to turn most gaps down.
_FIRST_STRIDE = 4
# How far behind a gap a line of sight is followed to see whether the gap is free space.
_BEYOND_M = 3.0
# Points compared per piece: enough for the fractions, bounded for large pieces.
_MAX_COMPARED = 2000
# Points of a smaller curved piece whose distances to a larger one's surface decide whether the two are compared.
_SURFACE_SAMPLES = 64
_MODELS_AT_ONCE = 32
_THREADED_QUERIES = 20_000
# Candidate pairs whose touching is answered together (see merge_pieces).
_TOUCH_AHEAD = 64
# A grid of at most this many cells is held as one bit per cell (32 MiB): it answers whether a cell is occupied,
# and sends only the occupied ones to the hash. A larger one has a coarse grid: cells this many fine cells wide
# (doubled until it has at most _MAX_COARSE_CELLS).
_MAX_BITSET_CELLS = 2**28
_COARSE_FACTOR = 8
_MAX_COARSE_CELLS = 2**24


@dataclass(frozen=True, eq=False)
class Piece:
    """A model, the points (indices into the working cloud) found for it, and the segment it came from."""

    model: Model
    members: np.ndarray
    segment: int = -1


def _limit(tolerance: np.ndarray | None, idx: np.ndarray, params: ExtractionParams) -> float | np.ndarray:
    """The inlier distance of the working points ``idx`` (see :func:`~wba_rules.perception.ransac.inlier_distance`)."""
    return inlier_distance(params, None if tolerance is None else take_rows(tolerance, idx))


def _subset(members: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    if len(members) <= _MAX_COMPARED:
        return members
    return members[rng.choice(len(members), _MAX_COMPARED, replace=False)]


def _shares_model(a: Piece, b: Piece, points: np.ndarray, params: ExtractionParams,
                  rng: np.random.Generator, tolerance: np.ndarray | None = None) -> bool:
    """Whether the smaller piece lies on the larger one's surface.

    Within twice the distance threshold, and without the normal test: a piece RANSAC left
    over next to a large one is often made of that surface's noisier points, the ones its
    inlier test turned away. Whether the models agree in direction is tested beforehand.
    """
    small, large = sorted((a, b), key=lambda p: len(p.members))
    idx = _subset(small.members, rng)
    sample = take_rows(points, idx)
    distance = residuals_of(large.model, sample, np.zeros_like(sample))[0][0]
    return bool((distance <= 2 * _limit(tolerance, idx, params)).mean() >= _SHARED)


def _one_surface(members: list[Piece], points: np.ndarray, normals: np.ndarray, params: ExtractionParams,
                 rng: np.random.Generator, tolerance: np.ndarray | None = None) -> bool:
    """Whether the largest piece's model, refitted to all the pieces' points, holds ``_SHARED`` of
    them within twice the distance threshold (the pairwise test, applied to a whole group), and
    leaves an rms of at most ``_GROUP_RMS`` times the threshold's: half of 3 sigma, where one
    surface's points leave about sigma."""
    largest = max(members, key=lambda p: len(p.members))
    idx = _subset(np.concatenate([p.members for p in members]), rng)
    sample = take_rows(points, idx)
    model = refit(largest.model, sample, take_rows(normals, idx), rng) or largest.model
    distance = residuals_of(model, sample, np.zeros_like(sample))[0][0]
    limit = np.broadcast_to(_limit(tolerance, idx, params), distance.shape)
    return bool((distance <= 2 * limit).mean() >= _SHARED
                and np.sqrt(np.mean(distance**2)) <= _GROUP_RMS * np.sqrt(np.mean(limit**2)))


class _Occupancy:
    """Which cells of a grid hold a point of the working cloud: a sorted hash, looked up in bulk.

    Lines of sight cross mostly empty space. A grid of up to ``_MAX_BITSET_CELLS`` cells (a room at
    2 cm) is also held as a bitset, one bit per cell, which answers :meth:`occupied` by indexing and
    sends :meth:`lookup` only the samples in occupied cells; a larger one has a dense boolean grid
    of coarse cells instead, and only the samples in occupied coarse cells are looked up in the
    hash. The answers are the same.
    """

    def __init__(self, points: np.ndarray, cell_m: float, index: np.ndarray | None = None) -> None:
        """``index`` is what a lookup gives for each of ``points`` (their position by default)."""
        self.index = np.arange(len(points)) if index is None else index
        self.origin, self.cell = column_min(points) - cell_m, cell_m
        cells = self._cells(points)
        self.dims = column_max(cells) + 2
        keys = self._keys(cells)
        self.order = np.argsort(keys, kind="stable")
        self.keys = keys[self.order]
        total = float(np.prod(self.dims.astype(np.float64)))
        self.bits = _bitset(self.keys, int(total)) if total <= _MAX_BITSET_CELLS else None
        if self.bits is None:
            self.factor = _COARSE_FACTOR
            while np.prod(-(-self.dims // self.factor).astype(np.float64)) > _MAX_COARSE_CELLS:
                self.factor *= 2
            self.coarse = np.zeros(tuple(-(-self.dims // self.factor)), dtype=bool)
            self.coarse[tuple((cells // self.factor).T)] = True

    def _cells(self, q: np.ndarray) -> np.ndarray:
        return np.floor(minus(q, self.origin) / self.cell).astype(np.int64)

    def _keys(self, cells: np.ndarray) -> np.ndarray:
        return grid_keys(cells, self.dims)

    def _near(self, cells: np.ndarray) -> np.ndarray:
        """The rows of ``cells`` in the grid and in an occupied cell (the bitset's), or in an occupied coarse cell."""
        inside = np.ones(len(cells), dtype=bool)
        for k in range(3):  # by columns: a test per row of three was most of a lookup's time
            inside &= (cells[:, k] >= 0) & (cells[:, k] < self.dims[k])
        near = np.flatnonzero(inside)
        if self.bits is not None:
            keys = self._keys(take_rows(cells, near))
            return near[(self.bits[keys >> 3] >> (keys & 7)) & 1 == 1]
        # the coarse cell by its flat index: the same cell, faster than a tuple of arrays
        return near[self.coarse.ravel()[grid_keys(cells[near] // self.factor, self.coarse.shape)]]

    def lookup(self, q: np.ndarray) -> np.ndarray:
        """The index of a point in the cell of each of ``q``, or -1."""
        cells = self._cells(q)
        result = np.full(len(q), -1, dtype=np.int64)
        near = self._near(cells)
        keys = self._keys(cells[near])
        at = np.clip(np.searchsorted(self.keys, keys), 0, len(self.keys) - 1)
        result[near] = np.where(self.keys[at] == keys, self.index[self.order[at]], -1)
        return result

    def occupied(self, q: np.ndarray) -> np.ndarray:
        """Whether the cell of each of ``q`` holds a point: ``lookup(q) >= 0``, without the hash when the bitset
        holds the grid."""
        if self.bits is None:
            return self.lookup(q) >= 0
        result = np.zeros(len(q), dtype=bool)
        result[self._near(self._cells(q))] = True
        return result


def _bitset(keys: np.ndarray, cells: int) -> np.ndarray:
    """One bit per cell of a grid of ``cells``, set for the sorted ``keys`` (bit k % 8 of byte k // 8)."""
    bits = np.zeros((cells + 7) // 8, dtype=np.uint8)
    byte = keys >> 3
    starts = np.flatnonzero(np.r_[True, byte[1:] != byte[:-1]]) if len(keys) else np.zeros(0, dtype=np.int64)
    bits[byte[starts]] = np.bitwise_or.reduceat((1 << (keys & 7)).astype(np.uint8), starts) if len(keys) else 0
    return bits


def _gaps_hidden(starts: np.ndarray, stops: np.ndarray, surfaces: list[Model], sensor: np.ndarray,
                 points: np.ndarray, occupancy: _Occupancy, params: ExtractionParams,
                 tolerance: np.ndarray | None = None) -> np.ndarray:
    """Whether each gap from ``starts[k]`` to ``stops[k]`` (``(G, 3)``) on ``surfaces[k]`` is hidden: behind
    points seen closer to the sensor, or never seen through.

    Lines of sight are marched in steps of a voxel; a cloud point in a cell one passes through
    hides the gap, unless it lies on the gap's surface itself (a line of sight grazing the surface).
    Free space is seen: a line of sight through an empty gap meets something behind it (the
    floor under a passage between two tables). A line of sight that meets nothing behind the
    gap either is a hole in the data (no return from a dark patch, sparse sampling), no
    evidence that the surface stops. The lines of sight of all the gaps are marched at once: one gap's were a
    few hundred samples, which numpy's per-call cost made slower than the samples themselves.
    """
    t = (np.arange(_GAP_SAMPLES) + 0.5) / _GAP_SAMPLES
    gaps = starts[:, None, :] + t[None, :, None] * (stops - starts)[:, None, :]  # (G, samples, 3)
    # at the sensor: nothing can be in front
    open_gaps = np.linalg.norm(gaps - sensor, axis=2).max(axis=1) - params.cluster_eps_m > params.voxel_size_m
    # most gaps are seen through: a few lines of sight spread over each gap usually show that
    # too many are not hidden, and the rest need not be marched
    allowed = _GAP_SAMPLES - int(np.ceil(_HIDDEN * _GAP_SAMPLES - 1e-9))  # lines of sight that may be seen through
    first = np.arange(_GAP_SAMPLES) % _FIRST_STRIDE == 0
    seen = np.zeros(len(gaps), dtype=np.int64)
    undecided = np.flatnonzero(open_gaps)
    for lines in (first, ~first):
        if not len(undecided):
            break
        asked = gaps[undecided][:, lines]  # (gaps, lines, 3)
        owner = np.repeat(np.arange(len(undecided)), asked.shape[1])
        hidden = _lines_hidden(asked.reshape(-1, 3), sensor, [surfaces[k] for k in undecided], points, occupancy,
                               params, tolerance, owner)
        seen[undecided] += np.bincount(owner[~hidden], minlength=len(undecided))
        undecided = undecided[seen[undecided] <= allowed]
    return open_gaps & (seen <= allowed)


def _lines_hidden(gap: np.ndarray, sensor: np.ndarray, surfaces: list[Model], points: np.ndarray,
                  occupancy: _Occupancy, params: ExtractionParams, tolerance: np.ndarray | None = None,
                  owner: np.ndarray | None = None) -> np.ndarray:
    """For each point of ``gap``, whether its line of sight is hidden (see :func:`_gaps_hidden`); line k lies on
    ``surfaces[owner[k]]`` (``owner`` ascending; all on the first when None).

    A line of sight that meets nothing behind the gap is hidden whatever lies in front of it: the
    lines are followed beyond the gap first, and marched from the sensor only where they meet
    something there.
    """
    owner = np.zeros(len(gap), dtype=np.int64) if owner is None else owner
    step = params.voxel_size_m
    ranges = np.linalg.norm(gap - sensor, axis=1)
    directions = (gap - sensor) / ranges[:, None]
    beyond = np.arange(params.cluster_eps_m, _BEYOND_M, step)
    beyond_points = np.empty((len(gap), len(beyond), 3))
    for k in range(3):  # gap[:, None] + beyond[None, :, None] * directions[:, None], by columns
        np.add(gap[:, None, k], beyond[None, :] * directions[:, None, k], out=beyond_points[:, :, k])
    seen_through = occupancy.occupied(beyond_points.reshape(-1, 3)).reshape(len(gap), len(beyond)).any(axis=1)
    hidden = ~seen_through
    rays = np.flatnonzero(seen_through)
    # every line of sight left at once: ray k has the samples of s below its own range (an element of arange
    # does not depend on where it stops)
    s = np.arange(step, float(ranges.max(initial=0.0)) - params.cluster_eps_m, step)
    if len(rays) and len(s):
        ray, depth = np.nonzero(s[None, :] < (ranges[rays] - params.cluster_eps_m)[:, None])
        ray = rays[ray]
        marched = np.empty((len(ray), 3))
        for k in range(3):  # sensor + s[depth, None] * directions[ray], by columns
            np.add(sensor[k], s[depth] * directions[ray, k], out=marched[:, k])
        nearest = occupancy.lookup(marched)
        found = nearest >= 0
        ray, nearest = ray[found], nearest[found]
        # the points each surface's lines met, in the order of its lines and then along them
        bounds = np.searchsorted(owner[ray], np.arange(len(surfaces) + 1))
        for k in np.flatnonzero(np.diff(bounds)):
            met_rays, met = ray[bounds[k]:bounds[k + 1]], nearest[bounds[k]:bounds[k + 1]]
            met_points = take_rows(points, met)
            off_surface = residuals_of(surfaces[k], met_points, np.zeros_like(met_points))[0][0] \
                > _limit(tolerance, met, params)
            hidden[met_rays[off_surface]] = True
    return hidden


def _touching(pairs: list[tuple[int, int]], pieces: list[Piece], points: np.ndarray, trees: dict[int, cKDTree],
              sensor: np.ndarray | None, occupancy: _Occupancy | None, params: ExtractionParams,
              tolerance: np.ndarray | None = None, level: np.ndarray | None = None) -> list[bool]:
    """Whether piece ``j`` touches piece ``i``, for each pair (i, j): their closest points are within the link
    distance there (or the inlier distance, where wider), or the gap between them is hidden
    (:func:`_gaps_hidden`, for all the pairs' gaps at once). ``trees`` holds each piece i's tree, made here
    when missing."""
    touching = [False] * len(pairs)
    gaps: list[tuple[int, np.ndarray, np.ndarray]] = []  # (pair, start on i, stop on j)
    for i, rows in itertools.groupby(range(len(pairs)), key=lambda row: pairs[row][0]):
        rows = list(rows)
        a = pieces[i]
        if i not in trees:
            trees[i] = cKDTree(take_rows(points, a.members), balanced_tree=False)
        # the points of every j of this i in one query; threads cost more than they save on a few hundred
        others = [pieces[pairs[row][1]].members for row in rows]
        queried = np.concatenate(others)
        distances, nearests = trees[i].query(take_rows(points, queried),
                                             workers=-1 if len(queried) > _THREADED_QUERIES else 1)
        offset = 0
        for row, members in zip(rows, others):
            distance, nearest = distances[offset:offset + len(members)], nearests[offset:offset + len(members)]
            offset += len(members)
            k = int(np.argmin(distance))
            ends = (members[k], a.members[nearest[k]])
            eps = params.cluster_eps_m if level is None else \
                float(link_m(params.cluster_eps_m, level[list(ends)]).max())
            # a gap narrower than the inlier distance there is noise or a depth step, not space
            if distance[k] <= max(eps, float(_limit(tolerance, members[k], params))):
                touching[row] = True
            elif sensor is not None and occupancy is not None:
                gaps.append((row, points[ends[1]], points[ends[0]]))
    if gaps:
        hidden = _gaps_hidden(np.array([g[1] for g in gaps]), np.array([g[2] for g in gaps]),
                              [pieces[pairs[g[0]][0]].model for g in gaps], sensor, points, occupancy, params,
                              tolerance)
        for (row, _, _), is_hidden in zip(gaps, hidden):
            touching[row] = bool(is_hidden)
    return touching


def _median_distances(models: Model, samples: np.ndarray) -> np.ndarray:
    """(K, P): the median distance of each piece's ``samples`` (P, S, 3) from each of the K ``models``,
    ``_MODELS_AT_ONCE`` models at a time (all at once, hundreds of pieces would take gigabytes)."""
    flat = samples.reshape(-1, 3)
    median = np.empty((len(models.valid), len(samples)))
    for start in range(0, len(median), _MODELS_AT_ONCE):
        rows = slice(start, start + _MODELS_AT_ONCE)
        some = Model(models.shape, {k: v[rows] for k, v in models.arrays.items()}, models.valid[rows])
        distance = residuals_of(some, flat, np.zeros_like(flat))[0]
        median[rows] = np.median(distance.reshape(len(some.valid), *samples.shape[:2]), axis=2)
    return median


def _candidate_pairs(pieces: list[Piece], points: np.ndarray, params: ExtractionParams,
                     tolerance: np.ndarray | None = None) -> list[tuple[int, int]]:
    """Pairs of pieces whose models are close enough to be compared point by point (a cheap test on parameters,
    or, for a curved piece smaller than the other, on where its points lie)."""
    typical = np.array([float(np.median(_limit(tolerance, p.members, params))) for p in pieces])
    cos_limit = np.cos(np.deg2rad(params.normal_threshold_deg))
    pairs = []
    for shape in ("plane", "cylinder", "sphere"):
        rows = [i for i, p in enumerate(pieces) if p.model.shape == shape]
        if len(rows) < 2:
            continue
        arrays = {k: np.concatenate([pieces[i].model.arrays[k] for i in rows]) for k in pieces[rows[0]].model.arrays}
        centroid = np.array([points[pieces[i].members].mean(axis=0) for i in rows])
        tolerance_ij = 2 * np.maximum(typical[rows][:, None], typical[rows][None, :])
        sizes = np.array([len(pieces[i].members) for i in rows])
        if shape == "plane":
            # the smaller piece's centroid on the larger one's plane: a small piece's own plane, fitted to a few
            # hundred points, can lean by degrees, which 30 cm away is a centimetre (the larger's centroid off it)
            n, d = arrays["normal"], arrays["offset"]
            off = np.abs(n @ centroid.T + d[:, None])  # (i, j): piece j's centroid from piece i's plane
            off = np.where(sizes[:, None] >= sizes[None, :], off, off.T)
            close = (np.abs(n @ n.T) >= cos_limit) & (off <= tolerance_ij)
        elif shape == "cylinder":
            axis, point, radius = arrays["axis"], arrays["point"], arrays["radius"]
            offset = point[None, :, :] - point[:, None, :]
            off_axis = offset - np.einsum("ijk,ik->ij", offset, axis)[:, :, None] * axis[:, None, :]
            close = ((np.abs(axis @ axis.T) >= cos_limit) & (np.abs(radius[:, None] - radius[None]) <= tolerance_ij)
                     & (np.linalg.norm(off_axis, axis=2) <= tolerance_ij))
        else:
            center, radius = arrays["center"], arrays["radius"]
            close = ((np.linalg.norm(center[:, None] - center[None], axis=2) <= tolerance_ij)
                     & (np.abs(radius[:, None] - radius[None]) <= tolerance_ij))
        close = close & close.T
        if shape != "plane":
            # a small piece's own model is fitted to a few points and can be centimetres off (a sphere's centre
            # 2 cm away for 55 points of a 13 cm ball): it is compared when most of its points lie on the larger
            # piece's surface; the point-by-point tests decide
            samples = points[np.stack([pieces[i].members[np.linspace(0, len(pieces[i].members) - 1,
                                                                     _SURFACE_SAMPLES).astype(np.int64)]
                                       for i in rows])]  # (pieces, samples, 3)
            models = Model(shape, arrays, np.ones(len(rows), dtype=bool))
            on_surface = (_median_distances(models, samples) <= tolerance_ij) & (sizes[None, :] < sizes[:, None])
            close = close | on_surface | on_surface.T
        for a, b in zip(*np.nonzero(np.triu(close, k=1))):
            pairs.append((rows[a], rows[b]))
    return sorted(pairs)


def merge_pieces(pieces: list[Piece], points: np.ndarray, normals: np.ndarray, params: ExtractionParams,
                 rng: np.random.Generator, sensor: np.ndarray | None = None,
                 tolerance: np.ndarray | None = None, cells: Cells | None = None) -> list[list[int]]:
    """Groups of piece indices that are one surface, each in order; every piece is in one group.

    ``points`` and ``normals`` are the working cloud the members index; ``sensor`` (world frame)
    lets a gap hidden behind nearer points count as touching; ``tolerance`` gives each working
    point's inlier distance (the fixed threshold if None). ``cells``, when ``points`` are the
    cells' (:mod:`wba_rules.perception.cells`), widen the gap allowed with their level, and
    lines of sight are looked up on their voxels, which are as fine as the voxel edge they march by.
    """
    parent = list(range(len(pieces)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    trees: dict[int, cKDTree] = {}
    occupancy = None
    group = {k: [k] for k in range(len(pieces))}  # the pieces of each root
    pairs = _candidate_pairs(pieces, points, params, tolerance)
    touching: dict[int, bool] = {}
    for n, (i, j) in enumerate(pairs):
        a, b = pieces[i], pieces[j]
        if root(i) == root(j) or not _shares_model(a, b, points, params, rng, tolerance):
            continue
        if n not in touching:
            if occupancy is None and sensor is not None:
                # a ray stepping one voxel crosses no wall unseen
                occupancy = _Occupancy(points, 2 * params.voxel_size_m) if cells is None else \
                    _Occupancy(cells.voxels.centers, 2 * params.voxel_size_m, cells.voxel_cell)
            # this pair and the next ones not joined yet, at once: touching depends on the two pieces alone, so
            # answering a pair that a join or its model later skips costs time, never a different answer
            ahead = [m for m in range(n, min(n + _TOUCH_AHEAD, len(pairs)))
                     if m == n or root(pairs[m][0]) != root(pairs[m][1])]
            touching.update(zip(ahead, _touching([pairs[m] for m in ahead], pieces, points, trees, sensor,
                                                 occupancy, params, tolerance,
                                                 None if cells is None else cells.level)))
        if not touching[n]:
            continue
        keep, gone = root(i), root(j)
        joined = group[keep] + group[gone]
        if not _one_surface([pieces[k] for k in joined], points, normals, params, rng, tolerance):
            continue
        group[keep] = joined
        del group[gone]
        parent[gone] = keep
    return sorted(sorted(members) for members in group.values())


def _near_others(points: np.ndarray, owner: np.ndarray, queried: np.ndarray, piece: np.ndarray,
                 reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Which of the ``queried`` points (of pieces ``piece``) have a point another piece owns (``owner``, -1
    for none) in their cube of edge ``reach_m`` or the 26 around it, and the owned points in the cubes around
    those: only they can be within ``reach_m`` of them.

    Only those queried points can have another piece's point within ``reach_m``: the points inside a large
    surface need no neighbour search. Returns a mask over ``queried`` and the indices of the owned points.
    """
    held = np.flatnonzero(owner >= 0)
    if not len(queried) or not len(held):
        return np.zeros(len(queried), dtype=bool), held
    held_points = take_rows(points, held)
    origin = column_min(held_points) - reach_m
    cubes = np.floor(minus(held_points, origin) / reach_m).astype(np.int64)
    dims = column_max(cubes) + 2
    keys, cube_of = np.unique(grid_keys(cubes, dims), return_inverse=True)
    cube_of = cube_of.reshape(-1)
    # each cube's lowest and highest owner: one owner when they agree
    lowest = np.full(len(keys), np.iinfo(np.int64).max)
    highest = np.full(len(keys), -1)
    np.minimum.at(lowest, cube_of, owner[held])
    np.maximum.at(highest, cube_of, owner[held])
    asked = np.floor(minus(take_rows(points, queried), origin) / reach_m).astype(np.int64)
    asked_keys, asked_cube = np.unique(grid_keys(asked, dims), return_inverse=True)
    asked_cube = asked_cube.reshape(-1)
    around = np.full((len(AROUND), len(asked_keys)), -1, dtype=np.int64)  # each asked cube's neighbours, -1: empty
    for row, (dx, dy, dz) in enumerate(AROUND):
        neighbour = asked_keys + (dx * dims[1] + dy) * dims[2] + dz
        at = np.minimum(np.searchsorted(keys, neighbour), len(keys) - 1)
        around[row] = np.where(keys[at] == neighbour, at, -1)
    found = around >= 0
    low = np.where(found, lowest[around], np.iinfo(np.int64).max).min(axis=0)
    high = np.where(found, highest[around], -1).max(axis=0)
    mask = (low[asked_cube] != piece) | (high[asked_cube] != piece)
    needed = np.zeros(len(keys), dtype=bool)
    used = np.zeros(len(asked_keys), dtype=bool)
    used[asked_cube[mask]] = True
    needed[around[:, used][found[:, used]]] = True
    return mask, held[needed[cube_of]]


def _simpler(surface: Piece, piece: Piece) -> bool:
    """A plane beside a cylinder or sphere: it may take the curved piece whatever their sizes."""
    return surface.model.shape == "plane" and piece.model.shape != "plane"


def absorb_edges(pieces: list[Piece], points: np.ndarray, params: ExtractionParams,
                 tolerance: np.ndarray | None = None, level: np.ndarray | None = None) -> list[Piece]:
    """Pieces made of the points along an edge given back to the surfaces that meet there.

    Normals blend across an edge within the normal radius, so the points along a floor-wall
    or box edge fail both faces' normal test; RANSAC then fits them as a strip of their own
    (a plane at 45 degrees, a thin cylinder). A piece is such a strip when it touches larger
    pieces and at least 80% of its points lie within the distance threshold of one of their
    surfaces; each of its points then joins the nearest of them. A book on a table (its top
    2 cm above) or a handle on a door stays: its points are farther than the threshold.
    A cylinder or sphere may also go to touching planes smaller than itself, the simpler
    model: in Kinect-like noise a box's top and front, whose normals blend over a 5 cm
    radius, came out as a 26 cm cylinder over the half of each face nearer the edge (3,900
    points) and two planes over the other halves (1,600 and 2,000), and 90% of the
    cylinder's points lie within a centimetre and a half of those planes. The pieces' models
    should be fitted to their members (a round's model is fitted to a sample, before
    merging; tilted 15 degrees there, those two planes held 40% of the cylinder).
    Touching is within ``cluster_eps_m``, widened by the points' ``level`` (their cells' size,
    :func:`~wba_rules.perception.cells.link_m`). Returns the pieces left, larger ones with the
    points they took in, in their order.
    """
    order = sorted(range(len(pieces)), key=lambda k: len(pieces[k].members))
    rank = {k: position for position, k in enumerate(order)}
    members = {k: pieces[k].members for k in range(len(pieces))}
    owner = np.full(len(points), -1, dtype=np.int64)  # which piece holds each working point
    for k in order[::-1]:
        owner[members[k]] = k
    absorbed: set[int] = set()
    # the neighbours of the points of the pieces that may go, in one query: the tree does not change, only
    # who owns its points does; the largest has no larger piece to go to, but if curved it may go to planes
    movable = order[:-1] + [k for k in order[-1:] if pieces[k].model.shape != "plane"]
    queried = np.concatenate([members[k] for k in movable]) if movable else np.zeros(0, dtype=np.int64)
    # the position in movable of the piece each query is for
    position_of = np.repeat(np.arange(len(movable)), [len(members[k]) for k in movable])
    reach = link_m(params.cluster_eps_m, None if level is None else take_rows(level, queried))
    reach_m = float(np.max(reach, initial=0.0))
    # a point with no other piece's point in the cells around it has none among its neighbours: not asked
    asked, held = _near_others(points, owner, queried, np.array(movable, dtype=np.int64)[position_of], reach_m)
    queried, reach = queried[asked], np.broadcast_to(reach, asked.shape)[asked]
    tree = cKDTree(take_rows(points, held), balanced_tree=False)
    gap, nearest = tree.query(take_rows(points, queried), k=8, distance_upper_bound=reach_m, workers=-1)
    gap = np.where(gap <= np.reshape(reach, (-1, 1)), gap, np.inf)
    bounds = np.searchsorted(position_of[asked], np.arange(len(movable) + 1))
    for position, k in enumerate(movable):
        rows = slice(bounds[position], bounds[position + 1])
        own = points[members[k]]
        near = np.unique(owner[held[nearest[rows][np.isfinite(gap[rows])]]])
        touching = [int(j) for j in near if j != k and j not in absorbed
                    and (rank[int(j)] > rank[k] or _simpler(pieces[int(j)], pieces[k]))]
        if not touching:
            continue
        distance = np.stack([residuals_of(pieces[j].model, own, np.zeros_like(own))[0][0] for j in touching])
        if (distance.min(axis=0) <= _limit(tolerance, members[k], params)).mean() < _SHARED:
            continue
        nearest_piece = np.argmin(distance, axis=0)
        for t, j in enumerate(touching):
            taken = members[k][nearest_piece == t]
            members[j] = np.concatenate([members[j], taken])
            owner[taken] = j
        absorbed.add(k)
    return [Piece(pieces[k].model, np.sort(members[k]), pieces[k].segment) for k in range(len(pieces))
            if k not in absorbed]
