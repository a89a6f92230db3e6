"""A sphere that is a capped cylinder: the side of a mug and the disc of its top, told apart by distance.

Algorithm 1 keeps the shape with the most inliers. A mug (an upright cylinder of 3.5-5 cm radius)
seen through 10 mm of noise is a sphere by that count: a sphere of about its radius holds its side
and the disc of its top (a quarter of its points) within the inlier distance, where the true cylinder
holds the side alone; and the normals, estimated over about the mug's radius, point almost anywhere,
so the normal test cannot tell the two apart either. In the ray-cast rooms at 10 mm a cylinder that
was exactly the truth would still have lost 13 of the 14 rounds a sphere took from the mug at
1280x800.

By distance alone the points do show a cylinder with a flat top. The pair is one model here: a
cylinder whose axis is the normal of a plane through some of the points (the cap), each point
explained by the nearer of the cylinder's side (on one side of the cap) and the disc of the cap
inside the circle. :func:`capped_cylinder` searches such pairs:

* a plane is fitted to the neighbourhood of each of up to ``hypotheses`` points (the cap's
  normal, and so the axis, comes from a patch, not from three noisy points);
* the points off that plane, seen along its normal, give the circle (an algebraic least-squares
  circle, Kasa 1976, which needs no start);
* the plane is refitted to the points its disc explains, and the circle again, ``_REFITS`` times;
* the pair with the least truncated squared distance (MSAC, Torr and Zisserman 2000) is kept.

A ball is no such pair: no plane takes a cap of it, and its points seen along any axis fill a disc,
not a circle; on the rooms' balls the best pair costs 3-8 times the sphere.

A pair is kept only when its cap is a disc: at least an eighth of the cap's points lie within half
the radius of the axis (a disc filled evenly has a quarter there). Where a sphere took pieces of a
pole in 5 mm of noise, the pairs the search found had a cap of none there: a rim or a strip of the
side, not a disc; the caps of the rooms' mugs had 0.23-0.35 of their points there.

In 10 mm of noise a strip of a mug's side is flat within the inlier distance (a 60-degree strip of a
4 cm mug bends by 5 mm), and a strip taken for the cap gives an axis that points at the sensor,
with the rest of the mug around it: by distance a pair too, which no sensor could have seen so.
With the sensor given, a pair is kept only when the sensor sees its side: the median angle between
the side's outward normal and the ray to the sensor is under ``_SEEN_DEG``. On the rooms' mugs (a
side seen square-on from the height of a table: about 50 degrees) the pairs the search chose had
cosines of 0.54-0.63, those with an axis at the sensor 0.23-0.37.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from wba_rules._columns import take_rows

__all__ = ["CappedCylinder", "capped_cylinder", "truncated_cost"]

# Points of the patch a cap's first plane is fitted to: enough to tilt it less than the noise does
# over three points, few enough to stay on a mug's top.
_CAP_NEIGHBOURS = 15
_HYPOTHESES = 100
_REFITS = 2
# Points scored: the pair's cost grows with them as the sphere's does, and a sample decides it as well.
_MAX_POINTS = 500
_RIDGE = 1e-12
_SEEN_DEG = 63.0
# A disc filled evenly has a quarter of its points within half its radius; the cap must have half that share.
_INNER = 0.5
_INNER_SHARE = 0.125


@dataclass(frozen=True, eq=False)
class CappedCylinder:
    """A cylinder of ``radius_m`` about ``axis`` (unit, the cap's normal) through ``point`` (on the cap's
    plane), the disc of that plane inside the circle its cap; ``cost`` is its truncated squared distance
    over the points given, ``side`` and ``cap`` mark the points each explains (within their tolerance)."""

    point: np.ndarray
    axis: np.ndarray
    radius_m: float
    cost: float
    side: np.ndarray
    cap: np.ndarray


def truncated_cost(distance: np.ndarray, tolerance: np.ndarray) -> float:
    """MSAC's cost: the squared distances, each at most its tolerance squared."""
    return float(np.sum(np.minimum(distance, tolerance) ** 2))


def _in_plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane of each (K, 3) unit normal."""
    helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u, np.cross(normal, u)


def _circles(x: np.ndarray, y: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The least-squares circle (x^2 + y^2 = 2 a x + 2 b y + c) of the weighted points of each row: centre, radius."""
    r2 = x**2 + y**2
    wx, wy = weight * x, weight * y
    sxx, sxy, syy = (wx * x).sum(1), (wx * y).sum(1), (wy * y).sum(1)
    sx, sy, s1 = wx.sum(1), wy.sum(1), weight.sum(1)
    normal_matrix = np.stack([np.stack([sxx, sxy, sx], -1), np.stack([sxy, syy, sy], -1),
                              np.stack([sx, sy, s1], -1)], -2) + _RIDGE * np.eye(3)
    rhs = np.stack([(wx * r2).sum(1), (wy * r2).sum(1), (weight * r2).sum(1)], -1)
    a, b, c = np.linalg.solve(normal_matrix, rhs[..., None])[..., 0].T / np.array([[2.0], [2.0], [1.0]])
    return a, b, np.sqrt(np.maximum(c + a**2 + b**2, 0.0))


def _explained(points: np.ndarray, tolerance: np.ndarray, origin: np.ndarray, normal: np.ndarray,
               sensor: np.ndarray | None = None):
    """For K caps (origin on the plane, unit normal): the circle of the points off each cap, each point's
    distance from the side (inf beyond the cap) and from the disc (inf outside the circle), as (K, N) arrays,
    (with ``sensor``) the cosine between the side's outward normal at each point and its ray to the sensor,
    and each point's distance from the axis."""
    height = normal @ points.T - np.einsum("ki,ki->k", normal, origin)[:, None]
    off_cap = np.abs(height) > tolerance[None]
    # the side lies below its cap: on the side of the plane most points off it are
    below = np.where((off_cap & (height < 0)).sum(1) > (off_cap & (height > 0)).sum(1), -1.0, 1.0)
    u, v = _in_plane_basis(normal)
    x = u @ points.T - np.einsum("ki,ki->k", u, origin)[:, None]
    y = v @ points.T - np.einsum("ki,ki->k", v, origin)[:, None]
    cx, cy, radius = _circles(x, y, off_cap.astype(np.float64))
    across = np.hypot(x - cx[:, None], y - cy[:, None])
    side = np.where(below[:, None] * height >= -tolerance[None], np.abs(across - radius[:, None]), np.inf)
    disc = np.where(across <= radius[:, None] + tolerance[None], np.abs(height), np.inf)
    centre = origin + cx[:, None] * u + cy[:, None] * v
    if sensor is None:
        return centre, radius, side, disc, None, across
    ray = sensor - points
    ray /= np.maximum(np.linalg.norm(ray, axis=1, keepdims=True), 1e-12)
    outward = (x - cx[:, None]) * (u @ ray.T) + (y - cy[:, None]) * (v @ ray.T)
    return centre, radius, side, disc, outward / np.maximum(across, 1e-12), across


def capped_cylinder(points: np.ndarray, tolerance: np.ndarray, rng: np.random.Generator, *,
                    sensor: np.ndarray | None = None, hypotheses: int = _HYPOTHESES) -> CappedCylinder | None:
    """The capped cylinder that leaves ``points`` (N, 3) closest by MSAC, each within its ``tolerance`` (N,), and
    whose side ``sensor`` (3,) sees, when it is given; None for fewer than ``_CAP_NEIGHBOURS`` points or when the
    sensor sees the side of none. Over more than ``_MAX_POINTS`` points, a random sample of them is scored
    (``cost``, ``side`` and ``cap`` are then over all the points, for the pair the sample chose)."""
    points, tolerance = np.asarray(points, dtype=np.float64), np.asarray(tolerance, dtype=np.float64)
    if len(points) < _CAP_NEIGHBOURS:
        return None
    scored = rng.choice(len(points), _MAX_POINTS, replace=False) if len(points) > _MAX_POINTS else \
        np.arange(len(points))
    # centred, so that the disc's second moments lose nothing to the points' distance from the origin
    sample = take_rows(points, scored)
    shift = sample.mean(axis=0)
    sample, reach = sample - shift, tolerance[scored]
    seeds = rng.choice(len(sample), min(hypotheses, len(sample)), replace=False)
    _, patch = cKDTree(sample).query(sample[seeds], k=_CAP_NEIGHBOURS)
    origin = sample[patch].mean(axis=1)
    centred = sample[patch] - origin[:, None]
    normal = np.linalg.eigh(np.matmul(centred.transpose(0, 2, 1), centred))[1][:, :, 0]
    for _ in range(_REFITS):
        _, _, side, disc, _, _ = _explained(sample, reach, origin, normal)
        on_disc = ((disc < side) & (disc <= reach[None])).astype(np.float64)
        count = on_disc.sum(axis=1)
        mean = on_disc @ sample / np.maximum(count, 1.0)[:, None]
        # the disc's covariance from its moments
        second = (on_disc @ (sample[:, :, None] * sample[:, None, :]).reshape(-1, 9)).reshape(-1, 3, 3)
        covariance = second / np.maximum(count, 1.0)[:, None, None] - mean[:, :, None] * mean[:, None, :]
        refitted = np.linalg.eigh(covariance)[1][:, :, 0]
        refitted *= np.sign(np.einsum("ki,ki->k", refitted, normal))[:, None]
        enough = count >= 3  # three points span a plane; fewer leave the patch's
        origin, normal = np.where(enough[:, None], mean, origin), np.where(enough[:, None], refitted, normal)
    seen_from = None if sensor is None else np.asarray(sensor, dtype=np.float64) - shift
    centre, radius, side, disc, facing, across = _explained(sample, reach, origin, normal, seen_from)
    cost = np.sum(np.minimum(np.minimum(side, disc), reach[None]) ** 2, axis=1)
    # the cap is a disc: its points reach in toward the axis
    on_cap = (disc <= side) & (disc <= reach[None])
    inner = (on_cap & (across <= _INNER * radius[:, None])).sum(1)
    cost = np.where(on_cap.any(1) & (inner >= _INNER_SHARE * on_cap.sum(1)), cost, np.inf)
    if facing is not None:
        # the median angle is under _SEEN_DEG when at least half of the side's points are seen within it
        on_side = (side < disc) & (side <= reach[None])
        seen = (on_side & (facing >= np.cos(np.deg2rad(_SEEN_DEG)))).sum(1) >= np.maximum(on_side.sum(1), 1) / 2
        cost = np.where(seen, cost, np.inf)
    best = int(np.argmin(cost))
    if not np.isfinite(cost[best]) or not np.isfinite(radius[best]) or radius[best] <= 0:
        return None
    centre, axis, radius = centre[best] + shift, normal[best], float(radius[best])
    _, _, side, disc, _, _ = _explained(points, tolerance, centre[None], axis[None])
    side, disc = side[0], disc[0]
    return CappedCylinder(centre, axis, radius, truncated_cost(np.minimum(side, disc), tolerance),
                          (side < disc) & (side <= tolerance), (disc <= side) & (disc <= tolerance))
