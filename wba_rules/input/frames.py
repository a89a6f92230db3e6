"""The world frame: z up, from a given up vector, a sensor pose, or the dominant plane.

Affordance rules speak of z_world ("a plane whose normal is parallel to z_world"), but a
camera-frame cloud has no up. :func:`world_frame` turns one of three statements of it into
the 4x4 input-to-world transform that is applied to the cloud and recorded in the output.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wba_rules._columns import minus, take_rows
from wba_rules.errors import CloudError, FrameError, FrameWarning, ParameterError
from wba_rules.input.cloud import Cloud
from wba_rules.params import as_rng

__all__ = ["WorldFrame", "parse_up", "load_pose", "rotation_between", "world_frame", "estimate_up"]

_AUTO_SAMPLE_POINTS = 50_000
_AUTO_DISTANCE_M = 0.02
_AUTO_HYPOTHESES = 512
_AUTO_SCORE_POINTS = 2000
_AUTO_NEIGHBOURS = 16     # a hypothesis's second and third points are among the first's nearest
_AUTO_MIN_FRACTION = 0.05
_AUTO_ROUNDS = 12         # planes found one after another; parallel ones count as one direction
_PARALLEL_COS = np.cos(np.deg2rad(10.0))
_AUTO_MIN_PLANE = 0.01    # smaller planes end the search (a direction needs _AUTO_MIN_FRACTION in all)
_CAMERA_VIEW_DEG = 45.0   # a cloud whose median point is this close to +z is taken to be in a camera frame
_CAMERA_PRIOR_DEG = 35.0  # spread of up about the camera's -y for a roughly level sensor
_HEAD_ON_DEG = 20.0       # a plane this close to facing the sensor is likely a wall it looks at
_AUTO_REFINE_STEPS = 30   # weighted total least squares on the band, while it moves
_AUTO_NEAR, _AUTO_NEAR_EVERY = 5.0, 3   # the refinement's points: within 5 band half-widths, every 3 steps
_AUTO_SETTLED = 1e-6      # the refinement stops when the normal turns and the plane moves by less (rad, m)
_TUKEY = 4.685            # Tukey's biweight constant, in robust spreads (95% efficiency under Gaussian noise)
_FLOOR_SHARE = 0.5        # a direction's normal is its lowest plane's among those this share of its largest
_AUTO_SURE = 0.7          # below this share of the two best directions' weight, --up auto warns
# A plane's inliers must be a surface of that plane: the local normals of this many of them, each from its
# nearest sample points, lie within this angle of the plane's normal (their median).
_SURFACE_PROBES = 200
_SURFACE_NEIGHBOURS = 48
_SURFACE_DEG = 15.0
_SURFACE_TESTED = 0.5  # a new direction is tested when its weight is at least this share of the best one's
_RIGID_TOLERANCE = 1e-4


@dataclass(frozen=True, eq=False)
class WorldFrame:
    """How the input cloud was placed in the world.

    Attributes
    ----------
    world_from_input : (4, 4) float64 array
        Homogeneous transform taking input-frame points to world points (z up).
    method : {"vector", "pose", "auto"}
        Which statement of up was used.
    up_in_input : (3,) float64 array
        The unit up direction in the input frame.
    detail : str
        How it was obtained, for the output record (e.g. the auto plane's support).
    """

    world_from_input: np.ndarray
    method: str
    up_in_input: np.ndarray
    detail: str = ""

    def translated(self, t: np.ndarray, note: str) -> "WorldFrame":
        """This frame followed by a translation ``t`` of the world, ``note`` added to the detail."""
        world_from_input = self.world_from_input.copy()
        world_from_input[:3, 3] += np.asarray(t, dtype=np.float64)
        return WorldFrame(world_from_input, self.method, self.up_in_input, f"{self.detail}; {note}" if self.detail
                          else note)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform ``(N, 3)`` input points to the world frame."""
        rotation, translation = self.world_from_input[:3, :3], self.world_from_input[:3, 3]
        return points @ rotation.T + translation


def parse_up(text: str) -> np.ndarray | str:
    """``"auto"`` or a comma-separated vector ``"X,Y,Z"`` (normalized); ParameterError otherwise."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        vector = np.array([float(v) for v in text.split(",")], dtype=np.float64)
    except ValueError:
        raise ParameterError(f"expected 'auto' or X,Y,Z, got {text!r}", source="up") from None
    return check_up_vector(vector)


def check_up_vector(vector: np.ndarray) -> np.ndarray:
    vector = np.asarray(vector, dtype=np.float64)
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ParameterError(f"expected three finite numbers X,Y,Z, got {vector.tolist()}", source="up")
    norm = float(np.linalg.norm(vector))
    if norm < 1e-12:
        raise ParameterError(f"the vector {','.join(f'{v:g}' for v in vector)} has zero length", source="up")
    return vector / norm


def load_pose(path: str | Path) -> np.ndarray:
    """A 4x4 sensor-to-world rigid transform from a text file (16 numbers) or a ``.npy``."""
    path = Path(path)
    if not path.is_file():
        raise FrameError("no such pose file", source=str(path))
    try:
        matrix = (np.load(path, allow_pickle=False) if path.suffix == ".npy"
                  else np.loadtxt(path, comments="#", ndmin=2)).astype(np.float64)
    except (ValueError, OSError) as exc:
        raise FrameError(f"not a pose matrix: {str(exc).splitlines()[0]}", source=str(path)) from None
    if matrix.size != 16:
        raise FrameError(f"expected a 4x4 matrix (16 numbers), found {matrix.size}", source=str(path))
    return check_rigid(matrix.reshape(4, 4), str(path))


def check_rigid(matrix: np.ndarray, source: str) -> np.ndarray:
    if not np.isfinite(matrix).all():
        raise FrameError("the pose has NaN or infinite entries", source=source)
    if not np.allclose(matrix[3], [0, 0, 0, 1], atol=_RIGID_TOLERANCE):
        raise FrameError(f"the last row is {matrix[3].tolist()}, not [0, 0, 0, 1]", source=source)
    rotation = matrix[:3, :3]
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=_RIGID_TOLERANCE) or np.linalg.det(rotation) < 0:
        raise FrameError("the upper-left 3x3 block is not a rotation (a rigid pose is required; "
                         "scale the points with --units instead)", source=source)
    return matrix


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``; (3, 3)."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    axis = np.cross(a, b)
    sin, cos = np.linalg.norm(axis), float(np.dot(a, b))
    if sin < 1e-12:
        if cos > 0:
            return np.eye(3)
        # Opposite vectors: turn half a circle about any axis perpendicular to a.
        helper = np.eye(3)[np.argmin(np.abs(a))]
        k = np.cross(a, helper)
        k /= np.linalg.norm(k)
        return 2.0 * np.outer(k, k) - np.eye(3)
    k = axis / sin
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + sin * skew + (1 - cos) * skew @ skew


def _looks_like_camera_frame(cloud: Cloud, points: np.ndarray) -> bool:
    """A camera optical frame (REP-103: z forward, y down, x right) with the sensor at its origin."""
    if np.linalg.norm(cloud.sensor_origin_m) > 1e-9:
        return False
    view = np.median(points, axis=0)
    return bool(view[2] > 0 and view[2] >= np.cos(np.deg2rad(_CAMERA_VIEW_DEG)) * np.linalg.norm(view))


def estimate_up(cloud: Cloud, rng: np.random.Generator, prior: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """Up as the normal of a large plane, turned toward the sensor, and how sure that is.

    The largest planes of a scan are found one after another; parallel ones (a second table,
    the depth steps of one far wall) add up as one direction. In a camera optical frame (the
    sensor at the origin, looking along +z) a sensor level in roll has up along its y axis:
    -y in the REP-103 convention (y down), +y for a camera mounted upside down or a driver
    that writes y up (the SICK time-of-flight scan). Each direction's support is weighted by
    ``exp(-a**2 / (2 * 35deg**2))`` for the angle a between its normal and the y axis, so the
    far wall a camera faces (whose normal is the viewing axis) loses to a smaller floor or
    table. In other frames the largest direction wins. A direction that may lead (half the
    weight of the best so far), new or grown by a parallel plane, must be a surface
    (:func:`_is_surface`), not a band across the steps of a staircase; one that is not keeps its
    points and is taken only if nothing else is. Each plane comes from :func:`_dominant_plane`
    (local hypotheses, ranked as directions are, refined until they stop moving); a direction's
    normal and sign are :class:`_Direction`'s. The detail says how far ahead the
    winner is; a :class:`~wba_rules.errors.FrameWarning` says when the second direction comes
    close, or when, with no camera frame to go by, the winner faces the sensor head-on.

    ``prior`` replaces the camera's y axis with a known rough up: for frames registered into one
    cloud, the mean of the cameras' -y axes in the fixed frame.
    """
    points = cloud.points
    if len(points) > _AUTO_SAMPLE_POINTS:
        points = points[rng.choice(len(points), _AUTO_SAMPLE_POINTS, replace=False)]
    if len(points) < 3:
        raise CloudError("too few points to estimate up (--up auto); give --up X,Y,Z", source=cloud.source)
    camera = prior is not None or _looks_like_camera_frame(cloud, points)
    axis = np.array([0.0, 1.0, 0.0]) if prior is None else check_up_vector(prior)

    def weight(direction: _Direction) -> float:
        return float(_prior_weight(direction.normal, axis)) if camera else 1.0

    candidates: list[_Direction] = []
    strips: list[_Direction] = []  # planes whose points are no surface of theirs (_is_surface)
    tree = _sample_tree(points)
    left = np.arange(len(points))
    for _ in range(_AUTO_ROUNDS):
        if len(left) < 3:
            break
        try:
            refused = np.array([d.normal for d in strips]).reshape(-1, 3)
            normal, inliers = _dominant_plane(points, left, tree, rng, refused, axis if camera else None,
                                              robust=cloud.depth_step == 0)
        except CloudError as exc:
            if candidates or strips:
                break
            raise CloudError(exc.message, source=cloud.source) from None
        if len(inliers) / len(points) < _AUTO_MIN_PLANE and (candidates or strips):
            break
        plane = _Plane.of(points[left[inliers]], normal, cloud.sensor_origin_m, len(points))
        # a parallel plane (a depth step of the same wall, a second table, the floor under a table) adds to
        # its direction
        twin = next((d for d in candidates if abs(float(d.normal @ plane.normal)) > _PARALLEL_COS), None)
        grown = _Direction([plane]) if twin is None else twin.joined(plane)
        best_other = max((weight(d) * d.support for d in candidates if d is not twin), default=0.0)
        # a direction that may lead, new or grown: the plane's points must be a surface of it
        leads = weight(grown) * grown.support >= _SURFACE_TESTED * best_other
        # quantised depths make a surface seen obliquely a stack of slabs, each a strip facing the sensor
        if cloud.depth_step == 0 and leads and not _is_surface(points, left[inliers], plane.normal, tree):
            # strips of the surfaces one band crosses: a direction only if nothing else is; its points
            # stay, for the planes they lie on, and the planes after it are sought in other directions
            strips.append(_Direction([plane]))
            continue
        left = np.delete(left, inliers)
        candidates = [grown if d is twin else d for d in candidates] + ([grown] if twin is None else [])
    candidates = candidates or strips
    scores = [weight(d) * d.support for d in candidates]
    best = candidates[int(np.argmax(scores))]
    if best.support < _AUTO_MIN_FRACTION:
        raise CloudError(f"--up auto found no dominant plane (best has {best.support:.1%} of the points); "
                         "give --up X,Y,Z or --pose FILE", source=cloud.source)
    runner = max((score for d, score in zip(candidates, scores) if d is not best), default=0.0)
    margin = max(scores) / (max(scores) + runner)
    detail = f"plane with {best.support:.0%} of the points"
    if camera:
        detail += f", {float(_angle_deg(best.normal, axis)):.0f} deg from the " + ("cameras' mean up" if prior is not None else "camera's y axis")
    detail += f"; {margin:.0%} of the weight of the two best directions"
    view = np.median(points, axis=0) - cloud.sensor_origin_m
    head_on = float(np.dot(best.normal, -view / max(np.linalg.norm(view), 1e-12))) > np.cos(np.deg2rad(_HEAD_ON_DEG))
    if margin < _AUTO_SURE or (head_on and not camera):
        why = "another direction comes close" if margin < _AUTO_SURE \
            else "the chosen plane faces the sensor head-on (it may be a wall)"
        warnings.warn(FrameWarning(f"{cloud.source}: --up auto is unsure: {why} ({detail}); "
                                   "give --up X,Y,Z or --pose FILE to be sure"), stacklevel=3)
    return best.normal, detail


@dataclass(frozen=True, eq=False)
class _Plane:
    """One plane :func:`estimate_up` found: its unit normal turned toward the sensor, its share of the sample, and
    its centroid's offset from the sensor."""

    normal: np.ndarray
    support: float
    offset: np.ndarray

    @classmethod
    def of(cls, points: np.ndarray, normal: np.ndarray, sensor: np.ndarray, sample: int) -> "_Plane":
        """The plane of ``points`` (its inliers) along unit ``normal``, seen from ``sensor``, of a ``sample``."""
        offset = points.mean(axis=0) - sensor
        return cls(normal if float(normal @ offset) <= 0 else -normal, len(points) / sample, offset)


@dataclass(frozen=True, eq=False)
class _Direction:
    """Parallel planes, and the normal they share: that of the lowest of those at least half as large as the
    largest (a floor, under the tables on it), whose refinement converges to the same plane whatever the seed.

    A normal pooled over the planes (the least eigenvector of their scatters summed) moved with the set of
    small planes each seed happened to add: on the NYU frame by 2.3 degrees over 16 seeds, against 0.04 for
    the largest plane's. The largest is not always the floor: office1's desk tops, quantised at 3-4 m, lean by
    4-10 degrees from its floor and hold as many points. Its sign is the side most of their points face the
    sensor from: a floor and the table tops on it face up, the underside of a shelf above the sensor faces
    down; the first plane found (which gave the sign before) can be either.
    """

    planes: list[_Plane]

    @property
    def support(self) -> float:
        return float(sum(p.support for p in self.planes))

    @property
    def normal(self) -> np.ndarray:
        largest = max(self.planes, key=lambda p: p.support)
        vote = sum(p.support * np.sign(float(p.normal @ largest.normal)) for p in self.planes)
        up = largest.normal if vote >= 0 else -largest.normal
        large = [p for p in self.planes if p.support >= _FLOOR_SHARE * largest.support]
        lowest = min(large, key=lambda p: float(p.offset @ up))
        return lowest.normal if float(lowest.normal @ up) >= 0 else -lowest.normal

    def joined(self, plane: _Plane) -> "_Direction":
        return _Direction([*self.planes, plane])


def _prior_weight(normal: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """How near a rough up ``axis`` each unit normal (3,) or (K, 3) lies: exp(-a^2 / (2 * 35deg^2)) for the angle a
    between them (:func:`_angle_deg`)."""
    return np.exp(-_angle_deg(normal, axis) ** 2 / (2 * _CAMERA_PRIOR_DEG**2))


def _angle_deg(normal: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The angle in degrees between each unit normal (3,) or (K, 3) and ``axis``, either way round."""
    return np.degrees(np.arccos(np.clip(np.abs(np.asarray(normal) @ axis), 0.0, 1.0)))


def _sample_tree(points: np.ndarray):
    from scipy.spatial import cKDTree

    return cKDTree(points)


def _is_surface(points: np.ndarray, inliers: np.ndarray, normal: np.ndarray, tree) -> bool:
    """Whether the points within the distance of a plane lie on a surface of that plane.

    A band 2 * ``_AUTO_DISTANCE_M`` thick that cuts a staircase along its pitch, through every
    nosing, holds the front strip of each tread and the top of each riser: more points than the
    floor itself when the steps fill the view (the stair-perception frame 0001: 51% against 16%).
    Those strips face up or forward, not along the band's normal: their local normals (from the
    ``_SURFACE_NEIGHBOURS`` nearest points) lie 21-28 degrees from it there (the median over evenly
    spaced inliers), those of the shared scans' floors, walls and table tops 3-9 degrees. The
    median must be within ``_SURFACE_DEG``.
    """
    if len(inliers) < _SURFACE_NEIGHBOURS:
        return True
    probes = inliers[np.linspace(0, len(inliers) - 1, min(_SURFACE_PROBES, len(inliers))).astype(np.int64)]
    _, near = tree.query(take_rows(points, probes), k=_SURFACE_NEIGHBOURS)
    patches = take_rows(points, near)
    patches = patches - patches.mean(axis=1, keepdims=True)
    local = np.linalg.eigh(np.matmul(patches.transpose(0, 2, 1), patches))[1][:, :, 0]
    cosine = np.abs(local @ normal)
    return bool(np.median(cosine) >= np.cos(np.deg2rad(_SURFACE_DEG)))


def _dominant_plane(sample: np.ndarray, left: np.ndarray, tree, rng: np.random.Generator,
                    excluded: np.ndarray | None = None, prior: np.ndarray | None = None,
                    robust: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Seeded plane RANSAC on the ``left`` points of ``sample`` (no normals needed): unit normal and inlier
    indices (into ``sample[left]``); no hypothesis within 10 degrees of a direction of ``excluded`` (K, 3) is taken.

    Each hypothesis is the plane through a point and two of its ``_AUTO_NEIGHBOURS`` nearest (``tree`` is over
    ``sample``), as Algorithm 1's samples are local: a surface holding a share s of the points is then drawn with
    probability s, not s^3 (three points drawn anywhere), and a floor of 6% under the depth steps of a far wall
    is found; drawn anywhere, a plane near the camera's y axis was a band across those steps.

    With a rough up ``prior``, the hypotheses are ranked by their inliers times :func:`_prior_weight`, the
    score :func:`estimate_up` chooses a direction by: a camera's floor is then found before the walls and
    the depth steps of a far wall it faces (``office1``: 60 slabs), not after them. The winner is refined
    by total least squares over its band, each point weighted by Tukey's biweight at ``_TUKEY`` robust
    spreads of the band (``robust``; on quantised depths, whose band is slabs rather than a peak about the
    plane, all alike), until the plane stops moving: refined once, it kept some of the tilt of the
    hypothesis it started from, and up moved by up to 2.5 degrees with the seed.

    Open3D's segment_plane is not used here: it returns slightly different planes from call
    to call with the same seed, and a different up moves every voxel of the extraction.
    """
    points = take_rows(sample, left)
    alive = np.zeros(len(sample), dtype=bool)
    alive[left] = True
    seeds = left[rng.integers(len(left), size=_AUTO_HYPOTHESES)]
    _, near = tree.query(take_rows(sample, seeds), k=min(_AUTO_NEIGHBOURS + 1, len(sample)))
    near = near.reshape(len(seeds), -1)
    usable = alive[near] & (near != seeds[:, None])
    # two of the live neighbours at random: the largest of random keys, the dead ones keyed below any
    pick = np.argsort(np.where(usable, rng.random(near.shape), -1.0), axis=1)[:, ::-1][:, :2]
    triples = sample[np.column_stack([seeds, np.take_along_axis(near, pick, axis=1)])]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    valid = (length > 1e-12) & (usable.sum(axis=1) >= 2)
    if not valid.any():
        raise CloudError("--up auto found no plane: the points are collinear or coincide", source="cloud")
    normals = normals / np.where(valid, length, 1.0)[:, None]
    if excluded is not None and len(excluded):
        valid &= (np.abs(normals @ excluded.T) <= _PARALLEL_COS).all(axis=1)
        if not valid.any():
            raise CloudError("--up auto found no plane in another direction", source="cloud")
    offsets = np.einsum("ij,ij->i", normals, triples[:, 0])
    subset = points[rng.choice(len(points), min(len(points), _AUTO_SCORE_POINTS), replace=False)]
    # in place: the (points, hypotheses) distances are the stage's largest array, and allocating it three times
    # cost more than the arithmetic
    distances = subset @ normals.T
    distances -= offsets
    counts = (np.abs(distances, out=distances) < _AUTO_DISTANCE_M).sum(axis=0)
    scores = counts * _prior_weight(normals, prior) if prior is not None else counts
    best = int(np.argmax(np.where(valid, scores, -1)))
    normal, origin = normals[best], triples[best, 0]
    # on all the points: refined on every fifth, it was two to three times faster and moved stair-perception
    # 0000's up by 3.5 degrees over the seeds
    for step in range(_AUTO_REFINE_STEPS):
        if step % _AUTO_NEAR_EVERY == 0:
            # the band moves by millimetres a step: the points near it, found again every few steps, hold it; a
            # wide margin found without subtracting the origin from every point (in less than half the time), as the
            # band itself is measured exactly below
            level = float(origin @ normal)
            near_plane = take_rows(points, np.abs(points @ normal - level) < _AUTO_NEAR * _AUTO_DISTANCE_M)
        distance = minus(near_plane, origin) @ normal
        near = np.abs(distance) < _AUTO_DISTANCE_M
        if near.sum() < 3:
            break
        band, distance = take_rows(near_plane, near), take_rows(distance, near)
        # Tukey's biweight at a few robust spreads of the band's distances: the strips of other surfaces a band
        # cuts (a riser under a tread's front edge) lie across it, not about its middle, and count for little;
        # on quantised depths the band is slabs, not a peak about the plane, and its points count alike
        if robust:
            scale = _TUKEY * max(1.4826 * float(np.median(np.abs(distance - np.median(distance)))), 1e-6)
            weight = np.clip(1.0 - (distance / scale) ** 2, 0.0, None) ** 2
        else:
            weight = np.ones(len(band))
        if weight.sum() <= 0:
            break
        centroid = weight @ band / weight.sum()
        centred = (band - centroid) * np.sqrt(weight)[:, None]
        refined = np.linalg.eigh(centred.T @ centred)[1][:, 0]
        refined = refined if refined @ normal >= 0 else -refined
        if excluded is not None and len(excluded) and (np.abs(excluded @ refined) > _PARALLEL_COS).any():
            break  # refined back into a direction already refused: a band across a staircase drifts to the last
        moved = float(np.linalg.norm(refined - normal)) + abs(float((centroid - origin) @ refined))
        normal, origin = refined, centroid
        if moved < _AUTO_SETTLED:
            break
    inliers = np.flatnonzero(np.abs(minus(points, origin) @ normal) < _AUTO_DISTANCE_M)
    return normal, inliers


def world_frame(cloud: Cloud, *, up: np.ndarray | str | None = "auto", pose: np.ndarray | None = None,
                rng: np.random.Generator | int | None = None, up_prior: np.ndarray | None = None) -> WorldFrame:
    """The input-to-world transform from exactly one of ``up`` and ``pose``.

    Parameters
    ----------
    up : (3,) array_like, "auto" or None
        The up direction in the cloud's frame. The world frame is the smallest rotation
        taking it to +z, about the cloud's origin.
    pose : (4, 4) array_like, optional
        Sensor-to-world rigid transform; used as is and takes precedence over ``up``.
    rng : numpy Generator, int seed >= 0 or None
        Randomness for ``up="auto"``; checked whatever ``up`` is, so a bad seed fails here
        rather than later in the extraction that reuses it.
    up_prior : (3,) array_like, optional
        For ``up="auto"``: a rough up to prefer planes near (see :func:`estimate_up`).
    """
    rng = as_rng(rng)
    if pose is not None:
        matrix = check_rigid(np.asarray(pose, dtype=np.float64), "pose")
        up_in_input = matrix[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        return WorldFrame(matrix, "pose", up_in_input, "sensor-to-world pose")
    if isinstance(up, str):
        up = parse_up(up)
    if up is None or isinstance(up, str):
        up_vector, detail = estimate_up(cloud, rng, up_prior)
        method = "auto"
    else:
        up_vector, method, detail = check_up_vector(up), "vector", "given up vector"
    matrix = np.eye(4)
    matrix[:3, :3] = rotation_between(up_vector, np.array([0.0, 0.0, 1.0]))
    return WorldFrame(matrix, method, up_vector, detail)
