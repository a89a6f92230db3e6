"""PLY reader: the header is checked here, the vertices are decoded by Open3D."""

from __future__ import annotations

import numpy as np

from wba_rules import _open3d
from wba_rules.errors import CloudError

__all__ = ["read_ply"]

_SCALAR_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
                 "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
                 "double": 8, "float64": 8}


Element = tuple[str, int, list[tuple[str, str | None]]]


def _parse_header(raw: bytes, source: str) -> tuple[str, list[Element], int]:
    end = raw.find(b"end_header")
    if not raw.startswith(b"ply") or end < 0:
        raise CloudError("not a PLY file: no 'ply' magic or no end_header", source=source)
    lines = raw[:end].decode("ascii", errors="replace").splitlines()[1:]
    fmt = None
    elements: list[Element] = []
    for line in lines:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        try:
            if words[0] == "format":
                fmt = words[1]
            elif words[0] == "element":
                elements.append((words[1], int(words[2]), []))
            elif words[0] == "property":
                # A list property has no fixed size: its type is recorded as None.
                elements[-1][2].append((words[-1], None if words[1] == "list" else words[1]))
                if words[1] != "list" and words[1] not in _SCALAR_SIZES:
                    raise CloudError(f"not a valid PLY header: unknown property type {words[1]!r}", source=source)
        except (IndexError, ValueError):
            raise CloudError(f"not a valid PLY header: cannot read {line.strip()!r}", source=source) from None
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise CloudError(f"not a valid PLY header: unknown format {fmt!r}", source=source)
    if not elements or elements[0][0] != "vertex":
        raise CloudError("PLY has no vertex element first", source=source)
    body_start = raw.find(b"\n", end) + 1
    return fmt, elements, body_start


def _read_ascii_vertices(raw: bytes, body_start: int, count: int, names: list[str],
                         source: str) -> tuple[np.ndarray, np.ndarray | None]:
    # Parsed here rather than by Open3D, which reads a malformed number as garbage silently.
    lines = [line for line in raw[body_start:].split(b"\n", count)[:count] if line.strip()]
    if len(lines) < count:
        raise CloudError(f"truncated: the header declares {count} vertices but {len(lines)} lines follow",
                         source=source)
    try:
        table = np.array([line.split() for line in lines], dtype=np.float64)
    except ValueError as exc:
        raise CloudError(f"garbage in the ascii vertices: {exc}", source=source) from None
    if table.ndim != 2 or table.shape != (count, len(names)):
        raise CloudError(f"each vertex line must hold {len(names)} numbers", source=source)
    column = {name: table[:, k] for k, name in enumerate(names)}
    if not {"x", "y", "z"} <= set(column):
        raise CloudError("PLY vertices have no x, y, z properties", source=source)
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
    if fmt == "ascii" and None not in types:
        return _read_ascii_vertices(raw, body_start, vertex_count, [n for n, _ in properties], path)
    if fmt != "ascii" and None not in types:
        need = vertex_count * sum(_SCALAR_SIZES[t] for t in types)
        if len(raw) - body_start < need:
            raise CloudError(f"truncated: the header declares {vertex_count} vertices ({need} bytes) "
                             f"but {len(raw) - body_start} bytes follow", source=path)
    elif fmt == "ascii":
        rows = raw[body_start:].count(b"\n") + (0 if raw.endswith(b"\n") else 1)
        if rows < vertex_count:
            raise CloudError(f"truncated: the header declares {vertex_count} vertices but {rows} lines follow",
                             source=path)
    points, colors = _open3d.read_point_cloud(path, "ply")
    if len(points) != vertex_count:
        raise CloudError(f"corrupt: decoded {len(points)} vertices, the header declares {vertex_count}",
                         source=path)
    return points, colors
