"""z = 0 at the floor: the floor chosen as a person would, and primitives moved with closed-form results."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception import ExtractionParams, extract_primitives
from wba_rules.perception.floor import translated
from wba_rules.perception.synthetic import make_room


def test_a_plane_cylinder_and_sphere_move_as_a_translation_says():
    from wba_rules.perception.primitive import Primitive

    common = dict(id="P000", area=1.0, extent=(1.0, 1.0, 0.0), extent_axes=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)),
                  inlier_count=3, inlier_indices=np.arange(3), rms=0.0, coverage=1.0, segment=0)
    t = np.array([0.5, -1.0, 2.0])
    plane = Primitive(type="plane", centroid=(0.0, 0.0, 1.0), normal=(0.0, 0.6, 0.8), offset=-0.8, **common)
    moved = translated(plane, t)
    x = np.array([1.0, 0.0, 1.0])  # on the plane: 0.8 - 0.8 = 0
    assert np.dot(moved.normal, x + t) + moved.offset == pytest.approx(0.0)
    assert moved.centroid == pytest.approx((0.5, -1.0, 3.0))
    cylinder = Primitive(type="cylinder", centroid=(1.0, 1.0, 1.0), point=(1.0, 1.0, 0.5), axis=(0.0, 0.0, 1.0),
                         radius=0.1, length=1.0, **common)
    assert translated(cylinder, t).point == pytest.approx((1.5, 0.0, 2.5))
    sphere = Primitive(type="sphere", centroid=(0.0, 0.0, 0.0), center=(0.0, 0.0, 0.1), radius=0.1, **common)
    assert translated(sphere, t).center == pytest.approx((0.5, -1.0, 2.1)) and translated(sphere, t).radius == 0.1


@pytest.fixture(scope="module")
def room_from_the_sensor():
    """The ray-cast room with its points given relative to the camera (a file's frame): the floor is about
    1.5 m below the sensor."""
    scene = make_room(1, noise_m=0.002)
    cloud = cloud_from_array(scene.points - scene.sensor)
    return scene, cloud


def test_the_floor_becomes_z_0_and_the_sensor_stands_above_it(room_from_the_sensor):
    scene, cloud = room_from_the_sensor
    result = extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    assert result.sensor_position[2] == pytest.approx(scene.sensor[2], abs=0.01)  # the camera's height in the room
    floor = max(result.primitives, key=lambda p: p.area)
    assert floor.type == "plane" and abs(floor.offset) < 0.005
    ball = next(t for t in scene.truths if t.name == "ball")
    expected = ball.model["center"] - [*scene.sensor[:2], 0.0]  # x, y from the sensor, z above the floor
    found = min((p for p in result.primitives if p.type == "sphere"),
                key=lambda p: np.linalg.norm(np.array(p.center) - expected))
    np.testing.assert_allclose(found.center, expected, atol=0.02)
    assert "z = 0 at the floor" in result.frame.detail
    np.testing.assert_allclose(result.frame.apply(np.zeros((1, 3)))[0], result.sensor_position)


def test_origin_sensor_and_a_pose_keep_the_frame_they_are_given(room_from_the_sensor):
    _, cloud = room_from_the_sensor
    kept = extract_primitives(cloud, ExtractionParams(origin="sensor"), frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    assert kept.sensor_position[2] == 0.0 and "floor" not in kept.frame.detail
    pose = np.eye(4)
    pose[2, 3] = 5.0  # the user's world: the sensor 5 m up
    posed = extract_primitives(cloud, frame=world_frame(cloud, pose=pose), rng=0)
    assert posed.sensor_position[2] == 5.0
    moved = extract_primitives(cloud, ExtractionParams(origin="floor"), frame=world_frame(cloud, pose=pose), rng=0)
    assert moved.sensor_position[2] == pytest.approx(posed.sensor_position[2] - 5.0 + 1.5, abs=0.15)


def _sheet(rng, u, v, spacing=0.01):
    """Points on a regular grid over u x v (ranges in metres), jittered within a cell."""
    uu, vv = np.meshgrid(np.arange(u[0], u[1], spacing), np.arange(v[0], v[1], spacing))
    return np.column_stack([uu.ravel(), vv.ravel()]) + rng.uniform(0, spacing, (uu.size, 2))


def _extract_z_up(points, sensor):
    cloud = cloud_from_array(points, sensor_origin=sensor)
    return extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)


def test_a_floor_that_droops_at_the_frames_edge_is_still_the_floor():
    """A 2 x 2 m floor seen from 1.2 m whose last 40 cm bend down by up to 8 cm, as the
    stair-perception frame 0000's floor does at the image's edge: 7.8% of the points lie more
    than 3 cm below the floor's plane, none more than 10 cm. It is the floor."""
    rng = np.random.default_rng(3)
    xy = _sheet(rng, (-1.0, 1.0), (-1.0, 1.0))
    droop = 0.08 * (np.clip(-0.6 - xy[:, 0], 0.0, None) / 0.4) ** 2
    floor = np.column_stack([xy, -droop + rng.normal(0, 0.002, len(xy))])
    assert 0.06 < np.mean(droop > 0.03) < 0.09  # the old 3 cm margin counted them as something below
    result = _extract_z_up(floor, np.array([0.0, -1.5, 1.2]))
    assert "z = 0 at the floor" in result.frame.detail
    assert result.sensor_position[2] == pytest.approx(1.2, abs=0.01)


def test_a_desk_seen_from_above_with_its_front_below_it_is_no_floor():
    """A 1.2 x 0.8 m desk top 0.75 m up, its front down to a strip of floor too small to fit
    (0.3 x 0.1 m): the desk is the lowest upward plane of 0.25 m^2, and its front lies up to 75 cm
    below it. Heights stay measured from the sensor."""
    rng = np.random.default_rng(4)
    top = _sheet(rng, (-0.6, 0.6), (-0.4, 0.4))
    desk = np.column_stack([top, np.full(len(top), 0.75)])
    xz = _sheet(rng, (-0.6, 0.6), (0.0, 0.75))
    front = np.column_stack([xz[:, 0], np.full(len(xz), -0.4), xz[:, 1]])
    strip = _sheet(rng, (-0.15, 0.15), (-0.5, -0.4))
    ground = np.column_stack([strip, np.zeros(len(strip))])
    points = np.vstack([desk, front, ground])
    points = points + rng.normal(0, 0.002, points.shape)
    result = _extract_z_up(points, np.array([0.0, -1.2, 1.6]))
    desks = [p for p in result.primitives if p.type == "plane" and p.normal[2] > 0.98 and p.area >= 0.25]
    assert len(desks) == 1 and desks[0].centroid[2] == pytest.approx(0.75, abs=0.01)  # the candidate is there
    assert "z = 0 at the floor" not in result.frame.detail and result.sensor_position[2] == pytest.approx(1.6)
