"""Where RANSAC draws its minimal samples, and how many it must draw.

A sample's first point is drawn uniformly from the points a segment has left; its companions
come from the cell around it, at one of several cell sizes (the levels of an octree, as
Schnabel et al. 2007 sample). The cells are built once per segment; points explained by a
primitive are masked out, not re-indexed.

How many samples: a shape of ``n`` of the ``N`` points left is found by one sample with
probability about ``P(n) = n / (N * levels * 2**(k - 1))`` for a sample of ``k`` points
(Schnabel et al.'s estimate: the first point in the shape, the right level drawn, and each
companion in the shape with probability one half at that level). After ``T`` samples, the
chance of having missed it is ``(1 - P(n))**T`` (:class:`Draws` keeps the product over
batches drawn while fewer points were left).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wba_rules.perception.voxels import VoxelGrid, voxelize

__all__ = ["CellIndex", "Draws", "detection_probability"]

# Candidates drawn per companion wanted: cells hold explained points and the first point itself.
_OVERDRAW = 8
_MIN_CELL_POINTS = 8


@dataclass(frozen=True, eq=False)
class CellIndex:
    """The points of one segment binned on grids of edge ``largest_m``, half that, and so on.

    Attributes
    ----------
    grids : tuple of VoxelGrid
        One per level, coarsest first, over the segment's points (indices local to them).
    edges_m : tuple of float
        The cell edge of each level.
    """

    grids: tuple[VoxelGrid, ...]
    edges_m: tuple[float, ...]

    @classmethod
    def build(cls, points: np.ndarray, largest_m: float, levels: int) -> "CellIndex":
        """Up to ``levels`` grids; a finer level is left out when the median point's cell holds fewer
        than ``_MIN_CELL_POINTS`` points (a sparse cloud's fine cells would mostly give no sample)."""
        grids, edges = [], []
        for level in range(levels):
            edge = largest_m / 2**level
            grid = voxelize(points, edge)
            if grids and np.median(grid.sizes[grid.point_voxel]) < _MIN_CELL_POINTS:
                break
            grids.append(grid)
            edges.append(edge)
        return cls(tuple(grids), tuple(edges))

    @property
    def levels(self) -> int:
        return len(self.grids)

    def samples(self, alive: np.ndarray, count: int, companions: int,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``count`` samples of 1 + ``companions`` distinct live point indices, and which are complete.

        ``alive`` flags the segment's points not yet explained. A sample is complete when its
        first point's cell, at the level drawn for it, held enough other live points.
        """
        live = np.flatnonzero(alive)
        first = live[rng.integers(len(live), size=count)]
        level = rng.integers(self.levels, size=count)
        wanted = _OVERDRAW * companions + 8
        candidates = np.empty((count, wanted), dtype=np.int64)
        for k, grid in enumerate(self.grids):
            rows = np.flatnonzero(level == k)
            candidates[rows] = grid.draw(grid.point_voxel[first[rows]], rng.random((len(rows), wanted)))
        candidates.sort(axis=1)
        usable = alive[candidates] & (candidates != first[:, None])
        usable[:, 1:] &= candidates[:, 1:] != candidates[:, :-1]  # each point once
        keys = np.where(usable, rng.random(candidates.shape), np.inf)
        order = np.argsort(keys, axis=1)[:, :companions]
        chosen = np.take_along_axis(candidates, order, axis=1)
        complete = np.isfinite(np.take_along_axis(keys, order, axis=1)).all(axis=1)
        return np.column_stack([first, chosen]), complete


def detection_probability(shape_points: float, points_left: int, levels: int, sample_size: int) -> float:
    """``P(n)``: the chance that one sample finds a shape of ``shape_points`` of ``points_left`` points."""
    if points_left <= 0:
        return 0.0
    return min(1.0, shape_points / (points_left * levels * 2.0 ** (sample_size - 1)))


@dataclass
class Draws:
    """The samples drawn so far for one shape in one segment: how many at a time, from how many live points.

    Samples drawn in earlier rounds still count: a shape left in the segment was as likely to be
    hit then (less, with more points live), so the chance of having missed it multiplies over
    every batch.
    """

    levels: int
    sample_size: int
    counts: list[int] = field(default_factory=list)
    live: list[int] = field(default_factory=list)

    def add(self, count: int, live: int) -> None:
        self.counts.append(count)
        self.live.append(live)

    @property
    def total(self) -> int:
        return sum(self.counts)

    def miss_probability(self, shape_points: float) -> float:
        """The chance that every sample so far missed a shape of ``shape_points`` points."""
        p = np.array([detection_probability(shape_points, n, self.levels, self.sample_size) for n in self.live])
        if (p >= 1.0).any():
            return 0.0
        return float(np.exp(np.dot(self.counts, np.log1p(-p)))) if len(p) else 1.0
