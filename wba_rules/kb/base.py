"""What every store offers once it can run SPARQL: primitives as arrays, scenes, counts.

The embedded store (:class:`~wba_rules.kb.store.KnowledgeBase`) and the remote one
(:class:`~wba_rules.kb.remote.RemoteKnowledgeBase`) implement ``query``, ``update`` and
``assert_primitives``; everything here is written once in SPARQL on top of them.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from rdflib import Literal, URIRef

from wba_rules.errors import KnowledgeBaseError
from wba_rules.kb.facts import (CLASS_OF_TYPE, EXTENT_PROPERTIES, FRAME_KEYS, GRASP_VECTOR_PROPERTIES,
                                SCALAR_PROPERTIES, SOURCE_KEYS, TYPE_OF_CLASS, VECTOR_PROPERTIES, SceneFacts,
                                decode_flat_ranges, parse_numbers)
from wba_rules.kb.namespace import ALIGNMENTS, ONTOLOGY_VERSION, WBA
from wba_rules.kb.sparql import QueryResult
from wba_rules.perception.primitive import MODEL_KEYS, GraspPoint, Primitive
from wba_rules.perception.records import ADDED_KEYS, PrimitivesDocument

__all__ = ["FactStore", "GraspPointRecord", "alignment_file"]

ONTOLOGY_FOLDER = Path(__file__).resolve().parents[2] / "ontology"


def alignment_file(name: str) -> tuple[str, Path]:
    """The ontology IRI and file of a shipped alignment module, or KnowledgeBaseError."""
    if name not in ALIGNMENTS:
        raise KnowledgeBaseError(f"unknown alignment {name!r}: expected one of {', '.join(ALIGNMENTS)}")
    iri, file_name = ALIGNMENTS[name]
    path = ONTOLOGY_FOLDER / file_name
    if not path.is_file():
        raise KnowledgeBaseError("the alignment file is missing", source=str(path))
    return iri, path

_EXTENTS = ("extentMajor", "extentMiddle", "extentMinor")
_NS = str(WBA._NS)
# Optional columns: variable (a record key, or a vector's component) -> the property's local name.
_OPTIONAL_COLUMNS = {**{f"{k}{c}": f"{k}{c}" for k in VECTOR_PROPERTIES for c in "XYZ"},
                     **{key: str(p)[len(_NS):] for key, p in SCALAR_PROPERTIES.items()}, **{n: n for n in _EXTENTS}}
_COLUMNS = ["p", "type", "scene", "primitiveId", *_OPTIONAL_COLUMNS]
_PRIMITIVES_QUERY = (
    f"SELECT ?{' ?'.join(_COLUMNS)} WHERE {{\n  ?p a ?type ; wba:inScene ?scene ; wba:primitiveId ?primitiveId .\n"
    "  VALUES ?type { wba:Plane wba:Cylinder wba:Sphere }\n"
    + "".join(f"  OPTIONAL {{ ?p wba:{local} ?{name} }}\n" for name, local in _OPTIONAL_COLUMNS.items())
    + "} ORDER BY ?p")
_COUNT_QUERY = "SELECT ?type (COUNT(?s) AS ?n) WHERE { ?s a ?type . VALUES ?type { wba:Scene wba:Plane " \
               "wba:Cylinder wba:Sphere } } GROUP BY ?type"
# The facts document() reads: every fact of the scene, and every fact of each primitive in it.
_SCENE_FACTS_QUERY = "SELECT ?property ?value WHERE { ?scene ?property ?value }"
_MEMBER_FACTS_QUERY = "SELECT ?s ?property ?value WHERE { ?s wba:inScene ?scene ; ?property ?value }"
# ... and every fact of the grasp points of those primitives (nodes of their own, not in the scene themselves).
_GRASP_FACTS_QUERY = ("SELECT ?s ?property ?value WHERE { ?p wba:inScene ?scene . ?s wba:graspPointOf ?p ; "
                      "?property ?value }")
_GRASP_POINT = str(WBA.GraspPoint)
_GRASP_REQUIRED = ("graspPointOf", "graspIndex",
                   *(str(p)[len(_NS):] for props in GRASP_VECTOR_PROPERTIES.values() for p in props))
# Every grasp point of the KB (or of the bound ?primitive or ?scene), with its primitive and place in order.
_GRASP_POINTS_QUERY = """SELECT ?grasp ?primitive ?id ?order ?scene ?index ?px ?py ?pz ?ax ?ay ?az WHERE {
  ?grasp wba:graspPointOf ?primitive ; wba:graspIndex ?index ;
         wba:positionX ?px ; wba:positionY ?py ; wba:positionZ ?pz ;
         wba:approachX ?ax ; wba:approachY ?ay ; wba:approachZ ?az .
  ?primitive wba:primitiveId ?id ; wba:primitiveIndex ?order ; wba:inScene ?scene .
}"""
_GRASP_IRIS_QUERY = ("SELECT ?g ?scene WHERE { ?g wba:graspPointOf ?p . ?p wba:inScene ?scene . "
                     "FILTER(?g = ?wanted || STRENDS(STR(?g), ?tail)) }")
_RDF_TYPE = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"
# Scene facts every document has (the source and frame keys are checked against wba:omittedKeys).
_SCENE_REQUIRED = ("worldFromInput", "sensorX", "sensorY", "sensorZ", "generator", "extractionParameters",
                   "voxelCount", "skippedSegments")
_NULLABLE = {"path", "width", "height"}  # the source and frame keys whose value may be null
_PRIMITIVE_REQUIRED = ("primitiveId", "primitiveIndex", "inlierCount", "segment", "extentAxes", "inlierRanges",
                       "area", "rms", "coverage", *(f"centroid{c}" for c in "XYZ"),
                       *(str(p)[len(_NS):] for p in EXTENT_PROPERTIES))
# Asserted since primitives came back out of the KB: a scene without them was asserted by an older wba-rules.
_ADDED_ALWAYS = ("generator", "extractionParameters", "voxelCount", "skippedSegments")
_ADDED_TO_PRIMITIVES = ("primitiveIndex", "segment", "extentAxes", "inlierRanges")
_ADDED = {*_ADDED_ALWAYS, *_ADDED_TO_PRIMITIVES, "sourcePoints", "sourceValidPoints", "sourceUnits", "upInInput",
          "frameDetail"}


@dataclass(frozen=True)
class GraspPointRecord:
    """A grasp point as a KB holds it (:meth:`FactStore.grasp_points`).

    Attributes
    ----------
    iri : str
        The grasp point's IRI, ``<primitive IRI>/grasp/K``.
    primitive, primitive_id, scene : str
        Its primitive's IRI and id (``P005``), and the scene's IRI.
    index : int
        K: its place (0, 1, ...) among its primitive's grasp points, along the boundary.
    position, approach : 3 floats
        World frame: metres, and the unit direction a hand approaches it along.
    """

    iri: str
    primitive: str
    primitive_id: str
    scene: str
    index: int
    position: tuple[float, float, float]
    approach: tuple[float, float, float]

    @property
    def short_id(self) -> str:
        """``P005/grasp/3``: the IRI after the scene's, unique within the scene."""
        return f"{self.primitive_id}/grasp/{self.index}"


class FactStore(ABC):
    """Shared behaviour of the knowledge-base stores (see the module doc)."""

    location: str = ""

    @abstractmethod
    def query(self, text: str, bindings: Mapping[str, Any] | None = None, *, source: str = "query") -> QueryResult:
        """Run a SPARQL 1.1 query; each store answers it its own way."""

    @abstractmethod
    def update(self, text: str, bindings: Mapping[str, Any] | None = None, *, source: str = "update") -> None:
        """Run a SPARQL 1.1 Update; bound values are allowed in a single DELETE/INSERT ... WHERE."""

    @abstractmethod
    def replace_derived(self, ruleset: str, scenes: list[str], facts: SceneFacts, described: list[str]) -> None:
        """Replace what a ruleset derived about these scenes by ``facts``, in one transaction.

        Removes the hypotheses derived with ``ruleset`` (an IRI) on primitives of ``scenes``
        and every fact about the ``described`` subjects (the ruleset, its rules, ...), then
        writes ``facts``. Hypotheses of other rulesets, and of this one on other scenes, stay.
        """

    @abstractmethod
    def align(self, name: str) -> str:
        """Add a shipped alignment module (see :data:`~wba_rules.kb.namespace.ALIGNMENTS`); returns its IRI.

        Adding it again changes nothing.
        """

    def scenes(self) -> list[str]:
        return sorted(str(s) for s in self.query("SELECT ?s WHERE { ?s a wba:Scene }").column("s"))

    def resolve_scene(self, scene: str | URIRef) -> URIRef:
        """The IRI of a scene of the KB: its full IRI, or the key after ``scene/`` when unique.

        KnowledgeBaseError when the KB has no such scene, listing the scenes it has.
        """
        known = self.scenes()
        text = str(scene).strip("<>")
        found = [s for s in known if s == text or s.rsplit("/", 1)[-1] == text]
        if len(found) == 1:
            return URIRef(found[0])
        listed = ", ".join(known[:5]) + (f" and {len(known) - 5} more" if len(known) > 5 else "")
        raise KnowledgeBaseError(f"no scene {text!r} in the KB (it has {listed or 'none'})", source=self.location)

    def _one_of(self, rows, scene, none: str, named: str, iri: str) -> URIRef:
        """The one (IRI, scene) row left once ``scene`` (if given) filters ``rows``; KnowledgeBaseError
        saying ``none`` when no row is, or listing the scenes when several are."""
        if scene is not None:
            scene_iri = self.resolve_scene(scene)
            rows = tuple(r for r in rows if r[1] == scene_iri)
        if len(rows) == 1:
            return URIRef(rows[0][0])
        if not rows:
            raise KnowledgeBaseError(none + (f" in scene {scene}" if scene else ""), source=self.location)
        scenes = ", ".join(sorted(str(r[1]) for r in rows))
        raise KnowledgeBaseError(f"{named} is in {len(rows)} scenes ({scenes}): give --scene or {iri}",
                                 source=self.location)

    def resolve_primitive(self, primitive: str | URIRef, scene: str | URIRef | None = None) -> URIRef:
        """The IRI of a primitive: its IRI, or its short id (``P011``) when unique in the KB (or the scene).

        KnowledgeBaseError when there is none, or when the id is in several scenes (naming them).
        """
        text = str(primitive).strip("<>")
        rows = self.query("SELECT ?p ?scene WHERE { ?p wba:primitiveId ?id ; wba:inScene ?scene . "
                          "FILTER(?p = ?wanted || STR(?id) = ?text) }",
                          {"wanted": URIRef(text) if ":" in text else URIRef("urn:wba:none"), "text": text}).rows
        return self._one_of(rows, scene, f"no primitive {text!r}",
                            f"primitive id {text!r}", "the primitive's IRI")

    def document(self, scene: str | URIRef | None = None) -> PrimitivesDocument:
        """The primitives document of one scene, as it was asserted: ``to_json()`` gives the same JSON.

        ``scene`` is the scene's IRI or its key; without it the KB must hold exactly one
        scene. KnowledgeBaseError when there is no such scene, when the KB holds several (or
        none) and no scene is given, listing them, and when the scene lacks facts a document
        needs, naming them: a scene asserted by a wba-rules older than this method lacks
        the extent axes, inlier ranges and the rest (assert its primitives JSON again).
        """
        if scene is None:
            known = self.scenes()
            if len(known) != 1:
                listed = ", ".join(known[:5]) + (f" and {len(known) - 5} more" if len(known) > 5 else "")
                raise KnowledgeBaseError(f"the KB has {len(known)} scenes ({listed}): give the scene"
                                         if known else "the KB has no scene", source=self.location)
            iri = URIRef(known[0])
        else:
            iri = self.resolve_scene(scene)
        scene_facts, member_facts = self._document_facts(iri)
        return _build_document(str(iri), scene_facts, member_facts, self.location)

    def _document_facts(self, scene: URIRef) -> tuple[list[tuple[str, Any]], list[tuple[str, str, Any]]]:
        """The scene's facts as (predicate, value) and its members' as (subject, predicate, value).

        A value is a Python value (float, int, str) for a literal and the IRI as a str for a
        resource. Two queries; a store may read its own tables instead (the embedded one does).
        """
        bindings = {"scene": scene}

        def value(term):
            return term.toPython() if isinstance(term, Literal) else str(term)

        scene_rows = [(str(p), value(v)) for p, v in self.query(_SCENE_FACTS_QUERY, bindings,
                                                                 source="document").rows]
        member_rows = [(str(s), str(p), value(v)) for query in (_MEMBER_FACTS_QUERY, _GRASP_FACTS_QUERY)
                       for s, p, v in self.query(query, bindings, source="document").rows]
        return scene_rows, member_rows

    def grasp_points(self, primitive: str | URIRef | None = None,
                     scene: str | URIRef | None = None) -> list[GraspPointRecord]:
        """The grasp points of the KB, of one scene or of one primitive, through SPARQL (any store).

        ``primitive`` is a primitive's IRI or short id (see :meth:`resolve_primitive`),
        ``scene`` a scene's IRI or key (see :meth:`resolve_scene`). Ordered by scene, then as
        the primitives document orders the primitives, then along each boundary. Empty when
        the scene was extracted before grasp points existed (extract it again to get them).
        KnowledgeBaseError for an unknown primitive or scene.
        """
        bindings: dict[str, Any] = {}
        if primitive is not None:
            bindings["primitive"] = self.resolve_primitive(primitive, scene)
        elif scene is not None:
            bindings["scene"] = self.resolve_scene(scene)
        result = self.query(_GRASP_POINTS_QUERY, bindings or None, source="grasp points")
        names = ("grasp", "primitive", "id", "order", "scene", "index", "px", "py", "pz", "ax", "ay", "az")
        found = []
        for grasp, owner, pid, order, where, index, *numbers in zip(*(result.column(n) for n in names)):
            values = [float(v) for v in numbers]
            found.append((str(where), int(order), int(index), GraspPointRecord(
                str(grasp), str(owner), str(pid), str(where), int(index), tuple(values[:3]),  # type: ignore[arg-type]
                tuple(values[3:]))))  # type: ignore[arg-type]
        return [record for *_, record in sorted(found, key=lambda item: item[:3])]

    def resolve_grasp_point(self, grasp: str | URIRef, scene: str | URIRef | None = None) -> URIRef:
        """The IRI of a grasp point: its IRI, or its short id (``P005/grasp/3``) when unique in the KB
        (or the scene); KnowledgeBaseError when there is none or several, as :meth:`resolve_primitive`."""
        text = str(grasp).strip("<>")
        rows = self.query(_GRASP_IRIS_QUERY, {"wanted": URIRef(text) if ":" in text else URIRef("urn:wba:none"),
                                              "tail": "/" + text}, source="grasp point").rows
        return self._one_of(rows, scene, f"no grasp point {text!r}",
                            f"grasp point {text!r}", "the grasp point's IRI")

    def primitives(self, scene: str | URIRef | None = None) -> dict[str, np.ndarray]:
        """All primitives (of one scene, or all) as columns for the rule engine.

        Returns a dict of arrays of equal length N, ordered by IRI: ``iri``, ``scene``, ``id``
        and ``type`` (str), ``normal``, ``point``, ``axis``, ``center``, ``centroid`` and
        ``extent`` (N, 3), and ``offset``, ``radius``, ``length``, ``area``, ``rms``,
        ``expected_rms``, ``coverage`` (N,); NaN where a key does not apply (and ``expected_rms``
        of a primitive asserted before it existed).
        """
        bindings = None if scene is None else {"scene": URIRef(str(scene))}
        result = self.query(_PRIMITIVES_QUERY, bindings)
        table: dict[str, np.ndarray] = {
            "iri": np.array(result.column("p"), dtype=object),
            "scene": np.array(result.column("scene"), dtype=object),
            "id": np.array(result.column("primitiveId"), dtype=object),
            "type": np.array([TYPE_OF_CLASS[URIRef(t)] for t in result.column("type")], dtype=object)}

        def as_float(name: str) -> np.ndarray:
            return np.array([np.nan if v is None else float(v) for v in result.column(name)], dtype=np.float64)

        for key in VECTOR_PROPERTIES:
            table[key] = np.column_stack([as_float(f"{key}{c}") for c in "XYZ"]) if result.rows else np.zeros((0, 3))
        for key in SCALAR_PROPERTIES:
            table[key] = as_float(key)
        table["extent"] = np.column_stack([as_float(name) for name in _EXTENTS]) if result.rows else np.zeros((0, 3))
        order = np.argsort(table["iri"].astype(str), kind="stable")  # engines order IRIs their own way
        return {key: value[order] for key, value in table.items()}

    def stats(self) -> dict[str, Any]:
        """Counts of scenes and primitives by type."""
        counts = {str(t): int(n) for t, n in zip(*(self.query(_COUNT_QUERY).column(c) for c in ("type", "n")))}
        by_type = {f"{name}s": counts.get(str(cls), 0) for name, cls in CLASS_OF_TYPE.items()}
        scenes = counts.get("https://w3id.org/wba-rules/ontology#Scene", 0)
        return {"location": self.location, "ontology_version": ONTOLOGY_VERSION, "scenes": scenes,
                "primitives": sum(by_type.values()), **by_type}


def _build_document(scene: str, scene_facts, member_facts, location: str) -> PrimitivesDocument:
    """A PrimitivesDocument from a scene's facts (see ``FactStore._document_facts``), or
    KnowledgeBaseError naming the facts it lacks."""
    header: dict[str, list] = {}
    for predicate, value in scene_facts:
        if predicate.startswith(_NS):
            header.setdefault(predicate[len(_NS):], []).append(value)
    members: dict[str, dict[str, list]] = {}
    for subject, predicate, value in member_facts:
        name = predicate[len(_NS):] if predicate.startswith(_NS) else ("type" if predicate == _RDF_TYPE else None)
        if name is not None:
            members.setdefault(subject, {}).setdefault(name, []).append(value)
    classes = {str(c): kind for c, kind in TYPE_OF_CLASS.items()}
    primitives = {s: facts for s, facts in members.items() if any(t in classes for t in facts.get("type", ()))}
    grasps = {s: facts for s, facts in members.items() if _GRASP_POINT in facts.get("type", ())}

    several = sorted({f"wba:{n}" for n, values in header.items() if len(values) > 1}
                     | {f"wba:{n}" for facts in (*primitives.values(), *grasps.values()) for n, values in facts.items()
                        if len(values) > 1 and n != "type"})
    if several:
        raise KnowledgeBaseError(f"scene <{scene}> has several values of {', '.join(several)}, which hold one "
                                 "value each: not a document", source=location)
    one = {n: values[0] for n, values in header.items()}
    omitted = set(str(one.get("omittedKeys", "")).split())
    missing_scene = [n for n in _SCENE_REQUIRED if n not in one]
    for part, keys in (("source", SOURCE_KEYS), ("frame", FRAME_KEYS)):
        missing_scene += [name for key, name in keys.items()
                          if key not in _NULLABLE and name not in one and f"{part}.{key}" not in omitted]
    lacking: dict[str, int] = {}
    for facts in primitives.values():
        kind = next(classes[t] for t in facts["type"] if t in classes)
        for name in (*_PRIMITIVE_REQUIRED, *_model_properties(kind)):
            if name not in facts:
                lacking[name] = lacking.get(name, 0) + 1
    lacking_grasp = sorted({n for facts in grasps.values() for n in _GRASP_REQUIRED if n not in facts})
    if lacking_grasp:
        raise KnowledgeBaseError(f"scene <{scene}> has grasp points without "
                                 f"{', '.join(f'wba:{n}' for n in lacking_grasp)}: not a document", source=location)
    if missing_scene or lacking:
        groups = [", ".join(f"wba:{n}" for n in missing_scene) + " on the scene"] if missing_scene else []
        for count in sorted(set(lacking.values()), reverse=True):
            names = ", ".join(f"wba:{n}" for n, k in lacking.items() if k == count)
            groups.append(f"{names} on {'all' if count == len(primitives) else f'{count} of'} its "
                          f"{len(primitives)} primitives")
        listing = "; ".join(groups)
        # An older wba-rules wrote none of the added facts, on the scene and on every primitive
        older = (set(missing_scene) | set(lacking) <= _ADDED and set(_ADDED_ALWAYS) <= set(missing_scene)
                 and all(lacking.get(n) == len(primitives) for n in _ADDED_TO_PRIMITIVES if primitives))
        if older:
            message = (f"scene <{scene}> was asserted by an older wba-rules, without facts a primitives document "
                       f"needs ({listing}): assert its primitives JSON again")
        else:
            message = f"scene <{scene}> lacks facts a primitives document needs: {listing}"
        raise KnowledgeBaseError(message, source=location)

    def part(keys: dict[str, str], prefix: str) -> dict[str, Any]:
        out = {}
        for key, name in keys.items():
            if f"{prefix}.{key}" in omitted:
                continue
            value = one.get(name)
            out[key] = parse_numbers(value) if key == "up_in_input" and value is not None else value
        return out

    where = f"<{scene}>"
    try:
        ordered = sorted(primitives.items(), key=lambda item: (int(item[1]["primitiveIndex"][0]), item[0]))
        of_primitive: dict[str, list] = {}
        for subject, facts in grasps.items():
            where = f"<{subject}>"
            of_primitive.setdefault(str(facts["graspPointOf"][0]), []).append(
                (int(facts["graspIndex"][0]), subject, _grasp_point(facts)))
        built = []
        for subject, facts in ordered:
            where = f"<{subject}>"
            points = tuple(g for *_, g in sorted(of_primitive.get(subject, []), key=lambda item: item[:2]))
            built.append(_primitive(facts, classes, points))
        where = f"<{scene}>"
        matrix = np.array([float(v) for v in str(one["worldFromInput"]).split()], dtype=np.float64)
        return PrimitivesDocument(
            primitives=tuple(built), source=part(SOURCE_KEYS, "source"), world_from_input=matrix.reshape(4, 4),
            frame=part(FRAME_KEYS, "frame"),
            sensor_position=(float(one["sensorX"]), float(one["sensorY"]), float(one["sensorZ"])),
            parameters=_json(one["extractionParameters"], dict, "wba:extractionParameters"),
            seed=None if one.get("extractionSeed") is None else int(one["extractionSeed"]),
            voxels=int(one["voxelCount"]),
            skipped_segments=tuple(_json(one["skippedSegments"], list, "wba:skippedSegments")),
            generator=str(one["generator"]))
    except (ValueError, TypeError) as exc:
        raise KnowledgeBaseError(f"{where}: a malformed fact, not a primitives document: {exc}",
                                 source=location) from None


def _json(text: Any, kind: type, name: str) -> Any:
    value = json.loads(str(text))
    if not isinstance(value, kind):
        raise ValueError(f"{name} is not a JSON {'object' if kind is dict else 'array'}")
    return value


def _model_properties(kind: str) -> list[str]:
    """The properties of a type's model keys (``normalX``, ..., ``offset`` for a plane)."""
    return [name for key in MODEL_KEYS[kind]
            for name in ([f"{key}{c}" for c in "XYZ"] if key in VECTOR_PROPERTIES else [key])]


def _grasp_point(facts: dict[str, list]) -> GraspPoint:
    def vector(key: str) -> tuple[float, float, float]:
        return tuple(float(facts[str(p)[len(_NS):]][0]) for p in GRASP_VECTOR_PROPERTIES[key])  # type: ignore

    return GraspPoint(vector("position"), vector("approach"))


def _primitive(facts: dict[str, list], classes: dict[str, str], grasp_points: tuple = ()) -> Primitive:
    one = {name: values[0] for name, values in facts.items()}
    kind = next(classes[t] for t in facts["type"] if t in classes)

    def vector(key: str) -> tuple[float, float, float]:
        return tuple(float(one[f"{key}{c}"]) for c in "XYZ")  # type: ignore[return-value]

    model = {key: vector(key) if key in VECTOR_PROPERTIES else float(one[key]) for key in MODEL_KEYS[kind]}
    axes = [float(v) for v in str(one["extentAxes"]).split()]
    if len(axes) != 9:
        raise ValueError(f"wba:extentAxes holds {len(axes)} numbers, not 9")
    return Primitive(
        id=str(one["primitiveId"]), type=kind, area=float(one["area"]), centroid=vector("centroid"),
        extent=tuple(float(one[str(p)[len(_NS):]]) for p in EXTENT_PROPERTIES),  # type: ignore[arg-type]
        extent_axes=(tuple(axes[0:3]), tuple(axes[3:6]), tuple(axes[6:9])),  # type: ignore[arg-type]
        inlier_count=int(one["inlierCount"]), inlier_indices=decode_flat_ranges(str(one["inlierRanges"])),
        rms=float(one["rms"]), coverage=float(one["coverage"]), segment=int(one["segment"]),
        expected_rms=float(one.get("expectedRms", ADDED_KEYS["expected_rms"])), grasp_points=grasp_points, **model)
