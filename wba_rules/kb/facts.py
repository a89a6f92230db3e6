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

__all__ = ["scene_key", "scene_iri", "primitive_iri", "scene_triples", "CLASS_OF_TYPE", "VECTOR_PROPERTIES"]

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


def _double(value: float) -> Literal:
    return Literal(float(value), datatype=XSD.double)


def _primitive_triples(p: Primitive, subject: URIRef, scene: URIRef) -> Iterator[tuple]:
    yield subject, RDF.type, CLASS_OF_TYPE[p.type]
    yield subject, WBA.inScene, scene
    yield subject, WBA.primitiveId, Literal(p.id)
    yield subject, WBA.inlierCount, Literal(int(p.inlier_count), datatype=XSD.integer)
    for key, properties in VECTOR_PROPERTIES.items():
        value = getattr(p, key)
        if value is not None:
            for prop, component in zip(properties, value):
                yield subject, prop, _double(component)
    for key, prop in SCALAR_PROPERTIES.items():
        value = getattr(p, key)
        if value is not None:
            yield subject, prop, _double(value)
    for prop, length in zip(EXTENT_PROPERTIES, p.extent):
        yield subject, prop, _double(length)


def scene_triples(document: PrimitivesDocument) -> tuple[URIRef, list[tuple]]:
    """The scene's IRI and all triples of the scene and its primitives."""
    key = scene_key(document)
    scene = scene_iri(key)
    matrix = " ".join(repr(float(v)) for v in document.world_from_input.reshape(-1))
    triples: list[tuple] = [
        (scene, RDF.type, WBA.Scene),
        (scene, WBA.sourcePath, Literal(str(document.source.get("path", "")))),
        (scene, WBA.worldFromInput, Literal(matrix)),
        (scene, WBA.upMethod, Literal(str(document.frame.get("method", "")))),
    ]
    for prop, value in zip((WBA.sensorX, WBA.sensorY, WBA.sensorZ), document.sensor_position):
        triples.append((scene, prop, _double(value)))
    for p in document.primitives:
        triples.extend(_primitive_triples(p, primitive_iri(key, p.id), scene))
    return scene, triples
