"""Primitives as RDF facts: the triples a scene's extraction asserts.

Pure functions from a :class:`~wba_rules.perception.records.PrimitivesDocument` to rdflib
triples, shared by the embedded and the remote store. IRIs are derived from the content, so
asserting the same scene twice yields the same IRIs and no duplicates.

Every field of the document has a fact, so that ``FactStore.document`` gives the document
back exactly: the numbers the rules query as doubles, one property per component; the rest
(extent axes, inlier ranges, the up vector) as text of numbers separated by spaces, and the
nested parameters and skipped segments as JSON text. A null value, and a key of ``source``
or ``frame`` the document leaves out, have no fact; ``wba:omittedKeys`` lists the keys left
out, so that the two come back apart.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from dataclasses import dataclass

import numpy as np
from rdflib import RDF, Literal, URIRef
from rdflib.namespace import XSD

from wba_rules.errors import KnowledgeBaseError
from wba_rules.kb.namespace import DATA, WBA
from wba_rules.perception.records import PrimitivesDocument

__all__ = ["scene_key", "scene_iri", "primitive_iri", "scene_columns", "SceneFacts", "Column", "scene_facts", "scene_triples", "fact_to_triple",
           "fact_to_ntriples", "CLASS_OF_TYPE", "VECTOR_PROPERTIES", "SOURCE_KEYS", "FRAME_KEYS", "numbers",
           "parse_numbers", "encode_flat_ranges", "decode_flat_ranges", "document_json"]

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
                     "rms": WBA.rms, "coverage": WBA.coverage}
EXTENT_PROPERTIES = (WBA.extentMajor, WBA.extentMiddle, WBA.extentMinor)


def scene_key(document: PrimitivesDocument) -> str:
    """A stable key for the scene: a hash of its source, frame, parameters and seed."""
    identity = {"source": document.source, "world_from_input": document.world_from_input.tolist(),
                "parameters": document.parameters, "seed": document.seed}
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:16]


def scene_iri(key: str) -> URIRef:
    return DATA[f"scene/{key}"]


def primitive_iri(key: str, primitive_id: str) -> URIRef:
    return DATA[f"scene/{key}/{primitive_id}"]


_XSD_DOUBLE, _XSD_INTEGER = str(XSD.double), str(XSD.integer)
_RDF_TYPE = str(RDF.type)
# Resolved once: DefinedNamespace attribute lookups cost more than the rest of a fact.
_P = {name: str(WBA[name]) for name in ("inScene", "primitiveId", "inlierCount", "sourcePath", "worldFromInput",
                                        "upMethod", "sensorX", "sensorY", "sensorZ", "extentAxes", "inlierRanges",
                                        "segment", "primitiveIndex", "extractionParameters", "extractionSeed",
                                        "voxelCount", "skippedSegments", "generator", "omittedKeys")}
_VECTOR_P = {key: tuple(str(p) for p in props) for key, props in VECTOR_PROPERTIES.items()}
_SCALAR_P = {key: str(p) for key, p in SCALAR_PROPERTIES.items()}
_EXTENT_P = tuple(str(p) for p in EXTENT_PROPERTIES)
_CLASS = {key: str(c) for key, c in CLASS_OF_TYPE.items()}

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
        Column(_P["inlierRanges"], "", every, [encode_flat_ranges(p.inlier_indices) for p in primitives]),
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
    return SceneFacts(scene, subjects, [c for c in columns if c.subjects])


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


def encode_flat_ranges(indices: np.ndarray) -> str:
    """Sorted unique indices as ``start stop start stop ...``: the half-open runs of
    :func:`~wba_rules.perception.records.encode_ranges`, flattened ('' for none)."""
    indices = np.asarray(indices, dtype=np.int64)
    if len(indices) == 0:
        return ""
    breaks = np.flatnonzero(np.diff(indices) != 1) + 1
    flat = np.empty(2 * (len(breaks) + 1), dtype=np.int64)
    flat[0::2] = indices[np.concatenate([[0], breaks])]
    flat[1::2] = indices[np.concatenate([breaks - 1, [len(indices) - 1]])] + 1
    return " ".join(map(str, flat.tolist()))


def decode_flat_ranges(text: str) -> np.ndarray:
    """The indices of :func:`encode_flat_ranges`' text, as an int64 array; ValueError if it is not
    pairs of integers with 0 <= start < stop, each range after the one before."""
    if not text:
        return np.zeros(0, dtype=np.int64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy warns, and stops, at the first token that is no integer
        try:
            flat = np.fromstring(text, dtype=np.int64, sep=" ")
        except (DeprecationWarning, ValueError):
            flat = None
    if flat is None or len(flat) != text.count(" ") + 1 or len(flat) % 2:
        raise ValueError("not pairs of integers separated by spaces")
    starts, stops = flat[0::2], flat[1::2]
    lengths = stops - starts
    if (lengths <= 0).any():
        raise ValueError("a range with start >= stop")
    if starts[0] < 0 or (starts[1:] < stops[:-1]).any():
        raise ValueError("ranges that do not increase from 0 without overlapping")
    offsets = np.repeat(starts - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
    return np.arange(int(lengths.sum()), dtype=np.int64) + offsets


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
