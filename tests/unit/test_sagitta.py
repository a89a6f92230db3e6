"""How far a cylinder or sphere bends over its inliers (the sagitta), against closed forms.

A curved model is kept only when it bends by more than the noise over its points
(wba_rules/perception/extraction.py); the sagitta is R (1 - cos a), a the 95% quantile of the
angles between the points' directions from the centre (across the axis) and their mean.
"""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.perception.extraction import sagitta
from wba_rules.perception.ransac import Model


def cylinder(point, axis, radius) -> Model:
    return Model("cylinder", {"point": np.array([point], float), "axis": np.array([axis], float),
                              "radius": np.array([radius])}, np.array([True]))


def sphere(center, radius) -> Model:
    return Model("sphere", {"center": np.array([center], float), "radius": np.array([radius])}, np.array([True]))


def arc(radius, half_angle_deg, n=20_001, length=1.0):
    """Points on a cylinder about the z axis, angles evenly over +-half_angle about +x, heights spread."""
    angle = np.radians(np.linspace(-half_angle_deg, half_angle_deg, n))
    height = np.linspace(-length / 2, length / 2, n)[np.random.default_rng(0).permutation(n)]
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), height])


@pytest.mark.parametrize("half_angle", [5.0, 40.0, 80.0])
def test_a_cylinder_arc_bends_by_r_one_minus_cos_of_its_quantile_angle(half_angle):
    r = 0.07
    expected = r * (1 - np.cos(np.radians(0.95 * half_angle)))
    assert sagitta(cylinder((0, 0, 0), (0, 0, 1), r), arc(r, half_angle)) == pytest.approx(expected, rel=1e-3)


def test_the_axis_can_point_anywhere_and_need_not_be_unit():
    r, points = 0.05, arc(0.05, 40.0)
    rotation = np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))[0]
    moved = points @ rotation.T + [1.0, -2.0, 0.5]
    model = cylinder([1.0, -2.0, 0.5], 3.0 * rotation[:, 2], r)
    assert sagitta(model, moved) == pytest.approx(sagitta(cylinder((0, 0, 0), (0, 0, 1), r), points), rel=1e-9)


def test_a_spherical_cap_bends_by_r_one_minus_cos_of_its_quantile_angle():
    r, rng = 0.2, np.random.default_rng(3)
    # uniform on a cap of half-angle 30 degrees about +z: cos(theta) uniform in [cos 30, 1]
    cosine = rng.uniform(np.cos(np.radians(30.0)), 1.0, 50_000)
    phi = rng.uniform(0, 2 * np.pi, len(cosine))
    sine = np.sqrt(1 - cosine**2)
    points = r * np.column_stack([sine * np.cos(phi), sine * np.sin(phi), cosine]) + [0.3, 0.1, -1.0]
    expected = r * (1 - np.quantile(cosine, 0.05))
    assert sagitta(sphere([0.3, 0.1, -1.0], r), points) == pytest.approx(expected, rel=1e-3)  # mean: +z, sampled


def test_points_all_round_bend_by_the_radius():
    r = 0.1
    assert sagitta(cylinder((0, 0, 0), (0, 0, 1), r), arc(r, 180.0, n=3600)) == pytest.approx(r)
    assert sagitta(cylinder((0, 0, 0), (0, 0, 1), r), arc(r, 120.0)) == pytest.approx(r)  # past a half-turn
