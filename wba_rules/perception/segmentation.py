"""The working cloud (voxel points, noise, normals) and its segments: the steps before Algorithm 1.

Both :func:`wba_rules.perception.extract_primitives` and ``wba segment`` start here: the
points are averaged on the voxel grid, the noise model sets each point's thresholds
(:mod:`wba_rules.perception.noise`), normals are fitted with the radius those ask for, and the
working points are cut into segments: LCCP's locally convex parts (Stein et al. 2014, the
seed paper's [26]; :mod:`wba_rules.perception.lccp`), euclidean clusters, or one segment.
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wba_rules import _open3d
from wba_rules._columns import minus, row_norms, take_rows
from wba_rules.errors import OutputError
from wba_rules.files import STDOUT, check_writable, write_bytes_safely
from wba_rules.input.cloud import Cloud
from wba_rules.perception.cells import Cells, noise_cells
from wba_rules.perception.clustering import euclidean_clusters
from wba_rules.perception.lccp import LCCPParams, lccp_segments, median_spacing
from wba_rules.perception.linking import linking
from wba_rules.perception.noise import NoiseModel, Tolerances, depth_step, dequantise, noise_model, tolerances
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.voxels import VoxelGrid, voxelize

__all__ = ["WorkingCloud", "Segmentation", "working_cloud", "estimate_normals", "segment_labels", "segment_cloud",
           "SEGMENT_FORMATS", "check_segments_path", "write_segments"]

# Normals wider than the fixed radius: from voxels a third of the radius wide, up to this many of them.
_COARSE_VOXELS_PER_RADIUS = 3.0
_COARSE_MAX_NN = 100
# LCCP's voxels at least this many point spacings wide, or a sparse surface's voxels do not touch.
_LCCP_VOXELS_PER_SPACING = 1.5
# The dither that spreads quantised depths over their steps is seeded: the same cloud, the same points.
_DITHER_SEED = 0


@dataclass(frozen=True, eq=False)
class WorkingCloud:
    """The points Algorithm 1 works on (the cells' means), with their normals, noise and thresholds."""

    cells: Cells
    normals: np.ndarray
    noise: NoiseModel
    tolerances: Tolerances
    sensor: np.ndarray

    @property
    def grid(self) -> VoxelGrid:
        """Each input point's working point."""
        return self.cells.grid

    @property
    def points(self) -> np.ndarray:
        return self.cells.grid.centers

    @property
    def level(self) -> np.ndarray:
        """Each working point's cell is ``2 ** level`` voxels wide (:mod:`wba_rules.perception.cells`)."""
        return self.cells.level


def working_cloud(points: np.ndarray, sensor: np.ndarray, params: ExtractionParams, *,
                  depths: np.ndarray | None = None, depth_step_per_m: float | None = None,
                  clock: dict | None = None) -> WorkingCloud:
    """Working points, noise model, thresholds and normals of ``points`` seen from ``sensor``.

    The points are averaged on voxels, and with ``params.cells = "noise"`` the voxels on cells
    that grow with the noise (:mod:`wba_rules.perception.cells`); the noise is measured on the voxels.

    ``depths`` (the input's z, for a camera-frame cloud) is where ``noise = auto`` looks for
    depth quantisation (``depth_step_per_m`` when it is known already:
    :attr:`~wba_rules.input.cloud.Cloud.depth_step`); ``clock`` gets the times after the noise
    estimate, the cells and the normals.
    With a noise model that knows depth steps (``auto``, ``kinect``) and depths that show
    them, each point first moves along its ray by a seeded uniform draw within half its step
    (:func:`~wba_rules.perception.noise.dequantise`), so that normals follow the surface
    rather than the slab of one step.
    """
    clock = {} if clock is None else clock
    step = 0.0
    if depths is not None and params.noise in ("auto", "kinect"):
        step = depth_step(depths) if depth_step_per_m is None else depth_step_per_m
    if step > 0:
        points = dequantise(points, sensor, depths, step, np.random.default_rng(_DITHER_SEED))
    voxels = voxelize(points, params.voxel_size_m)
    noise = noise_model(params.noise, voxels.centers, sensor, depths=depths, step_per_m=step, dithered=step > 0)
    clock["noise"] = time.perf_counter()
    if params.cells == "noise":
        sigma = tolerances(noise, voxels.centers, sensor, params).sigma_m
        cells = noise_cells(points, voxels, sigma, sensor, params.voxel_size_m)
    else:
        cells = Cells.of_voxels(voxels)
    clock["cells"] = time.perf_counter()
    tol = tolerances(noise, cells.grid.centers, sensor, params, level=cells.level)
    normals = estimate_normals(cells.grid.centers, tol, params, sensor)
    clock["normals"] = time.perf_counter()
    return WorkingCloud(cells, normals, noise, tol, np.asarray(sensor, dtype=np.float64))


def estimate_normals(points: np.ndarray, tol: Tolerances, params: ExtractionParams, sensor: np.ndarray) -> np.ndarray:
    """Normals with the radius each point's noise asks for.

    Radii are rounded up to steps of sqrt(2) from ``normal_radius_m``. The points of the first
    step get Open3D's normals at that radius and ``normal_max_nn``. A wider step would need
    the neighbours of a thick, noisy slab (thousands for each point); instead the whole cloud
    is averaged on voxels a third of that radius wide, which also averages the noise, and
    each point of the step takes the normal of its coarse voxel, fitted over the radius.
    Without noise, this is one pass at the fixed radius.
    """
    steps = np.ceil(np.round(2.0 * np.log2(tol.normal_radius_m / params.normal_radius_m), 6)).astype(np.int64)
    normals = np.empty_like(points)
    ranges = row_norms(minus(points, sensor))
    for step in np.unique(steps):
        at = np.flatnonzero(steps == step)
        radius = params.normal_radius_m * np.sqrt(2.0) ** step
        if step == 0:
            normals[at] = _open3d.estimate_normals(points, radius, int(tol.normal_max_nn[at].max()), sensor, at)
            continue
        # the step's points lie in a shell of ranges; its neighbours within the radius of it
        near = np.flatnonzero((ranges >= ranges[at].min() - radius) & (ranges <= ranges[at].max() + radius))
        coarse = voxelize(take_rows(points, near), radius / _COARSE_VOXELS_PER_RADIUS)
        fitted = _open3d.estimate_normals(coarse.centers, radius, _COARSE_MAX_NN, sensor)
        position = np.empty(len(points), dtype=np.int64)
        position[near] = np.arange(len(near))
        normals[at] = take_rows(fitted, coarse.point_voxel[position[at]])
    return normals


def segment_labels(work: WorkingCloud, params: ExtractionParams, link_level: np.ndarray | None = None) -> np.ndarray:
    """The segment of each working point, 0.. largest first, -1 for none (``params.segmentation``); the euclidean
    segments link points at ``segment_eps_m`` scaled by ``link_level``
    (:attr:`~wba_rules.perception.linking.Links.segment`), by their cells' level without it."""
    points = work.points
    if params.segmentation == "none":
        return np.zeros(len(points), dtype=np.int64)
    if params.segmentation == "euclidean":
        return euclidean_clusters(points, params.segment_eps_m, work.level if link_level is None else link_level)
    cells = work.cells
    if len(cells.voxels.centers) == len(points):  # each voxel its own cell
        return _pool_small_parts(points, _lccp_labels(points, work.normals, work.sensor, params), params)
    # LCCP parts the voxels, at the resolution its defaults are for; a cell takes its voxels' most common part
    voxels = cells.voxels.centers
    tol = tolerances(work.noise, voxels, work.sensor, params)
    parts = _lccp_labels(voxels, estimate_normals(voxels, tol, params, work.sensor), work.sensor, params)
    return _pool_small_parts(points, _by_size(_most_common(parts, cells.voxel_cell, len(points))), params, work.level)


def _lccp_labels(points: np.ndarray, normals: np.ndarray, sensor: np.ndarray, params: ExtractionParams) -> np.ndarray:
    settings = LCCPParams(voxel_m=params.lccp_voxel_m, seed_m=params.lccp_seed_m,
                          concavity_tolerance_deg=params.lccp_concavity_deg)
    spacing = median_spacing(points) if len(points) >= 2 else 0.0
    if _LCCP_VOXELS_PER_SPACING * spacing > settings.voxel_m:
        settings = settings.scaled_to_spacing(spacing, _LCCP_VOXELS_PER_SPACING)
    return lccp_segments(points, normals, settings, sensor=sensor)


def _by_size(labels: np.ndarray) -> np.ndarray:
    """``labels`` renumbered 0.. largest first (ties by the smaller old label); -1 stays."""
    kept = labels >= 0
    if not kept.any():
        return labels
    _, renumbered, counts = np.unique(labels[kept], return_inverse=True, return_counts=True)
    rank = np.empty(len(counts), dtype=np.int64)
    rank[np.argsort(-counts, kind="stable")] = np.arange(len(counts))
    result = labels.copy()
    result[kept] = rank[renumbered.reshape(-1)]
    return result


def _most_common(labels: np.ndarray, group: np.ndarray, groups: int) -> np.ndarray:
    """The most common of ``labels`` (-1 included) in each of ``groups`` groups, ``group`` giving each label's;
    ties go to the smallest label."""
    shifted = labels + 1
    pairs = group * (int(shifted.max(initial=0)) + 1) + shifted
    keys, counts = np.unique(pairs, return_counts=True)
    owner, label = np.divmod(keys, int(shifted.max(initial=0)) + 1)
    order = np.lexsort((label, -counts, owner))  # per group: most votes first, then the smallest label
    first = np.ones(len(order), dtype=bool)
    first[1:] = owner[order][1:] != owner[order][:-1]
    result = np.full(groups, -1, dtype=np.int64)
    result[owner[order][first]] = label[order][first] - 1
    return result


def _pool_small_parts(points: np.ndarray, labels: np.ndarray, params: ExtractionParams,
                      level: np.ndarray | None = None) -> np.ndarray:
    """LCCP's parts too small for Algorithm 1 (tau_min points or fewer), pooled by euclidean clustering.

    In a sparse cloud LCCP can cut a small object (a ball, a mug) into parts of a few dozen
    points each, which Algorithm 1 would skip; the parts that touch become one segment again,
    as euclidean clustering alone would have made them. Labels are renumbered largest first.
    """
    if not (labels >= 0).any():
        return labels
    sizes = np.bincount(labels[labels >= 0])
    small = (labels >= 0) & (sizes[np.maximum(labels, 0)] <= params.tau_min)
    if not small.any():
        return labels
    pooled = labels.copy()
    clusters = euclidean_clusters(take_rows(points, small), params.segment_eps_m,
                                  None if level is None else level[small])
    pooled[small] = np.where(clusters >= 0, clusters + int(labels.max()) + 1, -1)
    return _by_size(pooled)


@dataclass(frozen=True, eq=False)
class Segmentation:
    """The segments of a cloud, as :func:`segment_cloud` gives them.

    Attributes
    ----------
    labels : (n_source_points,) int64 array
        The segment of each point of the file, in its order: 0.. largest first, -1 for points
        that are not valid (NaN) or that no segment holds.
    cloud : Cloud
    method : str
        ``params.segmentation``.
    noise : NoiseModel
    """

    labels: np.ndarray
    cloud: Cloud
    method: str
    noise: NoiseModel

    @property
    def segments(self) -> int:
        return int(self.labels.max(initial=-1)) + 1


def segment_cloud(cloud: Cloud, params: ExtractionParams | None = None) -> Segmentation:
    """The segments Algorithm 1 would decompose, in the cloud's own frame, one label per point of the file."""
    params = params or ExtractionParams()
    work = working_cloud(cloud.points, cloud.sensor_origin_m, params, depths=cloud.points[:, 2],
                         depth_step_per_m=cloud.depth_step)
    params, links = linking(params, work, cloud)
    voxel_labels = segment_labels(work, params, links.segment)
    labels = np.full(cloud.n_source_points, -1, dtype=np.int64)
    labels[cloud.source_indices] = voxel_labels[work.grid.point_voxel]
    return Segmentation(labels, cloud, params.segmentation, work.noise)


SEGMENT_FORMATS = (".ply", ".npy")


def check_segments_path(path: str | Path) -> None:
    """OutputError unless ``path`` names a format :func:`write_segments` writes, and can be written."""
    if str(path) != STDOUT and Path(path).suffix.lower() not in SEGMENT_FORMATS:
        raise OutputError(f"cannot tell the format from the name: expected a name ending in "
                          f"{' or '.join(SEGMENT_FORMATS)}", source=str(path))
    check_writable(path)


def write_segments(segmentation: Segmentation, path: str | Path) -> None:
    """``.npy``: the labels, one per point of the file (-1: dropped). ``.ply``: the valid points (the
    cloud's frame, metres) with an int ``segment`` property, binary little-endian."""
    check_segments_path(path)
    if Path(path).suffix.lower() == ".npy":
        buffer = io.BytesIO()
        np.save(buffer, segmentation.labels, allow_pickle=False)
        write_bytes_safely(path, buffer.getvalue())
        return
    from wba_rules.input.ply import write_ply

    cloud = segmentation.cloud
    write_ply(path, cloud.points, extra={"segment": segmentation.labels[cloud.source_indices].astype(np.int32)},
              comment=f"wba-rules segments ({segmentation.method}) of {Path(cloud.source).name}; -1: no segment")
