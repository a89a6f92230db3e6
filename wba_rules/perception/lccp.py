"""Locally Convex Connected Patches (LCCP, Stein et al., CVPR 2014): part segmentation by convexity.

Supervoxels (:mod:`wba_rules.perception.supervoxels`) are joined across every edge of their
adjacency graph that is convex; the segments are the connected components of the convex edges.
Objects meet what they stand on, and each other, along concave seams, so a box on a floor, two
boxes side by side, or a mug on a table come apart, while a box's own faces (convex edges) stay
one segment. The edge tests follow Stein et al. and PCL's ``LCCPSegmentation``
(``pcl/segmentation/impl/lccp_segmentation.hpp``), for supervoxels i, j with centroids x_i,
x_j, unit normals n_i, n_j, d = x_i - x_j and beta the angle between the normals:

* convexity: convex if ``(n_i - n_j) . d >= 0``; a concave edge still joins when
  ``beta < concavity_tolerance_deg``, since noisy normals of one flat surface look slightly
  concave half of the time;
* sanity criterion: with s = n_i x n_j, theta = min(angle(d, s), angle(-d, s)); the edge
  is cut if ``theta < 60 / (1 + exp(-0.25 * (beta - 25)))`` degrees. This is the sigmoid of the
  paper with theta_max = 60 deg, beta_off = 25 deg, a = 0.25, as PCL has it: when d runs nearly
  along the line where the two patches' planes meet, the patches do not meet along that line
  and their connection is neither convex nor concave;
* smoothness (PCL's step check): cut if ``min(|d . n_i|, |d . n_j|) > |s| * seed_m +
  smoothness_threshold * voxel_m``: parallel patches at different heights are a step, not a
  surface;
* k-convexity (PCL's k_factor): with ``k_factor > 0`` a convex edge joins only when
  at least ``k_factor`` supervoxels adjacent to both ends are joined to each by a convex edge.

Segments of at most ``min_segment_size`` supervoxels then go to their largest adjacent segment
(PCL's ``mergeSmallSegments``), repeatedly, until none is left that has a neighbour as large.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from wba_rules.errors import CloudError, ParameterError
from wba_rules.params import Flag, Interval, check_params, param
from wba_rules.perception.supervoxels import Supervoxels, supervoxels

__all__ = ["LCCPParams", "LCCPResult", "lccp", "lccp_segments", "edge_convexity", "k_convex",
           "merge_small_segments", "median_spacing", "adjusted_rand_index"]

# Lengths as in ExtractionParams: 0.1 mm (finer than any depth sensor resolves) to 10 m.
_LENGTH_M = Interval(float, 1e-4, 10.0)
_WEIGHT = Interval(float, 0.0, 1e6)
# Seeds must be this many voxels apart at least: below it a supervoxel cannot grow past its seed
# (PCL grows for int(1.8 * seed / voxel) - 1 rounds).
_MIN_SEED_VOXELS = 2.0
# Stein et al.'s sigmoid for the sanity criterion (PCL's constants), in degrees.
_SANITY_MAX_DEG, _SANITY_SLOPE, _SANITY_OFFSET_DEG = 60.0, 0.25, 25.0
# PCL's example defaults (7.5 mm voxels, 3 cm seeds) suit a Kinect at about 1 m, where its points
# are 1.5-2 mm apart: a voxel edge of about four point spacings.
_VOXELS_PER_SPACING = 4.0


@dataclass(frozen=True)
class LCCPParams:
    """Every tunable of :func:`lccp`, with PCL's example defaults (``example_lccp_segmentation.cpp``).

    The defaults suit a Kinect-class frame of a table top seen from about 1 m; for other point
    spacings use :meth:`scaled_to_spacing`.
    """

    voxel_m: float = param(0.0075, _LENGTH_M, "edge of the voxel grid supervoxels are built on; PCL's "
                           "default, about four Kinect point spacings at 1 m so that a surface's voxels touch", "m")
    seed_m: float = param(0.03, _LENGTH_M, "spacing of the supervoxel seed grid, about the size of one "
                          "supervoxel; PCL's default, small enough that a mug gets several", "m")
    spatial_importance: float = param(1.0, _WEIGHT, "weight of the distance to a supervoxel's centroid "
                                      "(in seed_m) when it grows; PCL's example value", "")
    normal_importance: float = param(4.0, _WEIGHT, "weight of 1 - |cos| of the angle between a voxel's and a "
                                     "supervoxel's normals when it grows; PCL's example value, so that "
                                     "supervoxels stop at creases", "")
    color_importance: float = param(0.0, _WEIGHT, "weight of the RGB distance (0-1 per channel) when a "
                                    "supervoxel grows; 0 as in PCL's example: the segmentation is geometric", "")
    concavity_tolerance_deg: float = param(10.0, Interval(float, 0.0, 180.0), "a concave edge still joins when "
                                           "the supervoxels' normals differ by less than this: the noise of "
                                           "normals on one flat surface (Stein et al. and PCL use 10)", "deg")
    sanity_criterion: bool = param(True, Flag(), "cut edges whose convexity is undefined: patches side by side "
                                   "along the line their planes meet in (Stein et al.'s sanity criterion); on, "
                                   "since such an edge is no evidence that the patches are one surface")
    smoothness_check: bool = param(True, Flag(), "cut steps between parallel patches (PCL's smoothness check, "
                                   "on in its example)")
    smoothness_threshold: float = param(0.1, Interval(float, 0.0, 1e3), "slack of the smoothness check, in "
                                        "voxel_m: patches whose planes are further apart than |n_i x n_j| seed_m "
                                        "+ this * voxel_m are a step; PCL's example value", "")
    k_factor: int = param(0, Interval(int, 0, 100), "k of k-convexity: a convex edge joins only when at least "
                          "k supervoxels next to both ends are convexly joined to each; 0 (off) as in PCL's "
                          "example, whose -ec option sets 1 to cut single-supervoxel bridges", "")
    min_segment_size: int = param(3, Interval(int, 0, 1_000_000), "a segment of this many supervoxels or "
                                  "fewer joins its largest adjacent segment (PCL's mergeSmallSegments, same "
                                  "count); 3 absorbs the slivers noise leaves along seams, 0 keeps all",
                                  "supervoxels")

    def __post_init__(self) -> None:
        check_params(self)
        if self.seed_m < _MIN_SEED_VOXELS * self.voxel_m:
            raise ParameterError(f"The 'seed_m' parameter ({self.seed_m!r}) must be at least {_MIN_SEED_VOXELS:g} "
                                 f"times 'voxel_m' ({self.voxel_m!r}).", source="LCCPParams")

    def scaled_to_spacing(self, spacing_m: float, voxels_per_spacing: float = _VOXELS_PER_SPACING) -> LCCPParams:
        """These parameters with ``voxel_m = voxels_per_spacing * spacing_m`` and ``seed_m`` scaled alike.

        The seed-to-voxel ratio, and so the supervoxels' size in voxels, is kept. ``spacing_m``
        is the typical distance between neighbouring points (:func:`median_spacing`).
        """
        if not (np.isfinite(spacing_m) and spacing_m > 0):
            raise ParameterError(f"must be a finite float > 0, got {spacing_m!r}", source="spacing_m")
        voxel = float(voxels_per_spacing * spacing_m)
        return replace(self, voxel_m=voxel, seed_m=voxel * self.seed_m / self.voxel_m)


@dataclass(frozen=True, eq=False)
class LCCPResult:
    """The result of :func:`lccp`.

    Attributes
    ----------
    labels : (N,) int64 array
        Segment of each input point, 0.. in order of decreasing size in points (ties: the segment
        with the earlier first point first); -1 for points with no supervoxel (no normal, or out of
        reach of every seed).
    supervoxels : Supervoxels
        The supervoxels, their normals and adjacency (``supervoxels.edges``).
    segment_of_supervoxel : (S,) int64 array
        The segment (as in ``labels``) of each supervoxel.
    convex : (E,) bool array
        Per edge of ``supervoxels.edges``: convex (or within the concavity tolerance) and passing
        the sanity criterion and the smoothness check, as enabled (PCL's ``is_convex``).
    joined : (E,) bool array
        The edges the segments grew over: ``convex`` and k-convex (PCL's ``is_valid``).
    normal_angle_deg : (E,) float64 array
        Angle between the normals of each edge's supervoxels.
    params : LCCPParams
    timings_s : dict
        Wall time of each stage, in seconds.
    """

    labels: np.ndarray
    supervoxels: Supervoxels
    segment_of_supervoxel: np.ndarray
    convex: np.ndarray
    joined: np.ndarray
    normal_angle_deg: np.ndarray
    params: LCCPParams
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def segments(self) -> int:
        return int(self.labels.max(initial=-1)) + 1


def edge_convexity(centroids: np.ndarray, normals: np.ndarray, edges: np.ndarray,
                   params: LCCPParams) -> tuple[np.ndarray, np.ndarray]:
    """Which edges are convex connections (module docstring), and the angle between their normals in degrees.

    Returns ``convex`` (E,) bool and ``normal_angle_deg`` (E,) float64. Every test is symmetric in
    the two ends of an edge.
    """
    n_i, n_j = normals[edges[:, 0]], normals[edges[:, 1]]
    d = centroids[edges[:, 0]] - centroids[edges[:, 1]]
    cos_beta = np.clip(np.einsum("ij,ij->i", n_i, n_j), -1.0, 1.0)
    beta = np.degrees(np.arccos(cos_beta))
    convex = (np.einsum("ij,ij->i", n_i - n_j, d) >= 0) | (beta < params.concavity_tolerance_deg)
    cross = np.cross(n_i, n_j)
    cross_norm = np.linalg.norm(cross, axis=1)
    if params.sanity_criterion:
        scale = cross_norm * np.linalg.norm(d, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_theta = np.abs(np.einsum("ij,ij->i", cross, d)) / scale
        # Parallel normals have no intersection line; PCL's angle to a zero vector is 90 degrees.
        theta = np.degrees(np.arccos(np.clip(np.where(scale > 0, cos_theta, 0.0), 0.0, 1.0)))
        threshold = _SANITY_MAX_DEG / (1.0 + np.exp(-_SANITY_SLOPE * (beta - _SANITY_OFFSET_DEG)))
        convex &= theta >= threshold
    if params.smoothness_check:
        step = np.minimum(np.abs(np.einsum("ij,ij->i", d, n_i)), np.abs(np.einsum("ij,ij->i", d, n_j)))
        convex &= step <= cross_norm * params.seed_m + params.smoothness_threshold * params.voxel_m
    return convex, beta


def k_convex(edges: np.ndarray, convex: np.ndarray, count: int, k: int) -> np.ndarray:
    """``convex`` edges with at least ``k`` common neighbours joined to both ends by convex edges."""
    if k == 0 or not convex.any():
        return convex.copy()
    chosen = edges[convex]
    both = np.concatenate([chosen, chosen[:, ::-1]])
    graph = coo_matrix((np.ones(len(both)), (both[:, 0], both[:, 1])), shape=(count, count)).tocsr()
    common = np.asarray((graph @ graph)[chosen[:, 0], chosen[:, 1]]).ravel()
    joined = np.zeros_like(convex)
    joined[np.flatnonzero(convex)] = common >= k
    return joined


def merge_small_segments(segment: np.ndarray, edges: np.ndarray, min_size: int) -> np.ndarray:
    """Segments of at most ``min_size`` supervoxels joined to their largest neighbour, until none can move.

    A small segment moves only to a neighbour at least as large (PCL's rule); among equally large
    neighbours the lowest label wins. Each pass merges all small segments at once, chains included.
    """
    if min_size == 0 or len(edges) == 0:
        return segment
    while True:
        count = int(segment.max()) + 1
        sizes = np.bincount(segment, minlength=count)
        a, b = segment[edges[:, 0]], segment[edges[:, 1]]
        apart = a != b
        pairs = np.unique(np.concatenate([np.column_stack([a[apart], b[apart]]),
                                          np.column_stack([b[apart], a[apart]])]), axis=0)
        if len(pairs) == 0:
            return segment
        small, other = pairs[:, 0], pairs[:, 1]
        keep = (sizes[small] <= min_size) & (sizes[other] >= sizes[small])
        small, other = small[keep], other[keep]
        if len(small) == 0:
            return segment
        # Largest neighbour of each small segment (ties: lowest label): sort by (segment, -size, label).
        order = np.lexsort((other, -sizes[other], small))
        small, other = small[order], other[order]
        first = np.flatnonzero(np.r_[True, small[1:] != small[:-1]])
        moves = np.column_stack([small[first], other[first]])
        graph = coo_matrix((np.ones(len(moves)), (moves[:, 0], moves[:, 1])), shape=(count, count))
        _, merged = connected_components(graph, directed=False)
        segment = merged[segment]


def _ranked(labels: np.ndarray) -> np.ndarray:
    """Labels in ``[-1, L)`` renumbered 0.. by decreasing count, ties by first occurrence; -1 kept."""
    valid = np.flatnonzero(labels >= 0)
    if len(valid) == 0:
        return labels.astype(np.int64)
    present = labels.take(valid)
    sizes = np.bincount(present)
    first = np.full(len(sizes), len(labels))
    np.minimum.at(first, present, valid)
    order = np.lexsort((first, -sizes))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    out = np.full(len(labels), -1, dtype=np.int64)
    out[valid] = rank.take(present)
    return out


def _check_input(points: np.ndarray, normals: np.ndarray | None, colors: np.ndarray | None,
                 sensor: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None,
                                                     np.ndarray | None]:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise CloudError(f"expected points of shape (N, 3), got {points.shape}", source="lccp")
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        bad = int((~finite).sum())
        raise CloudError(f"{bad} of {len(points)} points have NaN or infinite coordinates; drop them first "
                         "(load_cloud does)", source="lccp")
    for name, array in (("normals", normals), ("colors", colors)):
        if array is not None and np.shape(array) != points.shape:
            raise CloudError(f"expected {name} of shape {points.shape} like the points, got {np.shape(array)}",
                             source="lccp")
    if sensor is not None:
        sensor = np.asarray(sensor, dtype=np.float64)
        if sensor.shape != (3,) or not np.isfinite(sensor).all():
            raise ParameterError(f"expected three finite coordinates, got {sensor!r}", source="sensor")
    return points, None if normals is None else np.asarray(normals, dtype=np.float64), colors, sensor


def lccp(points: np.ndarray, normals: np.ndarray | None = None, params: LCCPParams | None = None, *,
         sensor: np.ndarray | None = None, colors: np.ndarray | None = None) -> LCCPResult:
    """LCCP segmentation of a point cloud into locally convex parts.

    Parameters
    ----------
    points : (N, 3) float array
        Finite coordinates in metres, in any frame.
    normals : (N, 3) float array, optional
        Per-point unit normals, pointing out of the surfaces toward the viewer (the convexity test
        depends on it); NaN rows are ignored. By default normals are fitted per voxel (VCCS's way,
        from the voxel's two rings of neighbours) and turned toward ``sensor``.
    params : LCCPParams, optional
        Defaults suit a Kinect-class frame at about 1 m (PCL's example defaults).
    sensor : (3,) array, optional
        The viewpoint in the points' frame; default the origin, where a camera-frame cloud was seen
        from. Only estimated normals use it.
    colors : (N, 3) float array in [0, 1], optional
        Point colours, for ``params.color_importance > 0``.

    Returns
    -------
    LCCPResult
        The same input always gives the same labels.

    Raises
    ------
    CloudError
        Points not of shape (N, 3), or with NaN or infinite coordinates; normals or colours of
        another shape.
    ParameterError
        A sensor that is not three finite numbers.
    """
    params = params or LCCPParams()
    points, normals, colors, sensor = _check_input(points, normals, colors, sensor)
    clock = [time.perf_counter()]
    if len(points) == 0:
        empty = supervoxels(points, voxel_m=params.voxel_m, seed_m=params.seed_m)
        return LCCPResult(np.zeros(0, dtype=np.int64), empty, np.zeros(0, dtype=np.int64), np.zeros(0, bool),
                          np.zeros(0, bool), np.zeros(0), params, {})
    svx = supervoxels(points, normals, voxel_m=params.voxel_m, seed_m=params.seed_m,
                      spatial_importance=params.spatial_importance, normal_importance=params.normal_importance,
                      color_importance=params.color_importance, colors=colors, sensor=sensor)
    clock.append(time.perf_counter())
    convex, beta = edge_convexity(svx.centroids, svx.normals, svx.edges, params)
    joined = k_convex(svx.edges, convex, len(svx), params.k_factor)
    chosen = svx.edges[joined]
    graph = coo_matrix((np.ones(len(chosen)), (chosen[:, 0], chosen[:, 1])), shape=(len(svx), len(svx)))
    _, segment = connected_components(graph, directed=False)
    segment = merge_small_segments(segment.astype(np.int64), svx.edges, params.min_segment_size)
    clock.append(time.perf_counter())
    sv_of_point = svx.point_labels
    raw = np.full(len(points), -1, dtype=np.int64)
    has = sv_of_point >= 0
    raw[has] = segment[sv_of_point[has]]
    labels = _ranked(raw)
    # The rank of each supervoxel's segment, read off any one of its points.
    segment_rank = np.full(max(int(segment.max(initial=-1)) + 1, 0), -1, dtype=np.int64)
    segment_rank[raw[has]] = labels[has]
    clock.append(time.perf_counter())
    timings = {"supervoxels": clock[1] - clock[0], "segments": clock[2] - clock[1], "labels": clock[3] - clock[2]}
    return LCCPResult(labels, svx, segment_rank[segment], convex, joined, beta, params, timings)


def lccp_segments(points: np.ndarray, normals: np.ndarray | None = None, params: LCCPParams | None = None, *,
                  sensor: np.ndarray | None = None, colors: np.ndarray | None = None) -> np.ndarray:
    """The segment of each point, ``(N,)`` int64: 0.. by decreasing size, -1 for dropped points.

    :func:`lccp`'s ``labels``; see there for the parameters.
    """
    return lccp(points, normals, params, sensor=sensor, colors=colors).labels


def median_spacing(points: np.ndarray, samples: int = 2000, neighbour: int = 1) -> float:
    """Median distance from a point to its nearest neighbour (its ``neighbour``-th nearest), over up to ``samples``
    evenly strided points, in metres.

    For :meth:`LCCPParams.scaled_to_spacing` and :mod:`wba_rules.perception.linking`. The stride makes it
    reproducible without a random generator; on an organized cloud it samples rows across the whole image.
    """
    points = np.asarray(points, dtype=np.float64)
    if len(points) <= neighbour:
        raise CloudError(f"needs more than {neighbour} points to measure their spacing, got {len(points)}",
                         source="points")
    queries = points[::max(1, len(points) // samples)]
    distance, _ = cKDTree(points, balanced_tree=False).query(queries, k=neighbour + 1)
    return float(np.median(distance[:, neighbour]))


def adjusted_rand_index(a: np.ndarray, b: np.ndarray) -> float:
    """Adjusted Rand index (Hubert and Arabie 1985) of two labelings of the same items, from their contingency table.

    1 for identical partitions (whatever the label names), about 0 for independent ones. Any
    integers are labels; select the items to compare before calling (e.g. those both label >= 0).
    """
    a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
    if a.shape != b.shape:
        raise ParameterError(f"labelings of {a.shape[0]} and {b.shape[0]} items", source="adjusted_rand_index")
    n = len(a)
    if n < 2:
        return 1.0
    _, ia = np.unique(a, return_inverse=True)
    _, ib = np.unique(b, return_inverse=True)
    _, cells = np.unique(ia.astype(np.int64) * (int(ib.max()) + 1) + ib, return_counts=True)

    def pairs(counts: np.ndarray) -> float:
        counts = counts.astype(np.float64)
        return float(np.sum(counts * (counts - 1) / 2))

    index = pairs(cells)
    row, col = pairs(np.bincount(ia)), pairs(np.bincount(ib))
    expected = row * col / (n * (n - 1) / 2)
    maximum = (row + col) / 2
    if maximum == expected:  # both partitions trivial (all one cluster, or all singletons)
        return 1.0
    return (index - expected) / (maximum - expected)
