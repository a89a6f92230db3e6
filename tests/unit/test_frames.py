"""The world frame: up vectors, poses, and the dominant-plane estimate."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tests.helpers import plane_points
from wba_rules import FrameError, FrameWarning, ParameterError, load_pose, world_frame
from wba_rules.input import cloud_from_array, parse_up, rotation_between


@pytest.mark.parametrize("a", [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0.3, -0.8, 0.1], [0, -1e-3, -1]])
def test_rotation_between_maps_a_to_z_and_is_a_rotation(a):
    a = np.asarray(a, float) / np.linalg.norm(a)
    r = rotation_between(a, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(r @ a, [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_parse_up():
    assert parse_up("auto") == "auto"
    np.testing.assert_allclose(parse_up("0,-2,0"), [0, -1, 0])


@pytest.mark.parametrize("text, message", [("0,0,0", "zero length"), ("1,2", "three finite numbers"),
                                            ("nan,0,1", "three finite numbers"), ("up", "expected 'auto'")])
def test_bad_up(text, message):
    with pytest.raises(ParameterError, match=message):
        parse_up(text)


def test_up_vector_frame_puts_the_floor_level(rng):
    # A floor seen by a camera with y down: its up is -y in the camera frame.
    floor = plane_points(rng)[:, [0, 2, 1]]
    cloud = cloud_from_array(floor)
    frame = world_frame(cloud, up=[0, -1, 0])
    world = frame.apply(cloud.points)
    assert np.ptp(world[:, 2]) < 0.01
    assert frame.method == "vector"


def test_auto_up_recovers_a_tilted_floor(rng):
    tilt = rotation_between(np.array([0.0, 0.0, 1.0]), np.array([0.2, -0.9, -0.3]))
    points = plane_points(rng, 5000) @ tilt.T
    clutter = rng.uniform(-0.5, 0.5, size=(300, 3))
    cloud = cloud_from_array(np.vstack([points, clutter]))
    with pytest.warns(FrameWarning, match="head-on"):  # one plane and nothing else: it could be a wall
        frame = world_frame(cloud, up="auto", rng=0)
    expected = tilt @ np.array([0.0, 0.0, 1.0])
    sign = 1 if np.dot(frame.up_in_input, expected) > 0 else -1
    np.testing.assert_allclose(frame.up_in_input, sign * expected, atol=0.02)
    # Turned toward the sensor at the origin: the origin is above the floor.
    centroid = points.mean(axis=0)
    assert np.dot(frame.up_in_input, -centroid) > 0


def test_pose_file(tmp_path):
    pose = np.eye(4)
    pose[:3, :3] = rotation_between(np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    pose[:3, 3] = [1, 2, 3]
    np.savetxt(tmp_path / "pose.txt", pose)
    loaded = load_pose(tmp_path / "pose.txt")
    np.testing.assert_allclose(loaded, pose)
    frame = world_frame(cloud_from_array(np.eye(3) + 1), pose=loaded)
    assert frame.method == "pose"
    np.testing.assert_allclose(frame.up_in_input, [0, -1, 0], atol=1e-12)


@pytest.mark.parametrize("content, message", [("1 2 3", "16 numbers"), ("\n".join(["2 0 0 0", "0 2 0 0", "0 0 2 0",
                                                                                    "0 0 0 1"]), "not a rotation"),
                                               ("a b c d", "not a pose matrix"),
                                               ("\n".join(["1 0 0 0"] * 4), "last row")])
def test_bad_pose_files(tmp_path, content, message):
    (tmp_path / "p.txt").write_text(content)
    with pytest.raises(FrameError, match=message):
        load_pose(tmp_path / "p.txt")


def test_missing_pose_file(tmp_path):
    with pytest.raises(FrameError, match="no such pose file"):
        load_pose(tmp_path / "none.txt")


def test_auto_up_on_collinear_points_is_refused():
    from wba_rules import CloudError

    cloud = cloud_from_array(np.outer(np.linspace(0.5, 2.0, 200), [0.2, -0.1, 1.0]), source="line.xyz")
    with pytest.raises(CloudError, match="line.xyz: --up auto found no plane"):
        world_frame(cloud, up="auto", rng=0)


def _patch(rng, center, normal, size, count):
    from wba_rules.perception.fitting import orthonormal_basis

    e1, e2 = orthonormal_basis(np.asarray(normal, float))
    uv = rng.uniform(-0.5, 0.5, (count, 2)) * size
    return np.asarray(center, float) + uv[:, :1] * e1 + uv[:, 1:] * e2


def _facing_wall(rng, flip=False):
    """A level camera (REP-103 optical frame: z forward, y down) 3 m from a wall that fills most of the view, with
    a strip of floor 1.2 m below it. ``flip``: the same camera writing y up (turned half a turn about z)."""
    wall = _patch(rng, [0, 0, 3.0], [0, 0, -1], (4.0, 2.5), 6000)
    floor = _patch(rng, [0, 1.2, 2.0], [0, -1, 0], (4.0, 2.0), 2000)
    points = np.vstack([wall, floor])
    return points * [-1, -1, 1] if flip else points


@pytest.mark.parametrize("flip", [False, True])
def test_auto_up_in_a_camera_frame_takes_the_floor_not_the_wall_the_camera_faces(flip):
    import warnings

    from wba_rules import FrameWarning

    rng = np.random.default_rng(0)
    cloud = cloud_from_array(_facing_wall(rng, flip))
    with warnings.catch_warnings():
        warnings.simplefilter("error", FrameWarning)  # the prior leaves no doubt here: no warning
        frame = world_frame(cloud, up="auto", rng=0)
    truth = np.array([0.0, 1.0, 0.0]) if flip else np.array([0.0, -1.0, 0.0])
    assert np.degrees(np.arccos(frame.up_in_input @ truth)) < 2
    assert "deg from the camera's y axis" in frame.detail


def test_auto_up_outside_a_camera_frame_takes_the_largest_plane_and_warns_when_it_faces_the_sensor():
    from wba_rules import FrameWarning

    rng = np.random.default_rng(1)
    points = _facing_wall(rng)
    cloud = cloud_from_array(points, sensor_origin=[0.0, 0.0, -0.01])  # not at the origin: no camera frame to go by
    with pytest.warns(FrameWarning, match="faces the sensor head-on"):
        frame = world_frame(cloud, up="auto", rng=0)
    assert np.degrees(np.arccos(frame.up_in_input @ [0.0, 0.0, -1.0])) < 2


def test_auto_up_warns_when_two_directions_come_close():
    from wba_rules import FrameWarning

    rng = np.random.default_rng(2)
    floor = _patch(rng, [0, 0, 0], [0, 0, 1], (2.0, 2.0), 3000)
    wall = _patch(rng, [0, 1.0, 1.0], [0, -1, 0], (2.0, 2.0), 2800)
    cloud = cloud_from_array(np.vstack([floor, wall]), sensor_origin=[0.0, -1.0, 1.5])
    with pytest.warns(FrameWarning, match=r"another direction comes close \(plane with 5\d% of the points"):
        frame = world_frame(cloud, up="auto", rng=0)
    assert np.degrees(np.arccos(frame.up_in_input @ [0.0, 0.0, 1.0])) < 2


def test_auto_up_in_a_ray_cast_room_seen_from_its_camera():
    from wba_rules.perception.synthetic import make_room, points_in_camera

    scene = make_room(3, noise_m=0.005)
    cloud = cloud_from_array(points_in_camera(scene))
    frame = world_frame(cloud, up="auto", rng=0)
    up_in_camera = scene.world_from_camera[:3, :3].T @ [0.0, 0.0, 1.0]
    assert np.degrees(np.arccos(frame.up_in_input @ up_in_camera)) < 2


def _staircase(rng, steps=6, rise=0.17, run=0.28, width=1.0, noise=0.002, per_m2=20000):
    """A straight staircase rising along +y, z up, its treads and risers sampled uniformly, no floor. A plane
    along its pitch, through every nosing, crosses each tread and riser in a strip, and those strips hold more
    points than any one tread."""
    faces = []
    for k in range(steps):
        n = int(per_m2 * width * run)
        faces.append(np.column_stack([rng.uniform(0, width, n), k * run + rng.uniform(0, run, n),
                                      np.full(n, (k + 1) * rise)]))  # tread k, at the top of riser k
        n = int(per_m2 * width * rise)
        faces.append(np.column_stack([rng.uniform(0, width, n), np.full(n, k * run),
                                      k * rise + rng.uniform(0, rise, n)]))  # riser k, facing -y
    points = np.vstack(faces)
    return points + rng.normal(0.0, noise, points.shape)


def test_auto_up_on_a_staircase_is_the_treads_normal_not_its_pitch():
    rng = np.random.default_rng(3)
    cloud = cloud_from_array(_staircase(rng), sensor_origin=[0.5, -1.0, 2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FrameWarning)
        frame = world_frame(cloud, up="auto", rng=0)
    # refined with its band's points weighted down toward its edges: refined on them all alike, a tread's plane
    # leaned 1.3-1.8 degrees toward the strips of the risers under and over it
    assert np.degrees(np.arccos(abs(frame.up_in_input @ [0.0, 0.0, 1.0]))) < 0.5, frame.detail


def test_auto_up_takes_a_band_that_is_no_surface_when_nothing_else_is_found():
    """Points filling a slab 3 cm thick and 30 cm wide, densely: the nearest points of each are a ball, not a
    patch, so no plane found is a surface; the slab's plane, with the most points, is still the best guess."""
    rng = np.random.default_rng(5)
    points = rng.uniform([-0.15, -0.15, -0.015], [0.15, 0.15, 0.015], (40_000, 3))
    cloud = cloud_from_array(points, sensor_origin=[0.0, -2.0, 1.5])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FrameWarning)
        frame = world_frame(cloud, up="auto", rng=0)
    assert np.degrees(np.arccos(abs(frame.up_in_input @ [0.0, 0.0, 1.0]))) < 2, frame.detail


def _far_wall_in_depth_steps(rng, slabs=12, per_slab=750, floor=600, clutter=400):
    """A level camera (y down) facing a far wall seen as the parallel slabs of its depth steps, each a plane of
    constant depth 5 cm behind the last and each holding more points than the strip of floor 1.2 m below, and
    some clutter."""
    wall = [_patch(rng, [0, 0, 3.0 + 0.05 * k], [0, 0, -1], (2.0, 1.5), per_slab) for k in range(slabs)]
    ground = _patch(rng, [0, 1.2, 2.2], [0, -1, 0], (2.0, 1.4), floor)
    points = np.vstack([*wall, ground, rng.uniform([-1, -0.8, 1.5], [1, 1.1, 3.5], (clutter, 3))])
    return points + rng.normal(0.0, 0.002, points.shape)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_auto_up_finds_a_small_floor_before_the_depth_steps_of_a_far_wall(seed):
    """Planes are ranked by their points times their nearness to the camera's y axis, as directions are chosen:
    the floor is found first. Ranked by points alone, the 12 slabs (each 7.5% of the points) took the 12
    rounds before the floor (6%) was found, and up was the viewing axis."""
    import warnings

    from wba_rules import FrameWarning

    cloud = cloud_from_array(_far_wall_in_depth_steps(np.random.default_rng(10 + seed)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FrameWarning)
        frame = world_frame(cloud, up="auto", rng=seed)
    assert np.degrees(np.arccos(frame.up_in_input @ [0.0, -1.0, 0.0])) < 2, frame.detail


def test_auto_up_takes_the_side_most_planes_of_its_direction_face_the_sensor_from():
    """Under a shelf above the camera (its underside, facing down, the largest plane), a table and the floor below
    it face up with more points between them: up is up, not the underside's normal turned toward the sensor."""
    import warnings

    from wba_rules import FrameWarning

    rng = np.random.default_rng(20)
    underside = _patch(rng, [0, -0.6, 2.0], [0, 1, 0], (2.0, 1.5), 3000)
    table = _patch(rng, [0.5, 0.5, 2.2], [0, -1, 0], (1.2, 0.8), 1600)
    floor = _patch(rng, [0, 1.2, 2.5], [0, -1, 0], (2.0, 1.5), 2000)
    cloud = cloud_from_array(np.vstack([underside, table, floor]) + rng.normal(0.0, 0.002, (6600, 3)))
    for seed in range(4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FrameWarning)
            frame = world_frame(cloud, up="auto", rng=seed)
        assert frame.up_in_input @ [0.0, -1.0, 0.0] > np.cos(np.deg2rad(2)), (seed, frame.detail)


def test_auto_up_takes_the_floor_s_normal_not_a_larger_tilted_desk_s():
    """Parallel within 10 degrees, a desk top tilted by 6 degrees holds more points than the floor below it: the
    direction's normal is its lowest plane's (of those at least half as large as its largest), the floor's."""
    import warnings

    from wba_rules import FrameWarning

    rng = np.random.default_rng(21)
    tilt = np.deg2rad(6.0)
    desk = _patch(rng, [0, 0.5, 2.0], [np.sin(tilt), -np.cos(tilt), 0], (1.5, 1.0), 3000)
    floor = _patch(rng, [0, 1.3, 2.5], [0, -1, 0], (2.0, 1.5), 2000)
    wall = _patch(rng, [0, 0.0, 4.0], [0, 0, -1], (3.0, 2.5), 3000)
    cloud = cloud_from_array(np.vstack([desk, floor, wall]) + rng.normal(0.0, 0.002, (8000, 3)))
    for seed in range(4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FrameWarning)
            frame = world_frame(cloud, up="auto", rng=seed)
        assert np.degrees(np.arccos(frame.up_in_input @ [0.0, -1.0, 0.0])) < 0.5, (seed, frame.detail)
