"""The rule engine and what the KB keeps of it, checked against values computed here from the documented formulas.

Expected values come from the confidence formula as docs/guide/rulesets.md states it (a
linear ramp of width ``margin`` centred on the threshold; for directions the angular margin
turned into a ramp on the sine or cosine of the angle), computed in this file from angles
and areas, never from the engine's own helpers.
"""

from __future__ import annotations

import json
import math

import numpy as np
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
    small_vertical = _table(s=dict(type="plane", normal=(1, 0, 0), area=0.02, extent=(0.15, 0.13, 0.01), rms=0.0))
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
            assert {e["ruleset"] for e in entries} == {f"{name} {ruleset.version}"}
            assert [e["rule"] for e in entries] == [r.name for r in ruleset.rules if r.shape == document["type"]]
            outcome[name] = [(e["rule"], e["fired"], round(e["confidence"], 9)) for e in entries]
        differ.append(outcome["armar3"] != outcome["small-humanoid"])
    # the two bodies differ (constants scaled to the body), so some primitive's outcome differs
    assert any(differ)


# One rule per kind of ramp, and one per measure, with numbers easy to follow by hand.
ENGINE = """
format: wba-rules/ruleset
format_version: 1
name: engine-oracle
version: '1'
robot: none
fit_quality: {rms_limit: 0.02}
rules:
  up_plane:
    affordance: Support
    shape: plane
    confidence: 0.8
    conditions: [{direction: normal, parallel_to: up, tolerance_deg: 20, margin_deg: 10}]
    validation: {strategy: 2a, force_threshold: 100}
  thin_cylinder:
    affordance: Grasp
    shape: cylinder
    confidence: 0.6
    conditions: [{measure: radius, max: 0.05, margin: 0.02}]
    validation: {strategy: 1b, force_threshold: 20}
  mid_sphere:
    affordance: Lift
    shape: sphere
    confidence: 0.5
    conditions: [{measure: radius, min: 0.1, max: 0.3, margin: 0.04}]
    validation: {strategy: 1b, force_threshold: 30}
"""
MEASURED = ("area", "radius", "length", "height", "extent_major", "extent_middle", "extent_minor", "coverage")
UNITS = {"area": "m^2", "coverage": "1"}
ENGINE += "".join(f"""  m_{m}:
    affordance: Lift
    shape: cylinder
    confidence: 1.0
    conditions: [{{measure: {m}, min: -10, margin: 1}}]
    validation: {{strategy: 1b, force_threshold: 1}}
""" for m in MEASURED)


@pytest.fixture(scope="module")
def engine(tmp_path_factory):
    path = tmp_path_factory.mktemp("engine") / "engine.yaml"
    path.write_text(ENGINE)
    return load_ruleset(path)


def _confidence(records, rule):
    return {r["primitive_id"]: r["confidence"] for r in records if r["rule"] == rule}


@pytest.mark.parametrize("angle_deg", [0.0, 10.0, 17.5, 20.0, 22.0, 90.0, 150.0])
def test_the_parallel_direction_ramp_from_the_angle(engine, angle_deg):
    # c = n . z = cos(angle); the test is c >= cos(tol), the ramp 0.5 + (c - cos tol) / w with
    # w = cos(tol - m/2) - cos(tol + m/2)
    a, tol, half = math.radians(angle_deg), math.radians(20.0), math.radians(10.0) / 2
    plane = _table(p=dict(type="plane", normal=(math.sin(a), 0.0, math.cos(a)), area=1.0, extent=(1, 1, 0.01),
                          rms=0.0))
    found = _confidence(derive(engine, plane).records(), "up_plane")
    if angle_deg > 20.0:
        assert found == {}
    else:
        w = math.cos(tol - half) - math.cos(tol + half)
        assert found == {"p": pytest.approx(0.8 * min(1.0, 0.5 + (math.cos(a) - math.cos(tol)) / w), abs=1e-9)}


def test_the_upper_bound_ramp_and_the_two_sided_one_take_the_weaker_bound(engine):
    radii = [0.0, 0.03, 0.04, 0.045, 0.05, 0.051]  # thin_cylinder: radius <= 0.05, margin 0.02
    cylinders = _table(**{f"c{k}": dict(type="cylinder", axis=(0, 0, 1), radius=r, length=0.1, area=0.01,
                                        extent=(0.1, 0.1, 0.1), rms=0.0) for k, r in enumerate(radii)})
    assert _confidence(derive(engine, cylinders).records(), "thin_cylinder") == {
        "c0": 0.6, "c1": 0.6, "c2": pytest.approx(0.6 * 1.0), "c3": pytest.approx(0.6 * 0.75),
        "c4": pytest.approx(0.6 * 0.5)}
    radii = [0.09, 0.1, 0.11, 0.2, 0.29, 0.3, 0.31]  # mid_sphere: 0.1 <= radius <= 0.3, margin 0.04
    spheres = _table(**{f"s{k}": dict(type="sphere", radius=r, area=1.0, extent=(1, 1, 1), rms=0.0)
                        for k, r in enumerate(radii)})
    assert _confidence(derive(engine, spheres).records(), "mid_sphere") == {
        "s1": pytest.approx(0.5 * 0.5), "s2": pytest.approx(0.5 * 0.75), "s3": 0.5, "s4": pytest.approx(0.5 * 0.75),
        "s5": pytest.approx(0.5 * 0.5)}


def test_the_fit_quality_scales_the_confidence_down_to_zero_and_a_missing_fit_gives_no_hypothesis(engine):
    rms = {"q0": 0.0, "q1": 0.005, "q2": 0.01, "q3": 0.02, "q4": 0.03, "q5": math.nan}
    table = _table(**{k: dict(type="sphere", radius=0.2, area=1.0, extent=(1, 1, 1), rms=v) for k, v in rms.items()})
    records = [r for r in derive(engine, table).records() if r["rule"] == "mid_sphere"]
    assert {r["primitive_id"]: r["explanation"]["fit_quality"]["quality"] for r in records} == {
        "q0": 1.0, "q1": 0.75, "q2": 0.5, "q3": 0.0, "q4": 0.0}
    assert {r["primitive_id"]: r["confidence"] for r in records} == {
        "q0": 0.5, "q1": pytest.approx(0.375), "q2": pytest.approx(0.25), "q3": 0.0, "q4": 0.0}


def test_a_missing_measure_or_direction_gives_no_hypothesis(engine):
    table = _table(flat=dict(type="plane", normal=(math.nan,) * 3, area=1.0, extent=(1, 1, 0.01), rms=0.0),
                   round=dict(type="sphere", radius=math.nan, area=1.0, extent=(1, 1, 1), rms=0.0))
    assert derive(engine, table).records() == []


def test_each_measure_reads_its_own_quantity_of_the_primitive(engine):
    table = _table(c=dict(type="cylinder", axis=(0, 0, 1), radius=0.02, length=0.3, area=0.05, coverage=0.7,
                          extent=(0.3, 0.05, 0.04), rms=0.0))
    table["centroid"] = np.array([[0.1, 0.2, 0.75]])
    expected = {"area": 0.05, "radius": 0.02, "length": 0.3, "height": 0.75, "extent_major": 0.3,
                "extent_middle": 0.05, "extent_minor": 0.04, "coverage": 0.7}
    records = {r["rule"]: r for r in derive(engine, table).records()}
    for measure in MEASURED:
        (condition,) = records[f"m_{measure}"]["explanation"]["conditions"]
        assert condition == {"condition": f"{measure} >= -10", "measured": expected[measure],
                             "unit": UNITS.get(measure, "m"), "threshold": {"min": -10.0, "margin": 1.0},
                             "degree": 1.0}


def test_a_record_gives_the_hypothesis_its_rule_validation_and_explanation(engine):
    a = math.radians(12.0)
    table = _table(p=dict(type="plane", normal=(0.0, math.sin(a), math.cos(a)), area=1.0, extent=(1, 1, 0.01),
                          rms=0.005))
    (record,) = derive(engine, table).records()
    tol, half = math.radians(20.0), math.radians(5.0)
    degree = min(1.0, 0.5 + (math.cos(a) - math.cos(tol)) / (math.cos(tol - half) - math.cos(tol + half)))
    assert record == {
        "primitive": "https://w3id.org/wba-rules/data/scene/s/p", "primitive_id": "p", "affordance": "Support",
        "rule": "up_plane", "shape": "plane", "confidence": pytest.approx(0.8 * degree * 0.75), "prior": 0.8,
        "validation": {"strategy": "2a", "force_threshold_N": 100.0},
        "explanation": {
            "conditions": [{"condition": "normal parallel to up",
                            "measured": {"angle_to_up_deg": pytest.approx(12.0), "deviation_deg": pytest.approx(12.0),
                                         "dot_up": pytest.approx(math.cos(a))},
                            "threshold": {"max_deviation_deg": 20.0, "margin_deg": 10.0},
                            "degree": pytest.approx(degree)}],
            "fit_quality": {"rms_m": 0.005, "expected_rms_m": 0.0, "rms_limit_m": 0.02, "quality": 0.75},
            "formula": "confidence = prior * min(condition degrees) * fit quality, fit quality = "
                       "clip(1 - max(rms, expected rms) / rms limit, 0, 1)"}}


@pytest.mark.parametrize("rms, expected_rms, quality", [
    (0.0, 0.005, 0.75),     # a slab flat to the millimetre, 5 mm noise expected: judged by the noise
    (0.005, 0.0025, 0.75),  # a fit worse than the noise: judged by its rms
    (0.0, 0.03, 0.0),       # noise beyond the limit: no fit is good enough
    (0.001, float("nan"), 0.95),  # a primitive asserted before expected_rms existed: rms alone
])
def test_the_fit_quality_is_judged_by_the_larger_of_rms_and_the_expected_noise(engine, rms, expected_rms, quality):
    table = _table(p=dict(type="plane", normal=(0.0, 0.0, 1.0), area=1.0, extent=(1, 1, 0.01), rms=rms,
                          expected_rms=expected_rms))
    records = derive(engine, table).records()
    if quality == 0.0:
        assert [r["confidence"] for r in records] == [0.0]
        return
    (record,) = records
    assert record["explanation"]["fit_quality"]["quality"] == pytest.approx(quality)
    assert record["confidence"] == pytest.approx(0.8 * quality)  # up_plane's prior; the normal is straight up
    assert record["explanation"]["fit_quality"]["expected_rms_m"] == (0.0 if math.isnan(expected_rms)
                                                                     else expected_rms)


def test_a_perpendicular_condition_explains_its_deviation_from_horizontal(oracle):
    # lean_plane: normal perpendicular to up within 15 degrees; a normal tilted 10 degrees below the horizon
    d = math.radians(10.0)
    wall = _table(w=dict(type="plane", normal=(math.cos(d), 0.0, -math.sin(d)), area=5.0, extent=(2, 2, 0.01),
                         rms=0.0))
    (record,) = [r for r in derive(oracle, wall).records() if r["rule"] == "lean_plane"]
    (condition,) = record["explanation"]["conditions"]
    assert condition["condition"] == "normal perpendicular to up"
    assert condition["measured"] == {"angle_to_up_deg": pytest.approx(100.0), "deviation_deg": pytest.approx(10.0),
                                     "dot_up": pytest.approx(-math.sin(d))}
    assert condition["threshold"] == {"max_deviation_deg": TOL_DEG, "margin_deg": MARGIN_DEG}
    assert condition["degree"] == pytest.approx(_expected_lean(10.0))


def test_records_are_sorted_by_primitive_then_rule(engine):
    names = ["zeta", "alpha", "mid"]
    table = _table(**{n: dict(type="cylinder", axis=(0, 0, 1), radius=0.02, length=0.3, area=0.05, coverage=0.7,
                              extent=(0.3, 0.05, 0.04), rms=0.0) for n in names})
    keys = [(r["primitive_id"], r["rule"]) for r in derive(engine, table).records()]
    assert keys == sorted(keys) and {k[0] for k in keys} == set(names)
    assert [k[1] for k in keys[:9]] == sorted(["thin_cylinder", *(f"m_{m}" for m in MEASURED)])
