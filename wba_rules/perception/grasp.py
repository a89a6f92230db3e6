"""Grasp-point hypotheses of a primitive: the seed paper's Eq. 5.

    G = convexHull({project(x, ∂ψ) : x ∈ Pψ})

Each inlier x of a primitive ψ is projected onto the primitive's boundary ∂ψ, and the convex
hull of the projections is taken; its sparse vertices are the grasp points. What the
boundary is depends on the shape:

plane
    The edge of its inlier region. The inliers are projected orthogonally into the plane's
    2-D coordinates, and the vertices of their 2-D convex hull, lifted back onto the plane,
    are the grasp points. The approach lies in the plane: from outside the edge toward the
    region, minus the outward normal of the edge at the vertex (the mean of the outward
    normals of its two edges, on the hull as thinned below). It is tilted by nothing: not
    toward the plane's normal,
    although a hand taking a table's edge would come a little from above; where from is the
    robot's to choose.
cylinder
    Its two rims, the circles at ``±length / 2`` along the axis from ``point``, and its two
    silhouette lines, the surface lines where the line of sight from the viewer is tangent
    to it. Each inlier goes to the nearest point of the nearest of these four parts. Each
    part is then hulled in its own parameterisation, not all together in 3-D: in 3-D the
    silhouette lines lie on the hull's faces between the rims, so only their ends (which are
    rim points) would remain, and a side grasp would never be proposed. A rim's projections
    lie on a circle, where every point is a hull vertex: the hull is the arc they cover. A
    silhouette line's are on a segment, whose hull is its two ends (one point, the middle,
    when they are closer than the spacing). Rim points are approached along the axis into the
    cylinder (``-axis`` at the top rim, ``+axis`` at the bottom one); silhouette points
    perpendicular to the axis, from the viewer's side toward the axis (tangent to the surface
    there: the hand slides around the edge it sees). A viewer inside the cylinder (or on its
    axis) sees no silhouette: then only the rims count.
sphere
    The circle facing the robot: the great circle perpendicular to the line of sight from the
    viewer through the centre. Each inlier is projected into the circle's plane and then
    radially onto the circle; the hull of the projections is again the arc they cover. The
    approach points from the grasp point to the centre. (A viewer at the centre takes the
    line of sight as up, the world's z: the horizontal great circle.)

The viewer is the sensor (``Extraction.sensor_position``) during extraction; a robot at
another place can recompute the points for itself with :func:`grasp_points`.

**Sparse.** Hull vertices closer than ``spacing_m`` (2 cm, :data:`GRASP_SPACING_M`: about a
fingertip's width, below which two grasps are one) are merged, and at most ``max_points``
(:data:`MAX_GRASP_POINTS`, 16) are kept per primitive:

* around a plane's hull the most salient vertex wins, the one that holds the most of the hull
  (the largest triangle with its two neighbours), and a vertex nearer than the spacing to one
  already kept goes: corners outlast the vertices beside them. Over the cap, Visvalingam-Whyatt
  ranks them (take off the vertex of the smallest triangle, again and again) and the top ones
  stay, the corners among them;
* on an arc (a rim, a sphere's circle), where every projection is a hull vertex, the merge
  keeps the projections nearest to equal steps of at least the spacing along the arc, its two
  ends included (the middle alone, for an arc shorter than the spacing), and none closer than
  the spacing along the arc to another (where the inliers leave a hole); over the cap, the
  steps grow so that as many are left as allowed;
* a cylinder shares its cap among its parts, one point each in turn: top rim, bottom rim, the
  two silhouette lines.

So every grasp point is the projection of an inlier and lies on the boundary: merging picks,
it never averages (but for the middle of a silhouette span shorter than the spacing, which is
on the line too).

**Deterministic.** The inliers are sorted (lexicographically) before anything else, so the
result does not depend on their order, to the last bit; no randomness is involved. A plane's
inliers are first screened for the hull's vertices (those inside the polygon of the extremes
in eight directions go, whatever their order), and only the rest are sorted.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from wba_rules.errors import ParameterError
from wba_rules.perception.fitting import orthonormal_basis
from wba_rules.perception.primitive import GraspPoint, Primitive

__all__ = ["grasp_points", "GRASP_SPACING_M", "MAX_GRASP_POINTS"]

GRASP_SPACING_M = 0.02
MAX_GRASP_POINTS = 16
# An inlier this close (relative to the radius) to a circle's axis has no direction to the circle.
_ON_AXIS = 1e-9
# A plane's inliers are screened for hull vertices from this many on; a point this close (relative to
# the extent) to the screening polygon's edge counts as on it.
_FEW_FOR_HULL = 64
_HULL_MARGIN = 1e-9


def grasp_points(primitive: Primitive, points: np.ndarray, viewer: np.ndarray, *,
                 spacing_m: float = GRASP_SPACING_M, max_points: int = MAX_GRASP_POINTS) -> tuple[GraspPoint, ...]:
    """The grasp points of ``primitive`` from its inliers: Eq. 5 of the seed paper (see the module doc).

    Parameters
    ----------
    primitive : Primitive
        Its model (normal and offset; point, axis, radius and length; centre and radius).
    points : (N, 3) float64 array
        The primitive's inliers in the world frame, metres; their order does not matter.
    viewer : (3,) float64 array
        Where the robot looks from, world frame, metres: it sets a cylinder's silhouette lines
        and a sphere's facing circle (a plane does not depend on it).
    spacing_m : float, default GRASP_SPACING_M
        Hull vertices closer than this are merged (metres: straight across, around a plane's
        hull; along the arc, on a rim or a sphere's circle).
    max_points : int, default MAX_GRASP_POINTS
        At most this many grasp points.

    Returns
    -------
    tuple of GraspPoint
        In boundary order: around a plane's hull counter-clockwise about its normal; a
        cylinder's top rim, bottom rim, then its silhouette lines; around a sphere's circle.
        Empty for no inliers.

    Raises
    ------
    ParameterError
        A negative or non-finite ``spacing_m``, ``max_points`` below 1, points not of shape
        (N, 3) or not finite, or a viewer that is not three finite numbers.
    """
    if not (np.isfinite(spacing_m) and spacing_m >= 0):
        raise ParameterError(f"must be a finite length >= 0, got {spacing_m!r}", source="spacing_m")
    if isinstance(max_points, bool) or not isinstance(max_points, (int, np.integer)) or max_points < 1:
        raise ParameterError(f"must be an integer >= 1, got {max_points!r}", source="max_points")
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or not np.isfinite(points).all():
        raise ParameterError(f"expected finite points of shape (N, 3), got shape {points.shape}", source="points")
    viewer = np.asarray(viewer, dtype=np.float64)
    if viewer.shape != (3,) or not np.isfinite(viewer).all():
        raise ParameterError(f"expected three finite numbers, got {viewer.tolist()!r}", source="viewer")
    if not len(points):
        return ()
    if primitive.type == "plane":
        return _plane(primitive, points, spacing_m, int(max_points))
    # One order whatever the inliers' order: qhull and every sum below then see the same input.
    points = points[np.lexsort(points.T[::-1])]
    if primitive.type == "cylinder":
        return _cylinder(primitive, points, viewer, spacing_m, int(max_points))
    return _sphere(primitive, points, viewer, spacing_m, int(max_points))


def _dot(points: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """Row-wise dot products, element by element: the same bits for a point wherever it is in
    the array (a BLAS product may round a row differently by its position)."""
    return points[:, 0] * vector[0] + points[:, 1] * vector[1] + points[:, 2] * vector[2]


def _grasp(position: np.ndarray, approach: np.ndarray) -> GraspPoint:
    approach = approach / np.linalg.norm(approach)
    return GraspPoint(tuple(float(v) for v in position), tuple(float(v) for v in approach))  # type: ignore[arg-type]


# ----------------------------------------------------------------- sparse vertices of a convex ring
def _triangle_areas(ring: np.ndarray, closed: bool) -> np.ndarray:
    """The area of the triangle each vertex of a polygon makes with its two neighbours: how much
    of the hull it alone holds (infinite at the two ends of an open chain, which nothing replaces)."""
    before, after = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    area = 0.5 * np.abs((before[:, 0] - ring[:, 0]) * (after[:, 1] - ring[:, 1])
                        - (before[:, 1] - ring[:, 1]) * (after[:, 0] - ring[:, 0]))
    if not closed and len(ring):
        area[[0, -1]] = np.inf
    return area


def _spaced(ring: np.ndarray, closed: bool, spacing: float) -> np.ndarray:
    """Indices (in boundary order) of the vertices kept when those closer than ``spacing`` merge:
    the most salient first (the largest triangle area), each kept unless a kept one is nearer
    than the spacing. Corners outlast the vertices beside them, and an arc keeps its ends."""
    if spacing <= 0 or len(ring) < 2:
        return np.arange(len(ring))
    area = _triangle_areas(ring, closed) if len(ring) > 2 else np.full(len(ring), np.inf)
    kept: list[int] = []
    for k in np.lexsort((np.arange(len(ring)), -area)):  # by area, largest first; ties in boundary order
        if not kept or np.hypot(*(ring[kept] - ring[k]).T).min() >= spacing:
            kept.append(int(k))
    return np.sort(np.array(kept))


def _salience_ranking(ring: np.ndarray, closed: bool) -> list[int]:
    """The vertices of a polygon (boundary order), most salient first: Visvalingam-Whyatt, which
    takes off the vertex of the smallest triangle area, again and again; the last left rank first."""
    alive = list(range(len(ring)))
    taken_off: list[int] = []
    while len(alive) > 2:
        area = _triangle_areas(ring[alive], closed)
        drop = int(np.argmin(area))
        if np.isinf(area[drop]):
            break  # only the two ends of an arc are left
        taken_off.append(alive.pop(drop))
    return alive + taken_off[::-1]


def _arc(theta: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Points on a circle, by angle, along the arc they cover: their indices from the end after
    the widest gap, the arc length of each from that end, and the widest gap (metres).

    Every point of a circle is a vertex of the points' convex hull, so that hull is the arc.
    """
    order = np.argsort(theta, kind="stable")
    sorted_theta = theta[order]
    gaps = np.diff(np.concatenate([sorted_theta, [sorted_theta[0] + 2 * np.pi]]))
    widest = int(np.argmax(gaps))
    order = np.roll(order, -((widest + 1) % len(order)))
    return order, np.mod(theta[order] - theta[order[0]], 2 * np.pi) * radius, float(gaps[widest] * radius)


def _arc_count(along: np.ndarray, gap: float, spacing: float) -> int:
    """How many points of an arc the merge keeps: one per step of at least ``spacing`` along it,
    the ends included (one, the middle, for an arc shorter than the spacing); all of them
    without a spacing. A gap shorter than the spacing closes the arc into a circle."""
    if spacing <= 0:
        return len(along)
    if gap < spacing:
        return max(int((along[-1] + gap) // spacing), 1)
    return int(along[-1] // spacing) + 1


def _arc_picks(along: np.ndarray, gap: float, spacing: float, count: int) -> np.ndarray:
    """Positions (into ``along``) of ``count`` points at equal steps along the arc: the
    projections nearest to them, so each is an inlier's projection onto the boundary."""
    if count >= len(along):
        nearest = np.arange(len(along))
    else:
        if spacing > 0 and gap < spacing:  # a whole circle: equal steps all the way round
            targets = np.arange(count) * ((along[-1] + gap) / count)
        else:
            targets = np.linspace(0.0, along[-1], count) if count > 1 else np.array([along[-1] / 2.0])
        right = np.clip(np.searchsorted(along, targets), 1, len(along) - 1)
        nearest = np.unique(np.where(targets - along[right - 1] <= along[right] - targets, right - 1, right))
    # Where the arc has a hole, two steps can snap to the same side of it: keep them a spacing apart
    # (the arc's last end replaces the point before it).
    kept = [int(nearest[0])]
    for k in nearest[1:]:
        if along[k] - along[kept[-1]] >= spacing:
            kept.append(int(k))
        elif k == nearest[-1] and len(kept) > 1 and not gap < spacing:
            kept[-1] = int(k)
    if gap < spacing and len(kept) > 1 and along[-1] + gap - along[kept[-1]] + along[kept[0]] < spacing:
        kept.pop()  # round the circle, the last is too near the first
    return np.array(kept)


def _budgets(counts: list[int], budget: int) -> list[int]:
    """``budget`` shared among parts wanting ``counts`` points: one each in turn, in part order."""
    given = [0] * len(counts)
    while budget > 0 and any(g < c for g, c in zip(given, counts)):
        for k, count in enumerate(counts):
            if budget > 0 and given[k] < count:
                given[k] += 1
                budget -= 1
    return given


# ----------------------------------------------------------------- the shapes
def _plane_hull(uv: np.ndarray) -> np.ndarray:
    """Indices of the 2-D hull's vertices, counter-clockwise; the two ends (or one point) when
    the points are collinear (or coincide)."""
    try:
        vertices = ConvexHull(uv).vertices  # counter-clockwise in 2-D
    except (QhullError, ValueError):  # fewer than 3 points, or all on one line
        ends = np.lexsort(uv.T[::-1])[[0, -1]]
        return ends[:1] if np.array_equal(uv[ends[0]], uv[ends[1]]) else ends
    first = int(np.lexsort(uv[vertices].T[::-1])[0])
    return np.roll(vertices, -first)


def _hull_candidates(uv: np.ndarray) -> np.ndarray:
    """Indices of the 2-D points that may be vertices of their convex hull: all but those strictly inside
    the polygon of the extreme points in eight directions (Akl and Toussaint 1978), which is inside the hull.

    Most of a plane's inliers lie inside it, so qhull and the sort before it see a few of them. A point
    within rounding of the polygon's edge is kept.
    """
    if len(uv) < _FEW_FOR_HULL:
        return np.arange(len(uv))
    u, v = np.ascontiguousarray(uv[:, 0]), np.ascontiguousarray(uv[:, 1])
    # the extremes along (1, 0), (1, 1), (0, 1), (-1, 1) and their opposites: counter-clockwise around the hull
    extreme = np.array([f(x) for f in (np.argmax, np.argmin) for x in (u, u + v, v, v - u)])
    keep = np.ones(len(extreme), dtype=bool)
    keep[1:] = extreme[1:] != extreme[:-1]
    extreme = extreme[keep]
    if len(extreme) > 1 and extreme[-1] == extreme[0]:
        extreme = extreme[:-1]
    if len(extreme) < 3:
        return np.arange(len(uv))
    corners = uv[extreme]
    edges = np.roll(corners, -1, axis=0) - corners
    margin = _HULL_MARGIN * float(np.ptp(uv, axis=0).max()) * np.hypot(edges[:, 0], edges[:, 1])
    inside = np.ones(len(uv), dtype=bool)
    for corner, edge, tolerance in zip(corners, edges, margin):
        inside &= edge[0] * (v - corner[1]) - edge[1] * (u - corner[0]) > tolerance
    return np.flatnonzero(~inside)


def _plane(primitive: Primitive, points: np.ndarray, spacing: float, max_points: int) -> tuple[GraspPoint, ...]:
    normal = np.asarray(primitive.normal, dtype=np.float64)
    origin = -float(primitive.offset) * normal  # the plane's point nearest the world origin
    u, v = orthonormal_basis(normal)  # (u, v, normal) right-handed: counter-clockwise about the normal
    relative = points - origin
    uv = np.column_stack([_dot(relative, u), _dot(relative, v)])
    # only the points that may be hull vertices, in one order whatever the inliers' order, go to qhull
    candidates = _hull_candidates(uv)
    uv = uv[candidates[np.lexsort(points[candidates].T[::-1])]]
    ring = _plane_hull(uv)
    if len(ring) < 2:
        return ()
    corners = uv[ring][_spaced(uv[ring], True, spacing)]
    kept = corners[np.sort(_salience_ranking(corners, True)[:max_points])]
    grasps = []
    for k, at in enumerate(kept):
        if len(kept) == 1:
            inward = uv[ring].mean(axis=0) - at  # a region smaller than the spacing: toward its middle
            if not np.hypot(*inward) > 0:
                return ()
        elif len(kept) == 2:
            inward = kept[1 - k] - at  # a sliver: from each end toward the other
        else:
            outward = _edge_normal(kept[k - 1], at) + _edge_normal(at, kept[(k + 1) % len(kept)])
            inward = -outward
        grasps.append(_grasp(origin + at[0] * u + at[1] * v, inward[0] * u + inward[1] * v))
    return tuple(grasps)


def _edge_normal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The outward unit normal of the edge a -> b of a counter-clockwise polygon."""
    d = b - a
    return np.array([d[1], -d[0]]) / np.hypot(d[0], d[1])


def _cylinder(primitive: Primitive, points: np.ndarray, viewer: np.ndarray, spacing: float,
              max_points: int) -> tuple[GraspPoint, ...]:
    axis = np.asarray(primitive.axis, dtype=np.float64)
    centre = np.asarray(primitive.point, dtype=np.float64)
    radius, half = float(primitive.radius), float(primitive.length) / 2.0
    e1, e2 = orthonormal_basis(axis)
    relative = points - centre
    height, x1, x2 = _dot(relative, axis), _dot(relative, e1), _dot(relative, e2)
    rho = np.hypot(x1, x2)
    theta = np.arctan2(x2, x1)
    # Squared distances to the four parts of the boundary: top rim, bottom rim, two silhouette lines.
    distances = [(rho - radius) ** 2 + (height - half) ** 2, (rho - radius) ** 2 + (height + half) ** 2]
    w = viewer - centre
    w1, w2 = float(w @ e1), float(w @ e2)
    reach = float(np.hypot(w1, w2))
    silhouettes = []
    if reach > radius * (1 + _ON_AXIS):
        towards, spread = float(np.arctan2(w2, w1)), float(np.arccos(radius / reach))
        silhouettes = [towards + spread, towards - spread]
        along = np.clip(height, -half, half)
        for angle in silhouettes:
            distances.append((height - along) ** 2 + rho ** 2 + radius ** 2
                             - 2 * rho * radius * np.cos(theta - angle))
    part = np.argmin(np.vstack(distances), axis=0)
    rims = []  # per rim: the arc (indices into the rim's inliers, arc lengths, widest gap) and the angles
    for rim in (0, 1):
        angles = theta[(part == rim) & (rho > radius * _ON_AXIS)]
        rims.append((*_arc(angles, radius), angles) if len(angles) else None)
    spans = []  # per silhouette line: its projections' lowest and highest point along the axis
    for k in range(len(silhouettes)):
        heights = np.clip(height[part == 2 + k], -half, half)
        spans.append((float(heights.min()), float(heights.max())) if len(heights) else None)
    counts = [0 if r is None else _arc_count(r[1], r[2], spacing) for r in rims]
    counts += [0 if s is None else (2 if s[1] - s[0] >= spacing else 1) for s in spans]
    budgets = _budgets(counts, max_points)
    grasps = []
    for (side, rim), budget in zip(((1.0, 0), (-1.0, 1)), budgets):
        if rims[rim] is None or not budget:
            continue
        order, along, gap, angles = rims[rim]
        rim_centre = centre + side * half * axis
        for angle in angles[order[_arc_picks(along, gap, spacing, budget)]]:
            # along the axis into the cylinder: down through the top rim, up through the bottom one
            grasps.append(_grasp(rim_centre + radius * (np.cos(angle) * e1 + np.sin(angle) * e2), -side * axis))
    inward = -(w1 * e1 + w2 * e2)  # from the viewer's side toward the axis, across it
    for angle, span, budget in zip(silhouettes, spans, budgets[2:]):
        if span is None or not budget:
            continue
        line = centre + radius * (np.cos(angle) * e1 + np.sin(angle) * e2)
        for h in (span if budget == 2 else ((span[0] + span[1]) / 2.0,)):
            grasps.append(_grasp(line + h * axis, inward))
    return tuple(grasps)


def _sphere(primitive: Primitive, points: np.ndarray, viewer: np.ndarray, spacing: float,
            max_points: int) -> tuple[GraspPoint, ...]:
    centre = np.asarray(primitive.center, dtype=np.float64)
    radius = float(primitive.radius)
    sight = centre - viewer
    length = float(np.linalg.norm(sight))
    sight = sight / length if length > radius * _ON_AXIS else np.array([0.0, 0.0, 1.0])
    e1, e2 = orthonormal_basis(sight)
    relative = points - centre
    x1, x2 = _dot(relative, e1), _dot(relative, e2)
    mine = np.hypot(x1, x2) > radius * _ON_AXIS  # on the line of sight: no direction to the circle
    if not mine.any():
        return ()
    theta = np.arctan2(x2[mine], x1[mine])
    order, along, gap = _arc(theta, radius)
    count = min(_arc_count(along, gap, spacing), max_points)
    grasps = []
    for angle in theta[order[_arc_picks(along, gap, spacing, count)]]:
        direction = np.cos(angle) * e1 + np.sin(angle) * e2
        grasps.append(_grasp(centre + radius * direction, -direction))  # toward the centre
    return tuple(grasps)
