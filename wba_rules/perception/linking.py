"""How far apart two points may lie and still be one surface: the clustering distances, from how the points were
sampled (issue 10, point 2).

:func:`~wba_rules.perception.clustering.euclidean_clusters` links points within a distance, ``segment_eps_m``
or ``cluster_eps_m``, scaled per point by a level (``2 ** level`` times). The working cells' level grows with
the noise (:mod:`wba_rules.perception.cells`). Two things make the points of one surface farther apart than the
default 2 cm where the noise does not:

* a cloud sparser than the voxels: the distances are raised to the median distance from a voxel to its sixth
  nearest (among a random 20,000 of them, scaled as the sample thins). Points on a surface are one cluster when
  each has on average more than 4.5 neighbours within the distance (continuum percolation in the plane;
  Quintanilla, Torquato and Ziff 2000): the sixth nearest gives a random sample 5.7, and a grid its diagonal
  neighbours. 2000 random points on a square metre are 3 cm from
  their sixth nearest, and many clusters at 2 cm;
* a surface seen obliquely: a sensor's neighbouring rays are an angle apart, measured from the cloud
  (:func:`ray_spacing`), and where they meet a surface at incidence phi at range r their points lie
  ``r angle / cos(phi)`` apart across the rows. A point's level is raised until its distance reaches
  ``_SAMPLING_SPACINGS`` of those (:func:`sampling_levels`). A floor seen from 1.2 m up is sampled in rows
  2.5 cm apart at 4 m: in the clear-path simulation, without noise, it fell apart into strips at 2 cm.

On the shared scans and the rooms the voxels' sixth nearest lies 6-14 mm away, under the default.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from wba_rules._columns import minus, row_norms
from wba_rules.input.cloud import Cloud
from wba_rules.perception.cells import MAX_LEVEL
from wba_rules.perception.lccp import median_spacing
from wba_rules.perception.params import ExtractionParams

if TYPE_CHECKING:
    from wba_rules.perception.segmentation import WorkingCloud

__all__ = ["Links", "linking", "ray_spacing", "sampling_levels"]

_LINK_NEIGHBOURS = 6
# Spacings are medians over up to this many evenly strided points.
_SAMPLES = 2000
# Points searched for their neighbours: at most this many, a random subset beyond that. A random m of n points on
# a surface lie sqrt(n / m) times as far apart as all of them (exactly so for a random sample, within 5% at the
# sixth nearest for a grid).
_MAX_VOXELS = 20_000
_MAX_RAYS = 250_000
# A surface stays one cluster across one missing row: twice the rows' spacing.
_SAMPLING_SPACINGS = 2.0
# Beyond 80 degrees of incidence the rows' spacing is taken as at 80.
_GRAZING_COS = float(np.cos(np.deg2rad(80.0)))


@dataclass(frozen=True, eq=False)
class Links:
    """Each working point's linking level for the two distances of :func:`linking`'s parameters: ``segment`` for
    ``segment_eps_m`` (the euclidean segments), ``cluster`` for ``cluster_eps_m`` (a round's inliers). Each is
    the smallest level at which that distance reaches the sampling's spacing there, and at least the point's
    cell's; the two are one array when the distances are equal (the default)."""

    segment: np.ndarray
    cluster: np.ndarray


def linking(params: ExtractionParams, work: WorkingCloud, cloud: Cloud) -> tuple[ExtractionParams, Links]:
    """``params`` with the clustering distances at least the voxels' sixth-nearest spacing, and each working point's
    linking levels (:class:`Links`): at least its cell's, and as high as the sampling of ``cloud``'s sensor asks
    there for each distance."""
    params = _spaced(params, work)
    angle = ray_spacing(cloud.points, cloud.sensor_origin_m, cloud.source_indices, cloud.width,
                        np.random.default_rng(0))

    def levels(eps_m: float) -> np.ndarray:
        return np.maximum(work.level, sampling_levels(work.points, work.normals, work.sensor, angle, eps_m))

    cluster = levels(params.cluster_eps_m)
    return params, Links(cluster if params.segment_eps_m == params.cluster_eps_m else levels(params.segment_eps_m),
                         cluster)


def _spaced(params: ExtractionParams, work: WorkingCloud) -> ExtractionParams:
    """``params`` with ``segment_eps_m`` and ``cluster_eps_m`` at least the median distance from a voxel that is a
    cell of its own to its sixth nearest (coarser cells' distances grow with their size already)."""
    fine = work.points[work.level == 0]
    if len(fine) <= _LINK_NEIGHBOURS:
        return params
    searched = _subset(fine, _MAX_VOXELS)
    least = median_spacing(searched, _SAMPLES, _LINK_NEIGHBOURS) * np.sqrt(len(searched) / len(fine))
    if least <= min(params.cluster_eps_m, params.segment_eps_m):
        return params
    return replace(params, cluster_eps_m=max(params.cluster_eps_m, least),
                   segment_eps_m=max(params.segment_eps_m, least))


def ray_spacing(points: np.ndarray, sensor: np.ndarray, source_indices: np.ndarray, width: int | None,
                rng: np.random.Generator) -> float:
    """The angle (radians) between neighbouring rays from ``sensor``: for an organized cloud of ``width`` (its
    points' ``source_indices`` are pixels), the median between horizontally adjacent pixels; else the median from
    a ray to its nearest. 0 for fewer than two points."""
    if len(points) < 2:
        return 0.0
    if width:
        adjacent = np.flatnonzero((np.diff(source_indices) == 1) & (source_indices[1:] % width != 0))
        if not len(adjacent):
            return 0.0
        # every pair: the median over a strided 2,000 moved NYU's angle enough to change which of its seeds find the
        # pole with the fixed thresholds. The arc cosine falls as the cosine rises: the median of the one is that of
        # the other, taken once
        rays = minus(points, sensor)
        first, second = rays[adjacent], rays[adjacent + 1]
        lengths = np.sqrt(np.einsum("ij,ij->i", first, first) * np.einsum("ij,ij->i", second, second))
        cosine = np.einsum("ij,ij->i", first, second) / np.maximum(lengths, 1e-300)
        return float(np.arccos(np.clip(np.median(cosine), -1.0, 1.0)))
    rays = _subset(points, _MAX_RAYS, rng) - sensor
    rays /= np.maximum(np.linalg.norm(rays, axis=1, keepdims=True), 1e-12)
    return median_spacing(rays, _SAMPLES) * np.sqrt(len(rays) / len(points))


def _subset(points: np.ndarray, most: int, rng: np.random.Generator | None = None) -> np.ndarray:
    """``points``, or a seeded random ``most`` of them."""
    if len(points) <= most:
        return points
    rng = rng if rng is not None else np.random.default_rng(0)
    return points[np.sort(rng.choice(len(points), most, replace=False))]


def sampling_levels(points: np.ndarray, normals: np.ndarray, sensor: np.ndarray, angle: float,
                    eps_m: float) -> np.ndarray:
    """The smallest level L per point with ``eps_m * 2**L`` at least ``_SAMPLING_SPACINGS`` times the spacing of the
    rows of rays ``angle`` apart on its surface there: ``r angle / cos(incidence)`` (up to :data:`MAX_LEVEL`)."""
    if not angle > 0:
        return np.zeros(len(points), dtype=np.int64)
    rays = minus(points, sensor)
    ranges = np.maximum(row_norms(rays), 1e-12)
    incidence = np.abs(np.einsum("ij,ij->i", np.nan_to_num(normals), rays)) / ranges
    spacing = ranges * angle / np.maximum(incidence, _GRAZING_COS)
    needed = np.log2(np.maximum(_SAMPLING_SPACINGS * spacing / eps_m, 1.0))
    return np.clip(np.ceil(needed - 1e-9), 0, MAX_LEVEL).astype(np.int64)
