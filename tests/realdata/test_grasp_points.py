"""Grasp points on the bundled table-top scan: the mug's rims, the desk's edge, seen from the camera."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import extract_primitives, load_cloud

pytestmark = pytest.mark.realdata

EXACT = 1e-9


@pytest.fixture(scope="module")
def table_scene(data_dir):
    return extract_primitives(load_cloud(data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd"), rng=0)


def _desk_and_mug(scene):
    planes = [p for p in scene.primitives if p.type == "plane" and p.normal[2] > np.cos(np.radians(10))]
    desk = max(planes, key=lambda p: p.area)
    upright = [p for p in scene.primitives if p.type == "cylinder" and p.axis[2] > np.cos(np.radians(15))
               and 0.0 < np.dot(desk.normal, p.centroid) + desk.offset < 0.2]
    return desk, max(upright, key=lambda p: p.inlier_count)


def test_the_mugs_grasp_points_include_points_on_both_rims_and_its_sides(table_scene):
    _, mug = _desk_and_mug(table_scene)
    axis, centre = np.array(mug.axis), np.array(mug.point)
    positions = np.array([g.position for g in mug.grasp_points])
    approaches = np.array([g.approach for g in mug.grasp_points])
    height = (positions - centre) @ axis
    radial = np.linalg.norm(positions - centre - np.outer(height, axis), axis=1)
    assert np.allclose(radial, mug.radius, atol=EXACT)  # all on the fitted surface
    top, bottom = np.isclose(height, mug.length / 2, atol=EXACT), np.isclose(height, -mug.length / 2, atol=EXACT)
    # the opening and the foot: arcs of the half the camera sees, several points each
    assert top.sum() >= 3 and bottom.sum() >= 3
    assert np.allclose(approaches[top], -axis) and np.allclose(approaches[bottom], axis)
    # and its two sides as the camera sees them, approached from the camera's side
    side = ~(top | bottom)
    assert side.sum() >= 2
    toward = centre - table_scene.sensor_position
    assert (approaches[side] @ toward > 0).all() and np.abs(approaches[side] @ axis).max() < EXACT


def test_the_desks_grasp_points_lie_on_its_plane_around_its_edge(table_scene):
    desk, _ = _desk_and_mug(table_scene)
    normal = np.array(desk.normal)
    positions = np.array([g.position for g in desk.grasp_points])
    approaches = np.array([g.approach for g in desk.grasp_points])
    assert len(positions) >= 4
    assert np.abs(positions @ normal + desk.offset).max() < EXACT
    assert np.abs(approaches @ normal).max() < EXACT  # in the plane: a hand slides onto the desk from its edge
    assert ((np.array(desk.centroid) - positions) * approaches).sum(axis=1).min() > 0  # toward the desk
    # the desk is larger than the hand's spacing in both directions: its hull spans most of its extent
    assert np.ptp(positions, axis=0).max() > 0.8 * desk.extent[0]


def test_every_primitive_has_grasp_points_and_they_are_fast(table_scene):
    assert all(p.grasp_points for p in table_scene.primitives)
    assert table_scene.timings_s["grasp"] < 0.25 * sum(table_scene.timings_s.values())
