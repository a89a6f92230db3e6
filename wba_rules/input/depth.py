"""Depth images (16-bit PNG, PGM or TIFF) to metres, and back-projection to an organized cloud.

A depth image holds one integer per pixel whose meaning depends on who wrote it: millimetres
(OpenNI, RealSense, the PCL grabber), a fifth of a millimetre (TUM RGB-D), millimetres turned
by three bits (SUN RGB-D) or the Kinect's raw disparity (NYU Depth). :func:`read_depth_image`
turns it into metres; :func:`depth_to_cloud` puts each pixel where the camera saw it.

PNG is decoded by Pillow, after its header says it holds 16-bit greyscale; not by Open3D,
whose reader (libpng's simplified one) applies a ``gAMA`` or ``sRGB`` chunk to 16-bit samples
and so rewrites depths (a raw 1000 came back as 7). PGM is a header and raw samples, read
here (the NYU dumps store them little-endian, against the format). TIFF, with its many
layouts and compressions, is read by ``tifffile``.
"""

from __future__ import annotations

import io
import json
import logging
import math
import re
import struct
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from wba_rules._columns import take_rows
from wba_rules.errors import CloudError, CloudNotFoundError, ParameterError, UnitsWarning
from wba_rules.input.cloud import Cloud
from wba_rules.input.units import MIN_PLAUSIBLE_EXTENT_M

__all__ = ["Intrinsics", "parse_intrinsics", "read_depth_image", "depth_to_cloud", "DEPTH_ENCODINGS",
           "DEPTH_FORMATS"]

# What each encoding's raw value means; DEPTH_ENCODINGS is what the CLI and the errors list.
DEPTH_ENCODINGS = ("mm", "tum", "sun", "nyu")
DEPTH_FORMATS = ("png", "pgm", "tiff")
_TUM_SCALE = 5000.0
# The NYU Depth toolbox's depth_rel2depth_abs: metres = 351.3 / (1092.5 - raw disparity); the
# Kinect writes 2047 where it measured nothing, and any value at or above 1092.5 is no depth.
_NYU_NUMERATOR, _NYU_DISPARITY_LIMIT = 351.3, 1092.5
# No coordinate of a real scan lies this far away (the same bound as the point-cloud loader).
_MAX_COORDINATE_M = 1e9

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_TIFF_MAGICS = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")
_PNG_COLOURS = {0: "greyscale", 2: "RGB", 3: "palette", 4: "greyscale with alpha", 6: "RGBA"}
# A depth camera sees a room: its median depth is a few metres, and beyond this the encoding is
# wrong (NYU's little-endian disparities read as millimetres come out at 54 m).
_MAX_PLAUSIBLE_MEDIAN_M = 20.0
# An image larger than this is no depth frame; refusing it early keeps a damaged header from
# asking for gigabytes (a 4K sensor has 8.3 million pixels).
_MAX_PIXELS = 1 << 26


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera: focal lengths and principal point in pixels.

    Parameters
    ----------
    fx, fy : float
        Focal lengths in pixels, positive.
    cx, cy : float
        The principal point in pixels (column, row), positive; pixel centres are at integer
        coordinates, so the centre of a 640x480 image is (319.5, 239.5).
    width, height : int, optional
        The image size the intrinsics were calibrated for; when given, an image of another
        size is refused instead of back-projected with the wrong camera.

    Raises
    ------
    ParameterError
        A value that is not a positive finite number (or, for width and height, a positive integer).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int | None = None
    height: int | None = None

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy"):
            value = getattr(self, name)
            if not _is_number(value) or not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a positive finite number, got {value!r}", source="intrinsics")
            object.__setattr__(self, name, float(value))
        for name in ("width", "height"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
                                          and value > 0):
                raise ParameterError(f"{name} must be a positive integer, got {value!r}", source="intrinsics")


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


_INTRINSICS_KEYS = ("fx", "fy", "cx", "cy")


def parse_intrinsics(value: Intrinsics | str | Path | Sequence[float]) -> Intrinsics:
    """Intrinsics from ``"fx,fy,cx,cy"``, four numbers, or a JSON file.

    Parameters
    ----------
    value : Intrinsics, str, Path or sequence of four numbers
        A string naming an existing file, or ending in ``.json``, is read as a JSON object
        ``{"fx": .., "fy": .., "cx": .., "cy": ..}`` with optional ``"width"`` and ``"height"``;
        any other string is four comma-separated numbers.

    Raises
    ------
    ParameterError
        Not four positive finite numbers, a missing or unreadable file, unknown or missing keys.
    """
    if isinstance(value, Intrinsics):
        return value
    if isinstance(value, Path) or (isinstance(value, str) and (value.strip().lower().endswith(".json")
                                                              or Path(value).is_file())):
        return _intrinsics_file(Path(value))
    if isinstance(value, str):
        try:
            numbers = [float(v) for v in value.split(",")]
        except ValueError:
            raise ParameterError(f"expected fx,fy,cx,cy (four numbers) or a JSON file, got {value!r}",
                                 source="intrinsics") from None
    else:
        try:
            numbers = list(value)
        except TypeError:
            raise ParameterError(f"expected fx,fy,cx,cy, four numbers or a JSON file, got {value!r}",
                                 source="intrinsics") from None
    if len(numbers) != 4:
        raise ParameterError(f"expected four numbers fx,fy,cx,cy, got {len(numbers)}: {value!r}", source="intrinsics")
    return Intrinsics(*numbers)


def _intrinsics_file(path: Path) -> Intrinsics:
    source = str(path)
    if not path.is_file():
        raise ParameterError("no such intrinsics file", source=source)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ParameterError(f"not a JSON intrinsics file: {str(exc).splitlines()[0]}", source=source) from None
    if not isinstance(data, dict):
        raise ParameterError(f"expected a JSON object with keys {', '.join(_INTRINSICS_KEYS)}, got "
                             f"{type(data).__name__}", source=source)
    missing = [k for k in _INTRINSICS_KEYS if k not in data]
    unknown = sorted(set(data) - set(_INTRINSICS_KEYS) - {"width", "height"})
    if missing or unknown:
        problem = f"missing {', '.join(missing)}" if missing else f"unknown keys {', '.join(unknown)}"
        raise ParameterError(f"{problem}: expected fx, fy, cx, cy and optionally width, height", source=source)
    try:
        return Intrinsics(**data)
    except ParameterError as exc:  # the file, not the word "intrinsics", is what the user must fix
        raise ParameterError(exc.message, source=source) from None


def read_depth_image(path: str | Path, encoding: str | None = None, depth_scale: float | None = None) -> np.ndarray:
    """Read a 16-bit single-channel depth image as metres.

    Parameters
    ----------
    path : str or Path
        A PNG, binary PGM (P5) or TIFF file; the format is recognised from its first bytes.
    encoding : {"mm", "tum", "sun", "nyu"}, optional
        What the raw values mean. ``mm``: millimetres; ``tum``: raw / 5000 (TUM RGB-D);
        ``sun``: millimetres rotated by 3 bits, ``((d >> 3) | (d << 13)) & 0xFFFF`` (SUN RGB-D);
        ``nyu``: Kinect disparity, 351.3 / (1092.5 - d), with a PGM's samples read
        little-endian as the NYU Depth dumps are written (the PGM standard is big-endian).
        The default is ``mm`` unless ``depth_scale`` is given.
    depth_scale : float, optional
        Raw values per metre (metres = raw / depth_scale), instead of an ``encoding``.

    Returns
    -------
    (H, W) float64 array
        Depth along the optical axis in metres; NaN where the image has no depth (raw 0, or a
        NYU disparity at or above 1092.5).

    Raises
    ------
    CloudNotFoundError
        The file does not exist.
    CloudError
        Not a PNG, PGM or TIFF; truncated or corrupt; not 16-bit single-channel; no pixel with depth.
    ParameterError
        An unknown encoding, a depth scale that is not a positive finite number, or both given.

    Warns
    -----
    UnitsWarning
        The median depth is beyond 20 m or under 5 cm: the encoding or scale is wrong.
    """
    encoding, depth_scale = _check_encoding(encoding, depth_scale)
    path = Path(path)
    source = str(path)
    raw = _read_bytes(path)
    values = _decode(raw, source, little_endian_pgm=encoding == "nyu")
    depth = _to_metres(values, encoding, depth_scale)
    with_depth = np.isfinite(depth)
    read_as = f"encoding {encoding!r}" if encoding else f"depth scale {depth_scale:g}"
    if not with_depth.any():
        raise CloudError(f"no pixel has depth: all {depth.size} are 0 or invalid (read with {read_as})",
                         source=source)
    _warn_if_implausible(float(np.median(depth[with_depth])), source, read_as)
    return depth


def _check_encoding(encoding: str | None, depth_scale: float | None) -> tuple[str | None, float | None]:
    if encoding is not None and depth_scale is not None:
        raise ParameterError(f"give a depth encoding or a depth scale, not both (got {encoding!r} and "
                             f"{depth_scale!r})", source="depth_scale")
    if depth_scale is not None:
        if not _is_number(depth_scale) or not (math.isfinite(depth_scale) and depth_scale > 0):
            raise ParameterError(f"expected a positive finite number of raw units per metre, got {depth_scale!r}",
                                 source="depth_scale")
        return None, float(depth_scale)
    encoding = "mm" if encoding is None else encoding
    if encoding not in DEPTH_ENCODINGS:
        raise ParameterError(f"unknown depth encoding {encoding!r}: expected one of {', '.join(DEPTH_ENCODINGS)} "
                             "(or a depth scale)", source="depth_encoding")
    return encoding, None


def _read_bytes(path: Path) -> bytes:
    if not path.is_file():
        raise CloudNotFoundError("no such file", source=str(path))
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CloudError(f"cannot read: {exc.strerror}", source=str(path)) from None
    if not raw:
        raise CloudError("the file is empty", source=str(path))
    return raw


def _decode(raw: bytes, source: str, *, little_endian_pgm: bool) -> np.ndarray:
    """The image's raw samples as an (H, W) uint16 array, whatever the file's format."""
    if raw.startswith(_PNG_SIGNATURE):
        return _decode_png(raw, source)
    if raw[:2] == b"P5":
        return _decode_pgm(raw, source, little_endian=little_endian_pgm)
    if raw[:2] in (b"P1", b"P2", b"P3", b"P4", b"P6"):
        raise CloudError(f"a Netpbm {raw[:2].decode()} image, not a binary greyscale PGM (P5) of 16-bit depths",
                         source=source)
    if raw[:4] in _TIFF_MAGICS:
        return _decode_tiff(raw, source)
    raise CloudError("not a depth image: expected a PNG, PGM (P5) or TIFF file", source=source)


def _check_size(width: int, height: int, source: str) -> None:
    if width < 1 or height < 1 or width * height > _MAX_PIXELS:
        raise CloudError(f"not a usable image size: {width}x{height}", source=source)


def _not_16_bit(description: str, source: str) -> CloudError:
    return CloudError(f"{description}, not a 16-bit single-channel depth image", source=source)


# -- PGM -----------------------------------------------------------------------------------------

_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n\r]*[\n\r])*([^\s#]+)")


def _decode_pgm(raw: bytes, source: str, *, little_endian: bool) -> np.ndarray:
    position = 2
    fields = []
    for _ in range(3):  # width, height, maxval, separated by whitespace and comments
        match = _PGM_TOKEN.match(raw, position)
        if match is None or not match.group(1).isdigit():
            raise CloudError("not a valid PGM header: expected width, height and maxval", source=source)
        fields.append(int(match.group(1)))
        position = match.end()
    width, height, maxval = fields
    if position >= len(raw) or raw[position:position + 1] not in b" \t\n\r\x0b\x0c":
        raise CloudError("not a valid PGM header: no whitespace after maxval", source=source)
    position += 1  # exactly one whitespace character ends the header
    _check_size(width, height, source)
    if not 0 < maxval < 65536:
        raise CloudError(f"not a valid PGM header: maxval {maxval} is not in 1..65535", source=source)
    if maxval < 256:
        raise _not_16_bit(f"an 8-bit PGM (maxval {maxval})", source)
    need = width * height * 2
    if len(raw) - position < need:
        raise CloudError(f"truncated: the header declares {width}x{height} 16-bit pixels ({need} bytes) but "
                         f"{len(raw) - position} bytes follow", source=source)
    # Netpbm stores 16-bit samples most significant byte first; the NYU Depth dumps do not.
    dtype = "<u2" if little_endian else ">u2"
    return np.frombuffer(raw, dtype=dtype, count=width * height, offset=position).reshape(height, width).astype(
        np.uint16)


# -- PNG -----------------------------------------------------------------------------------------

def _png_chunks(raw: bytes, source: str):
    """(type, data) of each chunk up to IEND, each checked against its CRC."""
    position = len(_PNG_SIGNATURE)
    while True:
        if len(raw) - position < 12:
            raise CloudError("truncated: the PNG ends before its IEND chunk", source=source)
        length, kind = struct.unpack_from(">I4s", raw, position)
        end = position + 8 + length
        if end + 4 > len(raw):
            raise CloudError(f"truncated: the {kind.decode('latin-1')!r} chunk declares {length} bytes but "
                             f"{max(len(raw) - position - 12, 0)} follow", source=source)
        data = raw[position + 8:end]
        (crc,) = struct.unpack_from(">I", raw, end)
        if zlib.crc32(kind + data) != crc:
            raise CloudError(f"corrupt: the {kind.decode('latin-1')!r} chunk fails its CRC check", source=source)
        yield kind, data
        if kind == b"IEND":
            return
        position = end + 4


def _decode_png(raw: bytes, source: str) -> np.ndarray:
    chunks = _png_chunks(raw, source)
    kind, header = next(chunks)
    if kind != b"IHDR" or len(header) != 13:
        raise CloudError("not a valid PNG: the first chunk is not IHDR", source=source)
    width, height, bit_depth, colour, compression, filtering, interlace = struct.unpack(">IIBBBBB", header)
    _check_size(width, height, source)
    if colour != 0 or bit_depth != 16:
        raise _not_16_bit(f"a PNG of {bit_depth}-bit {_PNG_COLOURS.get(colour, f'colour type {colour}')}", source)
    if compression != 0 or filtering != 0:
        raise CloudError(f"not a valid PNG: compression method {compression}, filter method {filtering}",
                         source=source)
    compressed = b"".join(data for kind, data in chunks if kind == b"IDAT")
    if interlace == 0:
        # Pillow pads a short image with zeros (no depth) and ignores a bad filter type: checked here, since a
        # broken file must not read as a scene with holes
        stride = width * 2
        expected = height * (stride + 1)
        try:
            data = zlib.decompressobj().decompress(compressed, expected)  # at most what the header declares
        except zlib.error as exc:
            raise CloudError(f"corrupt image data: {exc}", source=source) from None
        if len(data) != expected:
            raise CloudError(f"truncated: the image data hold {len(data)} bytes, not the {expected} of "
                             f"{width}x{height} 16-bit pixels", source=source)
        filters = np.frombuffer(data, dtype=np.uint8)[::stride + 1]
        if (filters > 4).any():
            row = int(np.argmax(filters > 4))
            raise CloudError(f"corrupt image data: row {row} has filter type {filters[row]}, not 0 to 4",
                             source=source)
    from PIL import Image  # here, not at the top: only PNG input pays for importing it

    try:
        with Image.open(io.BytesIO(raw)) as image:
            image.load()
            samples = np.asarray(image)
    except Exception as exc:  # Pillow raises OSError, SyntaxError or ValueError on damaged data
        raise CloudError(f"corrupt image data: {(str(exc).strip().splitlines() or [type(exc).__name__])[0]}",
                         source=source) from None
    if samples.shape != (height, width):
        raise CloudError(f"truncated: the image data hold {samples.shape} samples, not {height}x{width}",
                         source=source)
    return samples.astype(np.uint16)


# -- TIFF ----------------------------------------------------------------------------------------

def _decode_tiff(raw: bytes, source: str) -> np.ndarray:
    import tifffile  # here, not at the top: only TIFF input pays for importing it

    # tifffile logs what it finds wrong (through logging, to stderr when nothing is set up)
    # and may then fail with a bare IndexError; its log is the better reason, and stderr
    # must hold one line only.
    log = _Collect()
    logger = logging.getLogger("tifffile")
    propagate, logger.propagate = logger.propagate, False
    logger.addHandler(log)
    try:
        with tifffile.TiffFile(io.BytesIO(raw)) as tiff:
            if not len(tiff.pages):
                raise ValueError("no image in it")
            page = tiff.pages[0]
            shape, dtype = tuple(page.shape), page.dtype
            if len(shape) != 2 or dtype != np.uint16:
                raise _not_16_bit(f"a {dtype} TIFF of shape {'x'.join(map(str, shape))}", source)
            _check_size(shape[1], shape[0], source)
            image = page.asarray()
    except CloudError:
        raise
    except Exception as exc:  # tifffile raises many kinds on a damaged file; all mean the same here
        reason = log.messages[0] if log.messages else (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise CloudError(f"not a readable TIFF: {reason}", source=source) from None
    finally:
        logger.removeHandler(log)
        logger.propagate = propagate
    # A warning it logged on a file it then read (an odd tag, say) is no reason to refuse the depths.
    return np.asarray(image, dtype=np.uint16)


class _Collect(logging.Handler):
    """Keeps the messages of tifffile's log, without the ``<tifffile.TiffPages @8>`` prefix."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append((re.sub(r"^<[^>]*>\s*", "", record.getMessage()).splitlines() or [""])[0])


# -- metres and the cloud ------------------------------------------------------------------------

def _to_metres(values: np.ndarray, encoding: str | None, depth_scale: float | None) -> np.ndarray:
    if encoding == "nyu":
        disparity = values.astype(np.float64)
        depth = np.full(values.shape, np.nan)
        measured = disparity < _NYU_DISPARITY_LIMIT
        depth[measured] = _NYU_NUMERATOR / (_NYU_DISPARITY_LIMIT - disparity[measured])
        return depth
    if encoding == "sun":
        values = (values >> 3) | (values << 13)  # a rotation: in uint16 the bits shifted past 16 drop out
    scale = {"mm": 1000.0, "tum": _TUM_SCALE, "sun": 1000.0}.get(encoding, depth_scale)
    depth = values / scale
    depth[values == 0] = np.nan  # 0 is how every one of these writers marks a pixel without depth
    return depth


def _warn_if_implausible(median_m: float, source: str, read_as: str) -> None:
    # The median, not the extent: a few stray far pixels (a NYU disparity just under its limit
    # is hundreds of metres) are no sign of a wrong scale, a whole scene at 40 km is.
    if median_m > _MAX_PLAUSIBLE_MEDIAN_M or median_m < MIN_PLAUSIBLE_EXTENT_M:
        warnings.warn(f"{source}: read with {read_as}, the median depth is {median_m:.3g} m, not what a depth "
                      "sensor sees; check --depth-encoding or --depth-scale", UnitsWarning, stacklevel=3)


def depth_to_cloud(depth_m: np.ndarray, intrinsics: Intrinsics | str | Path | Sequence[float], *, source: str,
                   colors: np.ndarray | None = None) -> Cloud:
    """Back-project a depth image into an organized cloud in the camera's optical frame.

    Pixel (u, v) (column, row) with depth z becomes ``x = (u - cx) z / fx``,
    ``y = (v - cy) z / fy``, ``z``: x right, y down, z forward, the sensor at the origin.

    Parameters
    ----------
    depth_m : (H, W) array_like
        Depth along the optical axis in metres; NaN, infinite, zero or negative is no depth.
    intrinsics : Intrinsics, or anything :func:`parse_intrinsics` reads
    source : str
        The file the depth came from, for messages and ``Cloud.source``.
    colors : (H, W, 3) array_like, optional
        uint8 (0-255) or floats in [0, 1] (clipped to it, NaN read as 0), registered to the depth.

    Returns
    -------
    Cloud
        The pixels with depth; ``source_indices`` is the pixel ``v * W + u``, ``width`` and
        ``height`` are the image's, ``n_source_points`` is ``H * W``.

    Raises
    ------
    CloudError
        Not a 2-D image, colours of another shape, an image size other than the intrinsics',
        or no pixel with depth.
    ParameterError
        Intrinsics that are not four positive finite numbers.
    """
    intrinsics = parse_intrinsics(intrinsics)
    with np.errstate(invalid="ignore"):
        depth = np.asarray(depth_m, dtype=np.float64)
    if depth.ndim != 2 or depth.size == 0:
        raise CloudError(f"expected a depth image of shape (H, W), got {depth.shape}", source=source)
    height, width = depth.shape
    expected = (intrinsics.width or width, intrinsics.height or height)
    if expected != (width, height):
        raise CloudError(f"the image is {width}x{height} but the intrinsics are for {expected[0]}x{expected[1]}",
                         source=source)
    v, u = np.indices(depth.shape, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        points = np.stack([(u - intrinsics.cx) * depth / intrinsics.fx, (v - intrinsics.cy) * depth / intrinsics.fy,
                           depth], axis=-1).reshape(-1, 3)
        valid = (depth.reshape(-1) > 0) & (np.abs(points) <= _MAX_COORDINATE_M).all(axis=1)
    if not valid.any():
        raise CloudError(f"no pixel has depth: all {depth.size} are NaN, zero, negative or beyond "
                         f"{_MAX_COORDINATE_M:.0e} m".replace("e+0", "e"), source=source)
    kept_colors = None
    if colors is not None:
        colors = np.asarray(colors)
        if colors.shape != (height, width, 3):
            raise CloudError(f"expected colours of shape {(height, width, 3)}, got {colors.shape}", source=source)
        scale = 255.0 if colors.dtype.kind in "ui" else 1.0
        with np.errstate(invalid="ignore"):
            kept_colors = np.clip(np.nan_to_num(take_rows(colors.reshape(-1, 3), valid).astype(np.float64) / scale),
                                  0.0, 1.0)
    return Cloud(points=take_rows(points, valid), colors=kept_colors,
                 source_indices=np.flatnonzero(valid).astype(np.int64),
                 source=source, n_source_points=int(depth.size), width=width, height=height,
                 sensor_origin_m=np.zeros(3), input_units="m")
