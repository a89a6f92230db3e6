"""PCD v0.5-v0.7 reader: ascii, binary and binary_compressed, organized or not.

The header is parsed and checked here, so that a truncated or garbage file fails with a
message that says what is wrong instead of decoding to zeros. ascii and binary data are
decoded with numpy; binary_compressed (LZF) is decoded by Open3D after its sizes are checked.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from wba_rules import _open3d
from wba_rules.errors import CloudError

__all__ = ["PcdHeader", "read_pcd", "parse_pcd_header"]

_MAX_HEADER_BYTES = 1 << 16
_TYPE_CODES = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
               ("U", 8): "<u8", ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4", ("I", 8): "<i8"}


@dataclass(frozen=True)
class PcdHeader:
    fields: tuple[str, ...]
    sizes: tuple[int, ...]
    types: tuple[str, ...]
    counts: tuple[int, ...]
    width: int
    height: int
    points: int
    viewpoint: tuple[float, ...]
    data: str
    data_offset: int

    @property
    def dtype(self) -> np.dtype:
        return np.dtype([(f"{name}_{i}" if count > 1 else name, _TYPE_CODES[(t, s)], (count,) if count > 1 else ())
                         for i, (name, s, t, count) in enumerate(zip(self.fields, self.sizes, self.types, self.counts))])


def parse_pcd_header(raw: bytes, source: str) -> PcdHeader:
    """Parse and check a PCD header; raises CloudError naming the first problem."""
    head = raw[:_MAX_HEADER_BYTES]
    entries: dict[str, list[str]] = {}
    offset = 0
    for line in head.split(b"\n"):
        offset += len(line) + 1
        text = line.decode("ascii", errors="replace").strip()
        if not text or text.startswith("#"):
            continue
        key, *values = text.split()
        entries[key.upper()] = values
        if key.upper() == "DATA":
            break
    else:
        raise CloudError("not a PCD file: no DATA line in the header", source=source)
    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS"):
        if key not in entries and not (key == "POINTS" and "WIDTH" in entries):
            raise CloudError(f"not a valid PCD header: missing {key}", source=source)
    fields = tuple(entries["FIELDS"])
    try:
        sizes = tuple(int(v) for v in entries["SIZE"])
        counts = tuple(int(v) for v in entries.get("COUNT", ["1"] * len(fields)))
        width, height = int(entries["WIDTH"][0]), int(entries["HEIGHT"][0])
        points = int(entries["POINTS"][0]) if "POINTS" in entries else width * height
        viewpoint = tuple(float(v) for v in entries.get("VIEWPOINT", "0 0 0 1 0 0 0".split()))
    except (ValueError, IndexError) as exc:
        raise CloudError(f"not a valid PCD header: {exc}", source=source) from None
    types = tuple(v.upper() for v in entries["TYPE"])
    if not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise CloudError("not a valid PCD header: FIELDS, SIZE, TYPE and COUNT differ in length", source=source)
    for t, s in zip(types, sizes):
        if (t, s) not in _TYPE_CODES:
            raise CloudError(f"not a valid PCD header: unsupported TYPE {t} with SIZE {s}", source=source)
    for name, count in zip(fields, counts):
        if count < 1:
            raise CloudError(f"not a valid PCD header: COUNT of field {name} is {count}, not at least 1",
                             source=source)
    if len(set(fields)) != len(fields):
        raise CloudError(f"not a valid PCD header: a field is named twice (fields: {' '.join(fields)})",
                         source=source)
    if not {"x", "y", "z"} <= set(fields):
        raise CloudError(f"PCD has no x, y, z fields (fields: {' '.join(fields)})", source=source)
    if any(counts[fields.index(axis)] != 1 for axis in "xyz"):
        raise CloudError("not a valid PCD header: x, y and z must each have COUNT 1", source=source)
    if width * height != points or min(width, height, points) < 0:
        raise CloudError(f"not a valid PCD header: WIDTH x HEIGHT = {width * height} but POINTS = {points}",
                         source=source)
    if len(viewpoint) != 7 or not np.isfinite(viewpoint).all():
        raise CloudError(f"not a valid PCD header: VIEWPOINT must be 7 finite numbers, got {list(viewpoint)}",
                         source=source)
    data = entries["DATA"][0].lower() if entries["DATA"] else ""
    if data not in ("ascii", "binary", "binary_compressed"):
        raise CloudError(f"unsupported PCD DATA type {data!r}", source=source)
    header = PcdHeader(fields, sizes, types, counts, width, height, points, viewpoint, data, offset)
    try:
        header.dtype
    except ValueError as exc:  # a COUNT beyond a C int; "x_1" both given and made from a COUNT 2 "x"
        raise CloudError(f"not a valid PCD header: the fields make no record ({exc})", source=source) from None
    return header


def _check_sizes(header: PcdHeader, raw: bytes, source: str) -> None:
    body = len(raw) - header.data_offset
    if header.data == "binary":
        need = header.points * header.dtype.itemsize
        if body < need:
            raise CloudError(f"truncated: the header declares {header.points} points ({need} bytes) "
                             f"but {max(body, 0)} bytes of data follow", source=source)
    elif header.data == "binary_compressed":
        if body < 8:
            raise CloudError("truncated: the compressed block has no size header", source=source)
        compressed, uncompressed = struct.unpack_from("<II", raw, header.data_offset)
        if uncompressed != header.points * header.dtype.itemsize:
            raise CloudError(f"corrupt: the compressed block expands to {uncompressed} bytes, "
                             f"not the {header.points * header.dtype.itemsize} the header declares", source=source)
        if body - 8 < compressed:
            raise CloudError(f"truncated: the compressed block declares {compressed} bytes "
                             f"but {body - 8} follow", source=source)


def _colors_from_packed(values: np.ndarray) -> np.ndarray:
    if values.dtype.kind == "f":
        # The packed colour is the bit pattern of a float32; a float64 field holds that value.
        with np.errstate(over="ignore", invalid="ignore"):
            values = np.ascontiguousarray(values, dtype=np.float32)
    values = np.ascontiguousarray(values)
    packed = values.view(np.uint32) if values.dtype.itemsize == 4 else values.astype(np.uint32)
    rgb = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255], axis=1)
    return rgb.astype(np.float64) / 255.0


def _ascii_rows(header: PcdHeader, raw: bytes, source: str) -> tuple[np.ndarray, np.ndarray]:
    """The data as a (points, values per point) float64 table, and each row's line number.

    Every line must hold exactly the values FIELDS and COUNT declare: reading the data as one
    stream of numbers would shift every later point by the surplus or deficit of one line.
    """
    width = sum(header.counts)
    first_line = raw[:header.data_offset].count(b"\n") + 1
    lines = raw[header.data_offset:].split(b"\n")
    counts = np.fromiter(map(len, map(bytes.split, lines)), dtype=np.int64, count=len(lines))
    line_numbers = np.flatnonzero(counts) + first_line  # blank lines hold no point
    counts = counts[counts > 0]
    if len(counts) > header.points:
        raise CloudError(f"line {line_numbers[header.points]}: more points than the header's "
                         f"POINTS = {header.points}", source=source)
    wrong = np.flatnonzero(counts != width)
    if len(wrong):
        raise CloudError(f"line {line_numbers[wrong[0]]}: {counts[wrong[0]]} values, but FIELDS and COUNT "
                         f"declare {width} per point", source=source)
    if len(counts) < header.points:
        raise CloudError(f"truncated: the header declares {header.points} points "
                         f"but the ascii data hold {len(counts)}", source=source)
    tokens = raw[header.data_offset:].split()
    try:
        return np.array(tokens, dtype=np.float64).reshape(header.points, width), line_numbers
    except ValueError:
        for number, line in zip(line_numbers, (line for line in lines if line.strip())):
            try:
                np.array(line.split(), dtype=np.float64)
            except ValueError as exc:
                raise CloudError(f"line {number}: garbage in the ascii data: {exc}", source=source) from None
        raise


def _ascii_column(values: np.ndarray, dtype: np.dtype, name: str, line_numbers: np.ndarray,
                  source: str) -> np.ndarray:
    if dtype.kind == "f":
        # ascii rgb is the packed float's decimal text; keep its bits, not its value. A value
        # beyond the type's range becomes infinite, and such a point is dropped like NaN.
        with np.errstate(over="ignore"):
            return values.astype(dtype)
    info = np.iinfo(dtype)
    bad = ~(np.isfinite(values) & (values == np.round(values)) & (values >= info.min) & (values <= info.max))
    if bad.any():
        row = int(np.flatnonzero(bad.reshape(len(values), -1).any(axis=1))[0])
        raise CloudError(f"line {line_numbers[row]}: field {name} holds {dtype} integers, "
                         f"not {values.reshape(len(values), -1)[row].tolist()}", source=source)
    return values.astype(dtype)


def _decode_numpy(header: PcdHeader, raw: bytes, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    dtype = header.dtype
    if header.data == "binary":
        table = np.frombuffer(raw, dtype=dtype, count=header.points, offset=header.data_offset)
    else:
        flat, line_numbers = _ascii_rows(header, raw, source)
        table = np.zeros(header.points, dtype=dtype)
        column = 0
        for name in dtype.names:
            width = int(np.prod(dtype[name].shape)) or 1
            values = flat[:, column:column + width].reshape((header.points, *dtype[name].shape))
            table[name] = _ascii_column(values, dtype[name].base, name, line_numbers, source)
            column += width
    with np.errstate(invalid="ignore"):  # widening a signalling NaN sets the flag; NaN is dropped later
        points = np.stack([table["x"], table["y"], table["z"]], axis=1).astype(np.float64)
    colors = None
    for name in ("rgb", "rgba"):
        if name in dtype.names:
            colors = _colors_from_packed(table[name])
    return points, colors


def read_pcd(path: str, raw: bytes) -> tuple[np.ndarray, np.ndarray | None, PcdHeader]:
    """Decode a PCD file's bytes; points keep the file order, NaN included."""
    header = parse_pcd_header(raw, path)
    _check_sizes(header, raw, path)
    if header.data == "binary_compressed":
        points, colors = _open3d.read_point_cloud(path, "pcd", header.points)
    else:
        points, colors = _decode_numpy(header, raw, path)
    return points, colors, header
