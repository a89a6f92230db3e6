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

from wba_rules.errors import CloudError, FrameError, FrameWarning, ParameterError
from wba_rules.input.cloud import Cloud
from wba_rules.params import as_rng

__all__ = ["WorldFrame", "parse_up", "load_pose", "rotation_between", "world_frame", "estimate_up"]

_AUTO_SAMPLE_POINTS = 50_000
_AUTO_DISTANCE_M = 0.02
_AUTO_HYPOTHESES = 512
_AUTO_SCORE_POINTS = 2000
_AUTO_MIN_FRACTION = 0.05
_AUTO_ROUNDS = 12         # planes found one after another; parallel ones count as one direction
_PARALLEL_COS = np.cos(np.deg2rad(10.0))
_AUTO_MIN_PLANE = 0.01    # smaller planes end the search (a direction needs _AUTO_MIN_FRACTION in all)
_CAMERA_VIEW_DEG = 45.0   # a cloud whose median point is this close to +z is taken to be in a camera frame
_CAMERA_PRIOR_DEG = 35.0  # spread of up about the camera's -y for a roughly level sensor
_HEAD_ON_DEG = 20.0       # a plane this close to facing the sensor is likely a wall it looks at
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
    table. In other frames the largest direction wins. A new direction that may lead (half the
    weight of the best so far) must be a surface (:func:`_is_surface`), not a band across the
    steps of a staircase; one that is not keeps its points and is taken only if nothing else is.
    The detail says how far ahead the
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
    candidates = []  # (score, support, normal, angle from -y)
    strips = []  # the same, of planes whose points are no surface of theirs (_is_surface)
    # quantised depths make a surface seen obliquely a stack of slabs, each a strip facing the sensor
    tree = _sample_tree(points) if cloud.depth_step == 0 else None
    left = np.arange(len(points))
    for _ in range(_AUTO_ROUNDS):
        if len(left) < 3:
            break
        try:
            normal, inliers = _dominant_plane(points[left], rng, np.array([c[2] for c in strips]).reshape(-1, 3))
        except CloudError as exc:
            if candidates or strips:
                break
            raise CloudError(exc.message, source=cloud.source) from None
        support = len(inliers) / len(points)
        if support < _AUTO_MIN_PLANE and (candidates or strips):
            break
        centroid = points[left[inliers]].mean(axis=0)
        if np.dot(normal, cloud.sensor_origin_m - centroid) < 0:
            normal = -normal
        twin = next((k for k, c in enumerate(candidates) if abs(float(np.dot(c[2], normal))) > _PARALLEL_COS), None)
        if twin is not None:  # a parallel plane (a depth step of the same wall, a second table): one direction
            score, total, kept, angle = candidates[twin]
            candidates[twin] = (score * (total + support) / total, total + support, kept, angle)
            left = np.delete(left, inliers)
            continue
        angle = float(np.degrees(np.arccos(np.clip(abs(float(np.dot(normal, axis))), 0.0, 1.0))))
        weight = float(np.exp(-angle**2 / (2 * _CAMERA_PRIOR_DEG**2))) if camera else 1.0
        # a new direction that may lead: its points must be a surface of it
        leads = support * weight >= _SURFACE_TESTED * max((c[0] for c in candidates), default=0.0)
        if tree is not None and leads and not _is_surface(points, left[inliers], normal, tree):
            # strips of the surfaces one band crosses: a direction only if nothing else is; its points
            # stay, for the planes they lie on, and the planes after it are sought in other directions
            strips.append((support * weight, support, normal, angle))
            continue
        left = np.delete(left, inliers)
        candidates.append((support * weight, support, normal, angle))
    candidates = candidates or strips
    best = max(candidates, key=lambda c: c[0])
    if best[1] < _AUTO_MIN_FRACTION:
        raise CloudError(f"--up auto found no dominant plane (best has {best[1]:.1%} of the points); "
                         "give --up X,Y,Z or --pose FILE", source=cloud.source)
    runner = max((c[0] for c in candidates if c is not best), default=0.0)
    margin = best[0] / (best[0] + runner)
    detail = f"plane with {best[1]:.0%} of the points"
    if camera:
        detail += f", {best[3]:.0f} deg from the " + ("cameras' mean up" if prior is not None else "camera's y axis")
    detail += f"; {margin:.0%} of the weight of the two best directions"
    view = np.median(points, axis=0) - cloud.sensor_origin_m
    head_on = float(np.dot(best[2], -view / max(np.linalg.norm(view), 1e-12))) > np.cos(np.deg2rad(_HEAD_ON_DEG))
    if margin < _AUTO_SURE or (head_on and not camera):
        why = "another direction comes close" if margin < _AUTO_SURE \
            else "the chosen plane faces the sensor head-on (it may be a wall)"
        warnings.warn(FrameWarning(f"{cloud.source}: --up auto is unsure: {why} ({detail}); "
                                   "give --up X,Y,Z or --pose FILE to be sure"), stacklevel=3)
    return best[2], detail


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
    _, near = tree.query(points[probes], k=_SURFACE_NEIGHBOURS)
    patches = points[near] - points[near].mean(axis=1, keepdims=True)
    local = np.linalg.eigh(np.matmul(patches.transpose(0, 2, 1), patches))[1][:, :, 0]
    cosine = np.abs(local @ normal)
    return bool(np.median(cosine) >= np.cos(np.deg2rad(_SURFACE_DEG)))


def _dominant_plane(points: np.ndarray, rng: np.random.Generator,
                    excluded: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Seeded plane RANSAC on raw points (no normals needed): unit normal and inlier indices;
    no hypothesis within 10 degrees of a direction of ``excluded`` (K, 3) is taken.

    Open3D's segment_plane is not used here: it returns slightly different planes from call
    to call with the same seed, and a different up moves every voxel of the extraction.
    """
    triples = points[rng.integers(len(points), size=(_AUTO_HYPOTHESES, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    valid = length > 1e-12
    if not valid.any():
        raise CloudError("--up auto found no plane: the points are collinear or coincide", source="cloud")
    normals = normals / np.where(valid, length, 1.0)[:, None]
    if excluded is not None and len(excluded):
        valid &= (np.abs(normals @ excluded.T) <= _PARALLEL_COS).all(axis=1)
        if not valid.any():
            raise CloudError("--up auto found no plane in another direction", source="cloud")
    offsets = np.einsum("ij,ij->i", normals, triples[:, 0])
    subset = points[rng.choice(len(points), min(len(points), _AUTO_SCORE_POINTS), replace=False)]
    counts = (np.abs(subset @ normals.T - offsets) < _AUTO_DISTANCE_M).sum(axis=0)
    best = int(np.argmax(np.where(valid, counts, -1)))
    inliers = np.flatnonzero(np.abs(points @ normals[best] - offsets[best]) < _AUTO_DISTANCE_M)
    if len(inliers) < 3:
        return normals[best], inliers
    # Total least squares on the inliers, and the inliers of that refined plane.
    centroid = points[inliers].mean(axis=0)
    normal = np.linalg.svd(points[inliers] - centroid, full_matrices=False)[2][2]
    return normal, np.flatnonzero(np.abs((points - centroid) @ normal) < _AUTO_DISTANCE_M)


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
