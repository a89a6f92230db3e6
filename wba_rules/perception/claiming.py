"""The points no primitive took, given to the primitive whose surface they lie on and touch.

RANSAC's inliers must pass the normal test, and a normal is estimated over a neighbourhood
that the noise makes wide (:func:`~wba_rules.perception.noise.tolerances`): on a thin
cylinder it reaches across the curvature, and a sixth of a 2.5 cm rod's normals are more than
25 degrees off at 3 mm of noise. Those points lie on the rod within the noise, touch its
inliers and belong to nothing else, yet stayed out of it: its inlier set, area and extent
fell short of the rod (IoU 0.89 against the truth on the 10^5-point synthetic scene, where
CGAL's, with normals over fewer neighbours, reached 0.92-0.94).

Once the primitives are final, a free working point joins one when

* it lies within the inlier distance of its surface,
* its normal is within twice the normal threshold of the surface's (a point of a face meeting
  the surface at an edge is farther off; a point without a normal joins nothing),
* and it is within the clustering's link distance of a point of that primitive, either one
  of its inliers or a point claimed before it: the claim grows outward hop by hop, as the
  euclidean clustering joins inliers, up to ``_MAX_HOPS`` links from the inliers.

A point next to two primitives goes to the surface it is nearer. The models are not
refitted: they come from the inliers whose normals agree, which fit a cylinder's radius
better than the noisier points at its silhouette.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.spatial import cKDTree

from wba_rules._columns import take_rows
from wba_rules.perception.cells import link_m
from wba_rules.perception.merging import Piece
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import inlier_distance, residuals_of

__all__ = ["claim_free_points", "claim_cosine"]

# A free point's normal may be this many times the normal threshold off the surface's.
_NORMAL_FACTOR = 2.0
# Neighbours looked at around each free point.
_NEIGHBOURS = 8
# The claim stops this many links from a primitive's inliers (40 cm at the 2 cm link).
_MAX_HOPS = 20


def claim_cosine(params: ExtractionParams) -> float:
    """The least |cos| a point's normal may make with a surface that takes it without the normal test:
    ``_NORMAL_FACTOR`` times the normal threshold off it (at most 90 degrees)."""
    return float(np.cos(np.deg2rad(min(90.0, _NORMAL_FACTOR * params.normal_threshold_deg))))


def _measure(touching: np.ndarray, rows: np.ndarray, distance: np.ndarray, pieces: list[Piece], points: np.ndarray,
             normals: np.ndarray, near_enough: np.ndarray, cosine: float) -> None:
    """Fill ``distance`` (pieces, free points; NaN where not measured yet) for the pairs of a piece and a free
    point that ``touching`` holds: for the free points ``rows``, the piece owning each of their neighbours (-1
    for none)."""
    row, slot = np.nonzero(touching >= 0)
    pairs = np.unique(touching[row, slot] * len(points) + rows[row])  # sorted by piece, then point
    piece_of, point_of = np.divmod(pairs, len(points))
    fresh = np.isnan(distance[piece_of, point_of])
    piece_of, point_of = piece_of[fresh], point_of[fresh]
    bounds = np.flatnonzero(np.diff(piece_of, prepend=-1, append=len(pieces) + 1))
    for start, stop in zip(bounds[:-1], bounds[1:]):
        at = point_of[start:stop]
        d, c = residuals_of(pieces[int(piece_of[start])].model, take_rows(points, at), take_rows(normals, at))
        with np.errstate(invalid="ignore"):
            distance[piece_of[start], at] = np.where((d[0] <= near_enough[at]) & (c[0] >= cosine), d[0], np.inf)


def claim_free_points(pieces: list[Piece], points: np.ndarray, normals: np.ndarray, params: ExtractionParams,
                      tolerance: np.ndarray | None = None, level: np.ndarray | None = None) -> list[Piece]:
    """``pieces`` with the free working points that lie on and touch their surfaces added (see the module).

    ``tolerance`` is each working point's inlier distance (the fixed threshold if None) and
    ``level`` its cell's size (:func:`~wba_rules.perception.cells.link_m`). The pieces keep
    their order and models.
    """
    owner = np.full(len(points), -1, dtype=np.int64)
    for k, piece in enumerate(pieces):
        owner[piece.members] = k
    free = np.flatnonzero(owner < 0)
    if not len(free) or not pieces:
        return pieces
    reach = np.broadcast_to(link_m(params.cluster_eps_m, None if level is None else take_rows(level, free)), free.shape)
    gap, neighbour = cKDTree(points, balanced_tree=False).query(
        take_rows(points, free), k=_NEIGHBOURS + 1, distance_upper_bound=float(reach.max()), workers=-1)
    linked = np.isfinite(gap) & (gap <= reach[:, None])
    neighbour = np.where(linked, neighbour, 0)
    # each surface's distance to each free point, inf where it may not take the point; measured for the
    # pairs the claim reaches, as it reaches them (NaN until then)
    distance = np.full((len(pieces), len(free)), np.nan, dtype=np.float32)
    near_enough = np.broadcast_to(inlier_distance(params, None if tolerance is None else take_rows(tolerance, free)),
                                  free.shape)
    cosine = claim_cosine(params)
    waiting = np.ones(len(free), dtype=bool)
    just_taken = np.zeros(len(points), dtype=bool)
    free_points, free_normals = take_rows(points, free), take_rows(normals, free)
    active = np.arange(len(free))  # the free points whose neighbours' owners changed: the others' claims cannot
    for _ in range(_MAX_HOPS):
        touching = np.where(linked[active], owner[neighbour[active]], -1)  # the owner of each neighbour
        _measure(touching, active, distance, pieces, free_points, free_normals, near_enough, cosine)
        # the nearest surface among the primitives each point touches
        offered = np.where(touching >= 0, distance[np.maximum(touching, 0), active[:, None]], np.inf)
        slot = np.argmin(offered, axis=1)
        took = np.isfinite(offered[np.arange(len(active)), slot])
        if not took.any():
            break
        taken = active[took]
        owner[free[taken]] = touching[took, slot[took]]
        waiting[taken] = False
        just_taken[:] = False
        just_taken[free[taken]] = True
        active = np.flatnonzero(waiting & (linked & just_taken[neighbour]).any(axis=1))
        if not len(active):
            break
    claimed = free[~waiting]
    by_owner = owner[claimed]
    return [replace(piece, members=np.sort(np.concatenate([piece.members, claimed[by_owner == k]])))
            for k, piece in enumerate(pieces)]
