"""Every field of a hypothesis survives derive -> KB -> query.

Random primitive tables (wba_rules.rules.testing) become a scene, which is asserted and derived
into the KB as ``wba derive --kb`` does (``derive_into``). A query written here, not the
library's, reads each hypothesis back, and every field is compared with the derivation's
records and the hypotheses document: each assertion says which bug it catches.
"""

from __future__ import annotations

import datetime as dt
import json

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st
from rdflib import URIRef

from tests.conftest import REPO
from wba_rules.kb import KnowledgeBase, WBA
from wba_rules.perception.primitive import Primitive
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.rules import derive, derive_into, hypotheses_document, load_ruleset, ruleset_iri
from wba_rules.rules.hypotheses import affordance_class
from wba_rules.rules.testing import cylinders, planes, primitives, spheres

RULESETS = {name: load_ruleset(REPO / "rulesets" / f"{name}.yaml") for name in ("base", "armar3", "small-humanoid")}
GENERATED_AT = "2026-12-15T10:00:00+00:00"
# Not rdflib's XSD namespace object at module level: pytest probes module attributes, and it warns.
DOUBLE = URIRef("http://www.w3.org/2001/XMLSchema#double")
DATETIME = URIRef("http://www.w3.org/2001/XMLSchema#dateTime")

# Independent of wba_rules/rules/sparql.py and hypotheses.py: the ontology's terms, nothing more. It needs
# no ontology in the store (a remote store may hold none), so the class is "the other type".
HYPOTHESES = """
SELECT ?h ?primitive ?from ?class ?confidence ?belief ?status ?rule ?ruleName ?ruleset ?explanation ?strategy ?time
WHERE {
  ?h a wba:AffordanceHypothesis ; a ?class ;
     wba:onPrimitive ?primitive ; prov:wasDerivedFrom ?from ;
     wba:confidence ?confidence ; wba:belief ?belief ; wba:hasStatus ?status ;
     wba:derivedByRule ?rule ; wba:derivedWithRuleset ?ruleset ; wba:explanation ?explanation ;
     wba:validatedBy ?strategy ; prov:generatedAtTime ?time .
  FILTER(?class != wba:AffordanceHypothesis)
  ?rule wba:ruleName ?ruleName ; wba:inRuleset ?ruleset .
}"""

# Mostly primitives some rule of the shipped rulesets accepts, so most examples have hypotheses.
_likely = st.one_of(primitives(), planes(normal_z=(0.97, 1.0), area=(0.05, 5.0), rms=(0.0, 0.01)),
                    planes(normal_z=(-0.1, 0.1), area=(0.01, 3.0)),
                    cylinders(radius=(0.01, 0.06), length=(0.05, 1.5), rms=(0.0, 0.01)),
                    spheres(radius=(0.02, 0.15), rms=(0.0, 0.01)))


def _primitive(table: dict, k: int) -> Primitive:
    """Row 0 of a one-primitive table as the record the KB asserts."""
    kind = str(table["type"][0])
    keys = {"plane": ("normal", "offset"), "cylinder": ("point", "axis", "radius", "length"),
            "sphere": ("center", "radius")}[kind]
    model = {key: tuple(float(v) for v in table[key][0]) if table[key].ndim == 2 else float(table[key][0])
             for key in keys}
    return Primitive(id=f"P{k:03d}", type=kind, area=float(table["area"][0]),
                     centroid=tuple(float(v) for v in table["centroid"][0]),
                     extent=tuple(float(v) for v in table["extent"][0]),
                     extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=1,
                     inlier_indices=np.array([k], dtype=np.int64), rms=float(table["rms"][0]),
                     coverage=float(table["coverage"][0]), segment=k, **model)


def scene_of(tables: list[dict]) -> PrimitivesDocument:
    return PrimitivesDocument(primitives=tuple(_primitive(t, k) for k, t in enumerate(tables)),
                              source={"path": "random.xyz", "points": len(tables)}, world_from_input=np.eye(4),
                              frame={"method": "vector"}, sensor_position=(0.0, 0.0, 1.0), parameters={}, seed=0,
                              voxels=0)


def check_hypotheses(kb, derivation, document) -> int:
    """The KB's hypotheses, read with HYPOTHESES, against the derivation's records; returns how many."""
    ruleset = derivation.ruleset
    expected = {r["iri"]: r for r in hypotheses_document(derivation, "kb", GENERATED_AT)["hypotheses"]}
    rows = kb.query(HYPOTHESES).rows
    names = ("h", "primitive", "from", "class", "confidence", "belief", "status", "rule", "ruleName", "ruleset",
             "explanation", "strategy", "time")
    found = [dict(zip(names, row)) for row in rows]
    # One row per hypothesis: no hypothesis lost (a field omitted drops its row, e.g. belief), none
    # invented, none with two values of a field or two affordance classes
    assert sorted(str(f["h"]) for f in found) == sorted(expected)
    for f in found:
        record = expected[str(f["h"])]
        # about its own primitive, derived from it (not the scene, not another primitive)
        assert str(f["primitive"]) == str(f["from"]) == record["primitive"]
        # of the affordance class the rule names (not AffordanceHypothesis, not another rule's class)
        assert str(f["class"]) == affordance_class(ruleset, record["affordance"])
        # the confidence as a double, bit for bit: not rounded, not 1.0, not another rule's
        assert f["confidence"].datatype == DOUBLE
        assert float(f["confidence"]).hex() == float(record["confidence"]).hex()
        # the belief starts at the confidence: not omitted (the row), not 1.0 or the prior
        assert f["belief"].datatype == DOUBLE and float(f["belief"]) == float(f["confidence"])
        # a new hypothesis is hypothesized, not validated or rejected
        assert f["status"] == WBA.hypothesized
        # derived by its own rule, of its own ruleset, which the rule belongs to
        assert str(f["ruleName"]) == record["rule"]
        assert str(f["rule"]) == f"{ruleset_iri(ruleset)}/rule/{record['rule']}"
        assert str(f["ruleset"]) == ruleset_iri(ruleset) == record["iri"].split("/hypothesis/")[0]
        # the explanation of this rule on this primitive: every condition's measured value, threshold
        # and degree, exactly (not another rule's, not rounded)
        assert json.loads(str(f["explanation"])) == record["explanation"]
        # tested by the rule's validation strategy, stamped with this derivation's time
        assert f["strategy"] == WBA["strategy" + record["validation"]["strategy"]]
        # (as a time: Oxigraph writes the same instant as ...Z)
        assert f["time"].datatype == DATETIME
        assert f["time"].toPython() == dt.datetime.fromisoformat(GENERATED_AT)
    # The same hypotheses as deriving over the document itself: the KB gave the rules the same columns
    iri_of = {p.id: str(kb.resolve_primitive(p.id)) for p in document.primitives}
    direct = sorted((iri_of[r["primitive_id"]], r["rule"], r["confidence"], json.dumps(r["explanation"]))
                    for r in derive(ruleset, document).records())
    assert direct == sorted((r["primitive"], r["rule"], r["confidence"], json.dumps(r["explanation"]))
                            for r in derivation.records())
    return len(found)


@settings(max_examples=40)
@given(st.lists(_likely, min_size=1, max_size=8), st.sampled_from(sorted(RULESETS)))
def test_every_hypothesis_field_survives_derive_kb_query(tables, name):
    document = scene_of(tables)
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        derivation = derive_into(kb, RULESETS[name], str(scene), generated_at=GENERATED_AT)
        found = check_hypotheses(kb, derivation, document)
        event(f"hypotheses: {'3 or more' if found >= 3 else found}")  # most examples have some
        assert kb.validate()[0]


def test_a_synthetic_scene_has_hypotheses_of_many_rules_and_every_field_survives():
    from tests.helpers import synthetic_document

    document = synthetic_document(3)
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        derivation = derive_into(kb, RULESETS["armar3"], generated_at=GENERATED_AT)
        assert check_hypotheses(kb, derivation, document) == len(derivation) >= 5
        assert len({r["rule"] for r in derivation.records()}) >= 4  # several rules, so a mix-up shows
        assert URIRef(derivation.records()[0]["primitive"]) in {URIRef(i) for i in kb.primitives()["iri"]}
