"""The rule engine: Table I on known geometry, confidence and explanations, the KB, the store-native path."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from rdflib import URIRef

from tests.conftest import REPO
from tests.helpers import own_parse_caches, random_document
from wba_rules.errors import KnowledgeBaseError
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.facts import scene_iri, scene_key
from wba_rules.rules import derive, derive_into, load_ruleset, table_from_document
from wba_rules.rules.engine import evaluate_condition
from wba_rules.rules.sparql import compile_ruleset, derive_in_store, stored_hypotheses
from wba_rules.rules.swrl import swrl_rules

RULESETS = REPO / "rulesets"


@pytest.fixture(scope="module")
def base():
    return load_ruleset(RULESETS / "base.yaml")


def _table(**primitives):
    """A table of hand-made primitives: name -> dict of the fields that matter."""
    n = len(primitives)
    table = {"iri": np.array([f"https://w3id.org/wba-rules/data/scene/s/{k}" for k in primitives], dtype=object),
             "scene": np.array(["https://w3id.org/wba-rules/data/scene/s"] * n, dtype=object),
             "id": np.array(list(primitives), dtype=object),
             "type": np.array([p["type"] for p in primitives.values()], dtype=object)}
    for key in ("normal", "point", "axis", "center", "centroid", "extent"):
        table[key] = np.array([p.get(key, (np.nan,) * 3) for p in primitives.values()], dtype=float)
    for key in ("offset", "radius", "length", "area", "coverage"):
        table[key] = np.array([p.get(key, np.nan) for p in primitives.values()], dtype=float)
    table["rms"] = np.array([p.get("rms", 0.002) for p in primitives.values()], dtype=float)
    table["expected_rms"] = np.array([p.get("expected_rms", 0.0) for p in primitives.values()], dtype=float)
    table["centroid"] = np.zeros((n, 3))
    return table


SCENE = _table(
    floor=dict(type="plane", normal=(0, 0, 1), area=4.0, extent=(2.0, 2.0, 0.01)),
    wall=dict(type="plane", normal=(1, 0, 0), area=3.0, extent=(2.0, 1.5, 0.01)),
    box_side=dict(type="plane", normal=(0, 1, 0), area=0.04, extent=(0.2, 0.2, 0.01)),
    plate=dict(type="plane", normal=(0, 0, 1), area=0.02, extent=(0.15, 0.13, 0.01)),
    handle=dict(type="cylinder", axis=(0, 0, 1), radius=0.015, length=0.12, area=0.01, extent=(0.12, 0.03, 0.03)),
    handrail=dict(type="cylinder", axis=(1, 0, 0), radius=0.02, length=1.5, area=0.2, extent=(1.5, 0.04, 0.04)),
    ball=dict(type="sphere", radius=0.03, area=0.006, extent=(0.06, 0.06, 0.04)),
    pillar=dict(type="cylinder", axis=(0, 0, 1), radius=0.4, length=2.5, area=3.0, extent=(2.5, 0.8, 0.8)),
)


def _affordances(derivation):
    out: dict[str, set[str]] = {}
    for record in derivation.records():
        out.setdefault(record["primitive_id"], set()).add(record["affordance"])
    return out


def test_table_one_on_known_geometry(base):
    got = _affordances(derive(base, SCENE))
    assert got["floor"] == {"Support"}  # too big to push, lift or grasp
    assert got["wall"] == {"Lean"}
    # a small vertical plane: too small to lean on, larger than a palm (lambda_4 = 0.038 m^2) to grasp
    assert got["box_side"] == {"Push", "Lift"}
    assert got["plate"] == {"Grasp", "Lift"}  # within [lambda_3, lambda_4]; level, so not pushed
    assert got["handle"] == {"Grasp", "Lift"}
    assert got["handrail"] == {"Hold"}
    assert got["ball"] == {"Grasp", "Lift"}
    assert "pillar" not in got  # too thick for a hand, too long to lift


def test_the_base_ruleset_covers_table_one(base):
    pairs = {(r.affordance, r.shape) for r in base.rules}
    assert pairs == {("Support", "plane"), ("Lean", "plane"), ("Grasp", "plane"), ("Grasp", "cylinder"),
                     ("Grasp", "sphere"), ("Hold", "cylinder"), ("Push", "plane"), ("Lift", "plane"),
                     ("Lift", "cylinder"), ("Lift", "sphere")}


def test_explanations_give_measured_value_threshold_and_degree(base):
    record = next(r for r in derive(base, SCENE).records() if r["rule"] == "hold_cylinder")
    radius, length = record["explanation"]["conditions"]
    assert radius["measured"] == pytest.approx(0.02) and radius["threshold"]["max"] == pytest.approx(0.05)
    assert length["measured"] == pytest.approx(1.5) and length["threshold"]["min"] == pytest.approx(0.38)
    assert radius["degree"] == 1.0 and length["degree"] == 1.0
    assert record["confidence"] == pytest.approx(0.8 * (1 - 0.002 / 0.02))


def test_degree_is_one_half_at_the_threshold_and_falls_with_fit_quality(base):
    rule = base.rule("support_plane")
    at = _table(p=dict(type="plane", normal=(0, 0, 1), area=base.constants["lambda_1"].value, rms=0.0))
    _, degree, _ = evaluate_condition(rule.conditions[1], at)
    assert degree[0] == pytest.approx(0.5)
    worse = dict(SCENE)
    worse["rms"] = np.full(len(SCENE["rms"]), 0.01)
    good, bad = (next(r["confidence"] for r in derive(base, t).records() if r["primitive_id"] == "floor")
                 for t in (SCENE, worse))
    assert bad == pytest.approx(good * 0.5 / 0.9)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_crisp_tests_and_confidence_bounds_on_random_primitives(seed):
    ruleset = load_ruleset(RULESETS / "armar3.yaml")
    table = table_from_document(random_document(seed, 30))
    derivation = derive(ruleset, table)
    for result in derivation.results:
        assert np.all((result.confidence >= 0) & (result.confidence <= result.rule.prior))
        # the crisp tests, recomputed independently of the engine
        for row in result.rows:
            for c in result.rule.conditions:
                if c.kind == "measure":
                    column = {"area": table["area"], "radius": table["radius"], "length": table["length"],
                              "extent_major": table["extent"][:, 0], "extent_middle": table["extent"][:, 1]}[c.subject]
                    x = column[np.flatnonzero(table["iri"] == derivation.table["iri"][row])[0]]
                    assert (c.lower is None or x >= c.lower) and (c.upper is None or x <= c.upper)
    matched = {(r["primitive"], r["rule"]) for r in derivation.records()}
    for rule in ruleset.rules:
        for k in np.flatnonzero(table["type"] == rule.shape):
            passes = all(_holds_by_hand(c, table, k) for c in rule.conditions) and np.isfinite(table["rms"][k])
            assert passes == ((table["iri"][k], rule.name) in matched)


_MEASURES = {"area": lambda t, k: t["area"][k], "radius": lambda t, k: t["radius"][k],
             "length": lambda t, k: t["length"][k], "height": lambda t, k: t["centroid"][k][2],
             "extent_major": lambda t, k: t["extent"][k][0], "extent_middle": lambda t, k: t["extent"][k][1],
             "extent_minor": lambda t, k: t["extent"][k][2], "coverage": lambda t, k: t["coverage"][k]}


def _holds_by_hand(c, table, k) -> bool:
    """A condition's crisp test recomputed here: directions from the angle to up, in degrees."""
    if c.kind == "measure":
        x = float(_MEASURES[c.subject](table, k))
        return bool(np.isfinite(x)) and (c.lower is None or x >= c.lower) and (c.upper is None or x <= c.upper)
    v = np.asarray(table[c.subject][k], dtype=float)
    angle = math.degrees(math.acos(max(-1.0, min(1.0, v[2] / np.linalg.norm(v)))))
    deviation = angle if c.relation == "parallel_to" else abs(90.0 - angle)
    return deviation <= c.tolerance_deg + 1e-9


def test_swapping_the_ruleset_changes_the_affordances_of_one_scene():
    armar, small = (load_ruleset(RULESETS / f"{n}.yaml") for n in ("armar3", "small-humanoid"))
    table = _table(desk=dict(type="plane", normal=(0, 0, 1), area=0.17, extent=(0.6, 0.5, 0.01)),
                   mug=dict(type="cylinder", axis=(0, 0, 1), radius=0.04, length=0.1, area=0.02,
                            extent=(0.1, 0.08, 0.08)))
    big, little = _affordances(derive(armar, table)), _affordances(derive(small, table))
    assert "Support" in little["desk"] and "Support" not in big["desk"]  # a platform base does not fit on a desk
    assert "Grasp" in big["mug"] and "Grasp" not in little.get("mug", set())  # too thick for a small hand


# ----------------------------------------------------------------------------- the KB
@pytest.fixture
def kb():
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(random_document(1, 60))
        yield kb


def test_a_document_gives_the_table_the_kb_gives_for_it(kb):
    # table_from_document reads the JSON's primitives; the KB reads its triples: the same columns, IRIs and values
    document = random_document(1, 60)
    from_document, from_kb = table_from_document(document), kb.primitives()
    assert set(from_document) == set(from_kb)
    order_d, order_k = np.argsort(from_document["iri"].astype(str)), np.argsort(from_kb["iri"].astype(str))
    for key in from_kb:
        a, b = from_document[key][order_d], np.asarray(from_kb[key])[order_k]
        assert a.dtype == b.dtype and a.shape == b.shape, key
        if a.dtype == object:
            assert [str(x) for x in a] == [str(x) for x in b], key
        else:
            assert np.allclose(a, b, rtol=0, atol=0, equal_nan=True), key


def test_a_document_with_whole_numbers_still_gives_columns_of_doubles():
    import dataclasses

    document = random_document(1, 6)
    whole = dataclasses.replace(document, primitives=tuple(dataclasses.replace(p, area=2, rms=0, coverage=1)
                                                           for p in document.primitives))
    table = table_from_document(whole)
    for key in ("area", "rms", "coverage"):
        assert table[key].dtype == np.float64 and table[key].tolist() == [float(getattr(whole.primitives[0], key))] * 6


def test_hypotheses_in_the_kb_with_provenance_idempotent_and_apart(kb):
    armar, small = (load_ruleset(RULESETS / f"{n}.yaml") for n in ("armar3", "small-humanoid"))
    first = derive_into(kb, armar)
    triples = kb.stats()["triples"]
    derive_into(kb, armar)
    assert kb.stats()["triples"] == triples  # idempotent
    derive_into(kb, small)
    counts = dict(kb.query("SELECT ?v (COUNT(?h) AS ?n) WHERE { ?h wba:derivedWithRuleset ?r . "
                           "?r wba:rulesetVersion ?version ; rdfs:label ?v } GROUP BY ?v").rows)
    assert {str(k): int(v) for k, v in counts.items()} == {"armar3": len(first), "small-humanoid": len(derive(
        small, kb.primitives()))}
    row = kb.query("SELECT ?rule ?rs ?t ?act ?e WHERE { ?h wba:derivedByRule ?r ; wba:derivedWithRuleset ?rs ; "
                   "prov:generatedAtTime ?t ; prov:wasGeneratedBy ?act ; wba:explanation ?e ; "
                   "wba:hasStatus wba:hypothesized . ?r wba:ruleName ?rule ; wba:inRuleset ?rs } LIMIT 1").rows[0]
    assert "ruleset/" in str(row[1]) and json.loads(str(row[4]))["conditions"]
    conforms, report = kb.validate()
    assert conforms, report


def _times_by_scene(kb, ruleset_iri):
    rows = kb.query("SELECT ?scene ?t WHERE { ?h wba:derivedWithRuleset ?rs ; wba:onPrimitive ?p ; "
                    "prov:generatedAtTime ?t . ?p wba:inScene ?scene }", {"rs": URIRef(ruleset_iri)}).rows
    out: dict[str, set[str]] = {}
    for scene, t in rows:
        out.setdefault(str(scene), set()).add(str(t))
    return out


def test_derive_into_one_scene_replaces_that_scenes_hypotheses_only_stamped_with_the_time_given():
    from wba_rules.rules import ruleset_iri

    armar = load_ruleset(RULESETS / "armar3.yaml")
    first, second = random_document(1, 45), random_document(2, 45)
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(first)
        kb.assert_primitives(second)
        one, other = (str(scene_iri(scene_key(d))) for d in (first, second))
        derive_into(kb, armar, generated_at="2024-01-01T00:00:00+00:00")
        assert _times_by_scene(kb, ruleset_iri(armar)) == {one: {"2024-01-01T00:00:00+00:00"},
                                                          other: {"2024-01-01T00:00:00+00:00"}}
        derivation = derive_into(kb, armar, one, generated_at="2025-01-01T00:00:00+00:00")
        # only the scene given was read and re-derived; the other keeps its earlier hypotheses
        assert {r["primitive"].rsplit("/", 1)[0] for r in derivation.records()} == {one}
        assert _times_by_scene(kb, ruleset_iri(armar)) == {one: {"2025-01-01T00:00:00+00:00"},
                                                          other: {"2024-01-01T00:00:00+00:00"}}
        derive_into(kb, armar, generated_at="2026-01-01T00:00:00+00:00")  # all scenes: every earlier one replaced
        assert _times_by_scene(kb, ruleset_iri(armar)) == {one: {"2026-01-01T00:00:00+00:00"},
                                                          other: {"2026-01-01T00:00:00+00:00"}}
        assert len(kb.query("SELECT ?h WHERE { ?h a wba:AffordanceHypothesis }").rows) == len(derive(
            armar, kb.primitives()))


@pytest.mark.parametrize("seed", [2, 3])
def test_store_native_sparql_gives_exactly_the_numpy_hypotheses(seed):
    ruleset = load_ruleset(RULESETS / "armar3.yaml")
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(random_document(seed, 90))
        expected = derive(ruleset, kb.primitives()).records()
        got = derive_in_store(kb, ruleset)
    assert len(got) == len(expected) > 20
    assert [(g["primitive"], g["rule"], g["affordance"]) for g in got] == \
        [(e["primitive"], e["rule"], e["affordance"]) for e in expected]
    assert max(abs(g["confidence"] - e["confidence"]) for g, e in zip(got, expected)) <= 1e-9


# Rules whose compiled form differs from the shipped rulesets': a direction as the only condition (its ramp goes
# above 1 near up and must be clipped there), two lower bounds and two upper bounds in one rule, both bounds on one
# measure, and an affordance type the ruleset declares.
STORE_CHECK = """\
format: wba-rules/ruleset
format_version: 1
name: store-check
version: 1.0.0
robot: rules that exercise every part of the SPARQL compilation
affordances:
  BimanualLift: {parent: Lift}
rules:
  level_plane:
    affordance: Support
    shape: plane
    confidence: 0.9
    conditions: [{direction: normal, parallel_to: up, tolerance_deg: 60, margin_deg: 40}]
    validation: {strategy: 2a, force_threshold: 100}
  upright_wall:
    affordance: Lean
    shape: plane
    confidence: 1.0
    conditions: [{direction: normal, perpendicular_to: up, tolerance_deg: 30, margin_deg: 20}]
    validation: {strategy: 2b, force_threshold: 30}
  upright_cylinder:
    affordance: Grasp
    shape: cylinder
    confidence: 0.8
    conditions: [{direction: axis, parallel_to: up, tolerance_deg: 50, margin_deg: 40}]
    validation: {strategy: 1b, force_threshold: 10}
  wide_plane:
    affordance: BimanualLift
    shape: plane
    confidence: 0.7
    conditions: [{measure: area, min: 0.05}, {measure: extent_major, min: 0.3}]
    validation: {strategy: 1b, force_threshold: 50}
  small_cylinder:
    affordance: Lift
    shape: cylinder
    confidence: 0.6
    conditions: [{measure: radius, max: 0.2}, {measure: length, max: 1.0}]
    validation: {strategy: 1b, force_threshold: 20}
  mid_sphere:
    affordance: Grasp
    shape: sphere
    confidence: 0.5
    conditions: [{measure: area, min: 0.01, max: 1.0, margin: 0.05}]
    validation: {strategy: 1b, force_threshold: 5}
"""


def test_store_native_on_one_scene_gives_the_numpy_hypotheses_for_every_kind_of_condition(tmp_path):
    from wba_rules.rules import ruleset_iri

    path = tmp_path / "store-check.yaml"
    path.write_text(STORE_CHECK)
    ruleset, armar = load_ruleset(path), load_ruleset(RULESETS / "armar3.yaml")
    first, second = random_document(1, 60), random_document(2, 60)
    one, other = (str(scene_iri(scene_key(d))) for d in (first, second))
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(first)
        kb.assert_primitives(second)
        numpy_armar = derive_into(kb, armar)  # another ruleset's hypotheses, which stay apart
        derive_in_store(kb, ruleset, generated_at="2024-01-01T00:00:00+00:00")
        got = derive_in_store(kb, ruleset, one, generated_at="2025-01-01T00:00:00+00:00")
        expected = derive(ruleset, kb.primitives()).records()
        # the scene given was derived again and its earlier hypotheses replaced; the other scene's stayed
        assert _times_by_scene(kb, ruleset_iri(ruleset)) == {one: {"2025-01-01T00:00:00+00:00"},
                                                            other: {"2024-01-01T00:00:00+00:00"}}
        declared = {str(t) for (t,) in kb.query("SELECT DISTINCT ?t WHERE { ?h wba:derivedByRule ?r ; a ?t . "
                                                "?r wba:ruleName 'wide_plane' }").rows}
        assert len(stored_hypotheses(kb, armar)) == len(numpy_armar)
        derive_in_store(kb, ruleset, generated_at="2026-01-01T00:00:00+00:00")  # all scenes again: all replaced
        assert _times_by_scene(kb, ruleset_iri(ruleset)) == {one: {"2026-01-01T00:00:00+00:00"},
                                                            other: {"2026-01-01T00:00:00+00:00"}}
    assert {r["rule"] for r in expected} == {"level_plane", "upright_wall", "upright_cylinder", "wide_plane",
                                             "small_cylinder", "mid_sphere"}
    # well within the tolerance, the direction-only rules' ramps are above 1 and clipped there
    clipped = [r for r in expected if r["rule"] in ("level_plane", "upright_wall", "upright_cylinder")
               and r["explanation"]["conditions"][0]["degree"] == 1.0 and r["confidence"] > 0]
    assert {r["rule"] for r in clipped} == {"level_plane", "upright_wall", "upright_cylinder"}
    assert [(g["primitive"], g["rule"], g["affordance"]) for g in got] == \
        [(e["primitive"], e["rule"], e["affordance"]) for e in expected]
    assert max(abs(g["confidence"] - e["confidence"]) for g, e in zip(got, expected)) <= 1e-9
    assert declared == {"https://w3id.org/wba-rules/ontology#AffordanceHypothesis",
                        f"{ruleset_iri(ruleset)}/affordance/BimanualLift"}


def test_derive_into_writes_the_documented_facts_of_the_ruleset_and_of_each_hypothesis(tmp_path):
    # docs/guide/rulesets.md, "In the KB"; read back with SPARQL written here, not with the library's queries
    from wba_rules.rules import ruleset_iri

    path = tmp_path / "store-check.yaml"
    path.write_text(STORE_CHECK)
    ruleset = load_ruleset(path)
    rs = ruleset_iri(ruleset)
    wba = "https://w3id.org/wba-rules/ontology#"
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(random_document(1, 45))
        records = derive_into(kb, ruleset, generated_at="2024-01-01T00:00:00+00:00").records()
        # plain literals are xsd:string, numbers xsd:double, the time xsd:dateTime
        about = kb.query("SELECT ?label ?version ?digest ?comment WHERE { ?rs a wba:Ruleset ; rdfs:label ?label ; "
                         "wba:rulesetVersion ?version ; wba:rulesetDigest ?digest ; rdfs:comment ?comment . "
                         "FILTER(datatype(?label) = xsd:string && datatype(?version) = xsd:string && "
                         "datatype(?digest) = xsd:string && datatype(?comment) = xsd:string) }",
                         {"rs": URIRef(rs)}).rows
        rules = kb.query("SELECT ?r ?name ?force WHERE { ?r a wba:Rule ; wba:ruleName ?name ; wba:inRuleset ?rs ; "
                         "wba:ruleForceThresholdN ?force . "
                         "FILTER(datatype(?name) = xsd:string && datatype(?force) = xsd:double) }",
                         {"rs": URIRef(rs)}).rows
        derivations = kb.query("SELECT ?d WHERE { ?d a wba:Derivation }").rows
        declared = kb.query("SELECT ?c ?parent ?label WHERE { ?c a owl:Class ; rdfs:subClassOf ?parent ; "
                            "rdfs:label ?label . FILTER(STRSTARTS(STR(?c), STR(?rs)) && datatype(?label) = xsd:string) "
                            "}", {"rs": URIRef(rs)}).rows
        hypotheses = kb.query(
            "SELECT ?h ?type ?p ?c ?b ?rule ?strategy ?t ?e WHERE { ?h a wba:AffordanceHypothesis , ?type ; "
            "wba:onPrimitive ?p ; prov:wasDerivedFrom ?p ; wba:confidence ?c ; wba:belief ?b ; "
            "wba:hasStatus wba:hypothesized ; wba:derivedByRule ?rule ; wba:derivedWithRuleset ?rs ; "
            "wba:validatedBy ?strategy ; prov:wasGeneratedBy ?d ; prov:generatedAtTime ?t ; wba:explanation ?e . "
            "FILTER(?type != wba:AffordanceHypothesis && datatype(?c) = xsd:double && datatype(?b) = xsd:double && "
            "datatype(?t) = xsd:dateTime && datatype(?e) = xsd:string) }",
            {"rs": URIRef(rs), "d": URIRef(f"{rs}/derivation")}).rows
    assert [tuple(map(str, row)) for row in about] == [
        ("store-check", "1.0.0", ruleset.digest, "Robot: rules that exercise every part of the SPARQL compilation.")]
    assert {(str(r), str(n), float(f)) for r, n, f in rules} == {
        (f"{rs}/rule/{r.name}", r.name, r.force_threshold_n) for r in ruleset.rules}
    assert [str(d) for (d,) in derivations] == [f"{rs}/derivation"]
    assert [tuple(map(str, row)) for row in declared] == [(f"{rs}/affordance/BimanualLift", f"{wba}Lift",
                                                           "BimanualLift")]
    classes = {a: f"{wba}{a}" for a in ("Support", "Lean", "Grasp", "Lift")} | {
        "BimanualLift": f"{rs}/affordance/BimanualLift"}
    strategies = {r.name: r.strategy for r in ruleset.rules}
    assert len(hypotheses) == len(records) and {r["rule"] for r in records} >= {"wide_plane", "level_plane"}
    stored = {(str(p), str(rule).rsplit("/", 1)[1]): (str(h), str(t), float(c), float(b), str(strategy), str(time),
                                                      json.loads(str(e)))
              for h, t, p, c, b, rule, strategy, time, e in hypotheses}
    for record in records:
        iri = f"{rs}/hypothesis/{record['rule']}/{record['primitive'][len('https://w3id.org/wba-rules/data/'):]}"
        assert stored[(record["primitive"], record["rule"])] == (
            iri, classes[record["affordance"]], record["confidence"], record["confidence"],
            f"{wba}strategy{strategies[record['rule']]}", "2024-01-01T00:00:00+00:00", record["explanation"])


def _shape(rule):
    """What a rule's compiled text depends on once its values are bound: its class of primitive, and each
    condition's kind, subject, relation and which of its bounds it has."""
    return rule.shape, [(c.kind, c.subject, c.relation, c.lower is None, c.upper is None) for c in rule.conditions]


def test_rules_of_one_shape_share_a_parse_whatever_their_values_scene_and_time(monkeypatch):
    """The rules' values, the scene and the time reach the compiled rules as bound values, so the texts repeat and
    their parses are reused (``kb.sparql.check_update``): with them written into the text, every derivation parsed
    every rule. small-humanoid's rules have armar3's shapes with other values: derived after armar3, it parses
    nothing, and its confidences are still its own (the NumPy engine's)."""
    from wba_rules.kb import sparql

    parsed = []
    original = sparql.prepareUpdate
    monkeypatch.setattr(sparql, "prepareUpdate", lambda text, **kw: parsed.append(text) or original(text, **kw))
    # an empty cache of parses for this test alone: the worker's own, cleared, would be parsed again by the next tests
    own_parse_caches(monkeypatch, names=("_prepared_update",))
    armar, small = load_ruleset(RULESETS / "armar3.yaml"), load_ruleset(RULESETS / "small-humanoid.yaml")
    assert sorted(map(_shape, small.rules)) == sorted(map(_shape, armar.rules))
    assert [r.conditions for r in small.rules] != [r.conditions for r in armar.rules]
    documents = random_document(1, 30), random_document(2, 30)
    with KnowledgeBase.open() as kb:
        scenes = [str(kb.assert_primitives(d)) for d in documents]
        derive_in_store(kb, armar, scenes[0], generated_at="2024-01-01T00:00:00+00:00")
        rules = [text for text in parsed if "INSERT {" in text]
        assert 0 < len(rules) <= len(armar.rules)
        derive_in_store(kb, armar, scenes[1], generated_at="2025-01-01T00:00:00+00:00")
        got = derive_in_store(kb, small, scenes[1], generated_at="2025-01-01T00:00:00+00:00")
        assert [text for text in parsed if "INSERT {" in text] == rules
        times = {str(t) for (t,) in kb.query("SELECT DISTINCT ?t WHERE { ?h wba:derivedWithRuleset ?rs ; "
                                              "prov:generatedAtTime ?t }").rows}
        expected = derive(small, kb.primitives(scenes[1])).records()
    assert times == {"2024-01-01T00:00:00+00:00", "2025-01-01T00:00:00+00:00"}
    assert [(g["primitive"], g["rule"], g["affordance"]) for g in got] == \
        [(e["primitive"], e["rule"], e["affordance"]) for e in expected]
    assert len(got) > 5 and max(abs(g["confidence"] - e["confidence"]) for g, e in zip(got, expected)) <= 1e-9


def test_the_compiled_updates_bind_each_variable_once_and_carry_the_time_given(tmp_path):
    # SPARQL 1.1 forbids a BIND to a variable already in scope; lenient stores evaluate such text anyway, strict
    # ones (Jena) refuse it, so the text itself is checked.
    path = tmp_path / "store-check.yaml"
    path.write_text(STORE_CHECK)
    for ruleset in (load_ruleset(path), load_ruleset(RULESETS / "armar3.yaml")):
        texts = compile_ruleset(ruleset, "https://w3id.org/wba-rules/data/scene/s", "2024-01-01T00:00:00+00:00")
        assert len(texts) == len(ruleset.rules)
        for rule, text in zip(ruleset.rules, texts):
            bound = re.findall(r" AS (\?\w+)\)", text)
            assert len(bound) == len(set(bound)), (rule.name, sorted(bound))
            assert text.count('"2024-01-01T00:00:00+00:00"^^xsd:dateTime') == 1
            assert "?p wba:inScene <https://w3id.org/wba-rules/data/scene/s> ." in text


class _RefusingUpdates:
    """A KB whose store refuses SPARQL updates, as an endpoint may in the middle of a derivation."""

    def __init__(self, kb):
        self._kb = kb

    def __getattr__(self, name):
        return getattr(self._kb, name)

    def update(self, text, bindings=None, *, source="update"):
        raise KnowledgeBaseError("the store refused the update", source=source)


def test_a_refused_compiled_update_names_the_ruleset():
    ruleset = load_ruleset(RULESETS / "armar3.yaml")
    with KnowledgeBase.open() as kb:
        with pytest.raises(KnowledgeBaseError,
                           match="^armar3: compiled rule support_plane: the store refused the update$"):
            derive_in_store(_RefusingUpdates(kb), ruleset)


def test_store_native_on_a_remote_endpoint(tmp_path):
    from wba_rules.kb.oxigraph import serve
    from wba_rules.kb.remote import RemoteKnowledgeBase

    ruleset = load_ruleset(RULESETS / "small-humanoid.yaml")
    document = random_document(4, 60)
    with serve(tmp_path / "oxigraph") as url, RemoteKnowledgeBase.open(url) as remote:
        remote.assert_primitives(document)
        expected = derive(ruleset, document).records()
        got = derive_in_store(remote, ruleset)
        assert [(g["primitive"], g["rule"]) for g in got] == [(e["primitive"], e["rule"]) for e in expected]
        assert max(abs(g["confidence"] - e["confidence"]) for g, e in zip(got, expected)) <= 1e-9
        derive_into(remote, ruleset)  # the NumPy path replaces them, same IRIs
        assert len(stored_hypotheses(remote, ruleset)) == len(expected)


def test_swrl_text_is_the_crisp_part_of_each_rule(tmp_path):
    # owlready2's SWRL syntax, as Pellet reads it: the shape, the rms, then per condition its property and the
    # comparisons of the engine's crisp tests (cosine of the tolerance for parallel, sine for perpendicular).
    path = tmp_path / "store-check.yaml"
    path.write_text(STORE_CHECK)
    cos60, sin30, cos50 = (repr(f(math.radians(a))) for f, a in ((math.cos, 60), (math.sin, 30), (math.cos, 50)))
    assert swrl_rules(load_ruleset(path)) == "\n".join([
        "# store-check 1.0.0: the crisp part of each rule as SWRL",
        "# unprefixed names: classes and properties of https://w3id.org/wba-rules/ontology# ; rule classes in "
        "https://w3id.org/wba-rules/data/ruleset/store-check/1.0.0/swrl#",
        "# axisLength (in the rule namespace) is declared equivalent to wba:length",
        f"Plane(?p), rms(?p, ?rms), normalZ(?p, ?v0), greaterThanOrEqual(?v0, {cos60}) -> level_plane(?p)",
        f"Plane(?p), rms(?p, ?rms), normalZ(?p, ?v0), abs(?a0, ?v0), lessThanOrEqual(?a0, {sin30}) -> upright_wall(?p)",
        f"Cylinder(?p), rms(?p, ?rms), axisZ(?p, ?v0), greaterThanOrEqual(?v0, {cos50}) -> upright_cylinder(?p)",
        "Plane(?p), rms(?p, ?rms), area(?p, ?m0), greaterThanOrEqual(?m0, 0.05), extentMajor(?p, ?m1), "
        "greaterThanOrEqual(?m1, 0.3) -> wide_plane(?p)",
        "Cylinder(?p), rms(?p, ?rms), radius(?p, ?m0), lessThanOrEqual(?m0, 0.2), axisLength(?p, ?m1), "
        "lessThanOrEqual(?m1, 1.0) -> small_cylinder(?p)",
        "Sphere(?p), rms(?p, ?rms), area(?p, ?m0), greaterThanOrEqual(?m0, 0.01), lessThanOrEqual(?m0, 1.0) "
        "-> mid_sphere(?p)"]) + "\n"


def test_add_swrl_declares_a_labelled_class_per_rule_and_the_length_alias():
    from wba_rules.rules.swrl import add_swrl, swrl_namespace

    ruleset = load_ruleset(RULESETS / "armar3.yaml")
    with KnowledgeBase.open() as kb:
        onto = add_swrl(kb._world, ruleset)
        namespace = swrl_namespace(ruleset)
        assert namespace == "https://w3id.org/wba-rules/data/ruleset/armar3/1.1.0/swrl#"
        labels = {c.iri: list(c.label) for c in onto.classes()}
        assert labels == {f"{namespace}{r.name}": [f"primitives matched by the crisp part of rule {r.name} of armar3"]
                          for r in ruleset.rules}
        (alias,) = onto.data_properties()
        assert alias.iri == f"{namespace}axisLength"
        assert [p.iri for p in alias.equivalent_to] == ["https://w3id.org/wba-rules/ontology#length"]
        assert len(list(onto.rules())) == len(ruleset.rules)


def test_swrl_with_pellet_gives_the_crisp_hypotheses_and_only_adds_memberships(kb, capfd):
    from wba_rules.kb.namespace import DATA
    from wba_rules.rules.swrl import pellet_matches, swrl_namespace

    ruleset = load_ruleset(RULESETS / "armar3.yaml")
    expected = {(r["primitive"], r["rule"]) for r in derive(ruleset, kb.primitives()).records()}
    before = set(kb._world.as_rdflib_graph())
    capfd.readouterr()
    assert pellet_matches(kb._world, ruleset) == expected and expected
    assert capfd.readouterr().err == ""  # Pellet runs quietly
    # the world gains the rule classes and rules (in their own namespace, or blank nodes) and the primitives'
    # memberships in the rule classes: no inferred property values on the primitives
    added = set(kb._world.as_rdflib_graph()) - before
    on_primitives = {(str(p), str(o)) for s, p, o in added if str(s).startswith(f"{DATA}scene/")}
    assert on_primitives and all(p == "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"
                                 and o.startswith(swrl_namespace(ruleset)) for p, o in on_primitives)


def test_pellet_reports_an_inconsistent_kb_as_inconsistent(kb):
    from wba_rules.rules.swrl import pellet_matches

    kb.update("INSERT DATA { wbad:odd a wba:Plane , wba:Sphere }")
    with pytest.raises(Exception, match="inconsistent"):
        pellet_matches(kb._world, load_ruleset(RULESETS / "armar3.yaml"))


def test_the_testing_strategies_draw_one_primitive_as_the_kb_gives_it(kb):
    from hypothesis import Phase, find
    from hypothesis.errors import NoSuchExample

    from wba_rules.rules.testing import cylinders, planes, primitives, spheres

    # the first example found: shrinking it to the simplest took most of this test's 10 s
    first = settings(phases=(Phase.generate,), database=None)
    stored = kb.primitives()  # the columns, dtypes and NaNs of FactStore.primitives, row by row
    for strategy, kind in ((planes(), "plane"), (cylinders(), "cylinder"), (spheres(), "sphere")):
        table = find(strategy, lambda t: True, settings=first)
        row = list(stored["type"]).index(kind)
        assert set(table) == set(stored)
        for key, column in table.items():
            assert column.dtype == stored[key].dtype and column.shape == (1, *stored[key].shape[1:]), key
            if column.dtype == np.float64:  # the fields a shape lacks are NaN, as in the KB
                assert np.array_equal(np.isnan(column[0]), np.isnan(stored[key][row])), (kind, key)
        assert table["type"][0] == kind
        assert table["iri"][0] == f"{table['scene'][0]}/{table['id'][0]}"  # a primitive's IRI is under its scene's
        assert str(stored["iri"][row]) == f"{stored['scene'][row]}/{stored['id'][row]}"
    for kind in ("plane", "cylinder", "sphere"):  # primitives(): any one primitive, of any shape
        assert find(primitives(), lambda t: t["type"][0] == kind, settings=first)["type"][0] == kind
    with pytest.raises(NoSuchExample):  # an open-ended range still draws finite values only
        find(planes(area=(1.0, math.inf)), lambda t: not np.isfinite(t["area"][0]),
             settings=settings(max_examples=200, database=None))


def test_shipped_rulesets_lint_and_follow_the_schema():
    import jsonschema
    import yaml

    from wba_rules.rules.schema import SCHEMA_FILE, ruleset_schema

    assert json.loads(SCHEMA_FILE.read_text()) == ruleset_schema()  # regenerate with wba rules schema -o
    for path in sorted(RULESETS.glob("*.yaml")):
        load_ruleset(path)
        jsonschema.validate(yaml.safe_load(path.read_text()), ruleset_schema())


def test_the_example_queries_answer_on_derived_hypotheses(kb):
    from rdflib import URIRef

    from wba_rules.validation import STRATEGIES, Observation, belief_rows, hypothesis_record, observe

    from tests.helpers import synthetic_document

    kb.assert_primitives(synthetic_document(0, spacing_m=0.02))  # an extracted scene: its primitives have grasp points
    derive_into(kb, load_ruleset(RULESETS / "armar3.yaml"))
    derive_into(kb, load_ruleset(RULESETS / "small-humanoid.yaml"))
    some = kb.query("SELECT ?p WHERE { ?h wba:onPrimitive ?p . ?g wba:graspPointOf ?p } LIMIT 1").rows[0][0]
    # the validation queries need an observation: two clear readings for the most confident hypothesis
    best = hypothesis_record(kb, max(belief_rows(kb), key=lambda r: r["confidence"])["hypothesis"])
    expects = STRATEGIES[best.strategy].expects
    reading = Observation("3", displacement_m=0.05) if expects == "move" else \
        Observation(best.strategy, force_n=0.0 if expects == "yield" else 10 * best.threshold_n)
    for _ in range(2):
        observe(kb, best.iri, reading)
    for path in sorted((REPO / "examples" / "queries").glob("*.rq")):
        bindings = {"min_area": 0.001} if "support" in path.name else \
            {"primitive": URIRef(some)} if "of-primitive" in path.name or path.name == "grasp-points.rq" else None
        assert kb.query(path.read_text(), bindings, source=str(path)).rows, path.name
    by_ruleset = kb.query((REPO / "examples" / "queries" / "hypotheses-by-ruleset.rq").read_text())
    assert {str(row[0]) for row in by_ruleset.rows} == {"armar3", "small-humanoid"}


CHAINED = """\
format: wba-rules/ruleset
format_version: 1
name: chained
version: 1.0.0
robot: a ruleset whose new affordance types build on each other
affordances:
  Perch: {parent: Support}
  HighPerch: {parent: Perch}
rules:
  level_plane:
    affordance: HighPerch
    shape: plane
    confidence: 0.9
    conditions: [{direction: normal, parallel_to: up, tolerance_deg: 60}]
    validation: {strategy: 1a, force_threshold: 100}
"""


def test_a_type_declared_on_a_declared_type_is_its_subclass_and_its_hypotheses_are_supports(tmp_path):
    # docs/guide/rulesets.md: a declared type is <ruleset>/affordance/<Name>, a subclass of its parent
    from wba_rules.rules import ruleset_iri

    path = tmp_path / "chained.yaml"
    path.write_text(CHAINED)
    ruleset = load_ruleset(path)
    rs, wba = ruleset_iri(ruleset), "https://w3id.org/wba-rules/ontology#"
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(random_document(1, 45))
        records = derive_into(kb, ruleset).records()
        parents = kb.query("SELECT ?c ?parent WHERE { ?c a owl:Class ; rdfs:subClassOf ?parent . "
                           "FILTER(STRSTARTS(STR(?c), STR(?rs))) }", {"rs": URIRef(rs)}).rows
        supports = kb.query("SELECT ?h WHERE { ?h a ?type . ?type rdfs:subClassOf* wba:Support . "
                            "?h a wba:AffordanceHypothesis }").rows
    assert {(str(c), str(p)) for c, p in parents} == {(f"{rs}/affordance/Perch", f"{wba}Support"),
                                                      (f"{rs}/affordance/HighPerch", f"{rs}/affordance/Perch")}
    assert len(supports) == len(records) > 0


def test_confidence_is_the_prior_times_the_fit_quality_for_a_rule_without_conditions_and_never_above_it(base):
    """A rule built in code may have no conditions (a ruleset file may not): every primitive of its shape passes
    with degree 1. An rms below zero in a hand-written table does not lift the confidence above the prior."""
    from dataclasses import replace

    rule = replace(base.rule("support_plane"), conditions=())
    ruleset = replace(base, rules=(rule,))
    table = _table(good=dict(type="plane", rms=0.005), odd=dict(type="plane", rms=-0.01),
                   ball=dict(type="sphere", radius=0.1))
    got = {r["primitive_id"]: r["confidence"] for r in derive(ruleset, table).records()}
    assert got == pytest.approx({"good": rule.prior * (1 - 0.005 / base.rms_limit_m), "odd": rule.prior})
