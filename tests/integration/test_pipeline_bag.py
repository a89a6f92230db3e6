"""`wba pipeline --bag`: a rendered room recorded as a ROS 2 bag, placed by its /tf or registered."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.conftest import REPO
from tests.integration.test_rosbag import Bag
from tests.rgbd_room import look_at, render
from wba_rules.cli.main import main
from wba_rules.input.depth import Intrinsics

ARMAR3 = str(REPO / "rulesets" / "armar3.yaml")
# A quarter of VGA keeps the bag small and the test quick.
CAMERA = Intrinsics(131.25, 131.25, 79.5, 59.5, 160, 120)
STAMPS_NS = [1_700_000_000 * 10**9 + k * 100_000_000 for k in range(3)]


@pytest.fixture(scope="module")
def room_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bag") / "room"
    bag = Bag(path, "ros2-sqlite3")
    poses = []
    for k, stamp in enumerate(STAMPS_NS):
        eye = np.array([-1.6 + 0.15 * k, -1.2, 1.4])
        pose = look_at(eye, [0.0, 0.9, 0.6])
        poses.append(pose)
        frame = render(pose, intrinsics=CAMERA)
        bag.tf("/tf", stamp, "map", "camera_optical", pose[:3, 3], Rotation.from_matrix(pose[:3, :3]).as_quat())
        bag.image("/camera/depth/image_raw", stamp, np.round(frame.depth_m * 1000).astype(np.uint16), "16UC1")
        bag.camera_info("/camera/depth/camera_info", stamp, k=(CAMERA.fx, 0, CAMERA.cx, 0, CAMERA.fy, CAMERA.cy,
                                                              0, 0, 1), size=(CAMERA.width, CAMERA.height))
        bag.image("/camera/color/image_raw", stamp + 2_000_000, frame.color, "rgb8")
    return bag.close(), np.stack(poses)


def test_a_bag_placed_by_its_tf_is_merged_and_decomposed(room_bag, capsys):
    path, poses = room_bag
    code = main(["pipeline", "--bag", str(path), "--depth-topic", "/camera/depth/image_raw", "--color-topic",
                 "/camera/color/image_raw", "--poses", "tf", "--voxel", "0.03", "--ruleset", ARMAR3, "--json"])
    out = capsys.readouterr().out
    assert code == 0
    summary = json.loads(out)
    assert summary["poses"] == "given" and len(summary["frames"]) == 3
    assert summary["frames"][0].endswith("/camera/depth/image_raw#0")
    assert summary["primitives"]["plane"] >= 3


def test_a_bag_without_tf_poses_is_registered(room_bag, tmp_path, capsys):
    path, poses = room_bag
    trajectory = tmp_path / "traj.txt"
    code = main(["pipeline", "--bag", str(path), "--depth-topic", "/camera/depth/image_raw", "--color-topic",
                 "/camera/color/image_raw", "--voxel", "0.03", "--ruleset", ARMAR3, "--trajectory-out",
                 str(trajectory), "--quiet"])
    assert code == 0
    lines = [line.split() for line in trajectory.read_text().splitlines() if not line.startswith("#")]
    stamps = [float(line[0]) for line in lines]
    np.testing.assert_allclose(stamps, np.array(STAMPS_NS) / 1e9, atol=1e-6)  # the bag's header stamps
    moved = np.linalg.norm(np.array([float(v) for v in lines[2][1:4]]))
    assert moved == pytest.approx(0.30, abs=0.02)  # two steps of 15 cm


def test_a_bag_without_the_named_topic_lists_its_topics(room_bag, capsys):
    path, _ = room_bag
    code = main(["pipeline", "--bag", str(path), "--depth-topic", "/kinect/depth", "--ruleset", ARMAR3])
    err = capsys.readouterr().err
    assert code == 2 and "/kinect/depth" in err and "/camera/depth/image_raw" in err and len(err.splitlines()) == 1
