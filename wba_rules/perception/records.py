"""The primitives JSON format (``wba extract -o primitives.json``), version 1.

Layout::

    {
      "format": "wba-rules/primitives", "format_version": 1, "generator": "wba-rules 0.1.0",
      "source": {"path": ..., "points": N, "valid_points": n, "width": W, "height": H, "units": "m"},
      "world_from_input": [[4 x 4]],          # input-frame points to the z-up world frame
      "frame": {"method": "auto|vector|pose", "up_in_input": [x, y, z], "detail": "..."},
      "sensor_position": [x, y, z],           # world frame, metres
      "parameters": {...}, "seed": 0, "voxels": V,
      "skipped_segments": [{"segment": k, "points": n, "reason": "..."}],
      "primitives": [record, ...]
    }

Each record has ``id``, ``type``, the model keys of its type (plane: ``normal``, ``offset``;
cylinder: ``point``, ``axis``, ``radius``, ``length``; sphere: ``center``, ``radius``) and
``area``, ``centroid``, ``extent``, ``extent_axes``, ``inlier_count``, ``inlier_indices``,
``rms``, ``coverage``, ``segment``. All lengths are metres, areas square metres, in the world
frame. ``inlier_indices`` lists half-open ranges ``[start, stop)`` of input point indices,
which keeps the dense runs of an organized cloud short. Floats are written with Python's
shortest round-trip repr, so reading and writing again is exact.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wba_rules.errors import FormatError
from wba_rules.params import params_to_dict
from wba_rules.perception.extraction import Extraction
from wba_rules.perception.primitive import MODEL_KEYS, PRIMITIVE_TYPES, Primitive

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "PrimitivesDocument", "write_primitives", "read_primitives",
           "encode_ranges", "decode_ranges"]

FORMAT_NAME = "wba-rules/primitives"
FORMAT_VERSION = 1
_COMMON_KEYS = ("area", "centroid", "extent", "extent_axes", "inlier_count", "rms", "coverage", "segment")


def encode_ranges(indices: np.ndarray) -> list[list[int]]:
    """Sorted unique indices as half-open ``[start, stop)`` runs."""
    indices = np.asarray(indices, dtype=np.int64)
    if len(indices) == 0:
        return []
    breaks = np.flatnonzero(np.diff(indices) != 1) + 1
    starts = np.concatenate([[0], breaks])
    stops = np.concatenate([breaks, [len(indices)]])
    return [[int(indices[a]), int(indices[b - 1]) + 1] for a, b in zip(starts, stops)]


def decode_ranges(ranges: list[list[int]]) -> np.ndarray:
    if not ranges:
        return np.zeros(0, dtype=np.int64)
    return np.concatenate([np.arange(a, b, dtype=np.int64) for a, b in ranges])


@dataclass(frozen=True, eq=False)
class PrimitivesDocument:
    """A primitives file in memory: the primitives and how they were made."""

    primitives: tuple[Primitive, ...]
    source: dict[str, Any]
    world_from_input: np.ndarray
    frame: dict[str, Any]
    sensor_position: tuple[float, float, float]
    parameters: dict[str, Any]
    seed: int | None
    voxels: int
    skipped_segments: tuple[dict[str, Any], ...] = ()
    generator: str = field(default="")

    @classmethod
    def from_extraction(cls, extraction: Extraction) -> "PrimitivesDocument":
        from wba_rules import __version__

        cloud = extraction.cloud
        return cls(
            primitives=extraction.primitives,
            source={"path": cloud.source, "points": cloud.n_source_points, "valid_points": len(cloud),
                    "width": cloud.width, "height": cloud.height, "units": cloud.input_units},
            world_from_input=extraction.frame.world_from_input,
            frame={"method": extraction.frame.method, "up_in_input": extraction.frame.up_in_input.tolist(),
                   "detail": extraction.frame.detail},
            sensor_position=tuple(extraction.sensor_position.tolist()),
            parameters=params_to_dict(extraction.params),
            seed=extraction.seed,
            voxels=extraction.voxels,
            skipped_segments=tuple({"segment": s.segment, "points": s.points, "reason": s.reason}
                                   for s in extraction.skipped_segments),
            generator=f"wba-rules {__version__}",
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT_NAME, "format_version": FORMAT_VERSION, "generator": self.generator,
            "source": self.source, "world_from_input": self.world_from_input.tolist(), "frame": self.frame,
            "sensor_position": list(self.sensor_position), "parameters": self.parameters, "seed": self.seed,
            "voxels": self.voxels, "skipped_segments": list(self.skipped_segments),
            "primitives": [_record(p) for p in self.primitives],
        }

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PrimitivesDocument) and self.to_json() == other.to_json()

    __hash__ = None  # type: ignore[assignment]


def _record(p: Primitive) -> dict[str, Any]:
    record: dict[str, Any] = {"id": p.id, "type": p.type}
    for key in MODEL_KEYS[p.type]:
        value = getattr(p, key)
        record[key] = list(value) if isinstance(value, tuple) else value
    for key in _COMMON_KEYS:
        value = getattr(p, key)
        record[key] = [list(v) for v in value] if key == "extent_axes" else (list(value) if isinstance(value, tuple)
                                                                              else value)
    record["inlier_indices"] = encode_ranges(p.inlier_indices)
    return record


def _vector(record: dict[str, Any], key: str, where: str) -> tuple[float, float, float]:
    value = record.get(key)
    if not (isinstance(value, list) and len(value) == 3 and all(isinstance(v, (int, float)) for v in value)):
        raise FormatError(f"{where}: {key!r} must be a list of 3 numbers, got {value!r}")
    return tuple(float(v) for v in value)  # type: ignore[return-value]


def _number(record: dict[str, Any], key: str, where: str) -> float:
    value = record.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise FormatError(f"{where}: {key!r} must be a finite number, got {value!r}")
    return float(value)


def _primitive(record: Any, index: int) -> Primitive:
    where = f"primitives[{index}]"
    if not isinstance(record, dict):
        raise FormatError(f"{where}: expected an object")
    kind = record.get("type")
    if kind not in PRIMITIVE_TYPES:
        raise FormatError(f"{where}: unknown type {kind!r}, expected one of {', '.join(PRIMITIVE_TYPES)}")
    model: dict[str, Any] = {}
    for key in MODEL_KEYS[kind]:
        model[key] = _vector(record, key, where) if key in ("normal", "point", "axis", "center") else \
            _number(record, key, where)
    axes = record.get("extent_axes")
    if not (isinstance(axes, list) and len(axes) == 3):
        raise FormatError(f"{where}: 'extent_axes' must be 3 vectors")
    try:
        indices = decode_ranges(record.get("inlier_indices", []))
    except (TypeError, ValueError):
        raise FormatError(f"{where}: 'inlier_indices' must be a list of [start, stop) ranges") from None
    return Primitive(
        id=str(record.get("id", f"P{index:03d}")), type=kind, area=_number(record, "area", where),
        centroid=_vector(record, "centroid", where), extent=_vector(record, "extent", where),
        extent_axes=tuple(_vector({"a": a}, "a", where) for a in axes),  # type: ignore[arg-type]
        inlier_count=int(_number(record, "inlier_count", where)), inlier_indices=indices,
        rms=_number(record, "rms", where), coverage=_number(record, "coverage", where),
        segment=int(_number(record, "segment", where)), **model)


def write_primitives(document: PrimitivesDocument | Extraction, path: str | Path) -> None:
    """Write a primitives file; atomically, so an existing file is never left half-written."""
    if isinstance(document, Extraction):
        document = PrimitivesDocument.from_extraction(document)
    path = Path(path)
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(json.dumps(document.to_json(), indent=1) + "\n", encoding="utf-8")
    temporary.replace(path)


def read_primitives(path: str | Path) -> PrimitivesDocument:
    """Read a primitives file; FormatError names the file and the problem."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FormatError("no such file", source=str(path)) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FormatError(f"not a JSON file: {exc}", source=str(path)) from None
    try:
        return _document(data)
    except FormatError as exc:
        raise FormatError(exc.message, source=str(path)) from None


def _document(data: Any) -> PrimitivesDocument:
    if not isinstance(data, dict) or data.get("format") != FORMAT_NAME:
        raise FormatError(f"not a primitives file (expected \"format\": \"{FORMAT_NAME}\")")
    version = data.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION or version < 1:
        raise FormatError(f"format_version {version!r} is not supported (this is wba-rules reading "
                          f"version {FORMAT_VERSION}; upgrade wba-rules for newer files)")
    matrix = np.asarray(data.get("world_from_input"), dtype=np.float64)
    if matrix.shape != (4, 4):
        raise FormatError("'world_from_input' must be a 4x4 matrix")
    primitives = data.get("primitives")
    if not isinstance(primitives, list):
        raise FormatError("'primitives' must be a list")
    parsed = tuple(_primitive(r, k) for k, r in enumerate(primitives))
    seen: set[str] = set()
    for k, p in enumerate(parsed):
        if p.id in seen:
            raise FormatError(f"primitives[{k}]: duplicate id {p.id!r}")
        seen.add(p.id)
    return PrimitivesDocument(
        primitives=parsed, source=dict(data.get("source", {})),
        world_from_input=matrix, frame=dict(data.get("frame", {})),
        sensor_position=_vector(data, "sensor_position", "document"), parameters=dict(data.get("parameters", {})),
        seed=data.get("seed"), voxels=int(data.get("voxels", 0)),
        skipped_segments=tuple(data.get("skipped_segments", [])), generator=str(data.get("generator", "")))
