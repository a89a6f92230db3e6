"""Normals from local PCA (wba_rules._open3d.estimate_normals), for all points or for some of them."""

import numpy as np
import pytest

from wba_rules import _open3d

SENSOR = np.zeros(3)


def _wall(rng, depth_m=2.0, size_m=1.0, spacing_m=0.005):
    """A wall facing the sensor at the origin: the plane z = depth, normal -z toward the sensor."""
    side = np.arange(-size_m / 2, size_m / 2, spacing_m)
    x, y = np.meshgrid(side, side)
    points = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, depth_m)])
    return points + rng.normal(0.0, 0.0002, points.shape)


def test_a_wall_s_normals_face_the_sensor():
    points = _wall(np.random.default_rng(0))
    normals = _open3d.estimate_normals(points, 0.02, 30, SENSOR)
    assert np.all(normals[:, 2] < -0.99)


def test_normals_of_some_points_are_those_of_the_whole_cloud():
    """The points asked for see all their neighbours, even a sparse one, whose wider search reaches 3 radii."""
    rng = np.random.default_rng(1)
    wall = _wall(rng, depth_m=2.0, size_m=0.6)
    # a sparse patch 2.5 cm apart in front of the wall, whose rows recede from the sensor 2.5 cm at a time (a
    # floor seen at a grazing angle): a point has no neighbour within 2 cm, so its normal comes from the wider
    # search, which reaches rows up to 6 cm farther away
    across, along = np.meshgrid(0.025 * np.arange(4), 0.025 * np.arange(4))
    sparse = np.column_stack([0.3 + across.ravel(), -0.2 + 0.002 * along.ravel() / 0.025, 1.5 + along.ravel()])
    sparse += rng.normal(0.0, 0.001, sparse.shape)
    points = np.vstack([wall, sparse])
    full = _open3d.estimate_normals(points, 0.02, 30, SENSOR)
    at = np.array([len(wall)])  # the patch's nearest corner
    some = _open3d.estimate_normals(points, 0.02, 30, SENSOR, at)
    assert np.all(np.isfinite(full[at]))
    np.testing.assert_allclose(some, full[at], atol=1e-12)


@pytest.mark.parametrize("depth_m", [1.0, 3.0])
def test_normals_of_a_shell_of_ranges_match_the_whole_cloud(depth_m):
    rng = np.random.default_rng(2)
    points = np.vstack([_wall(rng, depth_m=1.0), _wall(rng, depth_m=3.0)])
    at = np.flatnonzero(np.abs(np.linalg.norm(points, axis=1) - depth_m) < 0.2)
    np.testing.assert_allclose(_open3d.estimate_normals(points, 0.02, 30, SENSOR, at),
                               _open3d.estimate_normals(points, 0.02, 30, SENSOR)[at], atol=1e-12)
