"""Primitives as RDF facts: the triples a scene's extraction asserts.

Pure functions from a :class:`~wba_rules.perception.records.PrimitivesDocument` to rdflib
triples, shared by the embedded and the remote store. IRIs are derived from the content, so
asserting the same scene twice yields the same IRIs and no duplicates.

Every field of the document has a fact, so that ``FactStore.document`` gives the document
back exactly: the numbers the rules query as doubles, one property per component; the extent
axes and the up vector as text of numbers separated by spaces; the inlier ranges as compressed
text (:func:`encode_flat_ranges`); the nested parameters and skipped segments as JSON text.
Each grasp point is a node of its own, ``<primitive IRI>/grasp/K`` (a ``wba:GraspPoint``,
``wba:graspPointOf`` its primitive, ``wba:graspIndex`` K), with its position and approach as
three doubles each, so that SPARQL can filter on them.
A null value, and a key of ``source`` or ``frame`` the document leaves out, have no fact;
``wba:omittedKeys`` lists the keys left out, so that the two come back apart.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import json
import zlib
from dataclasses import dataclass

import numpy as np
from rdflib import RDF, Literal, URIRef
from rdflib.namespace import XSD

from wba_rules.errors import KnowledgeBaseError
from wba_rules.kb.namespace import DATA, WBA
from wba_rules.perception.records import MAX_INLIERS, PrimitivesDocument

__all__ = ["scene_key", "scene_iri", "primitive_iri", "grasp_point_iri", "scene_columns", "SceneFacts", "Column",
           "scene_facts", "scene_triples", "fact_to_triple", "fact_to_ntriples", "CLASS_OF_TYPE", "VECTOR_PROPERTIES",
           "GRASP_VECTOR_PROPERTIES", "SOURCE_KEYS", "FRAME_KEYS", "numbers", "parse_numbers", "encode_flat_ranges",
           "decode_flat_ranges", "RANGES_PREFIX", "document_json"]

CLASS_OF_TYPE = {"plane": WBA.Plane, "cylinder": WBA.Cylinder, "sphere": WBA.Sphere}
TYPE_OF_CLASS = {v: k for k, v in CLASS_OF_TYPE.items()}
# Record key -> the three properties that hold its components.
VECTOR_PROPERTIES = {
    "normal": (WBA.normalX, WBA.normalY, WBA.normalZ),
    "point": (WBA.pointX, WBA.pointY, WBA.pointZ),
    "axis": (WBA.axisX, WBA.axisY, WBA.axisZ),
    "center": (WBA.centerX, WBA.centerY, WBA.centerZ),
    "centroid": (WBA.centroidX, WBA.centroidY, WBA.centroidZ),
}
SCALAR_PROPERTIES = {"offset": WBA.offset, "radius": WBA.radius, "length": WBA.length, "area": WBA.area,
                     "rms": WBA.rms, "expected_rms": WBA.expectedRms, "coverage": WBA.coverage}
EXTENT_PROPERTIES = (WBA.extentMajor, WBA.extentMiddle, WBA.extentMinor)
# GraspPoint field -> the three properties of its components, on the grasp point's own node.
GRASP_VECTOR_PROPERTIES = {
    "position": (WBA.positionX, WBA.positionY, WBA.positionZ),
    "approach": (WBA.approachX, WBA.approachY, WBA.approachZ),
}


# The measured numbers a scene's key hashes (the noise model, the world frame) differ in their last bits from one
# CPU's BLAS kernels to another's (the README's mug scene had one key on an Intel Xeon and another on an AMD EPYC,
# with the same primitives to the printed digit): the key takes each number to this many significant digits, and
# any smaller than _KEY_ZERO as 0 (a rotation's zero entries come as +-1e-17).
_KEY_DIGITS = 6
_KEY_ZERO = 1e-9


def _key_value(value):
    """``value`` (a JSON value) with every float rounded as the scene key takes it."""
    if isinstance(value, float):
        return 0.0 if not abs(value) >= _KEY_ZERO else float(f"{value:.{_KEY_DIGITS - 1}e}")
    if isinstance(value, dict):
        return {k: _key_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_key_value(v) for v in value]
    return value


def scene_key(document: PrimitivesDocument) -> str:
    """A stable key for the scene: a hash of its source, frame, parameters and seed, each number to
    ``_KEY_DIGITS`` significant digits (the same scan, settings and seed give the same key on any machine)."""
    identity = {"source": document.source, "world_from_input": document.world_from_input.tolist(),
                "parameters": document.parameters, "seed": document.seed}
    return hashlib.sha256(json.dumps(_key_value(identity), sort_keys=True).encode()).hexdigest()[:16]


def scene_iri(key: str) -> URIRef:
    return DATA[f"scene/{key}"]


def primitive_iri(key: str, primitive_id: str) -> URIRef:
    return DATA[f"scene/{key}/{primitive_id}"]


def grasp_point_iri(key: str, primitive_id: str, index: int) -> URIRef:
    """The IRI of a primitive's grasp point number ``index`` (0, 1, ...): ``<primitive IRI>/grasp/K``."""
    return DATA[f"scene/{key}/{primitive_id}/grasp/{index}"]


_XSD_DOUBLE, _XSD_INTEGER = str(XSD.double), str(XSD.integer)
_RDF_TYPE = str(RDF.type)
# Resolved once: DefinedNamespace attribute lookups cost more than the rest of a fact.
_P = {name: str(WBA[name]) for name in ("inScene", "primitiveId", "inlierCount", "sourcePath", "worldFromInput",
                                        "upMethod", "sensorX", "sensorY", "sensorZ", "extentAxes", "inlierRanges",
                                        "segment", "primitiveIndex", "extractionParameters", "extractionSeed",
                                        "voxelCount", "skippedSegments", "generator", "omittedKeys",
                                        "graspPointOf", "graspIndex")}
_VECTOR_P = {key: tuple(str(p) for p in props) for key, props in VECTOR_PROPERTIES.items()}
_SCALAR_P = {key: str(p) for key, p in SCALAR_PROPERTIES.items()}
_EXTENT_P = tuple(str(p) for p in EXTENT_PROPERTIES)
_CLASS = {key: str(c) for key, c in CLASS_OF_TYPE.items()}
_GRASP_P = {key: tuple(str(p) for p in props) for key, props in GRASP_VECTOR_PROPERTIES.items()}

Fact = tuple  # (subject IRI, predicate IRI, object, datatype IRI | "" for a plain string | None for an IRI object)


@dataclass(frozen=True)
class Column:
    """One predicate's facts: ``subjects[k] predicate objects[k]`` (indices into SceneFacts.subjects)."""

    predicate: str
    datatype: str | None  # as in Fact
    subjects: list[int]
    objects: list


@dataclass(frozen=True)
class SceneFacts:
    """A scene's facts by predicate, the form bulk writers use (a few long columns, not 10^6 tuples)."""

    scene: str
    subjects: list[str]  # subject IRIs; subjects[0] is the scene
    columns: list[Column]

    def __len__(self) -> int:
        return sum(len(c.subjects) for c in self.columns)

    def facts(self) -> list[Fact]:
        return [(self.subjects[i], c.predicate, o, c.datatype)
                for c in self.columns for i, o in zip(c.subjects, c.objects)]


def scene_columns(document: PrimitivesDocument) -> SceneFacts:
    """The scene's facts as columns (see :class:`SceneFacts`)."""
    key = scene_key(document)
    scene = str(scene_iri(key))
    primitives = document.primitives
    prefix = str(primitive_iri(key, ""))  # IRIs by concatenation: rdflib's Namespace lookup costs 3 us each
    subjects = [scene, *(prefix + p.id for p in primitives)]
    every = list(range(1, len(subjects)))
    matrix = " ".join(repr(float(v)) for v in document.world_from_input.reshape(-1))
    columns = [
        Column(_RDF_TYPE, None, [0], [str(WBA.Scene)]),
        Column(_P["worldFromInput"], "", [0], [matrix]),
        *(Column(_P[name], _XSD_DOUBLE, [0], [float(value)])
          for name, value in zip(("sensorX", "sensorY", "sensorZ"), document.sensor_position)),
        *_document_columns(document),
        Column(_RDF_TYPE, None, every, [_CLASS[p.type] for p in primitives]),
        Column(_P["inScene"], None, every, [scene] * len(primitives)),
        Column(_P["primitiveId"], "", every, [p.id for p in primitives]),
        Column(_P["primitiveIndex"], _XSD_INTEGER, every, list(range(len(primitives)))),
        Column(_P["inlierCount"], _XSD_INTEGER, every, _integers([p.inlier_count for p in primitives],
                                                                 "inlier_count")),
        Column(_P["segment"], _XSD_INTEGER, every, _integers([p.segment for p in primitives], "segment")),
        Column(_P["extentAxes"], "", every, [numbers(v for axis in p.extent_axes for v in axis)
                                             for p in primitives]),
        Column(_P["inlierRanges"], "", every, _inlier_ranges(primitives)),
    ]
    for key_, properties in _VECTOR_P.items():
        have = [(i, v) for i, v in enumerate((getattr(p, key_) for p in primitives), 1) if v is not None]
        rows = [i for i, _ in have]
        for axis, prop in enumerate(properties):
            columns.append(Column(prop, _XSD_DOUBLE, rows, [float(v[axis]) for _, v in have]))
    for key_, prop in _SCALAR_P.items():
        have = [(i, v) for i, v in enumerate((getattr(p, key_) for p in primitives), 1) if v is not None]
        columns.append(Column(prop, _XSD_DOUBLE, [i for i, _ in have], [float(v) for _, v in have]))
    for axis, prop in enumerate(_EXTENT_P):
        columns.append(Column(prop, _XSD_DOUBLE, every, [float(p.extent[axis]) for p in primitives]))
    columns += _grasp_columns(primitives, subjects)
    return SceneFacts(scene, subjects, [c for c in columns if c.subjects])


def _grasp_columns(primitives, subjects: list[str]) -> list[Column]:
    """The grasp points' facts; their IRIs are appended to ``subjects`` (after the primitives')."""
    owners, indices, grasps = [], [], []
    for row, p in enumerate(primitives, 1):
        for k, grasp in enumerate(p.grasp_points):
            subjects.append(f"{subjects[row]}/grasp/{k}")
            owners.append(subjects[row])
            indices.append(k)
            grasps.append(grasp)
    rows = list(range(len(subjects) - len(grasps), len(subjects)))
    columns = [Column(_RDF_TYPE, None, rows, [str(WBA.GraspPoint)] * len(rows)),
               Column(_P["graspPointOf"], None, rows, owners),
               Column(_P["graspIndex"], _XSD_INTEGER, rows, indices)]
    for key, properties in _GRASP_P.items():
        for axis, prop in enumerate(properties):
            columns.append(Column(prop, _XSD_DOUBLE, rows, [float(getattr(g, key)[axis]) for g in grasps]))
    return columns


# The keys of a document's ``source`` and ``frame`` objects, in the order the KB gives them back,
# and the property of each. A value of None (JSON null) has no fact, like a key left out;
# wba:omittedKeys names the keys left out, so that the two come back apart.
SOURCE_KEYS = {"path": "sourcePath", "points": "sourcePoints", "valid_points": "sourceValidPoints",
               "width": "sourceWidth", "height": "sourceHeight", "units": "sourceUnits"}
FRAME_KEYS = {"method": "upMethod", "up_in_input": "upInInput", "detail": "frameDetail"}
_STRING_KEYS = {"path", "units", "method", "detail"}


def numbers(values) -> str:
    """Numbers separated by spaces, each as JSON writes it: a float by its shortest round-trip repr
    (so it reads back exactly), an int as an int. Read back by :func:`parse_numbers`."""
    return " ".join(repr(float(v)) if isinstance(v, (float, np.floating)) else str(int(v)) for v in values)


def parse_numbers(text: str) -> list:
    """The numbers :func:`numbers` wrote, ints as ints and floats as floats."""
    return json.loads("[" + ",".join(text.split()) + "]")


# wba:inlierRanges: "z1:" and the base64 of the zlib-compressed deltas of the flattened ranges
# (start_0, stop_0 - start_0, start_1 - stop_0, stop_1 - start_1, ...) as little-endian int64;
# "" for none (docs/formats/kb.md). Level 2: as fast as level 1 and 10% smaller, measured on
# the benchmark's ranges (level 6, the default, is 15% smaller again and 3x slower).
RANGES_PREFIX = "z1:"
RANGES_LEVEL = 2
_DELTA = np.dtype("<i8")
_MAX_DELTA_BYTES = 2 * _DELTA.itemsize * MAX_INLIERS  # as many ranges as inliers, at most


def encode_flat_ranges(indices: np.ndarray) -> str:
    """Sorted unique indices as the text of ``wba:inlierRanges``: ``RANGES_PREFIX`` and the
    base64 of the zlib-compressed deltas of their half-open runs (the ranges of
    :func:`~wba_rules.perception.records.encode_ranges`, flattened), '' for none.

    ValueError if the indices are negative or not sorted and unique (no value could hold them).
    """
    indices = np.asarray(indices, dtype=np.int64)
    if len(indices) == 0:
        return ""
    steps = indices[1:] - indices[:-1]  # slices, not np.diff: this runs once per primitive
    ends = np.flatnonzero(steps != 1)  # a run ends at each of these positions, and at the last
    deltas = np.empty(2 * len(ends) + 2, dtype=_DELTA)
    deltas[0] = indices[0]
    if len(ends):
        deltas[1] = ends[0] + 1  # the runs' lengths ...
        deltas[3:-1:2] = ends[1:] - ends[:-1]
        deltas[-1] = len(indices) - 1 - ends[-1]
        gaps = steps[ends] - 1  # ... and the gaps between them
        deltas[2::2] = gaps
        if gaps.min() < 0:
            raise ValueError("indices not sorted and unique")
    else:
        deltas[1] = len(indices)
    if indices[0] < 0:
        raise ValueError("a negative index")
    return RANGES_PREFIX + base64.b64encode(zlib.compress(deltas, RANGES_LEVEL)).decode("ascii")


def decode_flat_ranges(text: str) -> np.ndarray:
    """The indices of :func:`encode_flat_ranges`' text, as an int64 array; ValueError (never a
    zlib or binascii error) if it is not that encoding of ranges with 0 <= start < stop, each
    starting at or after the previous one's stop, all below 2^63, with at most
    ``MAX_INLIERS`` indices."""
    if not text:
        return np.zeros(0, dtype=np.int64)
    if not text.startswith(RANGES_PREFIX):
        raise ValueError(f"wba:inlierRanges does not start with {RANGES_PREFIX!r}, the one encoding this "
                         f"wba-rules reads: {text[:24]!r}")
    try:
        packed = base64.b64decode(text[len(RANGES_PREFIX):], validate=True)
    except binascii.Error as exc:
        raise ValueError(f"wba:inlierRanges is not base64 after {RANGES_PREFIX!r} ({exc})") from None
    stream = zlib.decompressobj()
    try:
        raw = stream.decompress(packed, _MAX_DELTA_BYTES + 1)
    except zlib.error as exc:
        raise ValueError(f"wba:inlierRanges is not zlib data ({exc})") from None
    if len(raw) > _MAX_DELTA_BYTES:
        raise ValueError(f"wba:inlierRanges holds more than {MAX_INLIERS} ranges")
    if not stream.eof or stream.unused_data:
        raise ValueError("wba:inlierRanges is " + ("cut short" if not stream.eof else "followed by extra bytes")
                         + " after its zlib data")
    if len(raw) % (2 * _DELTA.itemsize):
        raise ValueError(f"wba:inlierRanges holds {len(raw)} bytes, not pairs of 8-byte integers")
    deltas = np.frombuffer(raw, dtype=_DELTA).astype(np.int64)
    if not len(deltas):
        return np.zeros(0, dtype=np.int64)
    lengths = deltas[1::2]
    if deltas[0] < 0:
        raise ValueError(f"wba:inlierRanges starts at {int(deltas[0])}, below 0")
    if (lengths <= 0).any():
        raise ValueError("wba:inlierRanges has a range with start >= stop")
    if (deltas[2::2] < 0).any():
        raise ValueError("wba:inlierRanges has a range that starts before the previous one stops")
    flat = np.cumsum(deltas)  # wraps below 0 past 2^63 - 1, as every delta is >= 0
    if (flat < 0).any():
        raise ValueError("wba:inlierRanges runs past 2^63")
    total = int(lengths.sum())  # at most the last stop: no wrap
    if total > MAX_INLIERS:
        raise ValueError(f"wba:inlierRanges holds more than {MAX_INLIERS} inliers")
    indices = np.ones(total, dtype=np.int64)  # steps of 1 within a run ...
    firsts = np.cumsum(lengths) - lengths
    indices[firsts[0]] = deltas[0]
    indices[firsts[1:]] = deltas[2::2] + 1  # ... and over each gap to the next run
    return np.cumsum(indices, out=indices)


def document_json(value) -> str:
    """A JSON value of the document (parameters, skipped segments) as text that reads back exactly:
    keys in the document's order, floats by their repr, non-ASCII escaped."""
    return json.dumps(value)


def _integers(values: list, key: str) -> list[int]:
    """As :func:`_integer`, for one key of every primitive."""
    values = [int(v) for v in values]
    if values and not (-2 ** 63 <= min(values) and max(values) < 2 ** 63):
        bad = next(k for k, v in enumerate(values) if not -2 ** 63 <= v < 2 ** 63)
        raise KnowledgeBaseError(f"primitives[{bad}].{key}: {values[bad]} does not fit in the 64-bit integers "
                                 "a KB holds")
    return values


def _inlier_ranges(primitives) -> list[str]:
    """:func:`encode_flat_ranges` of every primitive, or KnowledgeBaseError naming the one it refuses."""
    out = []
    for k, p in enumerate(primitives):
        try:
            out.append(encode_flat_ranges(p.inlier_indices))
        except ValueError as exc:
            raise KnowledgeBaseError(f"primitives[{k}].inlier_indices ({p.id}): {exc}") from None
    return out


def _integer(value, where: str) -> int:
    """``value`` as an int that fits the stores' 64-bit integers (SQLite's, Oxigraph's), or KnowledgeBaseError."""
    value = int(value)
    if not -2 ** 63 <= value < 2 ** 63:
        raise KnowledgeBaseError(f"{where}: {value} does not fit in the 64-bit integers a KB holds")
    return value


def _document_columns(document: PrimitivesDocument) -> list[Column]:
    """The scene's facts that only rebuilding the document needs (see :meth:`FactStore.document`)."""
    columns = []
    omitted = []
    for part, keys in (("source", SOURCE_KEYS), ("frame", FRAME_KEYS)):
        values = getattr(document, part)
        for key, name in keys.items():
            if key not in values:
                omitted.append(f"{part}.{key}")
                continue
            value = values[key]
            if value is None:
                continue
            if key == "up_in_input":
                columns.append(Column(str(WBA[name]), "", [0], [numbers(value)]))
            elif key in _STRING_KEYS:
                columns.append(Column(str(WBA[name]), "", [0], [str(value)]))
            else:
                columns.append(Column(str(WBA[name]), _XSD_INTEGER, [0], [_integer(value, f"{part}.{key}")]))
    columns += [
        Column(_P["generator"], "", [0], [str(document.generator)]),
        Column(_P["extractionParameters"], "", [0], [document_json(document.parameters)]),
        Column(_P["voxelCount"], _XSD_INTEGER, [0], [_integer(document.voxels, "voxels")]),
        Column(_P["skippedSegments"], "", [0], [document_json(list(document.skipped_segments))]),
    ]
    if document.seed is not None:
        columns.append(Column(_P["extractionSeed"], _XSD_INTEGER, [0], [_integer(document.seed, "seed")]))
    if omitted:
        columns.append(Column(_P["omittedKeys"], "", [0], [" ".join(omitted)]))
    return columns


def scene_facts(document: PrimitivesDocument) -> tuple[str, list[Fact]]:
    """The scene's IRI and its facts as plain tuples (see ``Fact``)."""
    table = scene_columns(document)
    return table.scene, table.facts()


def fact_to_triple(fact: Fact) -> tuple:
    s, p, o, datatype = fact
    if datatype is None:
        obj = URIRef(o)
    elif datatype == "":
        obj = Literal(o)
    else:
        obj = Literal(o, datatype=URIRef(datatype))
    return URIRef(s), URIRef(p), obj


def fact_to_ntriples(fact: Fact) -> str:
    """One N-Triples line; numbers are written with repr, so they round-trip exactly."""
    s, p, o, datatype = fact
    if datatype is None:
        obj = f"<{o}>"
    elif datatype == "":
        obj = Literal(o).n3()
    elif isinstance(o, str):  # a typed lexical form, such as a prov:generatedAtTime
        obj = f"{Literal(o).n3()}^^<{datatype}>"
    else:
        obj = f'"{o!r}"^^<{datatype}>'
    return f"<{s}> <{p}> {obj} ."


def scene_triples(document: PrimitivesDocument) -> tuple[URIRef, list[tuple]]:
    """The scene's IRI and its facts as rdflib triples."""
    scene, facts = scene_facts(document)
    return URIRef(scene), [fact_to_triple(f) for f in facts]
