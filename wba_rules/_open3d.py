"""The one place that talks to Open3D.

Everything else in the package works on ``(N, 3)`` float64 numpy arrays in metres; this
module converts at the boundary. Open3D is imported lazily because importing it takes a
noticeable fraction of a second and ``wba --help`` should not pay for it.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["read_point_cloud", "estimate_normals", "segment_plane"]


@functools.cache
def _o3d():
    import open3d

    open3d.utility.set_verbosity_level(open3d.utility.VerbosityLevel.Error)
    return open3d


def _as_pcd(points: np.ndarray):
    o3d = _o3d()
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(points, dtype=np.float64)))


def read_point_cloud(path: str, file_format: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Decode a PCD or PLY file, keeping invalid (NaN) points in file order.

    Returns
    -------
    points : (N, 3) float64 array, in the file's units
    colors : (N, 3) float64 array in [0, 1], or None when the file has no colour
    """
    pcd = _o3d().io.read_point_cloud(path, format=file_format, remove_nan_points=False,
                                     remove_infinite_points=False)
    points = np.asarray(pcd.points, dtype=np.float64).copy()
    colors = np.asarray(pcd.colors, dtype=np.float64).copy() if pcd.has_colors() else None
    return points, colors


def estimate_normals(points: np.ndarray, radius_m: float, max_nn: int, sensor_m: np.ndarray) -> np.ndarray:
    """Unit normals from local PCA, each oriented toward ``sensor_m``; ``(N, 3)`` float64."""
    o3d = _o3d()
    pcd = _as_pcd(points)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius_m, max_nn=max_nn))
    pcd.orient_normals_towards_camera_location(np.asarray(sensor_m, dtype=np.float64))
    normals = np.asarray(pcd.normals, dtype=np.float64).copy()
    # Isolated points get a zero normal from Open3D; give them one that matches nothing.
    norm = np.linalg.norm(normals, axis=1)
    normals[norm < 0.5] = np.nan
    return normals


def segment_plane(points: np.ndarray, distance_threshold_m: float, iterations: int,
                  seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Open3D's plane RANSAC; returns ``(a, b, c, d)`` with a unit normal and the inlier indices."""
    o3d = _o3d()
    o3d.utility.random.seed(int(seed))
    model, inliers = _as_pcd(points).segment_plane(distance_threshold=distance_threshold_m,
                                                   ransac_n=3, num_iterations=iterations)
    return np.asarray(model, dtype=np.float64), np.asarray(inliers, dtype=np.int64)
