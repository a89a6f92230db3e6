"""The rule engine and what the KB keeps of it, checked against values computed here from the documented formulas.

Expected values come from the confidence formula as docs/guide/rulesets.md states it (a
linear ramp of width ``margin`` centred on the threshold; for directions the angular margin
turned into a ramp on the sine or cosine of the angle), computed in this file from angles
and areas, never from the engine's own helpers.
"""

from __future__ import annotations

import json
import math

import pytest

from tests.conftest import REPO
from tests.helpers import synthetic_document
from tests.integration.test_rules_engine import _table
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.rules import derive, derive_into, load_ruleset

PRIOR, LOW, MARGIN = 0.9, 1.0, 0.4  # support_plane below: area >= 1.0 m^2, margin 0.4 m^2
TOL_DEG, MARGIN_DEG = 15.0, 10.0  # lean_plane below

ORACLE = f"""
format: wba-rules/ruleset
format_version: 1
extends: {REPO / 'rulesets' / 'base.yaml'}
name: oracle
version: 1.0.0
robot: a body whose rules are easy to compute by hand
rules:
  support_plane:
    confidence: {PRIOR}
    conditions:
      - {{measure: area, min: {LOW}, margin: {MARGIN}}}
  lean_plane:
    confidence: 1.0
    conditions:
      - {{direction: normal, perpendicular_to: up, tolerance_deg: {TOL_DEG}, margin_deg: {MARGIN_DEG}}}
  grasp_plane: {{enabled: false}}
  push_plane: {{enabled: false}}
  lift_plane: {{enabled: false}}
"""


@pytest.fixture(scope="module")
def oracle(tmp_path_factory):
    path = tmp_path_factory.mktemp("oracle") / "oracle.yaml"
    path.write_text(ORACLE)
    return load_ruleset(path)


def _level_planes(areas):
    return _table(**{f"a{k}": dict(type="plane", normal=(0, 0, 1), area=a, extent=(1, 1, 0.01), rms=0.0)
                     for k, a in enumerate(areas)})


def test_the_measure_ramp_at_and_around_its_threshold(oracle):
    offsets = {-MARGIN / 4: None, 0.0: 0.5, MARGIN / 4: 0.75, MARGIN / 2: 1.0, MARGIN: 1.0}
    areas = [LOW + d for d in offsets]
    confidence = {r["primitive_id"]: r["confidence"] for r in derive(oracle, _level_planes(areas)).records()
                  if r["affordance"] == "Support"}
    for k, expected_degree in enumerate(offsets.values()):
        if expected_degree is None:  # below the threshold the crisp test fails: no hypothesis
            assert f"a{k}" not in confidence
        else:
            assert confidence[f"a{k}"] == pytest.approx(PRIOR * expected_degree, abs=1e-12)


def _expected_lean(deviation_deg: float) -> float | None:
    """A normal `deviation_deg` off horizontal: |n . z| = sin(deviation); the ramp is on the sine."""
    tol, half = math.radians(TOL_DEG), math.radians(MARGIN_DEG) / 2
    s = math.sin(math.radians(deviation_deg))
    if s > math.sin(tol) + 1e-15:
        return None
    width = math.sin(tol + half) - math.sin(tol - half)
    return min(1.0, max(0.0, 0.5 + (math.sin(tol) - s) / width))


@pytest.mark.parametrize("deviation_deg", [0.0, 7.5, 10.0, 12.5, 14.0, 15.0, 16.0, 30.0])
def test_the_direction_ramp_from_the_angle(oracle, deviation_deg):
    d = math.radians(deviation_deg)
    wall = _table(w=dict(type="plane", normal=(math.cos(d), 0.0, math.sin(d)), area=5.0, extent=(2, 2, 0.01),
                         rms=0.0))
    found = [r["confidence"] for r in derive(oracle, wall).records() if r["affordance"] == "Lean"]
    expected = _expected_lean(deviation_deg)
    if expected is None:
        assert found == []
    else:
        assert found == [pytest.approx(expected, abs=1e-9)]
    if deviation_deg == 12.5:  # a quarter margin inside: well above the threshold's 0.5, below 1
        assert 0.7 < expected < 0.8


def test_disabled_rules_do_not_fire(oracle):
    small_vertical = _table(s=dict(type="plane", normal=(1, 0, 0), area=0.04, extent=(0.2, 0.2, 0.01), rms=0.0))
    base = load_ruleset(REPO / "rulesets" / "base.yaml")
    assert {"Grasp", "Push", "Lift"} <= {r["affordance"] for r in derive(base, small_vertical).records()}
    assert not {r["affordance"] for r in derive(oracle, small_vertical).records()} & {"Grasp", "Push", "Lift"}
    assert {r.name for r in oracle.rules}.isdisjoint({"grasp_plane", "push_plane", "lift_plane"})


@pytest.fixture(scope="module")
def derived_kb(tmp_path_factory):
    folder = tmp_path_factory.mktemp("kbstore")
    path = folder / "kb.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(synthetic_document(2))
        derivation = derive_into(kb, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
    return path, derivation


def test_the_kb_keeps_each_hypothesis_confidence_and_belief(derived_kb):
    path, derivation = derived_kb
    engine = {(r["primitive"], r["rule"]): r["confidence"] for r in derivation.records()}
    assert len(set(engine.values())) > 2  # a KB that stored one constant would not pass below
    with KnowledgeBase.open(path) as kb:
        rows = kb.query("SELECT ?p ?rule ?c ?b WHERE { ?h wba:onPrimitive ?p ; wba:derivedByRule ?r ; "
                        "wba:confidence ?c ; wba:belief ?b . ?r wba:ruleName ?rule }").rows
    stored = {(str(p), str(rule)): (float(c), float(b)) for p, rule, c, b in rows}
    assert stored.keys() == engine.keys()
    for key, confidence in engine.items():
        assert stored[key] == (confidence, confidence)  # belief starts as the confidence, until validation


def test_explain_with_a_ruleset_evaluates_that_ruleset(derived_kb, capsys):
    path, _ = derived_kb
    with KnowledgeBase.open(path) as kb:
        ids = sorted(str(i) for i in kb.primitives()["id"])
    rulesets = {name: load_ruleset(REPO / "rulesets" / f"{name}.yaml") for name in ("armar3", "small-humanoid")}
    differ = []
    for primitive in ids:
        outcome = {}
        for name, ruleset in rulesets.items():
            capsys.readouterr()
            assert main(["rules", "explain", primitive, "--kb", str(path), "--ruleset",
                         str(REPO / "rulesets" / f"{name}.yaml"), "--format", "json"]) == 0
            document = json.loads(capsys.readouterr().out)
            entries = document["hypotheses"]
            assert {e["ruleset"] for e in entries} == {f"{name} 1.0.0"}
            assert [e["rule"] for e in entries] == [r.name for r in ruleset.rules if r.shape == document["type"]]
            outcome[name] = [(e["rule"], e["fired"], round(e["confidence"], 9)) for e in entries]
        differ.append(outcome["armar3"] != outcome["small-humanoid"])
    # the two bodies differ (constants scaled to the body), so some primitive's outcome differs
    assert any(differ)
