"""Primitives as RDF facts: the triples a scene's extraction asserts.

Pure functions from a :class:`~wba_rules.perception.records.PrimitivesDocument` to rdflib
triples, shared by the embedded and the remote store. IRIs are derived from the content, so
asserting the same scene twice yields the same IRIs and no duplicates.
"""

from __future__ import annotations

import hashlib
import json
from typing import Iterator

from rdflib import RDF, Literal, URIRef
from rdflib.namespace import XSD

from wba_rules.kb.namespace import DATA, WBA
from wba_rules.perception.primitive import Primitive
from wba_rules.perception.records import PrimitivesDocument

__all__ = ["scene_key", "scene_iri", "primitive_iri", "scene_facts", "scene_triples", "fact_to_triple",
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


def _primitive_facts(p: Primitive, subject: str, scene: str) -> Iterator[Fact]:
    yield subject, _RDF_TYPE, _CLASS[p.type], None
    yield subject, _P["inScene"], scene, None
    yield subject, _P["primitiveId"], p.id, ""
    yield subject, _P["inlierCount"], int(p.inlier_count), _XSD_INTEGER
    for key, properties in _VECTOR_P.items():
        value = getattr(p, key)
        if value is not None:
            for prop, component in zip(properties, value):
                yield subject, prop, float(component), _XSD_DOUBLE
    for key, prop in _SCALAR_P.items():
        value = getattr(p, key)
        if value is not None:
            yield subject, prop, float(value), _XSD_DOUBLE
    for prop, length in zip(_EXTENT_P, p.extent):
        yield subject, prop, float(length), _XSD_DOUBLE


def scene_facts(document: PrimitivesDocument) -> tuple[str, list[Fact]]:
    """The scene's IRI and its facts as plain tuples (see ``Fact``), the fast form for bulk writes."""
    key = scene_key(document)
    scene = str(scene_iri(key))
    matrix = " ".join(repr(float(v)) for v in document.world_from_input.reshape(-1))
    facts: list[Fact] = [
        (scene, _RDF_TYPE, str(WBA.Scene), None),
        (scene, _P["sourcePath"], str(document.source.get("path", "")), ""),
        (scene, _P["worldFromInput"], matrix, ""),
        (scene, _P["upMethod"], str(document.frame.get("method", "")), ""),
    ]
    for name, value in zip(("sensorX", "sensorY", "sensorZ"), document.sensor_position):
        facts.append((scene, _P[name], float(value), _XSD_DOUBLE))
    for p in document.primitives:
        facts.extend(_primitive_facts(p, str(primitive_iri(key, p.id)), scene))
    return scene, facts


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
