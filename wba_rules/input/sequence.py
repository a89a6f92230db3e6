"""Sequences of RGB-D frames: depth (and colour) images with their camera, the input of registration.

A frame is a depth image in metres, the pinhole camera that took it, and optionally the colour
image registered to it, a timestamp and a known pose. Depth images of any encoding
:func:`~wba_rules.input.depth.read_depth_image` reads, organized point clouds (PCD, or a ROS
``PointCloud2`` of height > 1) and ROS bags all become frames, so that registration has one input.

Poses follow REP-103 and REP-105: a frame's points are in the camera's *optical* frame (x right,
y down, z forward), and ``pose`` is the 4x4 transform taking them into the fixed frame of the
sequence (``map`` or ``odom``).
"""

from __future__ import annotations

import glob
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from wba_rules.errors import CloudError, ParameterError
from wba_rules.input.cloud import Cloud
from wba_rules.input.depth import Intrinsics, depth_to_cloud, parse_intrinsics, read_depth_image

__all__ = ["RGBDFrame", "expand_paths", "read_frames", "read_color_image", "frame_from_organized_points",
           "frames_from_organized_clouds", "check_same_size"]

# The least-squares camera of an organized cloud must explain its points to this many pixels
# (rms); an organized cloud that is not a pinhole image (a resampled or stitched one) is refused.
_PINHOLE_RMS_PX = 0.5


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One depth image with its camera, as registration takes it.

    Attributes
    ----------
    depth_m : (H, W) float64 array
        Depth along the optical axis in metres, NaN where there is none.
    intrinsics : Intrinsics
        The pinhole camera of the depth image.
    source : str
        The file (or ``bag:topic#index``) the depth came from, for messages.
    color : (H, W, 3) uint8 array, or None
        The colour image registered to the depth.
    timestamp : float, or None
        Seconds (a bag's header stamp, or the frame's order when the files have none).
    pose : (4, 4) float64 array, or None
        A known pose: optical frame to the sequence's fixed frame.
    """

    depth_m: np.ndarray
    intrinsics: Intrinsics
    source: str
    color: np.ndarray | None = None
    timestamp: float | None = None
    pose: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) of the image."""
        return self.depth_m.shape

    def cloud(self) -> Cloud:
        """The frame's pixels with depth as an organized cloud in its optical frame."""
        return depth_to_cloud(self.depth_m, self.intrinsics, source=self.source, colors=self.color)


def expand_paths(pattern_or_paths: str | Path | Sequence[str | Path], what: str) -> list[Path]:
    """Files from a glob pattern (sorted in natural order: ``2.png`` before ``10.png``) or a list.

    Raises
    ------
    ParameterError
        The pattern matches nothing, or a listed file does not exist.
    """
    if isinstance(pattern_or_paths, (str, Path)):
        text = str(pattern_or_paths)
        matches = sorted(glob.glob(text), key=_natural_key) if glob.has_magic(text) else [text]
    else:
        matches = [str(p) for p in pattern_or_paths]
    if not matches:
        raise ParameterError(f"no file matches {str(pattern_or_paths)!r}", source=what)
    paths = [Path(m) for m in matches]
    for path in paths:
        if not path.is_file():
            raise ParameterError(f"no such file: {path}", source=what)
    return paths


def _natural_key(text: str) -> list:
    import re

    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def read_color_image(path: str | Path) -> np.ndarray:
    """An 8-bit colour image as (H, W, 3) uint8 (PNG, JPEG, PPM: whatever Pillow reads).

    Raises
    ------
    CloudError
        The file is not an image Pillow can read.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            return np.asarray(image.convert("RGB"), dtype=np.uint8)
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise CloudError(f"not a colour image: {str(exc).splitlines()[0]}", source=str(path)) from None


def check_same_size(frames: Sequence[RGBDFrame]) -> None:
    """Refuse a sequence whose frames differ in size: one camera took them, or they cannot be registered."""
    if not frames:
        raise ParameterError("no frames", source="frames")
    first = frames[0]
    for frame in frames[1:]:
        if frame.shape != first.shape:
            raise CloudError(f"the frame is {frame.shape[1]}x{frame.shape[0]} but {first.source} is "
                             f"{first.shape[1]}x{first.shape[0]}: the frames of a sequence come from one camera",
                             source=frame.source)


def read_frames(depth: str | Path | Sequence[str | Path], *, intrinsics: Intrinsics | str | Path | Sequence[float],
                color: str | Path | Sequence[str | Path] | None = None, depth_encoding: str | None = None,
                depth_scale: float | None = None, poses: Sequence[np.ndarray] | None = None) -> list[RGBDFrame]:
    """Read a sequence of depth images (and colour images) as frames.

    Parameters
    ----------
    depth : glob pattern, path, or list of paths
        The depth images, in order (a pattern's matches in natural order).
    intrinsics : Intrinsics, ``"fx,fy,cx,cy"`` or a JSON file
        The depth camera (required: a depth image holds no camera).
    color : glob pattern, path, or list of paths, optional
        One colour image per depth image, of the same size.
    depth_encoding, depth_scale
        As :func:`~wba_rules.input.depth.read_depth_image`.
    poses : sequence of (4, 4) arrays, optional
        Known optical-to-fixed poses, one per frame.

    Raises
    ------
    ParameterError
        No intrinsics, no file matching a pattern, or counts of colour images or poses that are not one per frame.
    CloudError
        A depth or colour image that cannot be read, or frames of different sizes.
    """
    if intrinsics is None or (isinstance(intrinsics, str) and not intrinsics.strip()):
        raise ParameterError("depth images need the camera's intrinsics: give --intrinsics fx,fy,cx,cy or a JSON "
                             "file", source="intrinsics")
    camera = parse_intrinsics(intrinsics)
    depth_paths = expand_paths(depth, "depth")
    color_paths = expand_paths(color, "color") if color is not None else None
    if color_paths is not None and len(color_paths) != len(depth_paths):
        raise ParameterError(f"{len(color_paths)} colour images for {len(depth_paths)} depth images: give one per "
                             "frame", source="color")
    if poses is not None and len(poses) != len(depth_paths):
        raise ParameterError(f"{len(poses)} poses for {len(depth_paths)} frames: give one per frame", source="poses")
    frames = []
    for k, path in enumerate(depth_paths):
        depth_m = read_depth_image(path, encoding=depth_encoding, depth_scale=depth_scale)
        rgb = read_color_image(color_paths[k]) if color_paths is not None else None
        if rgb is not None and rgb.shape[:2] != depth_m.shape:
            raise CloudError(f"the colour image is {rgb.shape[1]}x{rgb.shape[0]} but its depth image {path} is "
                             f"{depth_m.shape[1]}x{depth_m.shape[0]}", source=str(color_paths[k]))
        frames.append(RGBDFrame(depth_m, camera, str(path), rgb, float(k),
                                None if poses is None else np.asarray(poses[k], dtype=np.float64)))
    check_same_size(frames)
    return frames


def frame_from_organized_points(points: np.ndarray, *, source: str, colors: np.ndarray | None = None,
                                timestamp: float | None = None, pose: np.ndarray | None = None) -> RGBDFrame:
    """A frame from an organized cloud in an optical frame: its depth is z, its camera fitted to the points.

    Each valid pixel (u, v) with point (x, y, z) satisfies ``u = fx x / z + cx`` and
    ``v = fy y / z + cy`` for a pinhole camera, so two least-squares line fits give the
    intrinsics; their residual tells whether the cloud is a pinhole image at all.

    Parameters
    ----------
    points : (H, W, 3) array
        The points, NaN (or all zero) where there is none.
    colors : (H, W, 3) array, optional
        uint8 or floats in [0, 1].

    Raises
    ------
    CloudError
        Not (H, W, 3), fewer than 100 points in front of the camera, or points no pinhole camera explains.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 3 or min(points.shape[:2]) < 2:
        raise CloudError(f"expected an organized cloud of shape (H, W, 3), got {points.shape}", source=source)
    height, width = points.shape[:2]
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(points).all(axis=2) & (points[..., 2] > 0)
    if valid.sum() < 100:
        raise CloudError(f"{int(valid.sum())} points in front of the camera (z > 0): too few to be a depth frame",
                         source=source)
    v, u = np.nonzero(valid)
    x, y, z = (points[v, u, i] for i in range(3))
    intrinsics = []
    for pixel, ratio in ((u, x / z), (v, y / z)):
        design = np.stack([ratio, np.ones_like(ratio)], axis=1)
        (focal, centre), *_ = np.linalg.lstsq(design, pixel.astype(np.float64), rcond=None)
        rms = float(np.sqrt(np.mean((design @ (focal, centre) - pixel) ** 2)))
        if not (focal > 0 and rms <= _PINHOLE_RMS_PX):
            raise CloudError(f"the organized cloud is not a pinhole image (best camera misses its pixels by {rms:.2g} "
                             "px rms): it cannot be registered as a depth frame", source=source)
        intrinsics += [focal, centre]
    fx, cx, fy, cy = intrinsics
    if not (cx > 0 and cy > 0):
        raise CloudError(f"the organized cloud's fitted principal point ({cx:.1f}, {cy:.1f}) is outside the image",
                         source=source)
    depth = np.full((height, width), np.nan)
    depth[v, u] = z
    rgb = None
    if colors is not None:
        colors = np.asarray(colors)
        rgb = colors.astype(np.uint8) if colors.dtype.kind in "ui" else np.clip(np.nan_to_num(colors) * 255 + 0.5,
                                                                                0, 255).astype(np.uint8)
    return RGBDFrame(depth, Intrinsics(fx, fy, cx, cy, width, height), source, rgb, timestamp, pose)


def frames_from_organized_clouds(paths: str | Path | Sequence[str | Path], *, units: str = "m") -> list[RGBDFrame]:
    """Frames from organized point-cloud files (PCD), each in its sensor's optical frame.

    Raises
    ------
    CloudError
        A file that is not organized, or not a pinhole image; frames of different sizes.
    """
    from wba_rules.input.loader import load_cloud

    frames = []
    for k, path in enumerate(expand_paths(paths, "clouds")):
        cloud = load_cloud(path, units=units)
        if not cloud.width or not cloud.height or cloud.height < 2:
            raise CloudError("not an organized cloud (it has no image height): give depth images with --depth, or "
                             "one registered cloud to wba extract", source=str(path))
        grid = np.full((cloud.height * cloud.width, 3), np.nan)
        grid[cloud.source_indices] = cloud.points
        colors = None
        if cloud.colors is not None:
            colors = np.zeros((cloud.height * cloud.width, 3))
            colors[cloud.source_indices] = cloud.colors
            colors = colors.reshape(cloud.height, cloud.width, 3)
        frames.append(frame_from_organized_points(grid.reshape(cloud.height, cloud.width, 3), source=str(path),
                                                  colors=colors, timestamp=float(k)))
    check_same_size(frames)
    return frames
