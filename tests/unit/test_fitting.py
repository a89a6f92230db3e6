"""Least-squares fits: accuracy on partial noisy views, and degenerate input."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import DegenerateGeometryError
from wba_rules.perception import fit_cylinder, fit_plane, fit_sphere
from wba_rules.perception.synthetic import cylinder_surface, sphere_surface


def test_plane_fit_normal_and_offset(rng):
    points = np.column_stack([rng.uniform(-1, 1, (500, 2)), 0.5 + rng.normal(0, 0.002, 500)])
    fit = fit_plane(points)
    assert abs(fit.normal[2]) == pytest.approx(1.0, abs=1e-4)
    assert fit.offset * np.sign(fit.normal[2]) == pytest.approx(-0.5, abs=1e-3)
    assert fit.rms_m == pytest.approx(0.002, rel=0.15)


@pytest.mark.parametrize("noise", [0.001, 0.005])
def test_sphere_fit_radius_unbiased_on_a_single_view_cap(rng, noise):
    points, truth = sphere_surface(rng, [0.2, 1.5, 0.1], 0.08, 0.003, noise, sensor=[0, 0, 1.2])
    fit = fit_sphere(points)
    assert fit.radius_m == pytest.approx(0.08, abs=max(1e-3, noise / 3))
    np.testing.assert_allclose(fit.center, truth.model["center"], atol=max(2e-3, noise / 2))


@pytest.mark.parametrize("noise", [0.001, 0.005])
def test_cylinder_fit_radius_and_axis_on_half_a_cylinder(rng, noise):
    axis = np.array([0.1, 0.2, 1.0]) / np.linalg.norm([0.1, 0.2, 1.0])
    points, truth = cylinder_surface(rng, [0.3, 1.2, 0], axis, 0.04, 0.3, 0.003, noise, sensor=[0, 0, 1.2])
    fit = fit_cylinder(points, init=(truth.model["point"] + 0.01, axis + 0.05, 0.05))
    assert fit.radius_m == pytest.approx(0.04, abs=max(1e-3, noise / 3))
    assert abs(fit.axis @ axis) > np.cos(np.deg2rad(1.0))


def test_cylinder_fit_from_normals_without_a_start(rng):
    axis = np.array([1.0, 0.0, 0.0])
    points, truth = cylinder_surface(rng, [-0.3, 1.5, 0.8], axis, 0.03, 0.6, 0.003, 0.001, sensor=[0, 0, 1.2])
    offset = points - truth.model["point"]
    normals = offset - np.outer(offset @ axis, axis)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    fit = fit_cylinder(points, normals=normals)
    assert fit.radius_m == pytest.approx(0.03, abs=1e-3)
    assert abs(fit.axis @ axis) > 0.999


@pytest.mark.parametrize("fit", [fit_plane, fit_sphere, fit_cylinder])
def test_points_on_one_line_are_degenerate(fit):
    line = np.outer(np.linspace(0, 1, 50), [1.0, 2.0, 3.0])
    with pytest.raises(DegenerateGeometryError, match="one line"):
        fit(line)


@pytest.mark.parametrize("fit", [fit_plane, fit_sphere, fit_cylinder])
def test_coincident_points_are_degenerate(fit):
    with pytest.raises(DegenerateGeometryError, match="coincide"):
        fit(np.ones((20, 3)))


def test_too_few_points():
    with pytest.raises(DegenerateGeometryError, match="at least 3 points"):
        fit_plane(np.zeros((2, 3)))


def test_coplanar_points_do_not_make_a_sphere(rng):
    with pytest.raises(DegenerateGeometryError, match="sphere"):
        fit_sphere(np.column_stack([rng.uniform(size=(30, 2)), np.zeros(30)]))
