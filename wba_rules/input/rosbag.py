"""ROS 1 and ROS 2 bags to RGB-D frames: depth or organized point-cloud topics, colour, camera info and tf.

A bag is read with the pure-Python ``rosbags`` package (no ROS installation): a ROS 1 ``.bag``
file, or a ROS 2 bag folder (``metadata.yaml`` with its ``.db3`` or ``.mcap`` files; naming one
of those files opens its folder). Each ``sensor_msgs/Image`` on the depth topic, with the
``sensor_msgs/CameraInfo`` nearest in time, becomes a :class:`~wba_rules.input.sequence.RGBDFrame`;
so does each organized ``sensor_msgs/PointCloud2`` on a cloud topic. The colour image nearest
in header stamp, within 20 ms, is paired to each depth image. ``/tf`` and ``/tf_static`` give
each frame's pose: its ``header.frame_id`` (the camera's optical frame, REP-103) in a fixed
frame (REP-105), interpolated at the frame's stamp as tf2 does.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from wba_rules.errors import CloudError, CloudNotFoundError, FrameError, ParameterError, WbaWarning
from wba_rules.input.depth import Intrinsics
from wba_rules.input.sequence import RGBDFrame, check_same_size, frame_from_organized_points

__all__ = ["read_bag", "DEPTH_IMAGE_ENCODINGS", "COLOR_IMAGE_ENCODINGS", "COLOR_PAIRING_S"]

IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"
# tf2's message, and the ROS 1 tf package's older one with the same fields (still in some bags).
TF_MESSAGES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
TF_TOPICS = ("/tf", "/tf_static")

# Depth encoding -> (numpy sample type, raw units per metre): 16UC1 is millimetres (OpenNI,
# RealSense, Azure Kinect drivers), 32FC1 metres (depth_image_proc, simulators).
DEPTH_IMAGE_ENCODINGS = {"16UC1": ("u2", 1000.0), "32FC1": ("f4", 1.0)}
# Colour encoding -> (bytes per pixel, the channels that give R, G, B in order).
COLOR_IMAGE_ENCODINGS = {"rgb8": (3, (0, 1, 2)), "bgr8": (3, (2, 1, 0)), "rgba8": (4, (0, 1, 2)),
                         "bgra8": (4, (2, 1, 0)), "mono8": (1, (0, 0, 0))}
# A colour image further than this from a depth image in header stamp was taken at another moment
# (a 30 Hz camera's images are 33 ms apart): the frame gets no colour rather than the wrong one.
COLOR_PAIRING_S = 0.020
_COLOR_PAIRING_NS = round(COLOR_PAIRING_S * 1e9)
# With max_frames, the other topics are read only this far past the last depth message's recording
# time (header stamps lag recording by the driver's latency, well under this), so that the first
# frames of a long bag do not cost reading all of it.
_READ_MARGIN_NS = 2_000_000_000
# sensor_msgs/PointField datatypes.
_POINT_FIELD_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
_FLOAT32, _FLOAT64, _UINT32 = 7, 8, 6
# Below this angle (radians) between two quaternions, slerp would divide by a sin(theta) near zero;
# the normalised linear blend used instead differs from slerp by about theta**3, under 1e-18.
_SLERP_LINEAR_RAD = 1e-6


def read_bag(path: str | Path, *, depth_topic: str | None = None, color_topic: str | None = None,
             info_topic: str | None = None, cloud_topic: str | None = None, fixed_frame: str | None = None,
             max_frames: int | None = None) -> list[RGBDFrame]:
    """Read the RGB-D frames of a ROS 1 or ROS 2 bag.

    Parameters
    ----------
    path : str or Path
        A ROS 1 ``.bag`` file, a ROS 2 bag folder (with ``metadata.yaml``), or a ``.db3`` or
        ``.mcap`` file (its folder is opened when it has a ``metadata.yaml``, so that every file
        of a split bag is read).
    depth_topic : str, optional
        A ``sensor_msgs/Image`` topic of depth: ``16UC1`` (millimetres, 0 where there is no depth)
        or ``32FC1`` (metres, NaN or 0 where there is none).
    color_topic : str, optional
        A ``sensor_msgs/Image`` topic of colour registered to the depth (the same size):
        ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8`` or ``mono8``. Each depth image gets the colour
        image nearest to it in header stamp if that is within 20 ms (``COLOR_PAIRING_S``);
        otherwise its frame has no colour, and a :class:`~wba_rules.errors.WbaWarning` says how
        many frames lack it.
    info_topic : str, optional
        The ``sensor_msgs/CameraInfo`` topic of the depth camera; its ``K`` gives the intrinsics
        (distortion is not applied: give a rectified depth topic). The default is the
        ``camera_info`` beside the depth topic (``/camera/depth/image_raw`` ->
        ``/camera/depth/camera_info``), the name ROS drivers publish it under.
    cloud_topic : str, optional
        Instead of a depth topic: a ``sensor_msgs/PointCloud2`` topic of organized clouds
        (height > 1) in the optical frame, with float32 (or float64) ``x``, ``y``, ``z`` and an
        optional packed ``rgb`` (or ``rgba``) float32 or uint32 field. The camera is fitted to
        the points (:func:`~wba_rules.input.sequence.frame_from_organized_points`).
    fixed_frame : str, optional
        The tf frame the poses are in. The default is the root of the tf tree above the images'
        frame (``map``, or ``odom`` when the bag has no localisation).
    max_frames : int, optional
        Read only the first this many depth images (or clouds), in recording order.

    Returns
    -------
    list of RGBDFrame
        Sorted by header stamp. ``timestamp`` is the header stamp in seconds (the recording time
        when a driver left the stamp at zero); ``source`` is ``"<path>:<topic>#<k>"``, ``k``
        counting the topic's messages from 0 in recording order. ``pose`` is the 4x4 transform
        from the frame's ``header.frame_id`` to the fixed frame, or None when the bag has no tf.

    Raises
    ------
    CloudNotFoundError
        No such file or folder.
    CloudError
        Not a bag; a message that cannot be decoded; an unsupported image encoding; a colour
        image or camera info of another size than the depth; an unorganized point cloud; a topic
        without messages.
    ParameterError
        No depth or cloud topic given (the message lists the bag's candidates), both given, a
        topic the bag does not have or of another message type (the message lists the bag's
        topics with their types), no camera info for a depth topic, or ``max_frames`` not a
        positive integer.
    FrameError
        A frame whose pose tf cannot give: its frame or ``fixed_frame`` is not in the tf tree,
        the two are in separate trees, or the stamp is outside the time a transform of the chain
        was recorded for (tf2 does not extrapolate either). Also a ``fixed_frame`` for a bag
        without tf.

    Examples
    --------
    >>> frames = read_bag("run.bag", depth_topic="/camera/depth/image_raw",
    ...                   info_topic="/camera/depth/camera_info",
    ...                   color_topic="/camera/rgb/image_rect_color")  # doctest: +SKIP
    >>> frames[0].source, frames[0].depth_m.shape, frames[0].pose is None  # doctest: +SKIP
    ('run.bag:/camera/depth/image_raw#0', (480, 640), False)
    """
    from rosbags.highlevel import AnyReaderError

    source = str(path)
    if max_frames is not None and not (isinstance(max_frames, (int, np.integer)) and not isinstance(max_frames, bool)
                                       and max_frames >= 1):
        raise ParameterError(f"must be a positive integer, got {max_frames!r}", source="max_frames")
    with _open_bag(Path(path), source) as bag:
        try:
            return _read(bag, depth_topic=depth_topic, color_topic=color_topic, info_topic=info_topic,
                         cloud_topic=cloud_topic, fixed_frame=fixed_frame, max_frames=max_frames)
        except AnyReaderError as exc:  # a message the bag's own type definitions do not describe
            raise CloudError(f"a message cannot be decoded: {_first_line(exc)}", source=source) from None


# --------------------------------------------------------------------------------------- opening


@dataclass
class _Bag:
    reader: Any
    source: str

    def __enter__(self) -> _Bag:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.reader.close()

    @property
    def topics(self) -> dict[str, Any]:
        return self.reader.topics

    def messages(self, topics: list[str], stop_ns: int | None = None) -> Iterator[tuple[str, int, Any]]:
        """(topic, recording time in ns, message) of the topics, in recording order."""
        connections = [c for t in topics for c in self.topics[t].connections]
        if not connections:
            return
        for connection, time_ns, raw in self.reader.messages(connections=connections, stop=stop_ns):
            yield connection.topic, time_ns, self.reader.deserialize(raw, connection.msgtype)


def _open_bag(path: Path, source: str) -> _Bag:
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    if not path.exists():
        raise CloudNotFoundError("no such bag file or folder", source=source)
    expected = ("expected a ROS 1 .bag file, a ROS 2 bag folder (with metadata.yaml), or the .db3 or .mcap file "
                "in one")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise CloudError(f"not a ROS bag: a folder without metadata.yaml; {expected}", source=source)
        bag_path, ros1 = path, False
    elif path.suffix == ".bag":
        bag_path, ros1 = path, True
    elif path.suffix in (".db3", ".mcap"):
        bag_path = path.parent if (path.parent / "metadata.yaml").is_file() else path
        ros1 = False
    else:
        raise CloudError(f"not a ROS bag: {expected}", source=source)
    # Bags written before ROS 2 Iron hold no message definitions: they are read with Humble's
    # (a ROS 1 bag always holds its own).
    typestore = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    kind = "ROS 1 bag" if ros1 else "ROS 2 bag"
    try:
        reader = AnyReader([bag_path], default_typestore=typestore)
        reader.open()
    except (AnyReaderError, OSError, ValueError, KeyError, TypeError, AssertionError) as exc:
        # rosbags raises its own errors for a damaged bag, and builtins for some garbage
        raise CloudError(f"not a readable {kind}: {_first_line(exc)}", source=source) from None
    return _Bag(reader, source)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]


def _topic_list(topics: dict[str, Any]) -> str:
    return ", ".join(f"{name} ({info.msgtype})" for name, info in sorted(topics.items())) or "none"


def _check_topic(bag: _Bag, topic: str, msgtypes: tuple[str, ...], parameter: str) -> None:
    topics = bag.topics
    if topic not in topics:
        raise ParameterError(f"no topic {topic} ({parameter}) in the bag; its topics: {_topic_list(topics)}",
                             source=bag.source)
    if topics[topic].msgtype not in msgtypes:
        raise ParameterError(f"topic {topic} ({parameter}) is {topics[topic].msgtype}, not {' or '.join(msgtypes)}; "
                             f"the bag's topics: {_topic_list(topics)}", source=bag.source)


def _topics_of(bag: _Bag, msgtype: str) -> str:
    return ", ".join(sorted(t for t, info in bag.topics.items() if info.msgtype == msgtype)) or "none"


# --------------------------------------------------------------------------------------- reading


@dataclass
class _Depth:
    """A depth image (or an organized cloud's points) before its colour, camera and pose are known."""

    stamp_ns: int
    source: str
    frame_id: str
    depth_m: np.ndarray | None = None
    points: np.ndarray | None = None
    colors: np.ndarray | None = None
    color_dt_ns: int | None = None
    color_msg: Any = None
    color_source: str = ""


def _read(bag: _Bag, *, depth_topic: str | None, color_topic: str | None, info_topic: str | None,
          cloud_topic: str | None, fixed_frame: str | None, max_frames: int | None) -> list[RGBDFrame]:
    if depth_topic is None and cloud_topic is None:
        raise ParameterError(f"give a depth topic (depth_topic, a {IMAGE}) or an organized cloud topic (cloud_topic, "
                             f"a {POINT_CLOUD2}); the bag's Image topics: {_topics_of(bag, IMAGE)}; its PointCloud2 "
                             f"topics: {_topics_of(bag, POINT_CLOUD2)}", source=bag.source)
    if depth_topic is not None and cloud_topic is not None:
        raise ParameterError("give depth_topic or cloud_topic, not both", source=bag.source)
    if cloud_topic is not None and (color_topic is not None or info_topic is not None):
        raise ParameterError("a PointCloud2 carries its own colour and its camera is fitted to its points: give "
                             "color_topic and info_topic with depth_topic only", source=bag.source)
    topic = depth_topic if depth_topic is not None else cloud_topic
    _check_topic(bag, topic, (IMAGE,) if depth_topic is not None else (POINT_CLOUD2,),
                 "depth_topic" if depth_topic is not None else "cloud_topic")
    if depth_topic is not None:
        info_topic = _info_topic(bag, depth_topic, info_topic)
    if color_topic is not None:
        _check_topic(bag, color_topic, (IMAGE,), "color_topic")
    tf_topics = [t for t in TF_TOPICS if t in bag.topics]
    for tf_topic in tf_topics:
        _check_topic(bag, tf_topic, TF_MESSAGES, "tf")

    # The depth topic first and alone, so that max_frames can stop reading early.
    items, last_time_ns = [], None
    for k, (_, time_ns, msg) in enumerate(bag.messages([topic])):
        item_source = f"{bag.source}:{topic}#{k}"
        item = _Depth(_stamp_ns(msg, time_ns), item_source, _frame_id(msg))
        if depth_topic is not None:
            item.depth_m = _decode_depth(msg, item_source)
        else:
            item.points, item.colors = _decode_cloud(msg, item_source)
        items.append(item)
        last_time_ns = time_ns
        if max_frames is not None and len(items) >= max_frames:
            break
    if not items:
        raise CloudError(f"topic {topic} has no messages", source=bag.source)
    stop_ns = last_time_ns + _READ_MARGIN_NS if max_frames is not None else None
    items.sort(key=lambda item: item.stamp_ns)
    stamps = np.array([item.stamp_ns for item in items], dtype=np.int64)

    infos, tf = [], _TfTree(bag.source)
    others = ([info_topic] if info_topic else []) + ([color_topic] if color_topic else []) + tf_topics
    counts = dict.fromkeys(others, 0)
    for name, time_ns, msg in bag.messages(others, stop_ns):
        msg_source = f"{bag.source}:{name}#{counts[name]}"
        counts[name] += 1
        if name == info_topic:
            infos.append((_stamp_ns(msg, time_ns), msg, msg_source))
        elif name == color_topic:
            _offer_color(items, stamps, msg, _stamp_ns(msg, time_ns), msg_source)
        else:
            for transform in msg.transforms:
                tf.add(transform, static=(name == "/tf_static"))
    if info_topic and not infos:
        raise CloudError(f"the camera info topic {info_topic} has no messages: the depth images have no camera",
                         source=bag.source)

    if fixed_frame is not None and tf.empty:
        raise FrameError(f"fixed_frame {fixed_frame!r} was given but the bag has no tf (/tf, /tf_static) to give poses "
                         "in it", source=bag.source)
    fixed = _strip(fixed_frame) if fixed_frame is not None else None
    frames, uncoloured, warned_distortion = [], 0, False
    info_stamps = np.array([s for s, _, _ in infos], dtype=np.int64)
    for item in items:
        pose = None if tf.empty else tf.pose(item.frame_id, fixed, item.stamp_ns, item.source)
        timestamp = item.stamp_ns / 1e9
        if item.points is not None:
            frames.append(frame_from_organized_points(item.points, source=item.source, colors=item.colors,
                                                      timestamp=timestamp, pose=pose))
            continue
        _, info, info_source = infos[_nearest(info_stamps, item.stamp_ns)]
        intrinsics, distorted = _intrinsics(info, item.depth_m.shape, info_source, item.source)
        if distorted and not warned_distortion:
            warned_distortion = True
            warnings.warn(WbaWarning(f"{info_source}: the camera has distortion coefficients, which are not applied: "
                                     "give a rectified depth topic (image_rect) for exact geometry"), stacklevel=3)
        color = None
        if item.color_msg is not None:
            color = _decode_color(item.color_msg, item.color_source)
            if color.shape[:2] != item.depth_m.shape:
                raise CloudError(f"the colour image is {color.shape[1]}x{color.shape[0]} but its depth image "
                                 f"{item.source} is {item.depth_m.shape[1]}x{item.depth_m.shape[0]}: give the colour "
                                 "registered to the depth (or the depth aligned to the colour)",
                                 source=item.color_source)
        elif color_topic is not None:
            uncoloured += 1
        frames.append(RGBDFrame(item.depth_m, intrinsics, item.source, color, timestamp, pose))
    if uncoloured:
        warnings.warn(WbaWarning(f"{bag.source}: {uncoloured} of {len(frames)} depth images have no colour image on "
                                 f"{color_topic} within {COLOR_PAIRING_S * 1e3:.0f} ms of their stamp: those frames "
                                 "have no colour"), stacklevel=3)
    check_same_size(frames)
    return frames


def _info_topic(bag: _Bag, depth_topic: str, info_topic: str | None) -> str:
    if info_topic is not None:
        _check_topic(bag, info_topic, (CAMERA_INFO,), "info_topic")
        return info_topic
    # image_transport's convention: a camera's info is published beside its image.
    sibling = depth_topic.rsplit("/", 1)[0] + "/camera_info"
    if sibling in bag.topics and bag.topics[sibling].msgtype == CAMERA_INFO:
        return sibling
    raise ParameterError(f"depth images need their camera: give info_topic (a {CAMERA_INFO}); there is no "
                         f"{sibling}, and the bag's CameraInfo topics are: {_topics_of(bag, CAMERA_INFO)}",
                         source=bag.source)


def _stamp_ns(msg: Any, time_ns: int) -> int:
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return ns if ns else int(time_ns)  # a driver that leaves the stamp at zero: its recording time


def _seconds(stamp_ns: int) -> str:
    return f"{int(stamp_ns) // 10**9}.{int(stamp_ns) % 10**9:09d}"  # exact: a float of 1.7e9 s is 0.2 us apart


def _strip(frame_id: str) -> str:
    return frame_id.lstrip("/")  # tf1 wrote "/map"; tf2 and REP-105 name it "map"


def _frame_id(msg: Any) -> str:
    return _strip(str(msg.header.frame_id))


def _nearest(stamps: np.ndarray, stamp_ns: int) -> int:
    return int(np.argmin(np.abs(stamps - stamp_ns)))  # the first of equally near ones


def _offer_color(items: list[_Depth], stamps: np.ndarray, msg: Any, stamp_ns: int, color_source: str) -> None:
    """Keep the colour message for each depth image it is the nearest to so far (decoded later, once)."""
    lo = np.searchsorted(stamps, stamp_ns - _COLOR_PAIRING_NS, side="left")
    hi = np.searchsorted(stamps, stamp_ns + _COLOR_PAIRING_NS, side="right")
    for i in range(lo, hi):
        item = items[i]
        dt = abs(int(item.stamp_ns) - stamp_ns)
        if item.color_dt_ns is None or dt < item.color_dt_ns:
            item.color_dt_ns, item.color_msg, item.color_source = dt, msg, color_source


# --------------------------------------------------------------------------------------- images


def _image_rows(msg: Any, bytes_per_pixel: int, source: str) -> np.ndarray:
    """The (H, W * bytes_per_pixel) uint8 pixels of an Image, without the padding at the end of each row."""
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if height < 1 or width < 1:
        raise CloudError(f"the image is empty ({width}x{height})", source=source)
    if step < width * bytes_per_pixel:
        raise CloudError(f"the row step is {step} bytes, less than a row of {width} {msg.encoding} pixels "
                         f"({width * bytes_per_pixel} bytes)", source=source)
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
    if data.size < step * height:
        raise CloudError(f"{data.size} bytes of pixels for {height} rows of {step}: the message is truncated",
                         source=source)
    return data[:step * height].reshape(height, step)[:, :width * bytes_per_pixel]


def _decode_depth(msg: Any, source: str) -> np.ndarray:
    encoding = str(msg.encoding)
    if encoding.upper() not in DEPTH_IMAGE_ENCODINGS:
        raise CloudError(f"depth encoding {encoding!r} is not supported: expected {' or '.join(DEPTH_IMAGE_ENCODINGS)}",
                         source=source)
    sample, units_per_metre = DEPTH_IMAGE_ENCODINGS[encoding.upper()]
    dtype = np.dtype(sample).newbyteorder(">" if msg.is_bigendian else "<")
    rows = _image_rows(msg, dtype.itemsize, source)
    raw = np.ascontiguousarray(rows).view(dtype).reshape(rows.shape[0], -1)
    depth = raw.astype(np.float64) / units_per_metre  # divided, so 1234 mm is the nearest double to 1.234 m
    with np.errstate(invalid="ignore"):
        depth[~(np.isfinite(depth) & (depth > 0))] = np.nan  # 0 (and NaN, inf) is "no depth" in every driver
    return depth


def _decode_color(msg: Any, source: str) -> np.ndarray:
    encoding = str(msg.encoding).lower()
    if encoding not in COLOR_IMAGE_ENCODINGS:
        raise CloudError(f"colour encoding {msg.encoding!r} is not supported: expected one of "
                         f"{', '.join(COLOR_IMAGE_ENCODINGS)}", source=source)
    channels, order = COLOR_IMAGE_ENCODINGS[encoding]
    rows = _image_rows(msg, channels, source)
    pixels = rows.reshape(rows.shape[0], -1, channels)
    return np.ascontiguousarray(pixels[..., list(order)])


def _intrinsics(info: Any, shape: tuple[int, int], info_source: str, source: str) -> tuple[Intrinsics, bool]:
    """The depth camera from a CameraInfo (``K`` in ROS 1, ``k`` in ROS 2), and whether it has distortion."""
    height, width = shape
    info_size = (int(info.width), int(info.height))
    if info_size != (0, 0) and info_size != (width, height):
        raise CloudError(f"the camera info {info_source} is for {info_size[0]}x{info_size[1]} images but the depth "
                         f"image is {width}x{height}", source=source)
    k = np.asarray(info.k if hasattr(info, "k") else info.K, dtype=np.float64).reshape(-1)
    d = np.asarray(info.d if hasattr(info, "d") else info.D, dtype=np.float64).reshape(-1)
    try:
        camera = Intrinsics(k[0], k[4], k[2], k[5], width, height)
    except (ParameterError, IndexError):
        raise CloudError(f"the camera info holds no calibration: K = {k.tolist()}", source=info_source) from None
    return camera, bool(d.size and np.any(np.abs(d) > 1e-9))


# --------------------------------------------------------------------------------------- clouds


def _decode_cloud(msg: Any, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    """An organized PointCloud2's (H, W, 3) float64 points and (H, W, 3) uint8 colours (or None)."""
    height, width = int(msg.height), int(msg.width)
    if height <= 1:
        raise CloudError(f"the point cloud is unorganized (height {height}, width {width}): registration works on "
                         "images, so give the depth image topic or an organized cloud (height > 1)", source=source)
    fields = {f.name: f for f in msg.fields}
    endian = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for name in ("x", "y", "z"):
        f = fields.get(name)
        if f is None or f.datatype not in (_FLOAT32, _FLOAT64) or f.count != 1:
            have = ", ".join(f"{g.name}:{_POINT_FIELD_TYPES.get(g.datatype, g.datatype)}" for g in msg.fields)
            raise CloudError(f"expected float32 fields x, y, z; the cloud has {have or 'no fields'}", source=source)
        names.append(name)
        formats.append(endian + _POINT_FIELD_TYPES[f.datatype])
        offsets.append(int(f.offset))
    color_field = fields.get("rgb") or fields.get("rgba")
    if color_field is not None and color_field.datatype in (_FLOAT32, _UINT32) and color_field.count == 1:
        # Packed as 0x00RRGGBB in a float32's (or uint32's) bits, PCL's convention: read the bits as uint32.
        names.append("rgb")
        formats.append(endian + "u4")
        offsets.append(int(color_field.offset))
    point_step, row_step = int(msg.point_step), int(msg.row_step)
    try:
        dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": point_step})
    except ValueError:
        raise CloudError(f"the fields do not fit in a point of {point_step} bytes", source=source) from None
    if row_step < width * point_step:
        raise CloudError(f"the row step is {row_step} bytes, less than {width} points of {point_step}", source=source)
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
    if data.size < row_step * height:
        raise CloudError(f"{data.size} bytes of points for {height} rows of {row_step}: the message is truncated",
                         source=source)
    rows = np.ascontiguousarray(data[:row_step * height].reshape(height, row_step)[:, :width * point_step])
    cloud = rows.view(dtype).reshape(height, width)
    points = np.stack([cloud[n].astype(np.float64) for n in ("x", "y", "z")], axis=-1)
    colors = None
    if "rgb" in names:
        packed = cloud["rgb"].astype(np.uint32)
        colors = np.stack([(packed >> 16) & 0xFF, (packed >> 8) & 0xFF, packed & 0xFF], axis=-1).astype(np.uint8)
    return points, colors


# --------------------------------------------------------------------------------------- tf


@dataclass
class _Track:
    """A dynamic transform's samples, sorted by stamp."""

    stamps: list[int] = field(default_factory=list)
    translations: list[tuple[float, float, float]] = field(default_factory=list)
    rotations: list[tuple[float, float, float, float]] = field(default_factory=list)
    arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def finish(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.arrays is None:
            stamps = np.asarray(self.stamps, dtype=np.int64)
            # Sorted by stamp; of samples with the same stamp the last recorded wins, as in tf2's buffer.
            order = np.lexsort((np.arange(len(stamps)), stamps))
            keep = np.append(stamps[order][1:] != stamps[order][:-1], True)
            order = order[keep]
            self.arrays = (stamps[order], np.asarray(self.translations)[order], np.asarray(self.rotations)[order])
        return self.arrays


class _TfTree:
    """The transforms of ``/tf`` and ``/tf_static``: each frame's parent, and the transform to it over time."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.parents: dict[str, str] = {}
        self.static: dict[str, np.ndarray] = {}
        self.dynamic: dict[str, _Track] = {}

    @property
    def empty(self) -> bool:
        return not self.parents

    def add(self, transform: Any, *, static: bool) -> None:
        parent, child = _strip(str(transform.header.frame_id)), _strip(str(transform.child_frame_id))
        if self.parents.get(child, parent) != parent:
            raise FrameError(f"tf gives frame {child!r} two parents, {self.parents[child]!r} and {parent!r}: a tf tree "
                             "has one parent per frame", source=self.source)
        self.parents[child] = parent
        t, q = transform.transform.translation, transform.transform.rotation
        translation, rotation = (float(t.x), float(t.y), float(t.z)), (float(q.x), float(q.y), float(q.z), float(q.w))
        if static:
            # A latched static transform holds for all time; a later one replaces it.
            self.static[child] = _matrix(np.array(translation), np.array(rotation))
        else:
            track = self.dynamic.setdefault(child, _Track())
            track.stamps.append(_stamp_ns(transform, 0))
            track.translations.append(translation)
            track.rotations.append(rotation)

    def _chain(self, frame: str, source: str) -> list[str]:
        """The frame and its ancestors, up to the root of its tree."""
        chain = [frame]
        while chain[-1] in self.parents:
            chain.append(self.parents[chain[-1]])
            if chain[-1] in chain[:-1]:
                raise FrameError(f"tf has a loop: {' -> '.join(chain)}", source=source)
        return chain

    def _to_parent(self, child: str, stamp_ns: int, source: str) -> np.ndarray:
        if child in self.dynamic:  # a frame on both topics (rare) moves: its samples, not its one static value
            stamps, translations, rotations = self.dynamic[child].finish()
            parent = self.parents[child]
            if not stamps[0] <= stamp_ns <= stamps[-1]:
                raise FrameError(f"no transform from {child!r} to {parent!r} at {_seconds(stamp_ns)} s: tf has it "
                                 f"from {_seconds(stamps[0])} to {_seconds(stamps[-1])} s only, and is not "
                                 "extrapolated", source=source)
            i = int(np.searchsorted(stamps, stamp_ns, side="left"))
            if stamps[i] == stamp_ns:
                return _matrix(translations[i], rotations[i])
            s = (stamp_ns - stamps[i - 1]) / (stamps[i] - stamps[i - 1])
            translation = (1 - s) * translations[i - 1] + s * translations[i]
            return _matrix(translation, _slerp(rotations[i - 1], rotations[i], s))
        return self.static[child]

    def _to_root(self, chain: list[str], stamp_ns: int, source: str) -> np.ndarray:
        pose = np.eye(4)
        for child in reversed(chain[:-1]):  # root -> ... -> frame
            pose = pose @ self._to_parent(child, stamp_ns, source)
        return pose

    def pose(self, frame: str, fixed: str | None, stamp_ns: int, source: str) -> np.ndarray:
        """The 4x4 transform from ``frame`` to ``fixed`` (the root of the frame's tree if None) at the stamp."""
        known = sorted(set(self.parents) | set(self.parents.values()))
        if not frame:
            raise FrameError("the message has no header.frame_id: its pose cannot be looked up in tf", source=source)
        if frame not in known:
            raise FrameError(f"frame {frame!r} is not in the bag's tf tree (its frames: {', '.join(known)})",
                             source=source)
        chain = self._chain(frame, source)
        if fixed is None or fixed == chain[-1]:
            return self._to_root(chain, stamp_ns, source)
        if fixed not in known:
            raise FrameError(f"fixed frame {fixed!r} is not in the bag's tf tree (its frames: {', '.join(known)})",
                             source=source)
        fixed_chain = self._chain(fixed, source)
        if fixed_chain[-1] != chain[-1]:
            raise FrameError(f"no tf chain connects {frame!r} to fixed frame {fixed!r}: {frame!r} is under "
                             f"{chain[-1]!r} and {fixed!r} under {fixed_chain[-1]!r}", source=source)
        # Only the links below the frames' lowest common ancestor matter (and need data at this stamp).
        common = next(f for f in chain if f in fixed_chain)
        below = chain[:chain.index(common) + 1]
        fixed_below = fixed_chain[:fixed_chain.index(common) + 1]
        return np.linalg.inv(self._to_root(fixed_below, stamp_ns, source)) @ self._to_root(below, stamp_ns, source)


def _matrix(translation: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
    """A 4x4 transform from a translation and a unit quaternion (x, y, z, w), ROS's order."""
    norm = math.sqrt(float(np.dot(quaternion, quaternion)))
    x, y, z, w = np.asarray(quaternion, dtype=np.float64) / (norm if norm > 0 else 1.0)
    matrix = np.eye(4)
    matrix[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    matrix[:3, 3] = translation
    return matrix


def _slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions, along the shorter arc."""
    q0 = np.asarray(q0, dtype=np.float64) / np.linalg.norm(q0)
    q1 = np.asarray(q1, dtype=np.float64) / np.linalg.norm(q1)
    dot = float(np.dot(q0, q1))
    if dot < 0:  # q and -q are one rotation; the other sign would go the long way round
        q1, dot = -q1, -dot
    theta = math.acos(min(dot, 1.0))
    if theta < _SLERP_LINEAR_RAD:
        q = (1 - s) * q0 + s * q1
        return q / np.linalg.norm(q)
    return (math.sin((1 - s) * theta) * q0 + math.sin(s * theta) * q1) / math.sin(theta)
