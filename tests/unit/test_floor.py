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
