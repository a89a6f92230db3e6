"""The rule engine: Table I on known geometry, confidence and explanations, the KB, the store-native path."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tests.conftest import REPO
from tests.helpers import random_document
from wba_rules.kb import KnowledgeBase
from wba_rules.rules import derive, derive_into, load_ruleset, table_from_document
from wba_rules.rules.engine import evaluate_condition
from wba_rules.rules.sparql import derive_in_store, stored_hypotheses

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
    table["centroid"] = np.zeros((n, 3))
    return table


SCENE = _table(
    floor=dict(type="plane", normal=(0, 0, 1), area=4.0, extent=(2.0, 2.0, 0.01)),
    wall=dict(type="plane", normal=(1, 0, 0), area=3.0, extent=(2.0, 1.5, 0.01)),
    box_side=dict(type="plane", normal=(0, 1, 0), area=0.04, extent=(0.2, 0.2, 0.01)),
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
    assert got["box_side"] == {"Grasp", "Push", "Lift"}  # a small vertical plane; too small to lean on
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


def test_swrl_with_pellet_gives_the_crisp_hypotheses(kb):
    from wba_rules.rules.swrl import pellet_matches

    ruleset = load_ruleset(RULESETS / "armar3.yaml")
    expected = {(r["primitive"], r["rule"]) for r in derive(ruleset, kb.primitives()).records()}
    assert pellet_matches(kb._world, ruleset) == expected and expected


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

    derive_into(kb, load_ruleset(RULESETS / "armar3.yaml"))
    derive_into(kb, load_ruleset(RULESETS / "small-humanoid.yaml"))
    some = kb.query("SELECT ?p WHERE { ?h wba:onPrimitive ?p } LIMIT 1").rows[0][0]
    for path in sorted((REPO / "examples" / "queries").glob("*.rq")):
        bindings = {"min_area": 0.001} if "support" in path.name else \
            {"primitive": URIRef(some)} if "of-primitive" in path.name else None
        assert kb.query(path.read_text(), bindings, source=str(path)).rows, path.name
    by_ruleset = kb.query((REPO / "examples" / "queries" / "hypotheses-by-ruleset.rq").read_text())
    assert {str(row[0]) for row in by_ruleset.rows} == {"armar3", "small-humanoid"}
