"""Fits along the rays (``wba_rules.perception.range_fitting``) against closed forms.

The points are built here: surfaces seen from a sensor, each point the surface's hit of a ray
moved along that ray by Gaussian range noise, as a depth sensor measures. Expected values are
the surfaces the points were made from.
"""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.perception.fitting import fit_cylinder, fit_sphere, orthonormal_basis
from wba_rules.perception.range_fitting import cylinder_along_rays, sphere_along_rays

SENSOR = np.array([0.0, 0.0, 0.0])


def _rays_at(targets: np.ndarray) -> np.ndarray:
    return targets / np.linalg.norm(targets, axis=1, keepdims=True)


def seen_cylinder(rng, radius: float, distance: float, noise: float, n: int = 6000):
    """A vertical cylinder of ``radius`` whose axis passes ``distance`` in front of the sensor on +y,
    hit by rays toward its visible side, each point moved along its ray by ``noise``."""
    axis, point = np.array([0.0, 0.0, 1.0]), np.array([0.0, distance, 0.0])
    # aim at random points of the near half and keep the first hit of each ray
    angle = rng.uniform(-np.pi / 2, np.pi / 2, n)
    height = rng.uniform(-0.3, 0.3, n)
    aims = point + radius * np.column_stack([np.sin(angle), -np.cos(angle), np.zeros(n)]) + np.outer(height, axis)
    rays = _rays_at(aims - SENSOR)
    w = SENSOR - point
    across = rays - np.outer(rays @ axis, axis)
    w_across = w - (w @ axis) * axis
    a, b, c = np.einsum("ij,ij->i", across, across), 2 * across @ w_across, w_across @ w_across - radius**2
    t = (-b - np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))) / (2 * a)
    return SENSOR + (t + rng.normal(0.0, noise, n))[:, None] * rays, point, axis


def seen_sphere(rng, radius: float, distance: float, noise: float, n: int = 6000):
    center = np.array([0.0, distance, 0.0])
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction[:, 1] = -np.abs(direction[:, 1])  # the half facing the sensor
    rays = _rays_at(center + radius * direction - SENSOR)
    w = SENSOR - center
    b, c = 2 * rays @ w, w @ w - radius**2
    t = (-b - np.sqrt(np.maximum(b * b - 4 * c, 0.0))) / 2
    return SENSOR + (t + rng.normal(0.0, noise, n))[:, None] * rays, center


@pytest.mark.parametrize("seed", [0, 1])
def test_on_exact_points_the_cylinder_along_rays_is_the_cylinder(seed):
    points, point, axis = seen_cylinder(np.random.default_rng(seed), 0.04, 2.5, 0.0)
    start = fit_cylinder(points)
    fit = cylinder_along_rays(points, SENSOR, start)
    assert fit.radius_m == pytest.approx(0.04, abs=1e-6)
    assert abs(fit.axis @ axis) == pytest.approx(1.0, abs=1e-9)
    offset = fit.point - point
    assert np.linalg.norm(offset - (offset @ axis) * axis) < 1e-6


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_range_noise_shrinks_the_orthogonal_radius_but_not_the_one_along_rays(seed):
    # a 4 cm pole 2.5 m away in 10 mm of range noise: the noise is a quarter of the radius
    points, _, _ = seen_cylinder(np.random.default_rng(seed), 0.04, 2.5, 0.010)
    start = fit_cylinder(points, init=(np.array([0.0, 2.5, 0.0]), np.array([0.0, 0.0, 1.0]), 0.04))
    along = cylinder_along_rays(points, SENSOR, start)
    assert start.radius_m < 0.04 * 0.975  # the bias this module exists for: 3-4% here
    assert along.radius_m == pytest.approx(0.04, rel=0.005)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_sphere_along_rays_is_exact_on_exact_points_and_unbiased_in_range_noise(seed):
    rng = np.random.default_rng(seed)
    points, center = seen_sphere(rng, 0.06, 2.0, 0.0)
    fit = sphere_along_rays(points, SENSOR, fit_sphere(points))
    assert fit.radius_m == pytest.approx(0.06, abs=1e-6) and np.allclose(fit.center, center, atol=1e-6)
    noisy, _ = seen_sphere(rng, 0.06, 2.0, 0.012)
    start = fit_sphere(noisy, init=(center, 0.06))
    along = sphere_along_rays(noisy, SENSOR, start)
    assert abs(along.radius_m - 0.06) < abs(start.radius_m - 0.06)
    assert along.radius_m == pytest.approx(0.06, rel=0.02)


def test_moving_points_and_sensor_together_moves_the_fit():
    points, _, _ = seen_cylinder(np.random.default_rng(3), 0.05, 2.0, 0.005)
    fit = cylinder_along_rays(points, SENSOR, fit_cylinder(points))
    e1, e2 = orthonormal_basis(np.array([1.0, 2.0, 2.0]) / 3.0)
    rotation = np.column_stack([e1, e2, np.cross(e1, e2)])
    shift = np.array([0.3, -1.2, 0.7])
    moved_points, moved_sensor = points @ rotation.T + shift, SENSOR @ rotation.T + shift
    moved = cylinder_along_rays(moved_points, moved_sensor, fit_cylinder(moved_points))
    # to the optimiser's tolerance: a frame mixed up would move the radius by millimetres
    assert moved.radius_m == pytest.approx(fit.radius_m, abs=2e-5)
    assert abs(moved.axis @ (rotation @ fit.axis)) == pytest.approx(1.0, abs=1e-6)


def test_a_start_the_rays_cannot_support_is_kept():
    # points all at the sensor's position have no rays: the start comes back as it was
    points, _, _ = seen_cylinder(np.random.default_rng(4), 0.05, 2.0, 0.0)
    start = fit_cylinder(points)
    assert cylinder_along_rays(points, points[0], start) is start
