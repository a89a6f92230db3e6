"""The primitives JSON format (``wba extract -o primitives.json``), version 3.

Layout::

    {
      "format": "wba-rules/primitives", "format_version": 3, "generator": "wba-rules 0.1.0",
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
``rms``, ``expected_rms``, ``coverage``, ``segment``, and ``grasp_points`` when it has any: a list of
``{"position": [x, y, z], "approach": [x, y, z]}`` (Eq. 5 of the seed paper,
:mod:`wba_rules.perception.grasp`; ``approach`` a unit vector). All lengths are metres, areas
square metres, in the world frame. ``inlier_indices`` lists half-open ranges ``[start, stop)``
of input point indices, which keeps the dense runs of an organized cloud short. Floats are
written with Python's shortest round-trip repr, so reading and writing again is exact.

The format is published as a JSON Schema, ``primitives.schema.json`` beside this module
(``$id`` ``https://w3id.org/wba-rules/schema/primitives/3``; ``wba rules schema primitives``
prints it). Version 3 added ``grasp_points``, optional (a primitive without any leaves the key
out); version 2 files are still read, their primitives without grasp points. Version 2 added
``expected_rms``, the rms the noise model expects of a primitive's inliers; version 1 files
are still read, their primitives with ``expected_rms`` 0 (no noise model), as an extraction
with ``noise = "none"`` gives. Reading checks a document against it, then checks what a
schema cannot say: ``normal``, ``axis``, ``extent_axes`` and each grasp point's ``approach``
unit vectors (within UNIT_TOLERANCE), a rigid
``world_from_input``, ranges with start < stop in increasing order, unique ids. An id is
letters, digits, ``_``, ``.`` and ``-`` only (ID_PATTERN), because it becomes part of an IRI.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wba_rules.documents import load_json, validate
from wba_rules.errors import FormatError
from wba_rules.files import write_text_safely
from wba_rules.params import params_to_dict
from wba_rules.perception.extraction import Extraction
from wba_rules.perception.primitive import MODEL_KEYS, GraspPoint, Primitive

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "SCHEMA_FILE", "ID_PATTERN", "PrimitivesDocument", "write_primitives",
           "read_primitives", "encode_ranges", "decode_ranges"]

FORMAT_NAME = "wba-rules/primitives"
FORMAT_VERSION = 3
COMMON_KEYS = ("area", "centroid", "extent", "extent_axes", "inlier_count", "rms", "coverage", "segment")
# Keys a record of an older version may lack, with the value that reads as what that version meant.
ADDED_KEYS = {"expected_rms": 0.0}
# Keys a record may leave out, with the version that brought them (older files never have them).
OPTIONAL_KEYS = {"grasp_points": 3}
# Ids become part of IRIs (``.../scene/KEY/ID``), so only characters no IRI needs escaped.
ID_PATTERN = r"^[A-Za-z0-9_.-]+$"
MAX_ID_LENGTH = 128
# Three significant digits, as a hand-edited file holds them: under 0.1 degree of direction.
UNIT_TOLERANCE = 1e-3
# Inlier ranges are decoded into int64 arrays: this bounds that memory (800 MB) for a hostile file.
MAX_INLIERS = 10 ** 8
_INDEX_LIMIT = 2 ** 63
SCHEMA_FILE = Path(__file__).with_name("primitives.schema.json")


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
            parameters={**params_to_dict(extraction.params), **extraction.noise.as_parameters()},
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
    for key in COMMON_KEYS:
        value = getattr(p, key)
        record[key] = [list(v) for v in value] if key == "extent_axes" else (list(value) if isinstance(value, tuple)
                                                                              else value)
    for key in ADDED_KEYS:
        record[key] = getattr(p, key)
    record["inlier_indices"] = encode_ranges(p.inlier_indices)
    if p.grasp_points:
        record["grasp_points"] = [{"position": list(g.position), "approach": list(g.approach)}
                                  for g in p.grasp_points]
    return record


def write_primitives(document: PrimitivesDocument | Extraction, path: str | Path) -> None:
    """Write a primitives file (``-`` for stdout) with :func:`~wba_rules.files.write_text_safely`.

    An existing file is replaced atomically, never left half-written; OutputError names a path
    that cannot be written.
    """
    if isinstance(document, Extraction):
        document = PrimitivesDocument.from_extraction(document)
    write_text_safely(path, json.dumps(document.to_json(), indent=1) + "\n")


def read_primitives(path: str | Path) -> PrimitivesDocument:
    """Read a primitives file; FormatError names the file, the JSON path and the problem.

    The document is checked against ``primitives.schema.json`` and then for what the schema
    cannot express (unit vectors, a rigid transform, ordered ranges, unique ids) before
    anything is built from it.
    """
    path = Path(path)
    data = load_json(path)
    try:
        return _document(data)
    except FormatError as exc:
        raise FormatError(exc.message, source=str(path)) from None


def _plain_ranges(value: Any) -> bool:
    """True if the schema would accept ``value`` as inlier_indices (pairs of integers >= 0)."""
    return type(value) is list and all(
        type(r) is list and len(r) == 2 and type(r[0]) is int and type(r[1]) is int and 0 <= r[0] < _INDEX_LIMIT
        and 0 <= r[1] < _INDEX_LIMIT for r in value)


def _without_plain_ranges(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with the inlier ranges the schema would accept left out of its check.

    jsonschema takes microseconds per range, and a scan has millions: ranges this plain test
    accepts are valid under the schema (and within int64), and any other is left in, for the
    schema's message.
    """
    records = data.get("primitives")
    if type(records) is not list:
        return data
    lighter = [{**r, "inlier_indices": []} if type(r) is dict and _plain_ranges(r.get("inlier_indices")) else r
               for r in records]
    return {**data, "primitives": lighter}


def _unit(vector: list[float], where: str) -> None:
    length = math.sqrt(sum(v * v for v in vector))
    if abs(length - 1.0) > UNIT_TOLERANCE:
        raise FormatError(f"{where}: must be a unit vector, got length {length:.6g}")


def _check_geometry(data: dict[str, Any]) -> None:
    """What the schema cannot express; ``data`` has passed it."""
    matrix = np.array(data["world_from_input"], dtype=np.float64)
    rotation = matrix[:3, :3]
    if not (np.allclose(matrix[3], [0, 0, 0, 1], atol=UNIT_TOLERANCE)
            and np.allclose(rotation.T @ rotation, np.eye(3), atol=UNIT_TOLERANCE) and np.linalg.det(rotation) > 0):
        raise FormatError("world_from_input: not a rigid transform (a rotation and a translation, last row "
                          "[0, 0, 0, 1])")
    points = data.get("source", {}).get("points")
    total = 0
    ids: set[str] = set()
    for k, record in enumerate(data["primitives"]):
        where = f"primitives[{k}]"
        if record["id"] in ids:
            raise FormatError(f"{where}: duplicate id {record['id']!r}")
        ids.add(record["id"])
        for key in ("normal", "axis"):
            if key in record:
                _unit(record[key], f"{where}.{key}")
        for i, axis in enumerate(record["extent_axes"]):
            _unit(axis, f"{where}.extent_axes[{i}]")
        for i, grasp in enumerate(record.get("grasp_points", ())):
            _unit(grasp["approach"], f"{where}.grasp_points[{i}].approach")
        axes = np.array(record["extent_axes"], dtype=np.float64)
        if not np.allclose(axes @ axes.T, np.eye(3), atol=UNIT_TOLERANCE):
            raise FormatError(f"{where}.extent_axes: the three axes must be orthogonal")
        extent = record["extent"]
        if not extent[0] >= extent[1] >= extent[2]:
            raise FormatError(f"{where}.extent: must be longest first, got {extent}")
        previous_stop = 0
        for i, (start, stop) in enumerate(record["inlier_indices"]):
            at = f"{where}.inlier_indices[{i}]"
            if start >= stop:
                raise FormatError(f"{at}: a range is [start, stop) with start < stop, got [{start}, {stop}]")
            if i and start < previous_stop:
                raise FormatError(f"{at}: ranges must increase without overlapping; [{start}, {stop}) starts "
                                  f"before the previous one ends at {previous_stop}")
            if points is not None and stop > points:
                raise FormatError(f"{at}: [{start}, {stop}) runs past the {points} points of source.points")
            previous_stop = stop
            total += stop - start
        if total > MAX_INLIERS:
            raise FormatError(f"{where}.inlier_indices: more than {MAX_INLIERS} inliers in the file")


def _primitive(record: dict[str, Any]) -> Primitive:
    """A record that passed the schema and the geometry checks (and the version's required keys)."""
    def vector(key: str) -> tuple[float, float, float]:
        return tuple(float(v) for v in record[key])  # type: ignore[return-value]

    kind = record["type"]
    model = {key: vector(key) if key in ("normal", "point", "axis", "center") else float(record[key])
             for key in MODEL_KEYS[kind]}
    return Primitive(
        id=record["id"], type=kind, area=float(record["area"]), centroid=vector("centroid"),
        extent=vector("extent"), extent_axes=tuple(tuple(float(v) for v in a) for a in record["extent_axes"]),
        inlier_count=int(record["inlier_count"]), inlier_indices=decode_ranges(record["inlier_indices"]),
        rms=float(record["rms"]), coverage=float(record["coverage"]), segment=int(record["segment"]),
        expected_rms=float(record.get("expected_rms", ADDED_KEYS["expected_rms"])),
        grasp_points=tuple(GraspPoint(tuple(float(v) for v in g["position"]),  # type: ignore[arg-type]
                                      tuple(float(v) for v in g["approach"]))  # type: ignore[arg-type]
                           for g in record.get("grasp_points", ())), **model)


def _check_version_keys(data: dict[str, Any], version: int) -> None:
    """Version 2 records carry the keys it added; version 1 records never had them; no record
    has a key of a version newer than its file's."""
    for k, record in enumerate(data["primitives"]):
        for key in ADDED_KEYS:
            if version >= 2 and key not in record:
                raise FormatError(f"primitives[{k}]: {key!r} is required in format_version {version}")
            if version < 2 and key in record:
                raise FormatError(f"primitives[{k}]: {key!r} is not a key of format_version {version} "
                                  f"(it came with version 2)")
        for key, since in OPTIONAL_KEYS.items():
            if version < since and key in record:
                raise FormatError(f"primitives[{k}]: {key!r} is not a key of format_version {version} "
                                  f"(it came with version {since})")


def _document(data: Any) -> PrimitivesDocument:
    if not isinstance(data, dict) or data.get("format") != FORMAT_NAME:
        raise FormatError(f"not a primitives file (expected \"format\": \"{FORMAT_NAME}\")")
    version = data.get("format_version")
    if isinstance(version, bool) or not isinstance(version, int) or version > FORMAT_VERSION or version < 1:
        raise FormatError(f"format_version {version!r} is not supported (this is wba-rules reading "
                          f"version {FORMAT_VERSION}; upgrade wba-rules for newer files)")
    validate(_without_plain_ranges(data), SCHEMA_FILE)
    _check_version_keys(data, version)
    _check_geometry(data)
    return PrimitivesDocument(
        primitives=tuple(_primitive(r) for r in data["primitives"]), source=dict(data.get("source", {})),
        world_from_input=np.array(data["world_from_input"], dtype=np.float64), frame=dict(data.get("frame", {})),
        sensor_position=tuple(float(v) for v in data["sensor_position"]),  # type: ignore[arg-type]
        parameters=dict(data.get("parameters", {})), seed=data.get("seed"), voxels=int(data.get("voxels", 0)),
        skipped_segments=tuple(dict(s) for s in data.get("skipped_segments", [])),
        generator=str(data.get("generator", "")))
