"""Choosing what to validate next (issue 11, point 4): gain per cost, from the library and the CLI."""

from __future__ import annotations

import json
import math

import pytest

from tests.conftest import REPO
from tests.helpers import random_document
from wba_rules.cli.main import main
from wba_rules.errors import ParameterError
from wba_rules.kb import KnowledgeBase
from wba_rules.rules import derive_into, load_ruleset
from wba_rules.validation import Observation, belief_rows, observe
from wba_rules.validation.planning import CostModel, expected_gain, next_validations

ARMAR = REPO / "rulesets" / "armar3.yaml"


@pytest.fixture
def kb(hypotheses_kb):
    return hypotheses_kb


def _centroid(store, primitive_id):
    row = store.query("SELECT ?x ?y WHERE { ?p wba:primitiveId ?id ; wba:centroidX ?x ; wba:centroidY ?y }",
                      {"id": primitive_id}).rows[0]
    return float(row[0]), float(row[1])


def test_candidates_are_ranked_by_gain_per_cost_as_the_cost_model_says(kb):
    ranked = next_validations(kb, (0.0, 0.0, 0.0))
    scores = [c.score for c in ranked]
    assert scores == sorted(scores, reverse=True)
    for c in ranked[:10]:
        # recomputed here from the documented model: touch 1, grasp 2, push and watch 3, 0.5 per metre
        x, y = _centroid(kb, c.primitive)
        action = {"1a": 1.0, "1b": 1.0, "2a": 2.0, "2b": 2.0, "3": 3.0}[c.strategy]
        assert c.cost == pytest.approx(action + 0.5 * math.hypot(x, y))
        assert c.gain_bits == pytest.approx(expected_gain(c.belief, 0.95))
    # a Push hypothesis comes with both strategies that test it; touching costs less, so it ranks first
    push = [c for c in ranked if c.affordance == "Push"]
    first = push[0].hypothesis
    assert [c.strategy for c in ranked if c.hypothesis == first] == ["1b", "3"]


def test_decided_hypotheses_are_not_candidates_and_the_robot_position_matters(kb):
    push = max((r for r in belief_rows(kb) if r["affordance"] == "Push"), key=lambda r: r["confidence"])
    observe(kb, push["hypothesis"], Observation("1b", force_n=0.0))
    assert push["hypothesis"] not in {c.hypothesis for c in next_validations(kb)}
    # standing at a primitive puts its hypotheses ahead of equally uncertain ones farther away
    target = next_validations(kb)[-1]
    x, y = _centroid(kb, target.primitive)
    near = next_validations(kb, (x, y, 0.0))
    assert near.index(next(c for c in near if c.hypothesis == target.hypothesis
                           and c.strategy == target.strategy)) < len(near) - 1
    assert all(c.distance_m >= 0 for c in near)


def test_bad_costs_and_positions_are_refused(kb):
    with pytest.raises(ParameterError, match="finite number >= 0"):
        CostModel(per_metre=-1.0)
    with pytest.raises(ParameterError, match="no cost for"):
        CostModel(action={"touch": 1.0})
    with pytest.raises(ParameterError, match="three finite numbers"):
        next_validations(kb, (0.0, float("nan"), 0.0))


def test_wba_validate_next(tmp_path, capsys):
    path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(path) as store:
        store.assert_primitives(random_document(2, 45))
        derive_into(store, load_ruleset(ARMAR))
    capsys.readouterr()
    assert main(["validate", "next", "--kb", str(path), "--limit", "3", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 3 and rows[0]["gain_per_cost"] >= rows[1]["gain_per_cost"] >= rows[2]["gain_per_cost"]
    assert {"hypothesis", "primitive", "affordance", "ruleset", "strategy", "belief", "gain_bits", "cost",
            "distance_m", "gain_per_cost"} == set(rows[0])
    assert main(["validate", "next", "--kb", str(path), "--robot", "1,2,0"]) == 0
    assert capsys.readouterr().out.splitlines()[0].split()[:3] == ["rank", "primitive", "affordance"]
    assert main(["validate", "next", "--kb", str(path), "--robot", "1,2"]) == 2
    assert "--robot: expected three finite numbers" in capsys.readouterr().err
    assert main(["validate", "next", "--kb", str(path), "--limit", "-1"]) == 2
