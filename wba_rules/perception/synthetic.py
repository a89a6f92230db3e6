"""Synthetic scenes with ground truth, for tests and benchmarks.

A scene is what one depth sensor sees: only the surface facing the sensor is sampled
(single view), with Gaussian noise, clutter blobs and uniform outliers. Every point carries
the label of the ground-truth primitive it was sampled from (-1 for clutter and outliers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wba_rules.perception.fitting import orthonormal_basis

__all__ = ["GroundTruth", "Scene", "plane_patch", "cylinder_surface", "sphere_surface", "make_scene",
           "scaled_scene"]


@dataclass(frozen=True)
class GroundTruth:
    """One true primitive: its type and model (``normal``/``offset``, ``point``/``axis``/``radius``,
    ``center``/``radius``), in metres."""

    type: str
    model: dict


@dataclass(frozen=True, eq=False)
class Scene:
    points: np.ndarray   # (N, 3) metres, world frame (z up)
    labels: np.ndarray   # (N,) index into truths, -1 for clutter and outliers
    truths: tuple[GroundTruth, ...]
    sensor: np.ndarray   # (3,)


def _facing(points: np.ndarray, normals: np.ndarray, sensor: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", normals, sensor - points) > 0


def plane_patch(rng: np.random.Generator, center, normal, size_m: tuple[float, float], spacing_m: float,
                noise_m: float) -> tuple[np.ndarray, GroundTruth]:
    """A rectangle of ``size_m`` on the plane through ``center`` with unit ``normal``."""
    center, normal = np.asarray(center, float), np.asarray(normal, float) / np.linalg.norm(normal)
    e1, e2 = orthonormal_basis(normal)
    count = max(3, int(size_m[0] * size_m[1] / spacing_m**2))
    uv = rng.uniform(-0.5, 0.5, size=(count, 2)) * size_m
    points = center + uv[:, :1] * e1 + uv[:, 1:] * e2 + rng.normal(0, noise_m, (count, 1)) * normal
    return points, GroundTruth("plane", {"normal": normal, "offset": -float(normal @ center)})


def cylinder_surface(rng: np.random.Generator, base, axis, radius_m: float, length_m: float, spacing_m: float,
                     noise_m: float, sensor) -> tuple[np.ndarray, GroundTruth]:
    """The half of a cylinder's side that faces ``sensor``."""
    base, axis = np.asarray(base, float), np.asarray(axis, float) / np.linalg.norm(axis)
    e1, e2 = orthonormal_basis(axis)
    count = max(5, int(2 * np.pi * radius_m * length_m / spacing_m**2))
    theta = rng.uniform(0, 2 * np.pi, count)
    t = rng.uniform(0, length_m, count)
    radial = np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2
    points = base + t[:, None] * axis + (radius_m + rng.normal(0, noise_m, count))[:, None] * radial
    visible = _facing(points, radial, np.asarray(sensor, float))
    middle = base + axis * length_m / 2
    return points[visible], GroundTruth("cylinder", {"point": middle, "axis": axis, "radius": radius_m,
                                                     "length": length_m})


def sphere_surface(rng: np.random.Generator, center, radius_m: float, spacing_m: float, noise_m: float,
                   sensor) -> tuple[np.ndarray, GroundTruth]:
    """The cap of a sphere that faces ``sensor``."""
    center = np.asarray(center, float)
    count = max(4, int(4 * np.pi * radius_m**2 / spacing_m**2))
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    points = center + (radius_m + rng.normal(0, noise_m, count))[:, None] * direction
    visible = _facing(points, direction, np.asarray(sensor, float))
    return points[visible], GroundTruth("sphere", {"center": center, "radius": radius_m})


def make_scene(rng: np.random.Generator | int | None = 0, *, noise_m: float = 0.002, spacing_m: float = 0.005,
               clutter_blobs: int = 4, outlier_fraction: float = 0.01) -> Scene:
    """A room corner seen from a head camera: floor, wall, a table top, two upright
    cylinders (a bin, a bottle), a horizontal rail, and two balls; with clutter and outliers.

    Sizes and poses are jittered by ``rng``; objects do not overlap.
    """
    rng = np.random.default_rng(rng)
    sensor = np.array([0.0, 0.0, 1.4])
    parts: list[np.ndarray] = []
    truths: list[GroundTruth] = []

    def add(sample: tuple[np.ndarray, GroundTruth]) -> None:
        parts.append(sample[0])
        truths.append(sample[1])

    jitter = lambda scale: rng.uniform(-scale, scale)  # noqa: E731
    add(plane_patch(rng, [0, 1.4, 0], [0, 0, 1], (1.8, 1.6), spacing_m, noise_m))                      # floor
    add(plane_patch(rng, [0, 2.25, 0.6], [0, -1, 0], (1.8, 1.1), spacing_m, noise_m))                  # wall
    tilt = np.array([jitter(0.05), jitter(0.05), 1.0])
    add(plane_patch(rng, [-0.45, 1.0, 0.7 + jitter(0.05)], tilt, (0.5, 0.4), spacing_m, noise_m))        # table top
    add(cylinder_surface(rng, [0.45 + jitter(0.05), 1.0, 0.0], [0, 0, 1], rng.uniform(0.10, 0.16),
                         rng.uniform(0.35, 0.5), spacing_m, noise_m, sensor))                          # bin
    add(cylinder_surface(rng, [0.05, 1.7, 0.0], [jitter(0.05), jitter(0.05), 1], rng.uniform(0.03, 0.05),
                         rng.uniform(0.2, 0.3), spacing_m, noise_m, sensor))                           # bottle
    add(cylinder_surface(rng, [-0.7, 2.1, 0.9 + jitter(0.05)], [1, jitter(0.05), 0], rng.uniform(0.02, 0.035),
                         1.2, spacing_m, noise_m, sensor))                                             # rail
    for x, y in ((-0.35, 1.9), (0.5, 1.75)):
        radius = rng.uniform(0.06, 0.12)
        add(sphere_surface(rng, [x + jitter(0.03), y, radius + 0.005], radius, spacing_m, noise_m, sensor))  # ball
    labels = [np.full(len(p), k) for k, p in enumerate(parts)]
    for _ in range(clutter_blobs):
        blob = rng.normal(0, 0.02, size=(200, 3)) + [rng.uniform(-0.8, 0.8), rng.uniform(0.7, 2.0), 0.03]
        parts.append(blob)
        labels.append(np.full(len(blob), -1))
    inliers = sum(len(p) for p in parts)
    outliers = rng.uniform([-0.9, 0.5, 0.0], [0.9, 2.3, 1.3], size=(int(outlier_fraction * inliers), 3))
    parts.append(outliers)
    labels.append(np.full(len(outliers), -1))
    return Scene(np.vstack(parts), np.concatenate(labels), tuple(truths), sensor)


def scaled_scene(rng: np.random.Generator | int | None, points_target: int, **kwargs) -> Scene:
    """A scene from :func:`make_scene` with about ``points_target`` points (the sampling
    density is changed, the geometry is not)."""
    base = make_scene(rng, **kwargs)
    spacing = kwargs.get("spacing_m", 0.005) * np.sqrt(len(base.points) / points_target)
    return make_scene(rng, **{**kwargs, "spacing_m": spacing})
