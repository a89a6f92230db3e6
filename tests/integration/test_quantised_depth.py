"""Depth from a disparity sensor comes in steps (issue 10, point 5): what the extraction makes of them.

A Kinect's depths are 1 / (k q) for integer disparities k, q about 2.85e-3 per metre, so a
floor seen from 1.5 m up is a stack of slabs, one per depth step, each flat to the
micrometre. The expected values are what a person sees of a bare floor: level planes at
z = 0, and nothing curved.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from wba_rules import extract_primitives
from wba_rules.input import cloud_from_array, world_frame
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


def test_a_bare_floor_seen_in_depth_steps_is_planes_only(floor):
    # before the slab check, the slabs beyond 3 m became about 110 cylinders and 70 spheres
    assert set(Counter(p.type for p in floor.primitives)) == {"plane"}


def test_most_of_the_floor_is_one_level_plane_at_z_zero(floor):
    largest = max(floor.primitives, key=lambda p: p.inlier_count)
    assert largest.inlier_count > 0.3 * len(floor.cloud)
    assert largest.normal[2] > np.cos(np.radians(1.0)) and abs(largest.centroid[2]) < 0.01
    assert floor.frame.detail.startswith("sensor-to-world pose")  # heights come from the pose, not a floor fit


def test_a_slab_flat_to_the_millimetre_is_not_judged_a_perfect_fit(floor):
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
        if p.rms < 0.001:  # a slab: the rms alone would have scored it near 1
            assert fit["quality"] < 0.9


def test_the_expected_rms_is_the_noise_given_and_zero_without_a_model():
    scene = make_room(0, noise_m=0.005)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    frame = world_frame(cloud, up=[0, 0, 1])
    fixed = extract_primitives(cloud, ExtractionParams(noise=0.005), frame=frame, rng=0)
    assert fixed.primitives and all(p.expected_rms == pytest.approx(0.005, rel=1e-12) for p in fixed.primitives)
    none = extract_primitives(cloud, ExtractionParams(noise="none"), frame=frame, rng=0)
    assert {p.expected_rms for p in none.primitives} == {0.0}


def test_a_quantised_room_keeps_its_curved_objects_and_takes_no_face_for_a_ball():
    scene = make_room(1, noise_m=0.002, depth_step_per_m=STEP_PER_M)
    cloud = cloud_from_array(points_in_camera(scene))
    frame = world_frame(cloud, pose=scene.world_from_camera)
    found = extract_primitives(cloud, ExtractionParams(noise="auto"), frame=frame, rng=0)
    names = [t.name for t in scene.truths]
    faces = [k for k, t in enumerate(scene.truths) if t.type == "plane"]
    for p in found.primitives:
        labels = scene.labels[p.inlier_indices]
        if p.type == "sphere":
            assert not np.isin(labels, faces).mean() > 0.5, p  # no sphere on the floor, a wall or a box face
    for name, kind in (("pipe", "cylinder"), ("pole", "cylinder"), ("ball", "sphere")):
        members = np.flatnonzero(scene.labels == names.index(name))
        best = max(found.primitives, key=lambda p: np.isin(p.inlier_indices, members).sum())
        assert best.type == kind and np.isin(best.inlier_indices, members).mean() > 0.9, name
