"""The world frame: z up, from a given up vector, a sensor pose, or the dominant plane.

Affordance rules speak of z_world ("a plane whose normal is parallel to z_world"), but a
camera-frame cloud has no up. :func:`world_frame` turns one of three statements of it into
the 4x4 input-to-world transform that is applied to the cloud and recorded in the output.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wba_rules.errors import CloudError, FrameError, ParameterError
from wba_rules.input.cloud import Cloud
from wba_rules.params import as_rng

__all__ = ["WorldFrame", "parse_up", "load_pose", "rotation_between", "world_frame", "estimate_up"]

_AUTO_SAMPLE_POINTS = 50_000
_AUTO_DISTANCE_M = 0.02
_AUTO_HYPOTHESES = 512
_AUTO_SCORE_POINTS = 2000
_AUTO_MIN_FRACTION = 0.05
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


def estimate_up(cloud: Cloud, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """Up as the normal of the dominant plane, turned toward the sensor.

    The largest plane in a scan taken by a robot's head camera is the floor or the table it
    looks at; its normal, pointing to the side the sensor is on, is up. Walls can win in
    corridors: give ``--up`` or ``--pose`` there.
    """
    points = cloud.points
    if len(points) > _AUTO_SAMPLE_POINTS:
        points = points[rng.choice(len(points), _AUTO_SAMPLE_POINTS, replace=False)]
    if len(points) < 3:
        raise CloudError("too few points to estimate up (--up auto); give --up X,Y,Z", source=cloud.source)
    try:
        normal, inliers = _dominant_plane(points, rng)
    except CloudError as exc:
        raise CloudError(exc.message, source=cloud.source) from None
    fraction = len(inliers) / len(points)
    if fraction < _AUTO_MIN_FRACTION:
        raise CloudError(f"--up auto found no dominant plane (best has {fraction:.1%} of the points); "
                         "give --up X,Y,Z or --pose FILE", source=cloud.source)
    centroid = points[inliers].mean(axis=0)
    if np.dot(normal, cloud.sensor_origin_m - centroid) < 0:
        normal = -normal
    return normal, f"dominant plane with {fraction:.0%} of the points"


def _dominant_plane(points: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Seeded plane RANSAC on raw points (no normals needed): unit normal and inlier indices.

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
                rng: np.random.Generator | int | None = None) -> WorldFrame:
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
    """
    rng = as_rng(rng)
    if pose is not None:
        matrix = check_rigid(np.asarray(pose, dtype=np.float64), "pose")
        up_in_input = matrix[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        return WorldFrame(matrix, "pose", up_in_input, "sensor-to-world pose")
    if isinstance(up, str):
        up = parse_up(up)
    if up is None or isinstance(up, str):
        up_vector, detail = estimate_up(cloud, rng)
        method = "auto"
    else:
        up_vector, method, detail = check_up_vector(up), "vector", "given up vector"
    matrix = np.eye(4)
    matrix[:3, :3] = rotation_between(up_vector, np.array([0.0, 0.0, 1.0]))
    return WorldFrame(matrix, method, up_vector, detail)
