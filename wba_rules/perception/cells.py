"""Working cells that grow with the noise: the resolution Algorithm 1 works at, range by range.

A depth sensor's noise grows with range (:mod:`wba_rules.perception.noise`): a Kinect-class
frame of a room has a few millimetres at 1 m and 3-4 cm at 5 m, where its points are about
9 mm apart. On a fixed 5 mm voxel grid the far half of such a frame keeps one voxel per
point, and every stage after it (normals, RANSAC's rounds, merging) pays for points that
resolve nothing finer than the noise: on ``office1.pcd`` 252k voxels of 254k points.

So where twice a voxel's noise sigma exceeds its edge, the voxels are averaged further, on
cells in the sensor's own geometry: a cell spans a solid angle one to two sigma wide at its
range (the voxel edge times a power of two, the *level*) and, along it, the run of voxels
that follow each other without a gap of more than a few sigma: the slab a noisy surface
spreads its points over along the rays, so that a surface is one layer of cells, and a
surface behind it is cells of its own. Where 2 sigma is below the voxel edge (level 0) the
voxels are the cells, unchanged.
A cell is made of whole voxels; its point is the mean of the input points in them.

Distances that were set against the voxel edge scale with a point's level (its cell is
``2 ** level`` voxels wide): the clustering of a model's inliers and of the segments, and the
gap two pieces of one surface may leave (:func:`link_m`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from wba_rules._columns import column_max, column_min, minus, row_norms
from wba_rules.perception.voxels import VoxelGrid, group_points

__all__ = ["Cells", "noise_cells", "link_m", "MAX_LEVEL"]

# Cells at most 2**MAX_LEVEL voxels wide: 16 voxels (8 cm at 5 mm), past any indoor range's noise.
MAX_LEVEL = 4
# A cell is at most this many sigma wide (more than one sigma: the largest power-of-two multiple of the
# voxel within it). Averaged over it, a surface's noise is taken out of the cell's point, and no shape
# the noise lets one tell apart is blurred: two surfaces closer than the inlier distance, 3 sigma, are one.
_WIDTH_SIGMAS = 2.0
# Along a line of sight, voxels this many cell widths apart (2 to 4 sigma) are on different surfaces;
# closer, they are the slab of one noisy surface (2 sigma either side of it).
_GAP_EDGES = 2.0
# Cells that hold fewer voxels than this (the median of a level's) average nothing: the points are as
# far apart as the cells are wide (a sparse cloud, whose noise estimate a patch's few points also
# inflate), and the level's voxels take the next finer level.
_MIN_VOXELS_PER_CELL = 3


@dataclass(frozen=True, eq=False)
class Cells:
    """The working cells: a grid over the input points, and which voxels each cell is made of.

    Attributes
    ----------
    grid : VoxelGrid
        Over the input points: each input point's cell, and the cells' points (means).
    level : (C,) int64 array
        Each cell is ``2 ** level`` voxels wide (0: one voxel).
    voxels : VoxelGrid
        The voxel grid the cells are built of, over the input points.
    voxel_cell : (V,) int64 array
        The cell of each voxel.
    """

    grid: VoxelGrid
    level: np.ndarray
    voxels: VoxelGrid
    voxel_cell: np.ndarray

    @classmethod
    def of_voxels(cls, voxels: VoxelGrid) -> "Cells":
        """Each voxel a cell of its own."""
        return cls(voxels, np.zeros(len(voxels.centers), dtype=np.int64), voxels, np.arange(len(voxels.centers)))

    @cached_property
    def _by_cell(self) -> VoxelGrid:
        return group_points(self.voxels.centers, self.voxel_cell)

    def voxels_of(self, cells: np.ndarray) -> np.ndarray:
        """The voxels (sorted indices into ``voxels.centers``) that make up ``cells``."""
        return self._by_cell.points_of(cells)


def noise_cells(points: np.ndarray, voxels: VoxelGrid, sigma: np.ndarray, sensor: np.ndarray,
                voxel_m: float) -> Cells:
    """Cells over ``points`` (the input) built of ``voxels`` (a grid of edge ``voxel_m`` over them).

    ``sigma`` is the noise of each voxel's point (metres). A voxel's level is the largest L up
    to :data:`MAX_LEVEL` with ``voxel_m * 2**L <= 2 sigma``. At level L > 0 a voxel joins the
    cell of its direction from ``sensor`` on a grid of ``voxel_m * 2**L`` at the nearest range
    of its octave of ranges (so a cell is one to two times that wide); along that line
    of sight a cell holds the voxels whose ranges follow each other by gaps of at most
    ``2 voxel_m * 2**L`` (2 to 4 sigma of that level's voxels): the slab of one surface, however
    deep its noise spreads it, and not the surface behind it. A level whose cells would hold
    fewer than 3 voxels (their median) steps down to the next. Level-0 voxels are cells of their
    own, numbered first in their order.
    """
    centers = voxels.centers
    width = _WIDTH_SIGMAS * np.asarray(sigma, dtype=np.float64)
    level = np.clip(np.floor(np.log2(np.maximum(width / voxel_m, 1.0)) + 1e-9), 0, MAX_LEVEL).astype(np.int64)
    offset = minus(centers, sensor)
    ranges = np.maximum(row_norms(offset), 1e-12)
    voxel_cell = np.empty(len(centers), dtype=np.int64)
    coarse: list[tuple[np.ndarray, np.ndarray]] = []
    for value in range(int(level.max(initial=0)), 0, -1):  # coarsest first: a level that averages nothing steps down
        at = np.flatnonzero(level == value)
        if not len(at):
            continue
        local = _cells_of(offset[at], ranges[at], voxel_m * 2.0**value)
        if np.median(np.bincount(local)) < _MIN_VOXELS_PER_CELL:
            level[at] = value - 1
            continue
        coarse.append((at, local))
    fine = np.flatnonzero(level == 0)
    voxel_cell[fine] = np.arange(len(fine))  # a voxel alone
    cells = len(fine)
    for at, local in coarse[::-1]:
        voxel_cell[at] = cells + local
        cells += int(local.max()) + 1
    grid = group_points(points, voxel_cell[voxels.point_voxel])
    cell_level = np.zeros(len(grid.centers), dtype=np.int64)
    cell_level[voxel_cell] = level
    return Cells(grid, cell_level, voxels, voxel_cell)


def _cells_of(offset: np.ndarray, ranges: np.ndarray, edge: float) -> np.ndarray:
    """The cell (0..) of each voxel of one level: its direction on a grid of ``edge`` at the nearest range of its
    octave of ranges (so a cell is one to two ``edge`` wide), and its run along that line of sight."""
    octave = np.floor(np.log2(ranges / float(ranges.min())) + 1e-12).astype(np.int64)
    nearest = float(ranges.min()) * 2.0**octave
    direction = np.floor(offset / ranges[:, None] * (nearest / edge)[:, None]).astype(np.int64)
    coords = np.column_stack([octave, direction])
    coords -= column_min(coords)
    lateral = np.ravel_multi_index(coords.T, tuple(column_max(coords) + 1))
    # along each line of sight, a cell runs on while the next voxel is within the gap
    order = _by_line_then_range(lateral, ranges)
    new_cell = np.ones(len(ranges), dtype=bool)
    new_cell[1:] = (lateral[order][1:] != lateral[order][:-1]) | (np.diff(ranges[order]) > _GAP_EDGES * edge)
    local = np.empty(len(ranges), dtype=np.int64)
    local[order] = np.cumsum(new_cell) - 1
    return local


def _by_line_then_range(lateral: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """An order of the voxels by line of sight, then by range: ``np.lexsort((ranges, lateral))`` but for the order
    of equal ranges on one line, which gives the same runs (the cells depend on the sorted values alone).

    One sort of unique integer keys (the line, then the rank of the range) instead of lexsort's two passes: on
    office1's 130,000 level-1 voxels 12 ms against 25.
    """
    count = len(ranges)
    if count == 0 or int(lateral.max()) >= np.iinfo(np.int64).max // count - 1:
        return np.lexsort((ranges, lateral))
    rank = np.empty(count, dtype=np.int64)
    rank[np.argsort(ranges)] = np.arange(count)
    return np.argsort(lateral * count + rank)


def link_m(distance_m: float, level: np.ndarray | None) -> float | np.ndarray:
    """``distance_m`` (set against one voxel) for points whose cells are ``2 ** level`` voxels wide."""
    return distance_m if level is None else distance_m * 2.0 ** np.asarray(level)
