"""Where the robot should stand to grasp: inverse reachability (Vahrenkamp et al., 2013) on a capability map.

For a grasp point (a position and an approach direction in the world frame, z up, the floor at
z = 0), :func:`place` turns the map around. The robot stands on the floor, so only the voxels at
the grasp's height can hold it (their centres within half a voxel of it, in the robot's floor
frame). For each such voxel and each of ``yaw_steps`` headings of the robot, the approach the
hand needs is the grasp's approach turned into the robot's frame; the voxel takes part when a
direction its samples hit lies within ``approach_tolerance_deg`` of it, and then gives one base
pose, the one that puts the voxel's centre on the grasp point. Its **rating** is the voxel's
orientation coverage around the needed approach: the fraction of the direction bins within
``cone_deg`` of it that the voxel hit, in [0, 1]. The base poses go onto an (x, y, yaw) grid
(``grid_m`` by ``360 / yaw_steps`` degrees); a cell's score is the best rating in it, and
it keeps the pose that gave it.

Poses whose footprint collides with the scene are excluded (:func:`footprint_collides`): a
primitive is an obstacle where it is between ``floor + 0.05 m`` and the robot's height, and its
obstacle footprint is its part in that slab seen from above (:func:`obstacle_footprints`); the
floor is none. The best free pose (score, then how many voxels gave it) is checked by inverse
kinematics (damped least squares on Pinocchio's Jacobian, seeded from the voxel's sample) and
by forward kinematics of the solution; when that fails, the next one is tried.

The first call on a map precomputes what does not depend on the grasp (voxel centres in the
floor frame, sorted by height; the direction bins turned into it); a query then takes a few
milliseconds (docs/benchmarks.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from wba_rules.errors import ParameterError, PlacementError
from wba_rules.perception.primitive import Primitive
from wba_rules.reach.capability import ReachMap
from wba_rules.reach.robot import Footprint, RobotChain

__all__ = ["OBSTACLE_MIN_HEIGHT_M", "Obstacle", "Candidates", "Placement", "place", "reach_scores",
           "obstacle_footprints", "footprint_collides", "base_pose_matrix"]

OBSTACLE_MIN_HEIGHT_M = 0.05
"""What lies lower than this above the floor is no obstacle to the base (a cable, a rug, the floor's noise)."""

_FLOOR_TILT_DEG = 10.0
_RING = 24  # vertices of a circle's outline (cylinders, spheres)
_COLLISION_CHUNK = 256  # candidate poses first tested for collisions, best first


@dataclass(frozen=True)
class Obstacle:
    """A primitive's footprint on the floor, between two heights.

    Attributes
    ----------
    id : str
        The primitive's id.
    polygon : (k, 2) float64 array
        The convex outline, counter-clockwise, metres; k is 1 or 2 for a point or a segment (a
        vertical plane seen edge-on).
    z_range : (float, float)
        The heights between which it was cut.
    """

    id: str
    polygon: np.ndarray
    z_range: tuple[float, float]


@dataclass(frozen=True)
class Candidates:
    """The scored base poses of a query, one per (x, y, yaw) cell of the grid.

    Attributes
    ----------
    x, y, yaw : (n,) float64 arrays
        The pose (metres, radians) in the world frame: where the robot's floor frame is.
    score : (n,) float64 array
        The cell's best rating (see the module doc).
    support : (n,) int array
        How many voxels gave a pose in the cell.
    collides : (n,) bool array
        Its footprint overlaps an obstacle's. A query tests the best poses first and stops at the
        ones it needs; the rest are tested when this is first read.
    grid_m, yaw_step : float
        The cell's size (metres, radians).
    """

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    score: np.ndarray
    support: np.ndarray
    collisions: "_Collisions" = field(repr=False)
    grid_m: float
    yaw_step: float
    rows: np.ndarray = field(repr=False, default=None)

    def __len__(self) -> int:
        return len(self.x)

    @property
    def collides(self) -> np.ndarray:
        return self.collisions.of(np.arange(len(self.x)))


class _Collisions:
    """Footprint collisions of a query's candidate poses, tested for the poses asked about and kept."""

    def __init__(self, footprint: Footprint | None, poses: np.ndarray, obstacles: list) -> None:
        self.footprint, self.poses, self.obstacles = footprint, poses, obstacles
        self.known = np.zeros(len(poses), dtype=bool)
        self.values = np.zeros(len(poses), dtype=bool)

    def of(self, rows: np.ndarray) -> np.ndarray:
        todo = rows[~self.known[rows]]
        if len(todo) and self.obstacles:
            self.values[todo] = footprint_collides(self.footprint, self.poses[todo], self.obstacles)
        self.known[todo] = True
        return self.values[rows].copy()


@dataclass(frozen=True)
class Placement:
    """The chosen base pose for a grasp point and the arm's configuration from it.

    Attributes
    ----------
    base : (x, y, yaw)
        The robot's pose on the floor (world frame; metres, radians).
    score : float
        Its rating.
    joints : (dof,) float64 array
        A configuration of :attr:`joint_names` that reaches the grasp point from ``base``.
    joint_names : tuple of str
    ee_position : (3,) float64 array
        Where forward kinematics of ``joints`` from ``base`` puts the end effector, world frame.
    position_error_m, approach_error_deg : float
        Its distance from the grasp point and its approach axis' angle from the grasp's.
    grasp_position, grasp_approach : (3,) float64 arrays
    candidates : Candidates
        Every scored pose of the query, the excluded ones too.
    obstacles : list of Obstacle
        The footprints of the scene's primitives that could touch a candidate pose (those farther from
        every candidate than the base's footprint reaches are left out).
    query_ms : float
        Time the query took, inverse kinematics included.
    ik_attempts : int
        Base poses tried before one was verified.
    """

    base: tuple[float, float, float]
    score: float
    joints: np.ndarray
    joint_names: tuple[str, ...]
    ee_position: np.ndarray
    position_error_m: float
    approach_error_deg: float
    grasp_position: np.ndarray
    grasp_approach: np.ndarray
    candidates: Candidates
    obstacles: list
    query_ms: float
    ik_attempts: int

    def to_dict(self) -> dict:
        """The JSON form (``wba reach place --format json``)."""
        return {"base": [float(v) for v in self.base], "score": float(self.score),
                "joints": [float(v) for v in self.joints], "joint_names": list(self.joint_names),
                "ee_position": [float(v) for v in self.ee_position],
                "position_error_m": float(self.position_error_m), "approach_error_deg": float(self.approach_error_deg),
                "candidates": int(len(self.candidates)), "excluded": int(self.candidates.collides.sum()),
                "query_ms": float(self.query_ms)}


def base_pose_matrix(x: float, y: float, yaw: float) -> np.ndarray:
    """The 4x4 pose in the world of a robot's floor frame standing at (x, y) with heading ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


# --- obstacles ------------------------------------------------------------------------------------------------

def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2-D points, counter-clockwise; its two extreme points when they are on one line."""
    points = np.unique(np.round(np.asarray(points, dtype=np.float64), 9), axis=0)
    if len(points) <= 2:
        return points
    try:
        return points[ConvexHull(points).vertices]  # counter-clockwise in 2-D
    except QhullError:  # collinear (a vertical plane seen edge-on): the segment's two ends
        along = points - points.mean(axis=0)
        direction = np.linalg.svd(along, full_matrices=False)[2][0]
        t = along @ direction
        return points[[int(np.argmin(t)), int(np.argmax(t))]]


def _clip_polygon(polygon: np.ndarray, z_min: float, z_max: float) -> np.ndarray:
    """A planar convex 3-D polygon cut to z_min <= z <= z_max (Sutherland-Hodgman against the two planes)."""
    for sign, bound in ((1.0, z_min), (-1.0, z_max)):
        kept = []
        for k in range(len(polygon)):
            a, b = polygon[k], polygon[(k + 1) % len(polygon)]
            inside_a, inside_b = sign * (a[2] - bound) >= 0, sign * (b[2] - bound) >= 0
            if inside_a:
                kept.append(a)
            if inside_a != inside_b:
                t = (bound - a[2]) / (b[2] - a[2])
                kept.append(a + t * (b - a))
        polygon = np.array(kept)
        if not len(polygon):
            return polygon.reshape(0, 3)
    return polygon


def _clip_segments(start: np.ndarray, end: np.ndarray, z_min: float, z_max: float) -> np.ndarray:
    """The parts of segments (n, 3) within the slab, as their end points (2m, 3)."""
    dz = end[:, 2] - start[:, 2]
    flat = np.abs(dz) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (z_min - start[:, 2]) / dz, (z_max - start[:, 2]) / dz
    lo = np.where(flat, np.where((start[:, 2] >= z_min) & (start[:, 2] <= z_max), 0.0, 2.0), np.minimum(t0, t1))
    hi = np.where(flat, 1.0, np.maximum(t0, t1))
    lo, hi = np.maximum(lo, 0.0), np.minimum(hi, 1.0)
    keep = lo <= hi
    direction = (end - start)[keep]
    return np.vstack([start[keep] + lo[keep, None] * direction, start[keep] + hi[keep, None] * direction])


def _basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def _primitive_outline(p: Primitive, z_min: float, z_max: float) -> np.ndarray:
    """The points whose hull is the primitive's part in the slab seen from above, (k, 2); empty when none."""
    if p.type == "plane":
        normal = np.asarray(p.normal, dtype=np.float64)
        if normal[2] >= np.cos(np.radians(_FLOOR_TILT_DEG)) and p.centroid[2] < z_min:
            return np.zeros((0, 2))  # the floor, or something lying on it
        axes = np.asarray(p.extent_axes, dtype=np.float64)
        order = np.argsort(np.abs(axes @ normal))[:2]  # the two extent axes in the plane
        (a, b), (ea, eb) = axes[order], np.asarray(p.extent, dtype=np.float64)[order] / 2
        c = np.asarray(p.centroid, dtype=np.float64)
        corners = np.array([c + ea * a + eb * b, c + ea * a - eb * b, c - ea * a - eb * b, c - ea * a + eb * b])
        return _clip_polygon(corners, z_min, z_max)[:, :2]
    if p.type == "cylinder":
        axis = np.asarray(p.axis, dtype=np.float64)
        u, v = _basis(axis)
        angles = np.linspace(0, 2 * np.pi, _RING, endpoint=False)
        rim = p.radius / np.cos(np.pi / _RING) * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
        centre = np.asarray(p.point, dtype=np.float64)
        half = axis * p.length / 2
        return _clip_segments(centre - half + rim, centre + half + rim, z_min, z_max)[:, :2]
    centre = np.asarray(p.center, dtype=np.float64)
    nearest = np.clip(centre[2], z_min, z_max)
    if abs(nearest - centre[2]) >= p.radius:
        return np.zeros((0, 2))
    radius = np.sqrt(p.radius ** 2 - (nearest - centre[2]) ** 2) / np.cos(np.pi / _RING)
    angles = np.linspace(0, 2 * np.pi, _RING, endpoint=False)
    return centre[:2] + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _outline_disc(p: Primitive) -> tuple[np.ndarray, float]:
    """A disc (centre, radius) on the floor that holds all of :func:`_primitive_outline`'s points, whatever the slab."""
    ring = 1.0 / np.cos(np.pi / _RING)
    if p.type == "plane":
        half = np.sort(np.asarray(p.extent, dtype=np.float64) / 2)[::-1][:2]  # at most the two largest half-extents
        return np.asarray(p.centroid, dtype=np.float64)[:2], float(half.sum())  # along unit axes
    if p.type == "cylinder":
        return np.asarray(p.point, dtype=np.float64)[:2], float(p.length / 2 + p.radius * ring)
    return np.asarray(p.center, dtype=np.float64)[:2], float(p.radius * ring)


def _within_reach(primitives, low: np.ndarray, high: np.ndarray) -> list:
    """The primitives whose outline can reach into the box ``low``-``high`` on the floor (a conservative test)."""
    near = []
    for p in primitives:
        centre, radius = _outline_disc(p)
        gap = np.maximum(np.maximum(low - centre, centre - high), 0.0)
        if float(np.hypot(*gap)) <= radius:
            near.append(p)
    return near


def _footprint_reach(footprint: Footprint) -> float:
    """The farthest the footprint gets from the base's origin."""
    offset = float(np.hypot(*footprint.center))
    if footprint.shape == "circle":
        return offset + footprint.radius_m
    return offset + float(np.hypot(footprint.length_m, footprint.width_m)) / 2


def obstacle_footprints(primitives, *, z_min: float = OBSTACLE_MIN_HEIGHT_M, z_max: float = 2.0) -> list[Obstacle]:
    """The footprints on the floor of the primitives' parts between ``z_min`` and ``z_max`` (metres above the floor).

    A plane's extent is the rectangle of its inliers' bounding box (its two axes in the plane);
    a cylinder's, its finite length; a sphere's, the whole sphere. Circles are drawn as
    24-gons around them (never smaller). Upward planes whose centroid lies below ``z_min`` (the
    floor) give none, and neither does a primitive wholly outside the slab.

    Parameters
    ----------
    primitives : iterable of Primitive
        In the world frame, z up, the floor at z = 0 (``kb.document(scene).primitives``).
    """
    found = []
    for p in primitives:
        outline = _primitive_outline(p, z_min, z_max)
        if len(outline):
            found.append(Obstacle(p.id, _hull(outline), (z_min, z_max)))
    return found


def _edges_distance2(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Squared distance from each point (n, 2) to the polygon's boundary (its edges, or its one point)."""
    if not len(points):
        return np.zeros(0)
    edges = len(polygon) if len(polygon) > 2 else 1  # a segment's one edge once, not there and back
    a = polygon[:edges]
    ab = np.roll(polygon, -1, axis=0)[:edges] - a  # (E, 2)
    rel_x = points[:, :1] - a[:, 0]  # (n, E)
    rel_y = points[:, 1:] - a[:, 1]
    t = np.clip((rel_x * ab[:, 0] + rel_y * ab[:, 1]) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18), 0.0, 1.0)
    gap_x, gap_y = rel_x - t * ab[:, 0], rel_y - t * ab[:, 1]
    return (gap_x * gap_x + gap_y * gap_y).min(axis=1)


def _circle_hits(centres: np.ndarray, radius: float, polygon: np.ndarray) -> np.ndarray:
    """Whether circles at ``centres`` (n, 2) overlap the convex polygon (counter-clockwise).

    The outward distances to the edges' lines settle most centres at once: inside when none is
    positive, clear when one is at least the radius. Only those between (beside a corner) are
    measured to the edges themselves.
    """
    hits = np.zeros(len(centres), dtype=bool)
    low, high = polygon.min(axis=0) - radius, polygon.max(axis=0) + radius
    near = np.flatnonzero((centres[:, 0] > low[0]) & (centres[:, 0] < high[0]) & (centres[:, 1] > low[1])
                          & (centres[:, 1] < high[1]))  # outside the box around the polygon: clear at once
    points = centres[near]
    if len(polygon) < 3 or not len(points):
        hits[near] = _edges_distance2(points, polygon) < (radius - 1e-9) ** 2
        return hits
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    offsets = np.einsum("ij,ij->i", normals, polygon)
    outward = (points[:, :1] * normals[:, 0] + points[:, 1:] * normals[:, 1] - offsets).max(axis=1)
    inside = outward <= 0
    corner = np.flatnonzero((outward > 0) & (outward < radius - 1e-9))
    if len(corner):
        inside[corner] = _edges_distance2(points[corner], polygon) < (radius - 1e-9) ** 2
    hits[near] = inside
    return hits


def _rectangle_hits(centres: np.ndarray, yaw: np.ndarray, length: float, width: float,
                    polygon: np.ndarray) -> np.ndarray:
    """Separating axes: the rectangle's two sides and the polygon's edge normals."""
    u = np.column_stack([np.cos(yaw), np.sin(yaw)])
    v = np.column_stack([-np.sin(yaw), np.cos(yaw)])
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack([-edges[:, 1], edges[:, 0]])
    normals = normals[np.linalg.norm(normals, axis=1) > 1e-12]
    separated = np.zeros(len(centres), dtype=bool)
    for axes in (u, v):  # per candidate
        projected = polygon @ axes.T  # (k, n)
        centre = np.einsum("ij,ij->i", centres, axes)
        half = length / 2 * np.abs(np.einsum("ij,ij->i", u, axes)) + width / 2 * np.abs(np.einsum("ij,ij->i", v, axes))
        separated |= (projected.max(axis=0) <= centre - half + 1e-9) | (projected.min(axis=0) >= centre + half - 1e-9)
    if len(normals):
        projected = polygon @ normals.T  # (k, E)
        centre = centres @ normals.T  # (n, E)
        half = length / 2 * np.abs(u @ normals.T) + width / 2 * np.abs(v @ normals.T)
        separated |= np.any((projected.max(axis=0) <= centre - half + 1e-9)
                            | (projected.min(axis=0) >= centre + half - 1e-9), axis=1)
    return ~separated


def footprint_collides(footprint: Footprint, poses, obstacles) -> np.ndarray:
    """Whether the footprint at each base pose overlaps an obstacle's footprint (touching is no overlap).

    Parameters
    ----------
    footprint : Footprint
        In the robot's floor frame.
    poses : (n, 3) array_like
        x, y, yaw in the world frame.
    obstacles : list of Obstacle
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=np.float64))
    collides = np.zeros(len(poses), dtype=bool)
    if not len(poses):
        return collides
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    offset = np.asarray(footprint.center, dtype=np.float64)
    centres = poses[:, :2] + np.column_stack([c * offset[0] - s * offset[1], s * offset[0] + c * offset[1]])
    for obstacle in obstacles:
        if footprint.shape == "circle":
            collides |= _circle_hits(centres, footprint.radius_m, obstacle.polygon)
        else:
            collides |= _rectangle_hits(centres, poses[:, 2] + footprint.yaw, footprint.length_m, footprint.width_m,
                                        obstacle.polygon)
    return collides


# --- the query ------------------------------------------------------------------------------------------------

class _Index:
    """What a query needs from a map and does not depend on the grasp."""

    def __init__(self, reach_map: ReachMap) -> None:
        floor = reach_map.floor_from_base
        centres = reach_map.centers @ floor[:3, :3].T + floor[:3, 3]
        self.order = np.argsort(centres[:, 2], kind="stable")
        self.z = centres[self.order, 2]
        self.xy = centres[:, :2]
        self.directions = reach_map.directions @ floor[:3, :3].T  # the bins, floor frame
        self.coverage = _bit_words(reach_map.coverage)  # (M, words): a query counts bins by AND and popcount


def _bit_words(flags: np.ndarray) -> np.ndarray:
    """Rows of booleans (n, B) as rows of uint64 words, bin b in bit b % 64 of word b // 64."""
    words = -(-flags.shape[1] // 64)
    padded = np.zeros((flags.shape[0], words * 64), dtype=bool)
    padded[:, :flags.shape[1]] = flags
    return np.packbits(padded.reshape(len(flags), words, 64), axis=2, bitorder="little").view(np.uint64)[..., 0]


def _popcount(words: np.ndarray) -> np.ndarray:
    """Set bits per uint64, as int64 (numpy 2's bitwise_count; a byte table before it)."""
    if hasattr(np, "bitwise_count"):
        return np.bitwise_count(words).astype(np.int64)
    return _BYTE_BITS[words[..., None].view(np.uint8)].sum(axis=-1)


_BYTE_BITS = np.array([bin(k).count("1") for k in range(256)], dtype=np.int64)


def _index(reach_map: ReachMap) -> _Index:
    if "placement" not in reach_map.derived:
        reach_map.derived["placement"] = _Index(reach_map)
    return reach_map.derived["placement"]


def _unit(vector, name: str) -> np.ndarray:
    array = np.asarray(vector, dtype=np.float64)
    if array.shape != (3,) or not np.all(np.isfinite(array)) or np.linalg.norm(array) < 1e-12:
        raise ParameterError(f"must be 3 finite numbers, not all zero, got {vector!r}", source=name)
    return array / np.linalg.norm(array)


def _rotation_z(angles: np.ndarray) -> np.ndarray:
    c, s = np.cos(angles), np.sin(angles)
    rotation = np.zeros((len(angles), 3, 3))
    rotation[:, 0, 0], rotation[:, 0, 1], rotation[:, 1, 0], rotation[:, 1, 1] = c, -s, s, c
    rotation[:, 2, 2] = 1.0
    return rotation


def _check_chain(reach_map: ReachMap, robot: RobotChain) -> None:
    reach_map.check_urdf(robot)
    if (robot.base, robot.ee) != (reach_map.base, reach_map.ee):
        raise ParameterError(f"the map is of the chain {reach_map.base} -> {reach_map.ee}, the robot's is "
                             f"{robot.base} -> {robot.ee}", source="robot")


def reach_scores(reach_map: ReachMap, base, positions, approaches=None, *,
                 tolerance_deg: float | None = None) -> np.ndarray:
    """The reachability index of grasp points from one base pose: 0 for those out of reach (to discard them).

    Parameters
    ----------
    base : (x, y, yaw)
        The robot's pose on the floor, world frame.
    positions : (n, 3) array_like
        Grasp points, world frame.
    approaches : (n, 3) array_like, optional
        Their approach directions; a point whose approach the arm does not take there scores 0.
    """
    world_from_base = base_pose_matrix(*base) @ reach_map.floor_from_base
    base_from_world = np.linalg.inv(world_from_base)
    positions = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    local = positions @ base_from_world[:3, :3].T + base_from_world[:3, 3]
    local_approaches = None
    if approaches is not None:
        local_approaches = np.atleast_2d(np.asarray(approaches, dtype=np.float64)) @ base_from_world[:3, :3].T
    return reach_map.score_at(local, local_approaches, tolerance_deg=tolerance_deg)


def place(reach_map: ReachMap, robot: RobotChain, position, approach, *, primitives=(),
          footprint: Footprint | None = None, height_m: float | None = None, yaw_steps: int = 36,
          grid_m: float | None = None, approach_tolerance_deg: float | None = None, cone_deg: float = 45.0,
          max_ik_attempts: int = 10, tolerance_m: float = 0.005, grasp_id: str = "the grasp point") -> Placement:
    """The best base pose for a grasp point, with a configuration of the arm that reaches it (see the module doc).

    Parameters
    ----------
    reach_map : ReachMap
    robot : RobotChain
        The chain the map was built for (checked by the URDF's sha256 and the base and end effector).
    position, approach : (3,) array_like
        The grasp point and the direction the hand moves in to take it, world frame (z up, floor at 0).
    primitives : iterable of Primitive
        The scene (world frame); their footprints exclude base poses.
    footprint : Footprint, optional
        The base's outline (default: the map's, from the URDF).
    height_m : float, optional
        The robot's height, the top of the obstacle slab (default: the map's).
    yaw_steps : int
        Headings tried (default 36: every 10 degrees).
    grid_m : float, optional
        Cell size of the (x, y) grid (default: the map's voxel).
    approach_tolerance_deg : float, optional
        How far off the wanted approach a direction bin may be (default: the bins' spacing).
    cone_deg : float
        The cone around the approach whose coverage rates a pose.
    max_ik_attempts : int
        Base poses tried, best first, before giving up.
    tolerance_m : float
        How close forward kinematics must put the end effector to the grasp point.
    grasp_id : str
        How errors name the grasp point.

    Raises
    ------
    PlacementError
        No voxel reaches the grasp point's height (the message says how far it is from the
        reachable set), or none with its approach; every pose that reaches it collides; or
        inverse kinematics succeeds from none of the best ``max_ik_attempts`` poses.
    """
    started = time.perf_counter()
    _check_chain(reach_map, robot)
    grasp = np.asarray(position, dtype=np.float64)
    if grasp.shape != (3,) or not np.all(np.isfinite(grasp)):
        raise ParameterError(f"must be 3 finite numbers, got {position!r}", source="position")
    wanted = _unit(approach, "approach")
    if not isinstance(yaw_steps, (int, np.integer)) or yaw_steps < 1:
        raise ParameterError(f"must be a positive integer, got {yaw_steps!r}", source="yaw_steps")
    footprint = footprint or reach_map.footprint
    height = reach_map.height_m if height_m is None else float(height_m)
    grid = float(grid_m or reach_map.voxel_m)
    if approach_tolerance_deg is not None and not 0 < approach_tolerance_deg <= 180:  # NaN fails too
        raise ParameterError(f"must be in (0, 180] degrees, got {approach_tolerance_deg!r}",
                             source="approach_tolerance_deg")
    tolerance = float(approach_tolerance_deg or reach_map.bin_spacing_deg)
    index = _index(reach_map)
    where = f"{grasp_id} at ({grasp[0]:.3f}, {grasp[1]:.3f}, {grasp[2]:.3f})"
    source = str(reach_map.path or "reach map")

    # The voxels at the grasp's height.
    half = reach_map.voxel_m / 2
    lo, hi = np.searchsorted(index.z, grasp[2] - half, "left"), np.searchsorted(index.z, grasp[2] + half, "right")
    rows = index.order[lo:hi]
    if not len(rows):
        if not len(index.z):
            raise PlacementError(f"{where}: the map reaches nowhere", source=source)
        nearest = index.z[np.argmin(np.abs(index.z - grasp[2]))]
        side = "below" if nearest < grasp[2] else "above"
        raise PlacementError(f"{where} is out of reach from every base pose: the arm reaches heights "
                             f"{index.z[0] - half:.2f} to {index.z[-1] + half:.2f} m above the floor, the nearest of "
                             f"them {abs(nearest - grasp[2]) - half:.2f} m {side} it", source=source)

    # Each heading's needed approach, in the robot's floor frame, against each voxel's directions.
    yaw_step = 2 * np.pi / yaw_steps
    yaws = -np.pi + yaw_step * np.arange(yaw_steps)
    needed = np.einsum("kji,j->ki", _rotation_z(yaws), wanted)  # Rz(yaw)^T wanted
    cosines = index.directions @ needed.T  # (B, K)
    near = cosines >= np.cos(np.radians(tolerance))
    cone = cosines >= np.cos(np.radians(max(cone_deg, tolerance)))
    # Bins hit near each heading's approach, and in its cone: AND and popcount, not a matrix product, whose
    # BLAS threads stall for a scheduler slice (~100 ms) when another process holds the other cores.
    coverage = index.coverage[rows]  # (L, words)
    masks = _bit_words(np.hstack([near, cone]).T)  # (2K, words)
    counts = _popcount(coverage[:, None, :] & masks[None, :, :]).sum(axis=2)  # (L, 2K)
    valid = counts[:, :yaw_steps] > 0
    if not valid.any():
        hit = reach_map.coverage[rows].any(axis=0)
        off = np.degrees(np.arccos(np.clip(cosines[hit].max(), -1, 1))) if hit.any() else 180.0
        raise PlacementError(f"{where}: the arm reaches this height but not with approach ({wanted[0]:.2f}, "
                             f"{wanted[1]:.2f}, {wanted[2]:.2f}); the nearest approach it takes there is "
                             f"{off:.0f} deg off", source=source)
    rating = counts[:, yaw_steps:] / np.maximum(cone.sum(axis=0), 1)
    voxel, heading = np.nonzero(valid)
    c, s = np.cos(yaws[heading]), np.sin(yaws[heading])
    local = index.xy[rows[voxel]]
    x = grasp[0] - (c * local[:, 0] - s * local[:, 1])
    y = grasp[1] - (s * local[:, 0] + c * local[:, 1])
    score = rating[voxel, heading]

    # Onto the (x, y, yaw) grid: each cell keeps its best pose.
    ix, iy = np.round(x / grid).astype(np.int64), np.round(y / grid).astype(np.int64)
    cell = ((ix + (1 << 20)) << 42) | ((iy + (1 << 20)) << 21) | heading
    order = np.lexsort((-score, cell))
    first = np.ones(len(order), dtype=bool)
    first[1:] = cell[order][1:] != cell[order][:-1]
    best = order[first]
    support = np.diff(np.append(np.flatnonzero(first), len(order)))
    poses = np.column_stack([x[best], y[best], yaws[heading[best]]])
    primitives = list(primitives)
    if footprint is not None and len(poses):  # a scene's far primitives can touch no candidate: not outlined
        reach = _footprint_reach(footprint) + 1e-6
        primitives = _within_reach(primitives, poses[:, :2].min(axis=0) - reach, poses[:, :2].max(axis=0) + reach)
    obstacles = obstacle_footprints(primitives, z_max=max(height, OBSTACLE_MIN_HEIGHT_M))
    if obstacles and footprint is None:
        raise ParameterError("the robot's root link has no box, cylinder or sphere to take its footprint from: give "
                             "one (--footprint)", source="footprint")
    collisions = _Collisions(footprint, poses, obstacles)
    candidates = Candidates(x=poses[:, 0], y=poses[:, 1], yaw=poses[:, 2], score=score[best], support=support,
                            collisions=collisions, grid_m=grid, yaw_step=yaw_step, rows=rows[voxel[best]])
    # The free poses, best first: tested in the order of their score, only until enough are free.
    order = np.lexsort((-candidates.support, -candidates.score))
    ranked: list[int] = []
    start, size = 0, _COLLISION_CHUNK
    while start < len(order) and len(ranked) < max_ik_attempts:
        chunk = order[start:start + size]
        ranked.extend(chunk[~collisions.of(chunk)].tolist())
        start, size = start + size, 2 * size  # doubling: never more than twice the tests needed, in few calls
    if not ranked:
        names = ", ".join(sorted({o.id for o in obstacles})[:5])
        raise PlacementError(f"{where}: all {len(best)} base poses that reach it collide with the scene "
                             f"({names})", source=source)

    # The best free poses, checked by inverse and forward kinematics.
    base_from_floor = np.linalg.inv(reach_map.floor_from_base)
    fallback = None
    for attempt, k in enumerate(ranked[:max_ik_attempts], start=1):
        floor_from_world = np.linalg.inv(base_pose_matrix(*poses[k]))
        base_from_world = base_from_floor @ floor_from_world
        world_from_base = np.linalg.inv(base_from_world)
        target = base_from_world[:3, :3] @ grasp + base_from_world[:3, 3]
        direction = base_from_world[:3, :3] @ wanted
        row = int(candidates.rows[k])
        # The approach asked for first; where the arm cannot take it exactly (the edge of the workspace, with a
        # wide tolerance), the nearest direction this voxel's samples took, which the map says it can.
        hit = np.flatnonzero(reach_map.coverage[row])
        for aim in (direction, reach_map.directions[hit[np.argmax(reach_map.directions[hit] @ direction)]]):
            result = robot.solve_ik(target, aim, seed=reach_map.seed(row), approach_axis=reach_map.approach_axis,
                                    tolerance_m=min(tolerance_m, 1e-3), approach_tolerance_deg=min(tolerance, 5.0))
            pose = world_from_base @ robot.forward(result.joints)
            reached = pose[:3, 3]
            error = float(np.linalg.norm(reached - grasp))
            off = float(np.degrees(np.arccos(np.clip(pose[:3, :3] @ reach_map.approach_axis @ wanted, -1.0, 1.0))))
            if error <= tolerance_m and (fallback is None or off < fallback[2]):
                fallback = (k, result, off, reached, error, attempt)
            if error <= tolerance_m:
                break
        if fallback is not None and fallback[0] == k and fallback[2] <= tolerance:
            break
    if fallback is None:
        raise PlacementError(f"{where}: inverse kinematics reached it from none of the "
                             f"{min(len(ranked), max_ik_attempts)} best base poses", source=source)
    k, result, off, reached, error, attempt = fallback
    return Placement(base=(float(poses[k, 0]), float(poses[k, 1]), float(poses[k, 2])),
                     score=float(candidates.score[k]), joints=result.joints, joint_names=robot.joint_names,
                     ee_position=reached, position_error_m=error, approach_error_deg=off,
                     grasp_position=grasp, grasp_approach=wanted, candidates=candidates, obstacles=obstacles,
                     query_ms=(time.perf_counter() - started) * 1000, ik_attempts=attempt)
