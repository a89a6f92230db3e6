"""Depth from a disparity sensor comes in steps (issue 10, point 5): what the extraction makes of them.

A Kinect's depths are 1 / (k q) for integer disparities k, q about 2.85e-3 per metre, so a
floor seen from 1.5 m up is a stack of slabs, one per depth step, each flat to the
micrometre. The expected values are what a person sees of a bare floor: one level plane at
z = 0, and nothing curved; and of the ray-cast room, its floor, walls, box faces, pipe, pole
and ball.
"""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import extract_primitives
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.evaluation import match_primitives
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.perception.synthetic import KINECT, make_room, points_in_camera
from wba_rules.rules import derive, load_ruleset
from tests.conftest import REPO

STEP_PER_M = 2.85e-3  # a Kinect's, as the office1 frame's depths give it


def bare_floor(seed: int, noise_m: float = 0.002, pitch_deg: float = 25.0) -> tuple[np.ndarray, np.ndarray]:
    """A 640x480 Kinect 1.5 m above an endless floor, pitched down: camera-frame points with range noise
    and quantised depth up to 6 m, and the camera's pose."""
    rng = np.random.default_rng(seed)
    rays = KINECT.rays()
    pitch = np.radians(pitch_deg)
    forward, right = np.array([0.0, np.cos(pitch), -np.sin(pitch)]), np.array([1.0, 0.0, 0.0])
    rotation = np.column_stack([right, np.cross(forward, right), forward])  # optical x right, y down, z forward
    origin = np.array([0.0, 0.0, 1.5])
    directions = rays @ rotation.T
    with np.errstate(divide="ignore"):
        ranges = -origin[2] / directions[:, 2]
    seen = (directions[:, 2] < 0) & (ranges * rays[:, 2] < 6.0)
    depth = (ranges[seen] + rng.normal(0.0, noise_m, seen.sum())) * rays[seen, 2]
    depth = 1.0 / (np.round(1.0 / (depth * STEP_PER_M)) * STEP_PER_M)
    points = rays[seen] * (depth / rays[seen, 2])[:, None]
    points[:, 2] = depth
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, origin
    return points, pose


@pytest.fixture(scope="module", params=[0, 1])
def floor(request):
    points, pose = bare_floor(request.param)
    cloud = cloud_from_array(points)
    return extract_primitives(cloud, ExtractionParams(noise="auto"), frame=world_frame(cloud, pose=pose), rng=0)


def test_the_depth_step_is_found(floor):
    assert floor.noise.step_per_m == pytest.approx(STEP_PER_M, rel=0.01)


def test_a_bare_floor_seen_in_depth_steps_is_one_level_plane_at_z_zero(floor):
    # before the depths were spread over their steps and curved fits had to show their curvature,
    # the slabs beyond 3 m became about 110 cylinders, 70 spheres and 4 planes
    (plane,) = floor.primitives
    assert plane.type == "plane" and plane.inlier_count > 0.9 * len(floor.cloud)
    assert plane.normal[2] > np.cos(np.radians(1.0)) and abs(plane.centroid[2]) < 0.01
    assert floor.frame.detail.startswith("sensor-to-world pose")  # heights come from the pose, not a floor fit


@pytest.mark.parametrize("noise", ["none", 0.005])
def test_without_the_depth_steps_in_the_noise_model_the_slabs_are_still_no_cylinders(noise):
    """Without a model of the steps the slabs stay (planes facing the camera), but a curved model
    that does not bend by more than the noise over its points is no primitive (14-17 cylinders with
    ``none``, 66-76 with 5 mm, before that check)."""
    points, pose = bare_floor(0)
    cloud = cloud_from_array(points)
    found = extract_primitives(cloud, ExtractionParams(noise=noise), frame=world_frame(cloud, pose=pose), rng=0)
    assert found.primitives and {p.type for p in found.primitives} == {"plane"}


def test_the_fit_is_judged_by_the_larger_of_rms_and_the_expected_noise(floor):
    """Each primitive's expected rms is the noise model's at its range; a fit is judged by the larger one."""
    ranges = {p.id: np.linalg.norm(np.asarray(p.centroid) - floor.sensor_position) for p in floor.primitives}
    for p in floor.primitives:
        # the quantisation alone spreads a surface by step / sqrt(12) at its range (half of it at the
        # centroid's range: the inliers' ranges spread about it)
        assert p.expected_rms >= 0.5 * STEP_PER_M * ranges[p.id] ** 2 / np.sqrt(12)
    document = PrimitivesDocument.from_extraction(floor)
    records = derive(load_ruleset(REPO / "rulesets" / "armar3.yaml"), document).records()
    by_id = {p.id: p for p in floor.primitives}
    assert records
    for r in records:
        p, fit = by_id[r["primitive_id"]], r["explanation"]["fit_quality"]
        assert fit["expected_rms_m"] == p.expected_rms
        assert fit["quality"] <= max(0.0, 1.0 - max(p.rms, p.expected_rms) / fit["rms_limit_m"]) + 1e-12


def test_the_expected_rms_is_the_noise_given_and_zero_without_a_model():
    scene = make_room(0, noise_m=0.005)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    frame = world_frame(cloud, up=[0, 0, 1])
    fixed = extract_primitives(cloud, ExtractionParams(noise=0.005), frame=frame, rng=0)
    assert fixed.primitives and all(p.expected_rms == pytest.approx(0.005, rel=1e-12) for p in fixed.primitives)
    none = extract_primitives(cloud, ExtractionParams(noise="none"), frame=frame, rng=0)
    assert {p.expected_rms for p in none.primitives} == {0.0}


@pytest.mark.parametrize("seed", [1, 2])
def test_a_quantised_room_has_its_floor_walls_box_faces_pipe_pole_and_ball(seed):
    """All truths but the mug (3.5-5 cm in radius, 2.5 m away, where a depth step is 1.8 cm; it comes
    out as a sphere today). Before the dither the walls beyond 3.5 m came in pieces, none found."""
    scene = make_room(seed, noise_m=0.002, depth_step_per_m=STEP_PER_M)
    cloud = cloud_from_array(points_in_camera(scene))
    frame = world_frame(cloud, pose=scene.world_from_camera)
    found = extract_primitives(cloud, ExtractionParams(noise="auto"), frame=frame, rng=0)
    names = [t.name for t in scene.truths]
    faces = [k for k, t in enumerate(scene.truths) if t.type == "plane"]
    for p in found.primitives:
        labels = scene.labels[p.inlier_indices]
        if p.type == "sphere":
            assert not np.isin(labels, faces).mean() > 0.5, p  # no sphere on the floor, a wall or a box face
    score = match_primitives(found.primitives, scene.truths, scene.labels)
    assert set(names) - {"mug"} <= {names[m.truth] for m in score.matches if m.found}


@pytest.mark.parametrize("seed", [1, 3, 4])
def test_no_cylinder_or_sphere_on_a_flat_face_in_kinect_noise(seed):
    """Noise growing with the square of the range (1 cm at 2 m, 4 cm at 4 m) and the depth steps:
    a box face or a pipe's flat end is never a cylinder or a sphere. On the voxels (``cells="voxels"``)
    seed 4 had a sphere where the pipe's end meets the floor; on cells it is clean. Seed 3 had a
    cylinder of 26 cm about the edge of the box's top and front, two faces whose normals the 5 cm
    normal radius blends, beside two planes on the rest of them: the planes, refitted to their
    pieces, now take it (wba_rules/perception/merging.py, absorb_edges)."""
    scene = make_room(seed, noise_m=0.01, noise_model="quadratic", depth_step_per_m=STEP_PER_M)
    cloud = cloud_from_array(points_in_camera(scene))
    frame = world_frame(cloud, pose=scene.world_from_camera)
    found = extract_primitives(cloud, ExtractionParams(noise="auto"), frame=frame, rng=0)
    curved = {k for k, t in enumerate(scene.truths) if t.type != "plane"}
    for p in found.primitives:
        if p.type != "plane":
            labels = scene.labels[p.inlier_indices]
            assert np.isin(labels, list(curved)).mean() > 0.5, (p.type, p.inlier_count, np.unique(labels))


@pytest.mark.parametrize("seed", [0, 1])
def test_a_pole_in_kinect_noise_as_wide_as_it_stays_a_cylinder(seed):
    """1 cm of noise at 2 m, growing with the square of the range, and the depth steps: the 3-5 cm pole's
    working points are cells, which average the voxels they hold and lie within the noise model's sigma of a
    plane. A plane that leaves no more than sigma takes a curved winner only on voxels
    (wba_rules.perception.extraction._voxel_sigma); on cells too, this pole was that plane with seeds 0-3."""
    scene = make_room(seed, noise_m=0.01, noise_model="quadratic", depth_step_per_m=STEP_PER_M)
    cloud = cloud_from_array(points_in_camera(scene))
    frame = world_frame(cloud, pose=scene.world_from_camera)
    found = extract_primitives(cloud, ExtractionParams(noise="auto"), frame=frame, rng=0)
    pole = [t.name for t in scene.truths].index("pole")
    assert [m for m in match_primitives(found.primitives, scene.truths, scene.labels).matches
            if m.truth == pole and m.found]
