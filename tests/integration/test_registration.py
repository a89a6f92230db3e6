"""Registration on rendered rooms, whose poses are known because they were chosen."""

from __future__ import annotations

import numpy as np
import pytest

from tests.rgbd_room import BLOCK, ROOM, look_at, render, walk
from wba_rules.errors import CloudError, ParameterError, RegistrationError
from wba_rules.input.sequence import RGBDFrame, check_same_size, frame_from_organized_points
from wba_rules.registration import (GraphSettings, PairSettings, estimate_poses, merge_frames, register_pair,
                                    trajectory_error)
from wba_rules.registration.pairs import depth_agreement


def _relative(frames) -> np.ndarray:
    """The true poses relative to the first camera (the frame the estimate is in)."""
    return np.stack([np.linalg.inv(frames[0].pose) @ f.pose for f in frames])


def _motion_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    error = np.linalg.inv(truth) @ estimate
    angle = np.degrees(np.arccos(np.clip((np.trace(error[:3, :3]) - 1) / 2, -1, 1)))
    return float(np.linalg.norm(error[:3, 3])), float(angle)


@pytest.fixture(scope="module")
def noisy_walk():
    return walk(4, noise_at_1m_m=0.0015, seed=1)


@pytest.fixture(scope="module")
def walk_estimate(noisy_walk):
    return estimate_poses(noisy_walk, GraphSettings(loop_span=2))  # the default span


def test_a_walk_through_a_room_is_recovered_within_a_centimetre(noisy_walk, walk_estimate):
    estimate = walk_estimate
    error = trajectory_error(estimate.poses, _relative(noisy_walk))
    assert error.ate_rmse_m < 0.01 and error.rpe_rotation_rmse_deg < 0.5
    # the first camera is the fixed frame
    np.testing.assert_allclose(estimate.poses[0], np.eye(4), atol=1e-9)


def test_frames_two_apart_become_loop_closures(noisy_walk, walk_estimate):
    estimate = walk_estimate
    assert estimate.loop_closures == 2  # (2, 0) and (3, 1)
    assert {(p.source, p.target) for p in estimate.pairs} == {(1, 0), (2, 1), (2, 0), (3, 2), (3, 1)}
    assert estimate_poses(noisy_walk, GraphSettings(loop_span=1)).loop_closures == 0


def test_a_large_motion_needs_and_gets_the_feature_start():
    # 60 cm and 25 degrees between frames: the odometry from the identity lands elsewhere.
    first = look_at([-1.5, -1.0, 1.4], [0.5, 1.0, 0.8])
    second = look_at([-0.9, -1.2, 1.5], [1.5, 0.3, 0.8])
    frames = [render(first), render(second)]
    truth = np.linalg.inv(first) @ second
    pair = register_pair(frames, 1, 0, PairSettings())
    assert pair.start == "features" and pair.matches > 50
    translation, angle = _motion_error(pair.target_from_source, truth)
    assert translation < 0.005 and angle < 0.2
    identity_agreement, _ = depth_agreement(frames[1], frames[0], np.eye(4), PairSettings())
    assert identity_agreement < 0.5  # what the identity start would have been judged


def test_frames_without_colour_register_by_geometry():
    frames = [RGBDFrame(f.depth_m, f.intrinsics, f.source, None, f.timestamp, f.pose)
              for f in walk(3, step_m=0.04, yaw_deg=2.0)]
    pair = register_pair(frames, 1, 0, PairSettings())
    assert pair.matches == 0
    translation, angle = _motion_error(pair.target_from_source, _relative(frames)[1])
    assert translation < 0.01 and angle < 0.5


def test_frames_that_share_nothing_are_named_and_not_merged():
    toward_block = look_at([-2.0, -1.5, 1.4], [0.0, 0.9, 0.5])
    away = look_at([-2.0, -1.5, 1.4], [-2.4, -1.9, 1.4])  # facing the corner behind it, nothing in common
    frames = [render(toward_block, source="a.pgm"), render(away, source="b.pgm")]
    with pytest.raises(RegistrationError, match=r"frames 0 and 1 cannot be registered") as caught:
        estimate_poses(frames)
    assert str(caught.value).startswith("b.pgm: ")


@pytest.mark.parametrize("method", ["tsdf", "voxel"])
def test_merged_frames_lie_on_the_room_surfaces(method):
    frames = walk(3)
    cloud = merge_frames(frames, _relative(frames), method=method, voxel_m=0.02)
    world = cloud.points @ frames[0].pose[:3, :3].T + frames[0].pose[:3, 3]
    to_room = np.min(np.abs(np.concatenate([world - ROOM[0], ROOM[1] - world], axis=1)), axis=1)
    inside_block = np.all((world >= BLOCK[0] - 0.03) & (world <= BLOCK[1] + 0.03), axis=1)
    to_block = np.min(np.abs(np.concatenate([world - BLOCK[0], BLOCK[1] - world], axis=1)), axis=1)
    distance = np.where(inside_block, np.minimum(to_room, to_block), to_room)
    assert len(cloud) > 10_000
    assert np.quantile(distance, 0.99) < 0.02  # within a voxel of a true surface
    assert cloud.colors is not None and cloud.colors.shape == cloud.points.shape


def test_tsdf_averages_noise_that_voxel_pooling_keeps():
    # Four noisy views of one room from one place: the TSDF averages along the rays.
    pose = look_at([-1.6, -1.2, 1.4], [0.5, 1.0, 0.2])
    rng = np.random.default_rng(4)
    frames = [render(pose, noise_at_1m_m=0.004, rng=rng) for _ in range(4)]
    poses = np.stack([np.eye(4)] * 4)
    world_floor = []
    for method in ("tsdf", "voxel"):
        cloud = merge_frames(frames, poses, method=method, voxel_m=0.02)
        world = cloud.points @ pose[:3, :3].T + pose[:3, 3]
        floor = world[(world[:, 2] < 0.1) & (np.abs(world[:, 0]) < 1.0) & (np.abs(world[:, 1]) < 0.5)]
        world_floor.append(float(np.sqrt(np.mean(floor[:, 2] ** 2))))
    assert world_floor[0] < 0.7 * world_floor[1]


def test_the_camera_of_an_organized_cloud_is_found_from_its_points():
    frame = render(look_at([0, 0, 1.4], [1, 1, 1]))
    cloud = frame.cloud()
    grid = np.full((480 * 640, 3), np.nan)
    grid[cloud.source_indices] = cloud.points
    again = frame_from_organized_points(grid.reshape(480, 640, 3), source="x.pcd")
    k = again.intrinsics
    np.testing.assert_allclose([k.fx, k.fy, k.cx, k.cy], [525, 525, 319.5, 239.5], atol=1e-6)
    np.testing.assert_allclose(again.depth_m, frame.depth_m, atol=1e-9)


def test_an_organized_cloud_no_pinhole_explains_is_refused():
    rng = np.random.default_rng(5)
    points = rng.uniform(0.5, 3.0, (48, 64, 3))
    with pytest.raises(CloudError, match="not a pinhole image"):
        frame_from_organized_points(points, source="scrambled.pcd")


def test_frames_of_different_sizes_are_refused():
    small = render(look_at([0, 0, 1.4], [1, 1, 1]))
    big = RGBDFrame(np.ones((240, 320)), small.intrinsics, "half.pgm")
    with pytest.raises(CloudError, match=r"half.pgm: the frame is 320x240 but room is 640x480"):
        check_same_size([small, big])
    with pytest.raises(ParameterError, match="no frames"):
        check_same_size([])


def test_merging_refuses_a_bad_method_and_voxel():
    frames = walk(2)
    with pytest.raises(ParameterError, match="unknown merge method 'mesh'"):
        merge_frames(frames, _relative(frames), method="mesh")
    with pytest.raises(ParameterError, match="voxel must be between"):
        merge_frames(frames, _relative(frames), voxel_m=0.0)
    with pytest.raises(ParameterError, match="1 poses for 2 frames"):
        merge_frames(frames, _relative(frames)[:1])


@pytest.mark.parametrize("method", ["tsdf", "voxel"])
def test_the_same_frames_merge_into_the_same_cloud(method):
    # Open3D's hash maps hand points back in a thread-dependent order; the merge must not.
    frames = walk(2)
    first, second = (merge_frames(frames, _relative(frames), method=method, voxel_m=0.02) for _ in range(2))
    np.testing.assert_array_equal(first.points, second.points)
    np.testing.assert_array_equal(first.colors, second.colors)
