"""PLY reader: the header is checked here; ascii vertices without lists are decoded here, the rest by Open3D."""

from __future__ import annotations

import numpy as np

from wba_rules import _open3d
from wba_rules.errors import CloudError

__all__ = ["read_ply", "write_ply", "read_vertex_property"]

_SCALAR_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
                 "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
                 "double": 8, "float64": 8}
_INTEGER_TYPES = {t for t in _SCALAR_SIZES if not t.startswith(("float", "double"))}
_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")
_MAX_HEADER_BYTES = 1 << 16

# (name, count, properties); a property is (name, type), the type of a list being the pair
# (count type, item type).
Element = tuple[str, int, list[tuple[str, str | tuple[str, str]]]]


def _header_lines(raw: bytes, source: str) -> tuple[list[str], int]:
    """The header's lines between the magic and end_header, and where the body starts."""
    lines, position = [], 0
    while position < min(len(raw), _MAX_HEADER_BYTES):
        newline = raw.find(b"\n", position)
        end = len(raw) if newline < 0 else newline + 1
        text = raw[position:end].decode("ascii", errors="replace").strip()
        if text == "end_header":
            return lines[1:], end
        if not lines and text != "ply":
            break
        lines.append(text)
        position = end
    raise CloudError("not a PLY file: no 'ply' magic or no end_header", source=source)


def _parse_property(words: list[str], line: str, source: str) -> tuple[str, str | tuple[str, str]]:
    if len(words) == 3 and words[1] in _SCALAR_SIZES:
        return words[2], words[1]
    if len(words) == 5 and words[1] == "list" and words[2] in _INTEGER_TYPES and words[3] in _SCALAR_SIZES:
        return words[4], (words[2], words[3])
    raise CloudError(f"not a valid PLY header: cannot read {line!r}", source=source)


def _parse_header(raw: bytes, source: str) -> tuple[str, list[Element], int]:
    lines, body_start = _header_lines(raw, source)
    fmt = None
    elements: list[Element] = []
    for line in lines:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3 and fmt is None:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isascii() and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            name, kind = _parse_property(words, line, source)
            if name in (n for n, _ in elements[-1][2]):
                raise CloudError(f"not a valid PLY header: property {name!r} of {elements[-1][0]!r} is declared "
                                 "twice", source=source)
            elements[-1][2].append((name, kind))
        else:
            raise CloudError(f"not a valid PLY header: cannot read {line!r}", source=source)
    if fmt not in _FORMATS:
        raise CloudError(f"not a valid PLY header: unknown format {fmt!r}", source=source)
    if not elements or elements[0][0] != "vertex":
        raise CloudError("PLY has no vertex element first", source=source)
    types = dict(elements[0][2])
    for axis in "xyz":
        if axis not in types:
            raise CloudError("PLY vertices have no x, y, z properties", source=source)
        if isinstance(types[axis], tuple):
            raise CloudError(f"not a valid PLY header: {axis} must be a scalar property, not a list", source=source)
    return fmt, elements, body_start


def _read_ascii_vertices(raw: bytes, body_start: int, count: int, names: list[str],
                         source: str) -> tuple[np.ndarray, np.ndarray | None]:
    # Parsed here rather than by Open3D, which reads a malformed number as garbage silently.
    # A damaged header may declare 10^20 vertices, too many for a split limit; no file has more
    # lines than bytes.
    lines = [line for line in raw[body_start:].split(b"\n", min(count, len(raw)))[:count] if line.strip()]
    if len(lines) < count:
        raise CloudError(f"truncated: the header declares {count} vertices but {len(lines)} lines follow",
                         source=source)
    rows = [line.split() for line in lines]
    for k, row in enumerate(rows):
        if len(row) != len(names):
            raise CloudError(f"vertex {k}: {len(row)} values, but each vertex line must hold {len(names)} numbers",
                             source=source)
    try:
        table = np.array(rows, dtype=np.float64).reshape(count, len(names))
    except ValueError as exc:
        raise CloudError(f"garbage in the ascii vertices: {exc}", source=source) from None
    column = {name: table[:, k] for k, name in enumerate(names)}
    points = np.column_stack([column["x"], column["y"], column["z"]])
    colors = None
    if {"red", "green", "blue"} <= set(column):
        colors = np.column_stack([column["red"], column["green"], column["blue"]]) / 255.0
    return points, colors


def read_ply(path: str, raw: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Decode a PLY file's vertices (points and colours)."""
    fmt, elements, body_start = _parse_header(raw, path)
    _, vertex_count, properties = elements[0]
    types = [t for _, t in properties]
    has_lists = any(isinstance(t, tuple) for t in types)
    if fmt == "ascii" and not has_lists:
        return _read_ascii_vertices(raw, body_start, vertex_count, [n for n, _ in properties], path)
    if fmt == "ascii":
        rows = raw[body_start:].count(b"\n") + (0 if raw.endswith(b"\n") else 1)
        if rows < vertex_count:
            raise CloudError(f"truncated: the header declares {vertex_count} vertices but {rows} lines follow",
                             source=path)
    else:
        # A list takes at least its count; checked before Open3D sizes its arrays from the header.
        need = vertex_count * sum(_SCALAR_SIZES[t[0] if isinstance(t, tuple) else t] for t in types)
        if len(raw) - body_start < need:
            at_least = "at least " if has_lists else ""
            raise CloudError(f"truncated: the header declares {vertex_count} vertices ({at_least}{need} bytes) "
                             f"but {len(raw) - body_start} bytes follow", source=path)
    return _open3d.read_point_cloud(path, "ply", vertex_count)


_PLY_TYPES = {"f8": "double", "f4": "float", "i4": "int", "u1": "uchar"}


def write_ply(path, points: np.ndarray, *, colors: np.ndarray | None = None,
              extra: dict[str, np.ndarray] | None = None, comment: str | None = None) -> None:
    """Write points (metres, double) with optional colours (floats in [0, 1], stored as uchar) and extra
    per-point columns as a binary little-endian PLY, atomically (``wba_rules.files.write_bytes_safely``)."""
    from wba_rules.files import write_bytes_safely

    points = np.asarray(points, dtype=np.float64)
    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    if colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    extra = {name: np.asarray(values) for name, values in (extra or {}).items()}
    fields += [(name, values.dtype.newbyteorder("<").str) for name, values in extra.items()]
    rows = np.zeros(len(points), dtype=fields)
    for k, axis in enumerate("xyz"):
        rows[axis] = points[:, k]
    if colors is not None:
        rgb = np.clip(np.rint(np.asarray(colors, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)
        for k, channel in enumerate(("red", "green", "blue")):
            rows[channel] = rgb[:, k]
    for name, values in extra.items():
        rows[name] = values
    properties = "".join(f"property {_PLY_TYPES[rows.dtype[name].str[1:]]} {name}\n" for name in rows.dtype.names)
    header = ("ply\nformat binary_little_endian 1.0\n" + (f"comment {comment}\n" if comment else "")
              + f"element vertex {len(rows)}\n{properties}end_header\n")
    write_bytes_safely(path, header.encode("ascii") + rows.tobytes())


_NUMPY_TYPES = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "i2", "ushort": "u2", "int16": "i2",
                "uint16": "u2", "int": "i4", "uint": "u4", "int32": "i4", "uint32": "u4", "float": "f4",
                "float32": "f4", "double": "f8", "float64": "f8"}


def read_vertex_property(path, name: str) -> np.ndarray | None:
    """One per-vertex property of a binary PLY of scalar properties (a ``segment`` label, say), or None
    when the file has no such property or is not laid out so (ascii, big-endian, with lists)."""
    source = str(path)
    with open(path, "rb") as handle:
        raw = handle.read()
    fmt, elements, body_start = _parse_header(raw, source)
    _, count, properties = elements[0]
    if fmt != "binary_little_endian" or name not in dict(properties) or any(isinstance(t, tuple)
                                                                            for _, t in properties):
        return None
    dtype = np.dtype([(n, "<" + _NUMPY_TYPES[t]) for n, t in properties])
    if len(raw) - body_start < count * dtype.itemsize:
        raise CloudError(f"truncated: the header declares {count} vertices but fewer bytes follow", source=source)
    return np.frombuffer(raw, dtype=dtype, count=count, offset=body_start)[name].copy()
