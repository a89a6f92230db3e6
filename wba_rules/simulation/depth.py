"""Depth images by ray casting in MuJoCo, with a Kinect-like noise model, merged into one cloud.

A pinhole camera (``DepthCamera``: image size, horizontal field of view, pose) casts one ray
per pixel with ``mujoco.mj_multiRay`` (static and moving geoms alike; the robot's own body
excluded when given). Each hit is perturbed along its ray by the depth error of a
Kinect-class sensor, sigma(z) = k z^2 with k = 1.6e-3 / m (Khoshelham and Elberink 2012,
about 4 cm at 5 m; :data:`wba_rules.perception.noise.KINECT_QUADRATIC_PER_M`), from a seeded
generator. Views taken from one standpoint with the head turned (several orientations, one
position) share their sensor position, so their clouds merge into one cloud with a known
sensor origin, as a robot panning its head registers its frames with known poses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wba_rules.perception.noise import KINECT_QUADRATIC_PER_M

__all__ = ["DepthCamera", "look_at", "ray_cast_cloud", "kinect_noise"]


@dataclass(frozen=True)
class DepthCamera:
    """A pinhole depth camera: ``width`` x ``height`` pixels, horizontal field of view in degrees,
    at ``position`` with the world-from-camera rotation ``rotation`` (x right, y down, z forward)."""

    position: tuple[float, float, float]
    rotation: np.ndarray
    width: int = 160
    height: int = 120
    fov_deg: float = 58.0  # a Kinect's horizontal field of view
    max_range_m: float = 8.0

    def ray_directions(self) -> np.ndarray:
        """Unit directions (H * W, 3) of the pixels' rays in the world frame, row by row."""
        f = 0.5 * self.width / np.tan(np.deg2rad(self.fov_deg) / 2)
        u, v = np.meshgrid(np.arange(self.width) + 0.5 - self.width / 2, np.arange(self.height) + 0.5 - self.height / 2)
        rays = np.column_stack([u.ravel() / f, v.ravel() / f, np.ones(u.size)])
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        return rays @ np.asarray(self.rotation, dtype=np.float64).T


def look_at(position, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """The world-from-camera rotation of a camera at ``position`` looking at ``target`` (optical axes)."""
    forward = np.asarray(target, dtype=np.float64) - np.asarray(position, dtype=np.float64)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, dtype=np.float64))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.column_stack([right, down, forward])


def kinect_noise(ranges: np.ndarray, rng: np.random.Generator, quadratic_per_m: float = KINECT_QUADRATIC_PER_M):
    """Range errors (N,) of a Kinect-class sensor: Gaussian with sigma = k r^2."""
    ranges = np.asarray(ranges, dtype=np.float64)
    return rng.normal(0.0, 1.0, len(ranges)) * quadratic_per_m * ranges**2


def ray_cast_cloud(model, data, cameras: list[DepthCamera], *, rng: np.random.Generator | int = 0,
                   noise: bool = True, exclude_body: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """The points (N, 3) the cameras see, in the world frame, and the geom id each ray hit.

    Every camera must stand at the same position (the views of one standpoint: see the module doc).
    """
    import mujoco

    rng = np.random.default_rng(rng)
    positions = {tuple(np.round(np.asarray(c.position, dtype=np.float64), 9)) for c in cameras}
    if len(positions) != 1:
        raise ValueError("the views must share one sensor position, the robot's standpoint")
    points, geoms = [], []
    for camera in cameras:
        rays = camera.ray_directions()
        n = len(rays)
        dist = np.full(n, -1.0)
        geomid = np.full(n, -1, dtype=np.int32)
        origin = np.asarray(camera.position, dtype=np.float64)
        mujoco.mj_multiRay(model, data, origin, rays.ravel().copy(), None, True, exclude_body, geomid, dist, None,
                           n, camera.max_range_m)
        hit = (geomid >= 0) & (dist > 0)
        ranges = dist[hit] + (kinect_noise(dist[hit], rng) if noise else 0.0)
        points.append(origin + rays[hit] * ranges[:, None])
        geoms.append(geomid[hit])
    return np.vstack(points), np.concatenate(geoms)
