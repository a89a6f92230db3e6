"""Primitives as RDF facts: the triples a scene's extraction asserts.

Pure functions from a :class:`~wba_rules.perception.records.PrimitivesDocument` to rdflib
triples, shared by the embedded and the remote store. IRIs are derived from the content, so
asserting the same scene twice yields the same IRIs and no duplicates.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from rdflib import RDF, Literal, URIRef
from rdflib.namespace import XSD

from wba_rules.kb.namespace import DATA, WBA
from wba_rules.perception.records import PrimitivesDocument

__all__ = ["scene_key", "scene_iri", "primitive_iri", "scene_columns", "SceneFacts", "Column", "scene_facts", "scene_triples", "fact_to_triple",
           "fact_to_ntriples", "CLASS_OF_TYPE", "VECTOR_PROPERTIES"]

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
                                        "upMethod", "sensorX", "sensorY", "sensorZ")}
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
        Column(_P["sourcePath"], "", [0], [str(document.source.get("path", ""))]),
        Column(_P["worldFromInput"], "", [0], [matrix]),
        Column(_P["upMethod"], "", [0], [str(document.frame.get("method", ""))]),
        *(Column(_P[name], _XSD_DOUBLE, [0], [float(value)])
          for name, value in zip(("sensorX", "sensorY", "sensorZ"), document.sensor_position)),
        Column(_RDF_TYPE, None, every, [_CLASS[p.type] for p in primitives]),
        Column(_P["inScene"], None, every, [scene] * len(primitives)),
        Column(_P["primitiveId"], "", every, [p.id for p in primitives]),
        Column(_P["inlierCount"], _XSD_INTEGER, every, [int(p.inlier_count) for p in primitives]),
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
    else:
        obj = f'"{o!r}"^^<{datatype}>'
    return f"<{s}> <{p}> {obj} ."


def scene_triples(document: PrimitivesDocument) -> tuple[URIRef, list[tuple]]:
    """The scene's IRI and its facts as rdflib triples."""
    scene, facts = scene_facts(document)
    return URIRef(scene), [fact_to_triple(f) for f in facts]
