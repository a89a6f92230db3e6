"""The primitives JSON Schema (format ``wba-rules/primitives``, versions 1 to 3), from the record layout.

The shipped file ``primitives.schema.json`` is this function's output (a test keeps them
equal) and is what :func:`~wba_rules.perception.records.read_primitives` validates every
document against; print it with ``wba rules schema primitives``, regenerate it with
``wba rules schema primitives -o wba_rules/perception/primitives.schema.json``. What a schema
cannot say the reader checks after it: unit vectors, a rigid ``world_from_input``, the order
of the inlier ranges, ids unique in the file.
"""

from __future__ import annotations

from typing import Any

from wba_rules.perception.primitive import MODEL_KEYS, PRIMITIVE_TYPES
from wba_rules.perception.records import (COMMON_KEYS, FORMAT_NAME, FORMAT_VERSION, ID_PATTERN, MAX_ID_LENGTH,
                                          UNIT_TOLERANCE)

# Every version this reader accepts; a newer file is refused before the schema is consulted.
_VERSIONS = list(range(1, FORMAT_VERSION + 1))

__all__ = ["primitives_schema"]

_NUMBER = {"type": "number"}
_COUNT = {"type": "integer", "minimum": 0}
_LENGTH = {"type": "number", "minimum": 0, "description": "metres"}


def _array(items: dict[str, Any], size: int, description: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "array", "minItems": size, "maxItems": size, "items": items}  # size first
    if description:
        out["description"] = description
    return out


def _closed(properties: dict[str, Any], required: list[str] | None = None, description: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object"}
    if description:
        out["description"] = description
    if required:
        out["required"] = required
    out["properties"] = properties
    out["additionalProperties"] = False
    return out


def primitives_schema() -> dict[str, Any]:
    vector = _array(_NUMBER, 3, "[x, y, z]")
    unit = _array(_NUMBER, 3, f"[x, y, z] of length 1 (within {UNIT_TOLERANCE:g}; checked by the reader)")
    common = {
        "id": {"type": "string", "pattern": ID_PATTERN, "maxLength": MAX_ID_LENGTH,
               "description": "unique in the file; part of the primitive's IRI, so letters, digits, _ . - only"},
        "type": {"enum": list(PRIMITIVE_TYPES)},
        "area": {"type": "number", "minimum": 0, "description": "square metres"},
        "centroid": vector,
        "extent": _array(_LENGTH, 3, "oriented bounding box lengths, longest first (checked by the reader)"),
        "extent_axes": _array(unit, 3, "the box's axes: orthonormal (checked by the reader)"),
        "inlier_count": _COUNT,
        "inlier_indices": {"type": "array", "items": _array(_COUNT, 2), "description": (
            "half-open [start, stop) ranges of input point indices: start < stop, increasing, not overlapping, "
            "stop <= source.points (checked by the reader)")},
        "rms": _LENGTH,
        "expected_rms": {"type": "number", "minimum": 0, "description": (
            "metres: the rms the noise model expects of the inliers at their range, 0 without one; required "
            "from format_version 2 (checked by the reader)")},
        "coverage": {"type": "number", "minimum": 0, "maximum": 1},
        "segment": _COUNT,
        "grasp_points": {"type": "array", "items": _closed({"position": vector, "approach": unit},
                                                             ["position", "approach"], "a grasp point, world frame"),
                         "description": "grasp-point hypotheses on the primitive's boundary (Eq. 5), left out when "
                         "there are none; from format_version 3 (checked by the reader)"},
    }
    model = {"normal": unit, "offset": {"type": "number", "description": "normal . x + offset = 0 on the plane"},
             "point": vector, "axis": unit, "center": vector,
             "radius": {"type": "number", "exclusiveMinimum": 0, "description": "metres"}, "length": _LENGTH}
    defs: dict[str, Any] = {
        kind: _closed({**common, **{k: model[k] for k in MODEL_KEYS[kind]}},
                      ["id", "type", *MODEL_KEYS[kind], *COMMON_KEYS, "inlier_indices"], f"a {kind}")
        for kind in PRIMITIVE_TYPES}
    defs["primitive"] = {"type": "object", "required": ["type"], "properties": {"type": common["type"]},
                         "allOf": [{"if": {"properties": {"type": {"const": kind}}},
                                    "then": {"$ref": f"#/$defs/{kind}"}} for kind in PRIMITIVE_TYPES]}
    source = _closed({"path": {"type": ["string", "null"]}, "points": _COUNT, "valid_points": _COUNT,
                      "width": {"type": ["integer", "null"], "minimum": 0},
                      "height": {"type": ["integer", "null"], "minimum": 0},
                      "units": {"type": "string"}}, description="the input cloud")
    frame = _closed({"method": {"enum": ["auto", "vector", "pose"]}, "up_in_input": vector,
                     "detail": {"type": "string"}}, description="how the world frame was found")
    skipped = _closed({"segment": _COUNT, "points": _COUNT, "reason": {"type": "string"}},
                      ["segment", "points", "reason"])
    top = _closed({
        "format": {"const": FORMAT_NAME}, "format_version": {"enum": _VERSIONS},
        "generator": {"type": "string"}, "source": source,
        "world_from_input": _array(_array(_NUMBER, 4), 4, "4x4 rigid transform from input to the z-up world "
                                   "frame (checked by the reader)"),
        "frame": frame, "sensor_position": vector,
        "parameters": {"type": "object", "additionalProperties": {"type": ["number", "string", "boolean", "null"]},
                       "description": "the extraction parameters used"},
        "seed": {"type": ["integer", "null"]}, "voxels": _COUNT,
        "skipped_segments": {"type": "array", "items": skipped},
        "primitives": {"type": "array", "items": {"$ref": "#/$defs/primitive"}},
    }, ["format", "format_version", "world_from_input", "sensor_position", "primitives"])
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": f"https://w3id.org/wba-rules/schema/primitives/{FORMAT_VERSION}",
            "title": "wba-rules primitives", **top, "$defs": defs}
