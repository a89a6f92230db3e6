"""What every store offers once it can run SPARQL: primitives as arrays, scenes, counts.

The embedded store (:class:`~wba_rules.kb.store.KnowledgeBase`) and the remote one
(:class:`~wba_rules.kb.remote.RemoteKnowledgeBase`) implement ``query``, ``update`` and
``assert_primitives``; everything here is written once in SPARQL on top of them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from rdflib import URIRef

from wba_rules.kb.facts import CLASS_OF_TYPE, SCALAR_PROPERTIES, TYPE_OF_CLASS, VECTOR_PROPERTIES, SceneFacts
from wba_rules.errors import KnowledgeBaseError
from wba_rules.kb.namespace import ALIGNMENTS, ONTOLOGY_VERSION
from wba_rules.kb.sparql import QueryResult

__all__ = ["FactStore", "alignment_file"]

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
_COLUMNS = ["p", "type", "scene", "primitiveId"] + [f"{k}{c}" for k in VECTOR_PROPERTIES for c in "XYZ"] \
    + list(SCALAR_PROPERTIES) + list(_EXTENTS)
_PRIMITIVES_QUERY = (
    f"SELECT ?{' ?'.join(_COLUMNS)} WHERE {{\n  ?p a ?type ; wba:inScene ?scene ; wba:primitiveId ?primitiveId .\n"
    "  VALUES ?type { wba:Plane wba:Cylinder wba:Sphere }\n"
    + "".join(f"  OPTIONAL {{ ?p wba:{name} ?{name} }}\n" for name in _COLUMNS[4:]) + "} ORDER BY ?p")
_COUNT_QUERY = "SELECT ?type (COUNT(?s) AS ?n) WHERE { ?s a ?type . VALUES ?type { wba:Scene wba:Plane " \
               "wba:Cylinder wba:Sphere } } GROUP BY ?type"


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

    def resolve_primitive(self, primitive: str | URIRef, scene: str | URIRef | None = None) -> URIRef:
        """The IRI of a primitive: its IRI, or its short id (``P011``) when unique in the KB (or the scene).

        KnowledgeBaseError when there is none, or when the id is in several scenes (naming them).
        """
        text = str(primitive).strip("<>")
        rows = self.query("SELECT ?p ?scene WHERE { ?p wba:primitiveId ?id ; wba:inScene ?scene . "
                          "FILTER(?p = ?wanted || STR(?id) = ?text) }",
                          {"wanted": URIRef(text) if ":" in text else URIRef("urn:wba:none"), "text": text}).rows
        if scene is not None:
            scene_iri = self.resolve_scene(scene)
            rows = tuple(r for r in rows if r[1] == scene_iri)
        if len(rows) == 1:
            return URIRef(rows[0][0])
        if not rows:
            raise KnowledgeBaseError(f"no primitive {text!r}" + (f" in scene {scene}" if scene else ""),
                                     source=self.location)
        scenes = ", ".join(sorted(str(r[1]) for r in rows))
        raise KnowledgeBaseError(f"primitive id {text!r} is in {len(rows)} scenes ({scenes}): give --scene "
                                 "or the primitive's IRI", source=self.location)

    def primitives(self, scene: str | URIRef | None = None) -> dict[str, np.ndarray]:
        """All primitives (of one scene, or all) as columns for the rule engine.

        Returns a dict of arrays of equal length N, ordered by IRI: ``iri``, ``scene``, ``id``
        and ``type`` (str), ``normal``, ``point``, ``axis``, ``center``, ``centroid`` and
        ``extent`` (N, 3), and ``offset``, ``radius``, ``length``, ``area``, ``rms``,
        ``coverage`` (N,); NaN where a key does not apply.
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
