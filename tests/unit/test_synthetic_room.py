"""The ray-cast room of ``make_room``, checked against closed forms; recall and precision of
``match_primitives`` on hand-built primitives.

Expected values come from the scene's description (a 4 x 3 m floor at z = 0, 2.5 m walls at
y = 3 and x = -2, a Kinect-like 640x480 camera with fx = fy = 525, cx = 319.5, cy = 239.5,
depth cut at 4 m) and from the analytic surfaces the truths describe, not from the generator.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from wba_rules.errors import ParameterError
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.evaluation import match_primitives
from wba_rules.perception.primitive import Primitive
from wba_rules.perception.synthetic import GroundTruth, make_room, make_scene, points_in_camera

WIDTH, HEIGHT, FOCAL, CX, CY = 640, 480, 525.0, 319.5, 239.5
MAX_DEPTH_M = 4.0
SEEDS = (0, 1)
ON_SURFACE_M = 1e-9  # exact points: only rounding separates them from their surface
NAMES = {"floor", "back wall", "side wall", "box top", "box front", "box right", "mug", "pipe", "pole", "ball"}


@lru_cache(maxsize=None)
def room(seed: int, noise_m: float = 0.0, noise_model: str = "constant"):
    return make_room(seed, noise_m=noise_m, noise_model=noise_model)


def truth_named(scene, name: str) -> GroundTruth:
    return next(t for t in scene.truths if t.name == name)


def members(scene, name: str) -> np.ndarray:
    index = next(k for k, t in enumerate(scene.truths) if t.name == name)
    return scene.points[scene.labels == index]


# --------------------------------------------------------------------------- closed forms


def surface_distance(truth: GroundTruth, points: np.ndarray) -> np.ndarray:
    """Distance of each point to the truth's infinite surface."""
    m = truth.model
    if truth.type == "plane":
        return np.abs(points @ m["normal"] + m["offset"])
    if truth.type == "cylinder":
        offset = points - m["point"]
        radial = offset - np.outer(offset @ m["axis"], m["axis"])
        return np.abs(np.linalg.norm(radial, axis=1) - m["radius"])
    return np.abs(np.linalg.norm(points - m["center"], axis=1) - m["radius"])


def within_extent(truth: GroundTruth, points: np.ndarray, slack: float = 1e-9) -> np.ndarray:
    """Inside the truth's rectangle (planes) or its length (cylinders); spheres are whole."""
    m = truth.model
    if truth.type == "plane":
        edges = m["half_edges"]
        local = (points - m["center"]) @ edges.T / np.linalg.norm(edges, axis=1)
        return np.all(np.abs(local) <= np.linalg.norm(edges, axis=1) + slack, axis=1)
    if truth.type == "cylinder":
        return np.abs((points - m["point"]) @ m["axis"]) <= m["length"] / 2 + slack
    return np.ones(len(points), dtype=bool)


def crossings(truth: GroundTruth, origin: np.ndarray, directions: np.ndarray) -> list[np.ndarray]:
    """Every ray parameter t at which a ray crosses the truth's finite surface (nan where not)."""
    m = truth.model
    with np.errstate(divide="ignore", invalid="ignore"):
        if truth.type == "plane":
            t = -(origin @ m["normal"] + m["offset"]) / (directions @ m["normal"])
            hit = origin + t[:, None] * directions
            return [np.where(within_extent(truth, hit), t, np.nan)]
        if truth.type == "sphere":
            # |o + t d - c|^2 = r^2 with |d| = 1
            w = origin - m["center"]
            b = directions @ w
            root = np.sqrt(b**2 - (w @ w - m["radius"] ** 2))
            return [-b - root, -b + root]
        a = m["axis"]
        w = origin - m["point"]
        d_perp = directions - np.outer(directions @ a, a)
        w_perp = w - (w @ a) * a
        qa = np.einsum("ij,ij->i", d_perp, d_perp)
        qb = d_perp @ w_perp
        root = np.sqrt(qb**2 - qa * (w_perp @ w_perp - m["radius"] ** 2))
        roots = [(-qb - root) / qa, (-qb + root) / qa]
        return [np.where(np.abs(w @ a + t * (directions @ a)) <= m["length"] / 2, t, np.nan) for t in roots]


def camera_rays(pose: np.ndarray) -> np.ndarray:
    """World directions (not normalized, camera z = 1) of every pixel, row-major."""
    rows, cols = np.divmod(np.arange(WIDTH * HEIGHT), WIDTH)
    camera = np.column_stack([(cols - CX) / FOCAL, (rows - CY) / FOCAL, np.ones(len(rows))])
    return camera @ pose[:3, :3].T


# --------------------------------------------------------------------------- the scene


@pytest.mark.parametrize("seed", SEEDS)
def test_exact_points_lie_on_their_truths_within_their_extent(seed):
    scene = room(seed)
    assert {t.name for t in scene.truths} == NAMES
    for k, truth in enumerate(scene.truths):
        points = scene.points[scene.labels == k]
        assert len(points) >= 100, truth.name
        assert surface_distance(truth, points).max() < ON_SURFACE_M, truth.name
        assert within_extent(truth, points).all(), truth.name


@pytest.mark.parametrize("seed", SEEDS)
def test_no_labelled_point_is_hidden_behind_a_truth(seed):
    scene = room(seed)
    offset = scene.points - scene.sensor
    length = np.linalg.norm(offset, axis=1)
    directions = offset / length[:, None]
    for truth in scene.truths:
        for t in crossings(truth, scene.sensor, directions):
            # a crossing strictly between the camera and a point hides the point
            hidden = (t > 1e-6) & (t < length - 1e-6)
            assert not hidden.any(), (truth.name, int(hidden.sum()))


@pytest.mark.parametrize("seed", SEEDS)
def test_curved_truths_show_only_their_side_facing_the_camera(seed):
    scene = room(seed)
    for name in ("pipe", "pole", "mug", "ball"):
        truth, points = truth_named(scene, name), members(scene, name)
        m = truth.model
        if truth.type == "sphere":
            outward = points - m["center"]
        else:
            outward = points - m["point"] - np.outer((points - m["point"]) @ m["axis"], m["axis"])
        assert (np.einsum("ij,ij->i", outward, scene.sensor - points) >= -1e-9).all(), name


@pytest.mark.parametrize("seed", SEEDS)
def test_floor_is_z_zero_and_nothing_is_below_it(seed):
    scene = room(seed)
    floor = truth_named(scene, "floor")
    np.testing.assert_allclose(floor.model["normal"], [0, 0, 1])
    assert floor.model["offset"] == 0.0
    assert np.abs(members(scene, "floor")[:, 2]).max() < ON_SURFACE_M
    assert scene.points[:, 2].min() > -ON_SURFACE_M
    # the floor is 4 x 3 m and the walls 2.5 m high
    assert np.ptp(members(scene, "floor")[:, 0]) <= 4.0 and np.ptp(members(scene, "floor")[:, 1]) <= 3.0
    assert members(scene, "back wall")[:, 1] == pytest.approx(3.0)
    assert members(scene, "side wall")[:, 0] == pytest.approx(-2.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_objects_rest_on_the_floor_and_touch(seed):
    scene = room(seed)
    top = truth_named(scene, "box top").model
    front = truth_named(scene, "box front").model
    pipe, pole = truth_named(scene, "pipe").model, truth_named(scene, "pole").model
    ball, mug = truth_named(scene, "ball").model, truth_named(scene, "mug").model
    height = -top["offset"]
    assert front["center"][2] - front["half_edges"][1][2] == pytest.approx(0.0, abs=1e-12)  # box on the floor
    assert front["center"][2] + front["half_edges"][1][2] == pytest.approx(height)
    assert pipe["axis"][2] == pytest.approx(0.0) and pipe["point"][2] == pytest.approx(pipe["radius"])
    # the pipe's axis is one radius from the box's front face: they touch along a line
    assert pipe["point"] @ front["normal"] + front["offset"] == pytest.approx(pipe["radius"])
    assert ball["center"][2] == pytest.approx(ball["radius"])
    assert np.linalg.norm(ball["center"][:2] - pole["point"][:2]) == pytest.approx(ball["radius"] + pole["radius"])
    assert pole["point"][2] - pole["length"] / 2 == pytest.approx(0.0, abs=1e-12)
    # the mug stands on the box top, inside it
    assert mug["point"][2] - mug["length"] / 2 == pytest.approx(height)
    foot = mug["point"] - mug["axis"] * mug["length"] / 2
    assert within_extent(truth_named(scene, "box top"), foot[None])[0]


@pytest.mark.parametrize("seed", SEEDS)
def test_the_mug_is_above_the_box_top(seed):
    scene = room(seed)
    height = -truth_named(scene, "box top").model["offset"]
    mug = members(scene, "mug")
    assert mug[:, 2].min() >= height - ON_SURFACE_M
    assert mug[:, 2].max() <= height + truth_named(scene, "mug").model["length"] + ON_SURFACE_M
    noisy = members(room(seed, 0.005), "mug")
    assert np.median(noisy[:, 2]) > height


@pytest.mark.parametrize("seed", SEEDS)
def test_camera_pose_is_a_level_kinect_about_1_5_m_up_pitched_down(seed):
    scene = room(seed)
    pose = scene.world_from_camera
    rotation = pose[:3, :3]
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])
    np.testing.assert_array_equal(pose[:3, 3], scene.sensor)
    assert scene.sensor[2] == pytest.approx(1.5, abs=0.06)
    assert rotation[2, 0] == pytest.approx(0.0, abs=1e-12)  # image x is level: no roll
    assert rotation[2, 1] < 0  # image y points down
    pitch = np.degrees(np.arcsin(-rotation[2, 2]))
    assert 15 < pitch < 35
    assert scene.image_shape == (HEIGHT, WIDTH)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("noise_m", [0.0, 0.005])
def test_each_point_projects_to_its_pixel(seed, noise_m):
    scene = room(seed, noise_m)
    camera = points_in_camera(scene)
    assert (camera[:, 2] > 0).all()
    rows, cols = np.divmod(scene.pixels, WIDTH)
    np.testing.assert_allclose(FOCAL * camera[:, 0] / camera[:, 2] + CX, cols, atol=1e-6)
    np.testing.assert_allclose(FOCAL * camera[:, 1] / camera[:, 2] + CY, rows, atol=1e-6)
    assert np.all(np.diff(scene.pixels) > 0)  # pixel order, each pixel once


@pytest.mark.parametrize("seed", SEEDS)
def test_points_are_the_pixels_that_hit_the_room(seed):
    scene = room(seed)
    # The empty room's shell in closed form: every object stands inside it, below the walls'
    # top, so a ray that meets an object also meets the shell behind it.
    directions = camera_rays(scene.world_from_camera)
    o = scene.sensor
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = -o[2] / directions[:, 2]
        t_back = (3.0 - o[1]) / directions[:, 1]
        t_side = (-2.0 - o[0]) / directions[:, 0]
    candidates = []
    for t, inside in ((t_floor, lambda p: (np.abs(p[:, 0]) <= 2) & (p[:, 1] >= 0) & (p[:, 1] <= 3)),
                      (t_back, lambda p: (np.abs(p[:, 0]) <= 2) & (p[:, 2] >= 0) & (p[:, 2] <= 2.5)),
                      (t_side, lambda p: (p[:, 1] >= 0) & (p[:, 1] <= 3) & (p[:, 2] >= 0) & (p[:, 2] <= 2.5))):
        with np.errstate(invalid="ignore"):
            hit = o + t[:, None] * directions
            candidates.append(np.where((t > 0) & inside(hit), t, np.inf))
    depth = np.min(candidates, axis=0)  # camera z of the rays is 1, so t is the depth
    shell = np.flatnonzero(depth <= MAX_DEPTH_M)
    assert 0.9 * WIDTH * HEIGHT < len(shell) < WIDTH * HEIGHT
    assert abs(len(scene.points) - len(shell)) <= 0.005 * len(shell)
    assert len(np.setdiff1d(scene.pixels, shell)) <= 0.005 * len(shell)
    assert len(room(seed, 0.005).points) == len(scene.points)  # noise drops no point


def test_the_same_seed_gives_the_same_scene_and_another_seed_another():
    first, again, other = make_room(3, noise_m=0.002), make_room(3, noise_m=0.002), make_room(4, noise_m=0.002)
    np.testing.assert_array_equal(first.points, again.points)
    np.testing.assert_array_equal(first.labels, again.labels)
    np.testing.assert_array_equal(first.world_from_camera, again.world_from_camera)
    assert [t.name for t in first.truths] == [t.name for t in again.truths]
    for a, b in zip(first.truths, again.truths):
        assert a.model.keys() == b.model.keys()
        assert all(np.array_equal(a.model[k], b.model[k]) for k in a.model)
    assert not np.array_equal(first.world_from_camera, other.world_from_camera)
    assert truth_named(first, "ball").model["radius"] != truth_named(other, "ball").model["radius"]
    generator = np.random.default_rng(3)
    np.testing.assert_array_equal(make_room(generator, noise_m=0.002).points, first.points)


def floor_range_residuals(scene) -> tuple[np.ndarray, np.ndarray]:
    """True range of each floor point's ray to z = 0, and the measured range minus it."""
    points = members(scene, "floor")
    offset = points - scene.sensor
    measured = np.linalg.norm(offset, axis=1)
    true = measured * scene.sensor[2] / -offset[:, 2]  # similar triangles down to z = 0
    return true, measured - true


@pytest.mark.parametrize("seed", SEEDS)
def test_range_noise_is_gaussian_constant_or_growing_with_the_square_of_range(seed):
    noise = 0.005
    for model, expected in (("constant", lambda r: np.full_like(r, noise)),
                            ("quadratic", lambda r: noise * (r / 2.0) ** 2)):
        r, residual = floor_range_residuals(room(seed, noise, model))
        stds = []
        for low, high in ((1.8, 2.4), (3.2, 4.2)):  # the floor is seen from about 2 to 4 m
            band = (r >= low) & (r < high)
            assert band.sum() > 3000
            sigma = np.sqrt(np.mean(expected(r[band]) ** 2))
            assert np.std(residual[band]) == pytest.approx(sigma, rel=0.05), (model, low)
            assert abs(np.mean(residual[band])) < 4 * sigma / np.sqrt(band.sum())
            stds.append(np.std(residual[band]))
        if model == "quadratic":
            assert stds[1] / stds[0] > (3.2 / 2.4) ** 2  # far over near: about (r_far / r_near)^2, at least 1.8
        else:
            assert stds[1] / stds[0] == pytest.approx(1.0, abs=0.1)


def test_camera_frame_cloud_with_its_pose_gives_back_the_world_points():
    scene = room(0, 0.005)
    cloud = cloud_from_array(points_in_camera(scene))
    frame = world_frame(cloud, pose=scene.world_from_camera)
    np.testing.assert_allclose(frame.apply(cloud.points), scene.points, atol=1e-9)
    assert points_in_camera(scene)[:, 2].max() <= MAX_DEPTH_M + 0.05
    with pytest.raises(ParameterError, match="no camera pose"):
        points_in_camera(make_scene(0, spacing_m=0.05))


def test_a_surface_with_too_few_points_is_no_truth():
    scene = make_room(0, noise_m=0.0, min_truth_points=3000)
    counts = np.bincount(scene.labels[scene.labels >= 0], minlength=len(scene.truths))
    assert (counts >= 3000).all()
    assert {"mug", "ball"}.isdisjoint(t.name for t in scene.truths)  # fewer than 3000 points each
    full = room(0)
    assert (scene.labels == -1).sum() == (full.labels == -1).sum() + sum(
        len(members(full, t.name)) for t in full.truths if t.name not in {u.name for u in scene.truths})


@pytest.mark.parametrize("seed", SEEDS)
def test_every_point_of_no_truth_is_on_a_part_and_the_parts_are_the_cylinders_ends(seed):
    scene = room(seed)
    assert ((scene.labels >= 0) ^ (scene.part_labels >= 0)).all()  # no clutter in the room: each point is one or other
    names = {part.name for part in scene.parts}
    assert names <= {"pipe end +1", "pipe end -1", "mug end +1", "pole end +1"} and "mug end +1" in names
    for k, part in enumerate(scene.parts):
        points = scene.points[scene.part_labels == k]
        cylinder = truth_named(scene, part.name.split()[0]).model
        # a disk across the cylinder's axis, at one of its ends, within its radius
        assert np.allclose(np.abs(part.model["normal"]), np.abs(cylinder["axis"]))
        assert np.abs(points @ part.model["normal"] + part.model["offset"]).max() < ON_SURFACE_M, part.name
        assert abs(abs((part.model["center"] - cylinder["point"]) @ cylinder["axis"]) - cylinder["length"] / 2) < 1e-12
        assert np.linalg.norm(points - part.model["center"], axis=1).max() <= cylinder["radius"] + ON_SURFACE_M


def test_a_truth_with_too_few_points_becomes_a_part():
    scene = make_room(0, noise_m=0.0, min_truth_points=3000)
    assert {"mug", "ball"} <= {part.name for part in scene.parts}
    ball = next(k for k, part in enumerate(scene.parts) if part.name == "ball")
    assert (scene.part_labels == ball).sum() == len(members(room(0), "ball"))


@pytest.mark.parametrize("kwargs, name", [({"noise_m": -0.001}, "noise_m"), ({"noise_model": "linear"}, "noise_model"),
                                          ({"reference_range_m": 0.0}, "reference_range_m"),
                                          ({"max_depth_m": float("nan")}, "max_depth_m"),
                                          ({"min_truth_points": 0}, "min_truth_points"),
                                          ({"depth_step_per_m": -1e-3}, "depth_step_per_m"),
                                          ({"depth_step_per_m": float("inf")}, "depth_step_per_m")])
def test_bad_arguments_name_the_parameter(kwargs, name):
    with pytest.raises(ParameterError, match=f"'{name}' parameter of make_room .* Got"):
        make_room(0, **kwargs)


def test_quantised_depths_are_disparity_steps_and_stay_on_their_rays():
    q = 2.85e-3
    plain, stepped = make_room(0, noise_m=0.002), make_room(0, noise_m=0.002, depth_step_per_m=q)
    depth = points_in_camera(stepped)[:, 2]
    disparity = 1.0 / (depth * q)
    # every depth is 1 / (k q) for an integer k: what a disparity sensor can report
    assert np.abs(disparity - np.round(disparity)).max() < 1e-6
    levels = np.unique(np.round(disparity))
    assert len(levels) < len(depth) / 1000  # a few hundred values for 300k points
    # neighbouring levels lie q z^2 apart (to first order in the step)
    z = 1.0 / (levels * q)
    gaps = -np.diff(z)
    assert np.allclose(gaps[np.diff(levels) == 1], q * (z[:-1] * z[1:])[np.diff(levels) == 1], rtol=1e-9)
    # each point moved along its own ray, by at most half a step
    assert np.array_equal(plain.pixels, stepped.pixels) and np.array_equal(plain.labels, stepped.labels)
    rays = (plain.points - plain.sensor) / np.linalg.norm(plain.points - plain.sensor, axis=1, keepdims=True)
    moved = stepped.points - plain.points
    assert np.allclose(np.cross(moved, rays), 0.0, atol=1e-9)
    plain_depth = points_in_camera(plain)[:, 2]
    assert (np.abs(depth - plain_depth) <= 0.5 * q * plain_depth**2 * 1.01 + 1e-9).all()


# --------------------------------------------------------------------------- recall and precision

# Three truths on 200 points: a plane (0-99), a cylinder (100-149), a sphere (150-179); 180-199 clutter.
LABELS = np.concatenate([np.full(100, 0), np.full(50, 1), np.full(30, 2), np.full(20, -1)])
TRUTHS = (GroundTruth("plane", {"normal": np.array([0.0, 0.0, 1.0]), "offset": 0.0}),
          GroundTruth("cylinder", {"point": np.zeros(3), "axis": np.array([0.0, 0.0, 1.0]), "radius": 0.05}),
          GroundTruth("sphere", {"center": np.zeros(3), "radius": 0.1}))


def primitive(id_: str, type_: str, indices) -> Primitive:
    indices = np.asarray(indices, dtype=np.int64)
    model = {"plane": {"normal": (0.0, 0.0, 1.0), "offset": 0.0},
             "cylinder": {"point": (0.0, 0.0, 0.0), "axis": (0.0, 0.0, 1.0), "radius": 0.05, "length": 0.2},
             "sphere": {"center": (0.0, 0.0, 0.0), "radius": 0.1}}[type_]
    return Primitive(id=id_, type=type_, area=1.0, centroid=(0.0, 0.0, 0.0), extent=(1.0, 1.0, 1.0),
                     extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=len(indices),
                     inlier_indices=indices, rms=0.0, coverage=1.0, segment=0, **model)


PERFECT = (primitive("P0", "plane", range(100)), primitive("P1", "cylinder", range(100, 150)),
           primitive("P2", "sphere", range(150, 180)))


def score(primitives):
    return match_primitives(tuple(primitives), TRUTHS, LABELS)


def test_a_perfect_set_has_recall_and_precision_one():
    s = score(PERFECT)
    assert (s.recall, s.precision, s.truths_found) == (1.0, 1.0, 3)


def test_a_split_truth_lowers_precision_only():
    split = (primitive("P0a", "plane", range(70)), primitive("P0b", "plane", range(70, 100)), *PERFECT[1:])
    s = score(split)
    assert s.recall == 1.0  # the larger piece has IoU 0.7
    assert s.precision == 3 / 4


def test_a_truth_split_in_pieces_below_half_is_not_found():
    thirds = [primitive(f"P0{k}", "plane", range(34 * k, min(100, 34 * (k + 1)))) for k in range(3)]
    s = score([*thirds, *PERFECT[1:]])
    assert s.recall == 2 / 3 and s.precision == 2 / 5


def test_a_missing_truth_lowers_recall_only():
    s = score(PERFECT[:2])
    assert (s.recall, s.precision) == (2 / 3, 1.0)


def test_a_wrong_type_is_not_found():
    s = score((PERFECT[0], primitive("P1", "plane", range(100, 150)), PERFECT[2]))
    assert not s.matches[1].found and s.matches[1].iou == 1.0
    assert (s.recall, s.precision) == (2 / 3, 2 / 3)


def test_an_iou_below_half_is_not_found():
    bloated = primitive("P2", "sphere", [*range(150, 180), *range(180, 200), *range(60, 100)])  # 30 of 90
    s = score((primitive("P0", "plane", range(60)), PERFECT[1], bloated))
    assert [m.found for m in s.matches] == [True, True, False]
    assert s.matches[2].iou == pytest.approx(30 / 90)
    assert (s.recall, s.precision) == (2 / 3, 2 / 3)


def test_a_fit_to_clutter_lowers_precision():
    s = score((*PERFECT, primitive("P3", "plane", range(180, 200))))
    assert (s.recall, s.precision) == (1.0, 3 / 4)


def test_a_primitive_that_is_the_found_match_of_two_truths_counts_once():
    labels = np.concatenate([np.full(50, 0), np.full(50, 1)])
    truths = (TRUTHS[0], TRUTHS[0])
    s = match_primitives((primitive("P0", "plane", range(100)),), truths, labels)
    assert [m.iou for m in s.matches] == [0.5, 0.5] and all(m.found for m in s.matches)
    assert (s.recall, s.precision) == (1.0, 1.0)


def test_no_primitives_and_no_truths():
    s = score(())
    assert (s.recall, s.precision) == (0.0, 1.0)
    s = match_primitives(PERFECT, (), np.full(200, -1))
    assert (s.recall, s.precision) == (1.0, 0.0)


def test_repeated_primitive_ids_are_refused():
    with pytest.raises(ValueError, match=r"repeated: \['P0'\]"):
        score((PERFECT[0], primitive("P0", "cylinder", range(100, 150))))


# A part of the scene on points 180-189 (a disk, a plane): fits to it are neither truths nor errors.
PARTS = (GroundTruth("plane", {"normal": np.array([1.0, 0.0, 0.0]), "offset": 0.0}, "pipe end"),)
PART_LABELS = np.concatenate([np.full(180, -1), np.full(10, 0), np.full(10, -1)])


def test_a_fit_to_a_part_is_left_out_of_precision():
    s = match_primitives((*PERFECT, primitive("P3", "plane", range(180, 190))), TRUTHS, LABELS, PARTS, PART_LABELS)
    assert (s.recall, s.precision, s.on_parts, s.primitives) == (1.0, 1.0, 1, 4)
    assert score((*PERFECT, primitive("P3", "plane", range(180, 190)))).precision == 3 / 4  # without the parts


def test_a_fit_to_a_part_of_the_wrong_type_or_mostly_off_it_is_an_error():
    wrong_type = primitive("P3", "sphere", range(180, 190))
    half_off = primitive("P3", "plane", range(180, 200))  # 10 of its 20 inliers on the part: not more than half
    for extra in (wrong_type, half_off):
        s = match_primitives((*PERFECT, extra), TRUTHS, LABELS, PARTS, PART_LABELS)
        assert (s.on_parts, s.precision) == (0, 3 / 4)


def test_only_a_primitive_that_is_no_truths_found_match_is_a_fit_to_a_part():
    # the plane truth's match also covers the part's points, more of them than its own
    labels = np.concatenate([np.full(10, 0), np.full(30, -1)])
    part_labels = np.concatenate([np.full(10, -1), np.full(30, 0)])
    s = match_primitives((primitive("P0", "plane", range(40)),), TRUTHS[:1], labels, PARTS, part_labels)
    assert s.matches[0].iou == 0.25 and not s.matches[0].found
    assert (s.on_parts, s.precision) == (1, 1.0)  # not found, so it is the part's fit
    labels = np.concatenate([np.full(30, 0), np.full(10, -1)])
    part_labels = np.concatenate([np.full(30, -1), np.full(10, 0)])
    s = match_primitives((primitive("P0", "plane", range(40)),), TRUTHS[:1], labels, PARTS, part_labels)
    assert s.matches[0].found and (s.on_parts, s.precision) == (0, 1.0)
