"""``load_cloud``: any supported file to a :class:`Cloud` of valid points in metres."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Sequence

import numpy as np

from wba_rules._columns import take_rows
from wba_rules.errors import CloudError, CloudNotFoundError, ParameterError
from wba_rules.input.arrays import read_npy, read_xyz
from wba_rules.input.cloud import Cloud
from wba_rules.input.depth import DEPTH_FORMATS, Intrinsics, depth_to_cloud, parse_intrinsics, read_depth_image
from wba_rules.input.pcd import read_pcd
from wba_rules.input.ply import read_ply
from wba_rules.input.units import metres_per_unit, warn_if_implausible_extent

__all__ = ["load_cloud", "cloud_from_array", "SUPPORTED_FORMATS"]

SUPPORTED_FORMATS = ("pcd", "ply", "xyz", "npy") + DEPTH_FORMATS
_FORMAT_ALIASES = {"txt": "xyz", "tif": "tiff"}


def _format_of(path: Path, file_format: str | None) -> str:
    fmt = (file_format or path.suffix.lstrip(".")).lower()
    fmt = _FORMAT_ALIASES.get(fmt, fmt)
    if fmt not in SUPPORTED_FORMATS:
        raise ParameterError(f"{path}: unsupported format {fmt!r}: expected one of {', '.join(SUPPORTED_FORMATS)}",
                             source="format")
    return fmt


# No measurement lies a million kilometres away; a coordinate beyond this is a sentinel (some
# drivers write FLT_MAX for "no return") or corruption, and squaring it, or dividing the
# extent by a voxel edge, would overflow later arithmetic.
MAX_COORDINATE_M = 1e9
_MAX_COORDINATE_TEXT = f"{MAX_COORDINATE_M:.0e}".replace("e+0", "e")  # "1e9"


def cloud_from_array(points: np.ndarray, *, colors: np.ndarray | None = None, units: str = "m",
                     source: str = "<array>", image_shape: tuple[int, int] | None = None,
                     sensor_origin: np.ndarray | None = None) -> Cloud:
    """Build a Cloud from raw points, dropping invalid ones.

    A point is invalid when any coordinate is NaN or infinite, or beyond
    ``MAX_COORDINATE_M`` (1e9 m) in metres, or when it is exactly the origin: depth sensors
    cannot measure at their own centre, and several drivers write (0, 0, 0) for a pixel
    without depth.

    Parameters
    ----------
    points : (N, 3) array_like, in ``units``
    colors : (N, 3) array_like in [0, 1], optional
        Values outside [0, 1] are clipped to it, NaN read as 0.
    units : {"m", "cm", "mm"}
    """
    scale = metres_per_unit(units)
    with np.errstate(invalid="ignore"):  # widening a signalling NaN sets the flag; it is dropped below
        points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise CloudError(f"expected points of shape (N, 3), got {points.shape}", source=source)
    n_source = len(points)
    if n_source == 0:
        raise CloudError("the cloud contains no points", source=source)
    if colors is not None:
        with np.errstate(invalid="ignore"):
            colors = np.asarray(colors, dtype=np.float64)
        if colors.shape != points.shape:
            raise CloudError(f"expected colors of shape {points.shape}, got {colors.shape}", source=source)
    scaled = points * scale
    # by columns: a test along each row of three took 16 ms on a 640x480 frame, 2 ms this way
    valid = np.ones(len(points), dtype=bool)
    seen = np.zeros(len(points), dtype=bool)
    for k in range(points.shape[1]):
        valid &= np.abs(scaled[:, k]) <= MAX_COORDINATE_M
        seen |= points[:, k] != 0.0
    valid &= seen
    if not valid.any():
        raise CloudError(f"the cloud has no valid points: all {n_source} are NaN, infinite, beyond "
                         f"{_MAX_COORDINATE_TEXT} m or missing", source=source)
    kept = take_rows(scaled, valid)
    warn_if_implausible_extent(kept, source, units)
    kept_colors = None if colors is None else np.clip(np.nan_to_num(take_rows(colors, valid)), 0.0, 1.0)
    origin = _sensor_origin(sensor_origin, scale, source)
    height, width = image_shape if image_shape else (None, None)
    return Cloud(points=kept, colors=kept_colors, source_indices=np.flatnonzero(valid).astype(np.int64),
                 source=source, n_source_points=n_source, width=width, height=height,
                 sensor_origin_m=origin, input_units=units)


def _sensor_origin(origin: np.ndarray | None, scale: float, source: str) -> np.ndarray:
    if origin is None:
        return np.zeros(3)
    origin = np.asarray(origin, dtype=np.float64) * scale
    if origin.shape != (3,) or not (np.abs(origin) <= MAX_COORDINATE_M).all():
        raise CloudError(f"the sensor origin {origin.tolist()} is not three finite coordinates within "
                         f"{_MAX_COORDINATE_TEXT} m", source=source)
    return origin


def load_cloud(path: str | Path, *, units: str = "m", file_format: str | None = None,
               sensor: np.ndarray | None = None, intrinsics: Intrinsics | str | Path | Sequence[float] | None = None,
               depth_encoding: str | None = None, depth_scale: float | None = None) -> Cloud:
    """Read a PCD, PLY, XYZ or NPY point cloud, or a depth image (PNG, PGM, TIFF) with its intrinsics.

    Parameters
    ----------
    path : str or Path
    units : {"m", "cm", "mm"}, default "m"
        The unit the file is written in; points are converted to metres. A UnitsWarning is
        issued when the result spans more than a room, the sign of millimetres read as metres,
        or, read in cm or mm, less than 5 cm, the sign of metres read as millimetres.
    file_format : {"pcd", "ply", "xyz", "npy", "png", "pgm", "tiff"}, optional
        Overrides the format guessed from the file name (``.txt`` is xyz, ``.tif`` tiff).
    sensor : (3,) array_like, optional
        The sensor position in the file's frame and units. PLY, XYZ and NPY files have none
        (the origin is assumed; for a depth image it is the camera's centre); for a PCD it
        replaces the ``VIEWPOINT``. Plane normals are turned toward it, and it is recorded in
        the output (``sensor_position``, world frame).
    intrinsics : Intrinsics, "fx,fy,cx,cy", four numbers or a JSON file, optional
        The depth camera's pinhole model; required for a depth image, refused for a cloud.
        The cloud is in the camera's optical frame (x right, y down, z forward), organized,
        its ``source_indices`` the pixels ``row * W + col`` (see :func:`depth_to_cloud`).
    depth_encoding : {"mm", "tum", "sun", "nyu"}, optional
        What a depth image's raw values mean (default ``mm``; see :func:`read_depth_image`).
    depth_scale : float, optional
        Raw values per metre, instead of ``depth_encoding``.

    Raises
    ------
    CloudNotFoundError
        The file does not exist.
    CloudError
        The file is truncated, garbage, empty, or has no valid point.
    ParameterError
        Unknown unit or format; a depth image without intrinsics, or with ``units`` other
        than metres; depth options for a point cloud; bad intrinsics, encoding or scale.
    """
    path = Path(path)
    metres_per_unit(units)
    fmt = _format_of(path, file_format)
    source = str(path)
    if not path.is_file():
        raise CloudNotFoundError("no such file", source=source)
    if fmt in DEPTH_FORMATS:
        return _load_depth_image(path, units, sensor, intrinsics, depth_encoding, depth_scale)
    if intrinsics is not None or depth_encoding is not None or depth_scale is not None:
        raise ParameterError("intrinsics, a depth encoding and a depth scale apply to depth images (PNG, PGM, "
                             f"TIFF) only, not to a {fmt} cloud", source=source)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CloudError(f"cannot read: {exc.strerror}", source=source) from None
    if not raw:
        raise CloudError("the file is empty", source=source)
    shape = None
    origin = None
    if fmt == "pcd":
        points, colors, header = read_pcd(source, raw)
        shape = (header.height, header.width) if header.height > 1 else None
        origin = np.asarray(header.viewpoint[:3])
    elif fmt == "ply":
        points, colors = read_ply(source, raw)
    elif fmt == "xyz":
        points, colors = read_xyz(source, raw)
    else:
        points, colors, shape = read_npy(source, raw)
    if sensor is not None:
        origin = sensor
    return cloud_from_array(points, colors=colors, units=units, source=source, image_shape=shape,
                            sensor_origin=origin)


def _load_depth_image(path: Path, units: str, sensor, intrinsics, depth_encoding: str | None,
                      depth_scale: float | None) -> Cloud:
    source = str(path)
    if intrinsics is None:
        raise ParameterError("a depth image needs the camera intrinsics to become a cloud: give --intrinsics "
                             "fx,fy,cx,cy or FILE.json", source=source)
    if units != "m":
        # The encoding says what the raw values are; a unit on top would scale them twice.
        raise ParameterError(f"units {units!r} do not apply to a depth image: give --depth-encoding or "
                             "--depth-scale", source=source)
    camera = parse_intrinsics(intrinsics)  # before the image is read: a typo fails fast
    cloud = depth_to_cloud(read_depth_image(path, depth_encoding, depth_scale), camera, source=source)
    if sensor is not None:
        cloud = dataclasses.replace(cloud, sensor_origin_m=_sensor_origin(sensor, 1.0, source))
    return cloud
