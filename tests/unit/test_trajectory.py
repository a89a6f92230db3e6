"""Trajectories: the TUM format both ways, and ATE/RPE against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wba_rules.errors import ParameterError
from wba_rules.registration import (Trajectory, absolute_trajectory_error, read_trajectory, relative_pose_error,
                                    write_trajectory)
from wba_rules.registration.trajectory import align_rigid, pose_from_tum, pose_to_tum


def _pose(rotvec, t) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    pose[:3, 3] = t
    return pose


def _random_trajectory(rng, n=8) -> np.ndarray:
    return np.stack([_pose(rng.normal(0, 0.5, 3), rng.normal(0, 2, 3)) for _ in range(n)])


def test_a_tum_line_is_the_pose_it_names():
    # 90 degrees about z: qz = qw = sqrt(1/2)
    pose = pose_from_tum([1, 2, 3, 0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    np.testing.assert_allclose(pose[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(pose[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(pose_to_tum(pose), [1, 2, 3, 0, 0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)


def test_the_quaternion_written_has_a_non_negative_scalar():
    pose = _pose([0, 0, np.deg2rad(350)], [0, 0, 0])
    assert pose_to_tum(pose)[6] >= 0


def test_written_and_read_back_is_the_same_trajectory(tmp_path):
    rng = np.random.default_rng(1)
    trajectory = Trajectory(_random_trajectory(rng), np.arange(8) * 0.033 + 1305031102.175304)
    write_trajectory(trajectory, tmp_path / "t.txt")
    lines = (tmp_path / "t.txt").read_text().splitlines()
    assert lines[0].startswith("#") and len(lines) == 9 and len(lines[1].split()) == 8
    back = read_trajectory(tmp_path / "t.txt")
    np.testing.assert_allclose(back.poses, trajectory.poses, atol=1e-7)
    np.testing.assert_allclose(back.timestamps, trajectory.timestamps, rtol=0, atol=1e-3)


def test_slambook2_poses_have_no_timestamps(data_dir):
    trajectory = read_trajectory(data_dir / "slambook2-rgbd" / "pose.txt")
    assert len(trajectory) == 5
    np.testing.assert_array_equal(trajectory.timestamps, np.arange(5))
    # the first line: t = (-0.228993, 0.00645704, 0.0287837)
    np.testing.assert_allclose(trajectory.positions[0], [-0.228993, 0.00645704, 0.0287837])


@pytest.mark.parametrize("text, problem", [
    ("1 2 3\n", "line 1: expected 'timestamp tx ty tz"),
    ("0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "mixed"),
    ("0 0 0 0 0 0 2\n", "unit quaternion"),
    ("0 0 0 0 0 x 1\n", "line 1: expected numbers"),
    ("# only a comment\n", "no pose"),
])
def test_a_bad_trajectory_file_is_refused_with_its_line(tmp_path, text, problem):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(ParameterError, match=problem) as caught:
        read_trajectory(path)
    assert str(path) in str(caught.value)


def test_a_trajectory_of_the_wrong_length_is_refused(data_dir):
    with pytest.raises(ParameterError, match="5 poses for 4 frames"):
        read_trajectory(data_dir / "slambook2-rgbd" / "pose.txt", frames=4)


def test_the_alignment_of_a_moved_copy_is_the_motion():
    rng = np.random.default_rng(2)
    points = rng.normal(size=(20, 3))
    motion = _pose([0.3, -0.2, 1.1], [0.5, -2.0, 3.0])
    np.testing.assert_allclose(align_rigid(points, points @ motion[:3, :3].T + motion[:3, 3]), motion, atol=1e-10)


def test_a_rigidly_moved_trajectory_has_no_error():
    rng = np.random.default_rng(3)
    reference = _random_trajectory(rng)
    moved = _pose([0.1, 0.7, -0.3], [4, 5, 6]) @ reference  # another fixed frame, same camera motion
    rmse, worst, _ = absolute_trajectory_error(moved, reference)
    assert rmse < 1e-9 and worst < 1e-9
    rpe_t, rpe_r = relative_pose_error(moved, reference)
    assert rpe_t < 1e-9 and rpe_r < 1e-6


def test_ate_of_offsets_that_alignment_cannot_remove():
    # A square of positions, each raised or lowered by d in turn: the offsets are uncorrelated with
    # the positions, so the best rigid alignment is the identity and every residual is d.
    d = 0.03
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    reference = np.stack([_pose([0, 0, 0], [x, y, 0]) for x, y in corners])
    estimate = reference.copy()
    estimate[:, 2, 3] += d * np.array([1, -1, 1, -1])
    rmse, worst, alignment = absolute_trajectory_error(estimate, reference)
    assert rmse == pytest.approx(d, rel=1e-6) and worst == pytest.approx(d, rel=1e-6)
    np.testing.assert_allclose(alignment, np.eye(4), atol=1e-9)


def test_rpe_of_a_constant_extra_step_is_that_step():
    # Every estimated step is 2 cm longer along the camera's z than the reference's.
    reference = np.stack([_pose([0, 0.1 * k, 0], [0.3 * k, 0, 0]) for k in range(5)])
    steps = [np.linalg.inv(reference[k]) @ reference[k + 1] @ _pose([0, 0, 0], [0, 0, 0.02]) for k in range(4)]
    estimate = [reference[0]]
    for step in steps:
        estimate.append(estimate[-1] @ step)
    rpe_t, rpe_r = relative_pose_error(np.stack(estimate), reference)
    assert rpe_t == pytest.approx(0.02, rel=1e-9) and rpe_r < 1e-6


def test_rpe_of_an_extra_turn_is_that_angle():
    reference = np.stack([_pose([0, 0, 0], [k, 0, 0]) for k in range(4)])
    estimate = reference.copy()
    for k in range(4):  # each frame turned one more degree about its z than the last
        estimate[k, :3, :3] = Rotation.from_rotvec([0, 0, np.deg2rad(k)]).as_matrix()
    _, rpe_r = relative_pose_error(estimate, reference)
    assert rpe_r == pytest.approx(1.0, rel=1e-6)


def test_trajectories_of_different_lengths_are_refused():
    poses = np.stack([np.eye(4)] * 3)
    with pytest.raises(ParameterError, match="3 estimated poses against 2"):
        absolute_trajectory_error(poses, poses[:2])
