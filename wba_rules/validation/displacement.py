"""How far a primitive moved, perceived from clouds before and after an action (strategy 3).

The primitive's inliers before the push are registered onto the cloud after it by ICP
(Open3D's point-to-point ICP, from no motion, with correspondences up to ``max_distance_m``),
and the displacement is how far that rigid motion carries the inliers' centroid. What a
surface does not constrain is not measured: a plane sliding within itself looks still, a
cylinder turning about its axis too; a push along a face's normal, or a lift, is seen. When
fewer than 30% of the inliers have a point of the cloud after within ``max_distance_m``
where they were (the object left the region, or was lifted away), the motion is larger than
ICP can follow: the displacement is reported as ``max_distance_m``, a lower bound
(``moved_beyond`` is set).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wba_rules.errors import ObservationError

__all__ = ["Displacement", "perceived_displacement"]

# Below this fraction of inliers with a neighbour after the action, ICP has nothing to follow.
_MIN_FITNESS = 0.3


@dataclass(frozen=True)
class Displacement:
    """The motion of a primitive's inliers: the distance, the translation of their centroid, ICP's
    fitness (the fraction of inliers matched) and rms, and whether it went beyond what ICP follows."""

    distance_m: float
    translation: tuple[float, float, float]
    fitness: float
    rms_m: float
    moved_beyond: bool = False


def perceived_displacement(before: np.ndarray, after: np.ndarray, *, max_distance_m: float = 0.1,
                           iterations: int = 50) -> Displacement:
    """The displacement of the points ``before`` (a primitive's inliers) into the cloud ``after``,
    both (N, 3) in one frame (metres)."""
    from wba_rules._open3d import _o3d

    before, after = (np.asarray(a, dtype=np.float64) for a in (before, after))
    for name, points in (("before", before), ("after", after)):
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 3 or not np.isfinite(points).all():
            raise ObservationError(f"expected at least 3 finite points (N, 3), got shape {points.shape}", source=name)
    if not (np.isfinite(max_distance_m) and max_distance_m > 0):
        raise ObservationError(f"must be a finite distance > 0, got {max_distance_m!r}", source="max_distance_m")
    o3d = _o3d()
    source = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(before))
    target = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(after))
    registration = o3d.pipelines.registration
    # judged before ICP moves anything: ICP can drag a face onto the floor it stood on
    start = registration.evaluate_registration(source, target, max_distance_m, np.eye(4))
    if start.fitness < _MIN_FITNESS:
        return Displacement(float(max_distance_m), (float("nan"),) * 3, float(start.fitness),
                            float(start.inlier_rmse), True)
    result = o3d.pipelines.registration.registration_icp(
        source, target, max_distance_m, np.eye(4), o3d.pipelines.registration.TransformationEstimationPointToPoint(),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=iterations))
    centroid = before.mean(axis=0)
    moved = result.transformation[:3, :3] @ centroid + result.transformation[:3, 3]
    translation = moved - centroid
    return Displacement(float(np.linalg.norm(translation)), tuple(float(v) for v in translation),
                        float(result.fitness), float(result.inlier_rmse))
