"""ROS 1 and ROS 2 bags to RGB-D frames (wba_rules.input.rosbag), on small bags written here with rosbags' writers.

The scene is closed form: a 32x24 pinhole camera looks at a tilted plane n.p = d, so the depth of
pixel (u, v) is d / (n . ((u - cx) / fx, (v - cy) / fy, 1)). The tf tree is map -> odom ->
base_link (dynamic) -> camera_optical (static); its expected poses are computed here with
scipy's Rotation and Slerp, not with the reader's code.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation, Slerp

from wba_rules.errors import CloudError, CloudNotFoundError, FrameError, ParameterError, WbaWarning
from wba_rules.input.rosbag import read_bag

WIDTH, HEIGHT = 32, 24
FX, FY, CX, CY = 30.0, 31.0, 15.5, 11.5
T0_NS = 1_700_000_000 * 10**9
FRAME_NS = [T0_NS, T0_NS + 50_000_000, T0_NS + 100_000_000]  # 0, 50, 100 ms
PLANE_NORMAL = np.array([0.2, -0.3, 1.0])
PLANE_OFFSETS_M = [2.0, 2.1, 2.2]  # one plane per frame, so the frames differ

DEPTH, INFO, COLOR, CLOUD = "/camera/depth/image_raw", "/camera/depth/camera_info", "/camera/color/image_raw", \
    "/camera/depth/points"
FLAVOURS = ["ros1", "ros2-sqlite3", "ros2-mcap"]

# map -> odom: constant but sent twice (at -10 ms and 110 ms); odom -> base_link: moves 1 m along x and turns
# 90 degrees about z between 0 and 100 ms; base_link -> camera_optical: static, the REP-103 optical rotation.
MAP_ODOM = ((1.0, 2.0, 0.0), Rotation.from_euler("z", 30, degrees=True).as_quat())
ODOM_BASE = [(FRAME_NS[0], (0.0, 0.0, 0.0), Rotation.identity().as_quat()),
             (FRAME_NS[2], (1.0, 0.0, 0.0), Rotation.from_euler("z", 90, degrees=True).as_quat())]
BASE_CAMERA = ((0.1, 0.0, 1.2), np.array([-0.5, 0.5, -0.5, 0.5]))


def plane_depth_m(offset_m: float) -> np.ndarray:
    v, u = np.indices((HEIGHT, WIDTH), dtype=np.float64)
    rays = np.stack([(u - CX) / FX, (v - CY) / FY, np.ones_like(u)], axis=-1)
    return offset_m / (rays @ PLANE_NORMAL)


def plane_points(offset_m: float) -> np.ndarray:
    v, u = np.indices((HEIGHT, WIDTH), dtype=np.float64)
    z = plane_depth_m(offset_m)
    return np.stack([(u - CX) * z / FX, (v - CY) * z / FY, z], axis=-1)


def matrix(translation, quaternion) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat(quaternion).as_matrix()
    out[:3, 3] = translation
    return out


def expected_odom_base(stamp_ns: int) -> np.ndarray:
    # seconds after T0: nanoseconds since 1970 as floats are 256 ns apart, 3e-6 of the 100 ms between the samples
    times = [(s - T0_NS) * 1e-9 for s, _, _ in ODOM_BASE]
    at = (stamp_ns - T0_NS) * 1e-9
    slerp = Slerp(times, Rotation.from_quat([q for _, _, q in ODOM_BASE]))
    translation = [np.interp(at, times, [t[i] for _, t, _ in ODOM_BASE]) for i in range(3)]
    out = np.eye(4)
    out[:3, :3] = slerp([at]).as_matrix()[0]
    out[:3, 3] = translation
    return out


def expected_pose(stamp_ns: int, fixed: str = "map") -> np.ndarray:
    below_odom = expected_odom_base(stamp_ns) @ matrix(*BASE_CAMERA)
    return matrix(*MAP_ODOM) @ below_odom if fixed == "map" else below_odom


class Bag:
    """A bag of one flavour being written: messages built by name with the flavour's own field names."""

    def __init__(self, path: Path, flavour: str) -> None:
        self.ros1 = flavour == "ros1"
        if self.ros1:
            self.store = get_typestore(Stores.ROS1_NOETIC)  # which has no tf2_msgs: registered here
            self.store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                                   "tf2_msgs/msg/TFMessage"))
            self.path = path.with_suffix(".bag")
            self.writer = Writer1(self.path)
        else:
            self.store = get_typestore(Stores.ROS2_HUMBLE)
            self.path = path
            plugin = StoragePlugin.MCAP if flavour.endswith("mcap") else StoragePlugin.SQLITE3
            self.writer = Writer2(path, version=9, storage_plugin=plugin)
        self.writer.open()
        self.connections = {}

    def make(self, typename: str, **values):
        """A message; keys match the store's field names case-insensitively (CameraInfo's K is k in ROS 2)."""
        names = {name.lower(): name for name, _ in self.store.fielddefs[typename][1]}
        return self.store.types[typename](**{names[key.lower()]: value for key, value in values.items()})

    def header(self, stamp_ns: int, frame_id: str):
        stamp = self.make("builtin_interfaces/msg/Time", sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        extra = {"seq": 0} if self.ros1 else {}
        return self.make("std_msgs/msg/Header", stamp=stamp, frame_id=frame_id, **extra)

    def write(self, topic: str, msg, time_ns: int) -> None:
        typename = msg.__msgtype__
        if topic not in self.connections:
            self.connections[topic] = self.writer.add_connection(topic, typename, typestore=self.store)
        data = self.store.serialize_ros1(msg, typename) if self.ros1 else self.store.serialize_cdr(msg, typename)
        self.writer.write(self.connections[topic], time_ns, data)

    def image(self, topic: str, stamp_ns: int, pixels: np.ndarray, encoding: str, *, frame_id: str = "camera_optical",
              big_endian: bool = False, padding: int = 0) -> None:
        """An Image of (H, W[, C]) samples, each row followed by `padding` junk bytes."""
        height, width = pixels.shape[:2]
        pixels = pixels.astype(pixels.dtype.newbyteorder(">" if big_endian else "<"))
        rows = pixels.reshape(height, -1).view(np.uint8).reshape(height, -1)
        rows = np.concatenate([rows, np.full((height, padding), 0xAB, np.uint8)], axis=1)
        self.write(topic, self.make("sensor_msgs/msg/Image", header=self.header(stamp_ns, frame_id), height=height,
                                    width=width, encoding=encoding, is_bigendian=int(big_endian),
                                    step=rows.shape[1], data=rows.reshape(-1)), stamp_ns + 10_000_000)

    def camera_info(self, topic: str, stamp_ns: int, k=(FX, 0.0, CX, 0.0, FY, CY, 0.0, 0.0, 1.0),
                    size=(WIDTH, HEIGHT), d=(0.0,) * 5) -> None:
        roi = self.make("sensor_msgs/msg/RegionOfInterest", x_offset=0, y_offset=0, height=0, width=0,
                        do_rectify=False)
        self.write(topic, self.make("sensor_msgs/msg/CameraInfo", header=self.header(stamp_ns, "camera_optical"),
                                    height=size[1], width=size[0], distortion_model="plumb_bob",
                                    d=np.array(d, dtype=np.float64), k=np.array(k, dtype=np.float64),
                                    r=np.eye(3).reshape(-1), p=np.zeros(12), binning_x=0, binning_y=0, roi=roi),
                   stamp_ns + 10_000_000)

    def tf(self, topic: str, stamp_ns: int, parent: str, child: str, translation, quaternion) -> None:
        transform = self.make("geometry_msgs/msg/Transform",
                              translation=self.make("geometry_msgs/msg/Vector3", x=translation[0], y=translation[1],
                                                    z=translation[2]),
                              rotation=self.make("geometry_msgs/msg/Quaternion", x=quaternion[0], y=quaternion[1],
                                                 z=quaternion[2], w=quaternion[3]))
        stamped = self.make("geometry_msgs/msg/TransformStamped", header=self.header(stamp_ns, parent),
                            child_frame_id=child, transform=transform)
        self.write(topic, self.make("tf2_msgs/msg/TFMessage", transforms=[stamped]), stamp_ns + 1_000_000)

    def cloud(self, topic: str, stamp_ns: int, points: np.ndarray, rgb: np.ndarray | None = None) -> None:
        """A PointCloud2 of (H, W, 3) points: x, y, z float32 at 0, 4, 8, packed rgb float32 at 16, 32-byte points,
        rows padded by 16 bytes."""
        height, width = points.shape[:2]
        point_step, row_step = 32, width * 32 + 16
        data = np.zeros((height, row_step), np.uint8)
        records = data[:, :width * point_step].reshape(height, width, point_step)
        records[..., :12] = points.astype("<f4").view(np.uint8).reshape(height, width, 12)
        fields = [self.make("sensor_msgs/msg/PointField", name=n, offset=4 * i, datatype=7, count=1)
                  for i, n in enumerate("xyz")]
        if rgb is not None:
            packed = (rgb[..., 0].astype("<u4") << 16) | (rgb[..., 1].astype("<u4") << 8) | rgb[..., 2]
            records[..., 16:20] = packed.astype("<u4").view(np.uint8).reshape(height, width, 4)
            fields.append(self.make("sensor_msgs/msg/PointField", name="rgb", offset=16, datatype=7, count=1))
        self.write(topic, self.make("sensor_msgs/msg/PointCloud2", header=self.header(stamp_ns, "camera_optical"),
                                    height=height, width=width, fields=fields, is_bigendian=False,
                                    point_step=point_step, row_step=row_step, data=data.reshape(-1),
                                    is_dense=False), stamp_ns + 10_000_000)

    def close(self) -> Path:
        self.writer.close()
        return self.path


def color_image(k: int) -> np.ndarray:
    """(H, W, 3) RGB: red is the column, green the row, blue the frame (so a wrong pairing shows)."""
    v, u = np.indices((HEIGHT, WIDTH))
    return np.stack([u * 8, v * 10, np.full_like(u, 100 + 50 * k)], axis=-1).astype(np.uint8)


def write_tf(bag: Bag, odom_base=ODOM_BASE) -> None:
    bag.tf("/tf_static", T0_NS - 500_000_000, "base_link", "camera_optical", *BASE_CAMERA)
    for stamp_ns in (T0_NS - 10_000_000, T0_NS + 110_000_000):
        bag.tf("/tf", stamp_ns, "map", "odom", *MAP_ODOM)
    for stamp_ns, translation, quaternion in odom_base:
        bag.tf("/tf", stamp_ns, "odom", "base_link", translation, quaternion)


def write_camera_bag(path: Path, flavour: str, *, encoding: str = "16UC1", big_endian: bool = False,
                     info: bool = True, tf: bool = True, color_encoding: str | None = "bgr8",
                     odom_base=ODOM_BASE, frame_id: str = "camera_optical") -> Path:
    """Three depth images of the plane (a zero or NaN at pixel (0, 0): no depth), their camera info, colour and tf.

    Colour: frame 0 has an image 5 ms after it and a decoy 12 ms before (the nearer wins); frame 1 one 5 ms
    before; frame 2 only one 30 ms after, too far to pair.
    """
    bag = Bag(path, flavour)
    if tf:
        write_tf(bag, odom_base)
    for k, stamp_ns in enumerate(FRAME_NS):
        depth = plane_depth_m(PLANE_OFFSETS_M[k])
        if encoding == "16UC1":
            pixels = np.round(depth * 1000).astype(np.uint16)
            pixels[0, 0] = 0
        else:
            pixels = depth.astype(np.float32)
            pixels[0, 0] = np.nan
        bag.image(DEPTH, stamp_ns, pixels, encoding, big_endian=big_endian, padding=6, frame_id=frame_id)
        if info:
            bag.camera_info(INFO, stamp_ns)
        if color_encoding is not None:
            offsets_ms = {0: (5, -12), 1: (-5,), 2: (30,)}[k]
            for offset_ms in offsets_ms:
                rgb = color_image(k) if offset_ms != -12 else np.zeros((HEIGHT, WIDTH, 3), np.uint8)
                bag.image(COLOR, stamp_ns + offset_ms * 1_000_000, encode_color(rgb, color_encoding), color_encoding,
                          padding=3)
    return bag.close()


def encode_color(rgb: np.ndarray, encoding: str) -> np.ndarray:
    alpha = np.full(rgb.shape[:2] + (1,), 7, np.uint8)
    return {"rgb8": rgb, "bgr8": rgb[..., ::-1], "rgba8": np.concatenate([rgb, alpha], axis=-1),
            "bgra8": np.concatenate([rgb[..., ::-1], alpha], axis=-1), "mono8": rgb[..., 0],
            "yuv422": rgb[..., :2]}[encoding]


def read_quietly(path: Path, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WbaWarning)
        return read_bag(path, **kwargs)


@pytest.fixture(params=FLAVOURS)
def flavour(request) -> str:
    return request.param


@pytest.fixture
def camera_bag(tmp_path, flavour) -> Path:
    return write_camera_bag(tmp_path / "run", flavour)


# ----------------------------------------------------------------------------- depth, camera, colour


def test_16uc1_depth_is_millimetres_with_its_camera_and_stamps(camera_bag):
    with pytest.warns(WbaWarning, match="1 of 3 depth images have no colour image"):
        frames = read_bag(camera_bag, depth_topic=DEPTH, info_topic=INFO, color_topic=COLOR)
    assert len(frames) == 3
    for k, frame in enumerate(frames):
        expected = np.round(plane_depth_m(PLANE_OFFSETS_M[k]) * 1000) / 1000
        expected[0, 0] = np.nan
        np.testing.assert_array_equal(frame.depth_m, expected)
        assert frame.depth_m.dtype == np.float64
        assert (frame.intrinsics.fx, frame.intrinsics.fy, frame.intrinsics.cx, frame.intrinsics.cy) == (FX, FY, CX, CY)
        assert (frame.intrinsics.width, frame.intrinsics.height) == (WIDTH, HEIGHT)
        assert frame.timestamp == FRAME_NS[k] / 1e9  # the nearest double to the header stamp
        assert frame.source == f"{camera_bag}:{DEPTH}#{k}"
    assert [f.timestamp for f in frames] == sorted(f.timestamp for f in frames)


def test_32fc1_big_endian_depth_is_metres(tmp_path, flavour):
    bag = write_camera_bag(tmp_path / "run", flavour, encoding="32FC1", big_endian=True, color_encoding=None)
    frames = read_bag(bag, depth_topic=DEPTH, info_topic=INFO)
    for k, frame in enumerate(frames):
        expected = plane_depth_m(PLANE_OFFSETS_M[k]).astype(np.float32).astype(np.float64)
        expected[0, 0] = np.nan
        np.testing.assert_array_equal(frame.depth_m, expected)
        assert frame.color is None


def test_camera_info_defaults_to_the_one_beside_the_depth_topic(camera_bag):
    frames = read_quietly(camera_bag, depth_topic=DEPTH)
    assert frames[0].intrinsics.fx == FX


def test_bgr8_colour_is_read_as_rgb_and_paired_by_the_nearest_stamp_within_20_ms(camera_bag):
    frames = read_quietly(camera_bag, depth_topic=DEPTH, info_topic=INFO, color_topic=COLOR)
    np.testing.assert_array_equal(frames[0].color, color_image(0))  # +5 ms, not the black decoy at -12 ms
    np.testing.assert_array_equal(frames[1].color, color_image(1))  # -5 ms
    assert frames[2].color is None  # the only image is 30 ms away
    cloud = frames[0].cloud()
    assert cloud.colors is not None and len(cloud.colors) == WIDTH * HEIGHT - 1


@pytest.mark.parametrize("encoding", ["rgb8", "rgba8", "bgra8", "mono8"])
def test_other_colour_encodings(tmp_path, encoding):
    bag = write_camera_bag(tmp_path / "run", "ros2-sqlite3", color_encoding=encoding)
    frames = read_quietly(bag, depth_topic=DEPTH, info_topic=INFO, color_topic=COLOR)
    rgb = color_image(0)
    expected = np.repeat(rgb[..., :1], 3, axis=-1) if encoding == "mono8" else rgb
    np.testing.assert_array_equal(frames[0].color, expected)


def test_max_frames_reads_the_first_ones(camera_bag):
    frames = read_bag(camera_bag, depth_topic=DEPTH, info_topic=INFO, max_frames=2)
    assert [f.source.rsplit("#", 1)[1] for f in frames] == ["0", "1"]
    assert frames[1].pose is not None


def test_a_file_of_a_ros2_bag_opens_its_folder(tmp_path):
    for flavour, suffix in (("ros2-sqlite3", ".db3"), ("ros2-mcap", ".mcap")):
        folder = write_camera_bag(tmp_path / flavour, flavour, color_encoding=None)
        (storage_file,) = folder.glob(f"*{suffix}")
        assert len(read_bag(storage_file, depth_topic=DEPTH, info_topic=INFO)) == 3


# ----------------------------------------------------------------------------- tf


def test_pose_is_the_chain_of_transforms_interpolated_at_each_stamp(camera_bag):
    frames = read_quietly(camera_bag, depth_topic=DEPTH, info_topic=INFO)
    for k, frame in enumerate(frames):
        np.testing.assert_allclose(frame.pose, expected_pose(FRAME_NS[k]), atol=1e-12)


def test_halfway_between_two_tf_messages_is_the_halfway_pose(camera_bag):
    frames = read_quietly(camera_bag, depth_topic=DEPTH, info_topic=INFO, fixed_frame="odom")
    odom_base = frames[1].pose @ np.linalg.inv(matrix(*BASE_CAMERA))  # frame 1 is at 50 ms, tf at 0 and 100 ms
    np.testing.assert_allclose(odom_base[:3, 3], [0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(odom_base[:3, :3], Rotation.from_euler("z", 45, degrees=True).as_matrix(), atol=1e-12)
    for k, frame in enumerate(frames):
        np.testing.assert_allclose(frame.pose, expected_pose(FRAME_NS[k], fixed="odom"), atol=1e-12)


def test_fixed_frame_below_the_camera_inverts_the_chain(camera_bag):
    frames = read_quietly(camera_bag, depth_topic=DEPTH, info_topic=INFO, fixed_frame="base_link")
    np.testing.assert_allclose(frames[2].pose, matrix(*BASE_CAMERA), atol=1e-12)


def test_ros1_frame_ids_with_a_leading_slash(tmp_path):
    bag = write_camera_bag(tmp_path / "run", "ros1", frame_id="/camera_optical", color_encoding=None)
    frames = read_bag(bag, depth_topic=DEPTH, info_topic=INFO, fixed_frame="/map")
    np.testing.assert_allclose(frames[0].pose, expected_pose(FRAME_NS[0]), atol=1e-12)


def test_no_tf_means_no_pose(tmp_path, flavour):
    bag = write_camera_bag(tmp_path / "run", flavour, tf=False, color_encoding=None)
    assert all(f.pose is None for f in read_bag(bag, depth_topic=DEPTH, info_topic=INFO))
    with pytest.raises(FrameError, match="no tf"):
        read_bag(bag, depth_topic=DEPTH, info_topic=INFO, fixed_frame="map")


def test_unresolvable_chains_are_frame_errors(tmp_path, flavour):
    bag = write_camera_bag(tmp_path / "run", flavour, color_encoding=None)
    with pytest.raises(FrameError, match="fixed frame 'world' is not in the bag's tf tree") as error:
        read_bag(bag, depth_topic=DEPTH, info_topic=INFO, fixed_frame="world")
    assert "base_link, camera_optical, map, odom" in str(error.value)
    other = write_camera_bag(tmp_path / "other", flavour, frame_id="ir_optical", color_encoding=None)
    with pytest.raises(FrameError, match="frame 'ir_optical' is not in the bag's tf tree"):
        read_bag(other, depth_topic=DEPTH, info_topic=INFO)
    # odom -> base_link only up to 50 ms: the frame at 100 ms would need extrapolation
    short = write_camera_bag(tmp_path / "short", flavour, color_encoding=None,
                             odom_base=[ODOM_BASE[0], (FRAME_NS[1], (0.5, 0, 0), ODOM_BASE[1][2])])
    with pytest.raises(FrameError, match="no transform from 'base_link' to 'odom' at 1700000000.100000000 s: tf has "
                                         "it from 1700000000.000000000 to 1700000000.050000000 s only"):
        read_bag(short, depth_topic=DEPTH, info_topic=INFO)


# ----------------------------------------------------------------------------- point clouds


def test_organized_point_cloud_round_trips_to_its_points(tmp_path, flavour):
    bag = Bag(tmp_path / "clouds", flavour)
    write_tf(bag)
    written = []
    for k, stamp_ns in enumerate(FRAME_NS):
        points = plane_points(PLANE_OFFSETS_M[k]).astype(np.float32)
        points[3, 4] = np.nan
        written.append(points)
        bag.cloud(CLOUD, stamp_ns, points, rgb=color_image(k))
    frames = read_bag(bag.close(), cloud_topic=CLOUD)
    for k, frame in enumerate(frames):
        cloud = frame.cloud()
        valid = np.isfinite(written[k]).all(axis=-1).reshape(-1)
        np.testing.assert_allclose(cloud.points, written[k].reshape(-1, 3)[valid], atol=1e-5)
        np.testing.assert_array_equal(cloud.source_indices, np.flatnonzero(valid))
        np.testing.assert_array_equal(frame.color, color_image(k))
        np.testing.assert_allclose(frame.pose, expected_pose(FRAME_NS[k]), atol=1e-12)
        assert frame.intrinsics.fx == pytest.approx(FX, rel=1e-5)


def test_unorganized_point_cloud_is_refused(tmp_path, flavour):
    bag = Bag(tmp_path / "clouds", flavour)
    bag.cloud(CLOUD, T0_NS, plane_points(2.0).reshape(1, -1, 3))
    with pytest.raises(CloudError, match=r"unorganized \(height 1, width 768\): registration works on images"):
        read_bag(bag.close(), cloud_topic=CLOUD)


# ----------------------------------------------------------------------------- bad input


def one_line(error: pytest.ExceptionInfo, path: Path) -> str:
    text = str(error.value)
    assert "\n" not in text and text.startswith(str(path))
    return text


def test_paths_that_are_not_bags(tmp_path):
    with pytest.raises(CloudNotFoundError, match="no such bag"):
        read_bag(tmp_path / "missing.bag", depth_topic=DEPTH)
    notes = tmp_path / "notes.txt"
    notes.write_text("hello")
    with pytest.raises(CloudError, match="not a ROS bag: expected a ROS 1 .bag file") as error:
        read_bag(notes, depth_topic=DEPTH)
    one_line(error, notes)
    with pytest.raises(CloudError, match="not a ROS bag: a folder without metadata.yaml"):
        read_bag(tmp_path, depth_topic=DEPTH)
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 4)
    with pytest.raises(CloudError, match="not a readable ROS 1 bag") as error:
        read_bag(garbage, depth_topic=DEPTH)
    one_line(error, garbage)
    (tmp_path / "ros2").mkdir()
    (tmp_path / "ros2" / "metadata.yaml").write_text("not: [a, bag")
    with pytest.raises(CloudError, match="not a readable ROS 2 bag"):
        read_bag(tmp_path / "ros2", depth_topic=DEPTH)


def test_missing_topic_lists_the_topics_with_their_types(camera_bag):
    with pytest.raises(ParameterError, match=r"no topic /camera/depth \(depth_topic\)") as error:
        read_bag(camera_bag, depth_topic="/camera/depth")
    text = one_line(error, camera_bag)
    for listed in (f"{DEPTH} (sensor_msgs/msg/Image)", f"{INFO} (sensor_msgs/msg/CameraInfo)",
                   "/tf (tf2_msgs/msg/TFMessage)", "/tf_static (tf2_msgs/msg/TFMessage)"):
        assert listed in text
    with pytest.raises(ParameterError, match=f"no topic /nope \\(color_topic\\).*{DEPTH}"):
        read_bag(camera_bag, depth_topic=DEPTH, color_topic="/nope")


def test_topic_of_the_wrong_type(camera_bag):
    with pytest.raises(ParameterError, match=f"topic {INFO} \\(depth_topic\\) is sensor_msgs/msg/CameraInfo, not "
                                             "sensor_msgs/msg/Image"):
        read_bag(camera_bag, depth_topic=INFO)
    with pytest.raises(ParameterError, match=f"topic {DEPTH} \\(cloud_topic\\) is sensor_msgs/msg/Image, not "
                                             "sensor_msgs/msg/PointCloud2"):
        read_bag(camera_bag, cloud_topic=DEPTH)
    with pytest.raises(ParameterError, match=f"topic {DEPTH} \\(info_topic\\) is sensor_msgs/msg/Image"):
        read_bag(camera_bag, depth_topic=DEPTH, info_topic=DEPTH)


def test_depth_without_camera_info(tmp_path, flavour):
    bag = write_camera_bag(tmp_path / "run", flavour, info=False, color_encoding=None)
    with pytest.raises(ParameterError, match="depth images need their camera: give info_topic .*there is no "
                                             "/camera/depth/camera_info, and the bag's CameraInfo topics are: none"):
        read_bag(bag, depth_topic=DEPTH)


def test_no_topic_given_lists_the_candidates(camera_bag):
    with pytest.raises(ParameterError, match=f"the bag's Image topics: {COLOR}, {DEPTH}; its PointCloud2 topics: "
                                             "none") as error:
        read_bag(camera_bag)
    one_line(error, camera_bag)
    with pytest.raises(ParameterError, match="give depth_topic or cloud_topic, not both"):
        read_bag(camera_bag, depth_topic=DEPTH, cloud_topic=CLOUD)
    with pytest.raises(ParameterError, match="max_frames: must be a positive integer, got 0"):
        read_bag(camera_bag, depth_topic=DEPTH, max_frames=0)


def test_unsupported_encodings_list_what_is(tmp_path):
    bag = write_camera_bag(tmp_path / "depth", "ros2-sqlite3", encoding="8UC1", color_encoding=None)
    with pytest.raises(CloudError, match=f"{DEPTH}#0: depth encoding '8UC1' is not supported: expected 16UC1 or "
                                         "32FC1"):
        read_bag(bag, depth_topic=DEPTH, info_topic=INFO)
    bag = write_camera_bag(tmp_path / "color", "ros1", color_encoding="yuv422")
    with pytest.raises(CloudError, match="colour encoding 'yuv422' is not supported: expected one of rgb8, bgr8, "
                                         "rgba8, bgra8, mono8"):
        read_quietly(bag, depth_topic=DEPTH, info_topic=INFO, color_topic=COLOR)


def test_distortion_is_not_applied_and_says_so(tmp_path):
    bag = Bag(tmp_path / "distorted", "ros1")
    bag.image(DEPTH, T0_NS, np.full((HEIGHT, WIDTH), 1000, np.uint16), "16UC1")
    bag.camera_info(INFO, T0_NS, d=(0.1, -0.2, 0.0, 0.0, 0.0))
    with pytest.warns(WbaWarning, match=f"{INFO}#0: the camera has distortion coefficients, which are not applied"):
        frames = read_bag(bag.close(), depth_topic=DEPTH)
    assert frames[0].intrinsics.fx == FX


def test_uncalibrated_or_mis_sized_camera_info(tmp_path):
    bag = Bag(tmp_path / "zero", "ros2-sqlite3")
    bag.image(DEPTH, T0_NS, np.full((HEIGHT, WIDTH), 1000, np.uint16), "16UC1")
    bag.camera_info(INFO, T0_NS, k=(0.0,) * 9)
    with pytest.raises(CloudError, match=r"camera_info#0: the camera info holds no calibration: K = \[0.0"):
        read_bag(bag.close(), depth_topic=DEPTH)
    bag = Bag(tmp_path / "size", "ros2-sqlite3")
    bag.image(DEPTH, T0_NS, np.full((HEIGHT, WIDTH), 1000, np.uint16), "16UC1")
    bag.camera_info(INFO, T0_NS, size=(640, 480))
    with pytest.raises(CloudError, match=f"{DEPTH}#0: the camera info .*{INFO}#0 is for 640x480 images but the "
                                         "depth image is 32x24"):
        read_bag(bag.close(), depth_topic=DEPTH)
