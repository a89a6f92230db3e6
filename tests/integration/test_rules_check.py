"""``wba rules check`` (issue 14): the shipped rulesets have every property; deliberately broken rulesets,
a broken engine and a broken compilation are each caught with the counterexample that shows the fault."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import REPO
from wba_rules.cli.main import main
from wba_rules.errors import ParameterError, RulesetError
from wba_rules.rules import checks
from wba_rules.rules.checks import PROPERTIES, check_ruleset

BROKEN = REPO / "tests" / "data" / "rulesets-broken"
SHIPPED = [REPO / "rulesets" / f"{name}.yaml" for name in ("base", "armar3", "small-humanoid")]


def _result(report, name):
    return next(r for r in report.results if r.name == name)


def test_the_shipped_rulesets_have_every_property(capsys):
    assert main(["rules", "check", *map(str, SHIPPED), "--examples", "30", "--format", "json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["format"] == "wba-rules/rules-check" and len(document["rulesets"]) == 3
    for ruleset in document["rulesets"]:
        assert ruleset["ok"] and [r["property"] for r in ruleset["results"]] == list(PROPERTIES)
        assert all(r["holds"] is True for r in ruleset["results"]), ruleset  # Java 25 is there: Pellet ran


def test_a_dead_rule_is_caught_with_the_conditions_that_exclude_each_other():
    report = check_ruleset(BROKEN / "dead.yaml", properties=("no-dead-rule", "boundaries"))
    dead = _result(report, "no-dead-rule")
    assert dead.holds is False and dead.counterexample.rule == "grasp_cylinder"
    assert dead.counterexample.got.startswith("no radius satisfies radius >= 0.05 and radius <= 0.01")
    assert _result(report, "boundaries").holds  # a dead rule has no boundary to probe: reported once
    assert not report.ok


def test_a_shadowed_rule_is_caught_with_the_rule_that_shadows_it():
    report = check_ruleset(BROKEN / "shadowed.yaml", properties=("no-shadowed-rule",))
    (result,) = report.results
    assert result.holds is False and result.counterexample.rule == "support_floor"
    assert "support_plane (Support on planes, prior 0.9) fires wherever support_floor (prior 0.5) does" in \
        result.counterexample.got
    p = result.counterexample.primitive  # a primitive of the shadowed rule's region, where both fire
    assert p["shape"] == "plane" and p["normal_z"] >= np.cos(np.radians(5)) and p["area"] >= 2 * 0.26 * 0.10


def test_a_boundary_off_by_a_unit_slip_is_caught_at_the_slipped_bound():
    report = check_ruleset(BROKEN / "unit-slip.yaml", properties=("boundaries",))
    (result,) = report.results
    assert result.holds is False and result.detail == "hold_cylinder: length min 40"
    assert result.counterexample.primitive["length"] == 40.0
    assert result.counterexample.expected == "a bound of the body's scale (0.001 to 14.5 m)"  # base's body


def test_a_margin_off_by_a_unit_slip_leaves_no_primitive_its_full_degree(tmp_path):
    text = (BROKEN / "unit-slip.yaml").read_text().replace("extends: ../../../rulesets/base.yaml",
                                                           f"extends: {REPO / 'rulesets' / 'base.yaml'}")
    text = text.replace("{measure: length, min: 40, margin: 8}", "{measure: length, min: lambda_12, margin: 0.2}")
    text = text.replace("margin: 0.2 * lambda_11}", "margin: 20 * lambda_11}")  # 1 m, meant 1 cm
    path = tmp_path / "margin-slip.yaml"
    path.write_text(text)
    (result,) = check_ruleset(path, properties=("boundaries",)).results
    assert result.holds is False and result.detail == "hold_cylinder: radius min 0.01"  # lambda_10, 0.05 hand spans
    assert (result.counterexample.expected, result.counterexample.got) == \
        ("a margin no wider than the interval [0.01, 0.05]", "margin 1")  # 20 * lambda_11: 0.2 meant


def test_an_extends_override_that_does_nothing_is_caught_by_its_place():
    (result,) = check_ruleset(BROKEN / "idle-override.yaml", properties=("extends",)).results
    assert result.holds is False and result.detail.endswith("idle-override.yaml:9:3: constants.lamda_6 changes nothing")
    assert result.counterexample.expected == "constants.lamda_6, set in idle-override.yaml, changes the resolved rules"


def test_an_override_that_changes_a_rule_is_no_failure(tmp_path):
    text = (BROKEN / "idle-override.yaml").read_text().replace("lamda_6", "lambda_6").replace(
        "extends: ../../../rulesets/base.yaml", f"extends: {REPO / 'rulesets' / 'base.yaml'}")
    path = tmp_path / "override.yaml"
    path.write_text(text)
    (result,) = check_ruleset(path, properties=("extends",)).results
    assert result.holds is True and result.detail.startswith("1 values set over an extended file")


def test_a_non_monotone_engine_is_caught_and_the_counterexample_shrunk(monkeypatch):
    """An engine whose confidence falls as a measure moves inside its bounds: prior * (1 - degree)."""
    real = checks.derive

    def inverted(ruleset, table):
        derivation = real(ruleset, table)
        for result in derivation.results:
            result.confidence[:] = result.rule.prior * (1 - result.degrees.min(axis=1, initial=1.0)) * result.quality
        derivation.__dict__.pop("_records", None)
        return derivation

    monkeypatch.setattr(checks, "derive", inverted)
    (result,) = check_ruleset(REPO / "rulesets" / "base.yaml", properties=("monotone",), examples=100).results
    assert result.holds is False and result.counterexample.rule is not None
    assert "moved inside its bounds" in result.counterexample.expected
    assert float(result.counterexample.got) < float(result.counterexample.expected.split("at least ")[1].split()[0])


def test_a_nondeterministic_engine_is_caught(monkeypatch):
    real, rng = checks.derive, np.random.default_rng(0)

    def noisy(ruleset, table):
        derivation = real(ruleset, table)
        for result in derivation.results:
            result.confidence[:] *= rng.uniform(0.9, 1.0, len(result.confidence))
        return derivation

    monkeypatch.setattr(checks, "derive", noisy)
    (result,) = check_ruleset(REPO / "rulesets" / "armar3.yaml", properties=("determinism",), examples=50).results
    assert result.holds is False and result.counterexample.primitive["shape"] in ("plane", "cylinder", "sphere")


def test_a_compiled_form_that_drops_a_rule_is_caught(monkeypatch):
    from wba_rules.rules import sparql

    real = sparql.bound_ruleset
    monkeypatch.setattr(sparql, "bound_ruleset", lambda ruleset, *a, **k: real(ruleset, *a, **k)[:-1])
    (result,) = check_ruleset(REPO / "rulesets" / "armar3.yaml", properties=("sparql",), examples=60).results
    assert result.holds is False and result.counterexample.rule == "lift_sphere"  # armar3's last rule
    assert result.counterexample.expected == "compiled SPARQL Update: the hypothesis"


def test_scenarios_hold_on_armar3_and_a_wrong_expectation_is_reported(tmp_path):
    good = REPO / "rulesets" / "scenarios" / "armar3.yaml"
    (result,) = check_ruleset(REPO / "rulesets" / "armar3.yaml", properties=(), scenarios=good).results
    assert result.name == "scenarios" and result.holds is True
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("format: wba-rules/scenarios\nformat_version: 1\nscenarios:\n"
                     "  - name: a 3 cm rail 1 m long\n"
                     "    primitive: {shape: cylinder, radius: 0.015, length: 1.0, axis_z: 0.0, height: 0.9}\n"
                     "    expect: [Grasp]\n    forbid: [Hold]\n")
    (result,) = check_ruleset(REPO / "rulesets" / "armar3.yaml", properties=(), scenarios=wrong).results
    assert result.holds is False and result.counterexample.primitive["radius"] == 0.015
    assert result.counterexample.expected == "Grasp, not Hold"
    assert result.counterexample.got.startswith("no Grasp; Hold hypothesised (found: Hold (hold_cylinder")


def test_bad_scenarios_are_reported_as_lint_reports_a_ruleset(capsys):
    bad = BROKEN / "scenarios-bad.yaml"
    assert main(["rules", "check", str(REPO / "rulesets" / "armar3.yaml"), "--scenarios", str(bad)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"{bad}:5:57: scenarios[0].primitive.radius: 'radius' is not a quantity of a plane; expected one of area, "
        "height, extent_major, extent_middle, extent_minor, coverage, rms, expected_rms, normal_z",
        f"{bad}:8:70: scenarios[1].primitive.axis_z: axis_z: 2 lies outside [-1, 1]",
        f"{bad}:9:14: scenarios[1].expect[0]: expect: unknown affordance 'Hodl'; expected one of Support, Lean, "
        "Grasp, Hold, Push, Lift",
        f"{bad}:10:5: scenarios[2]: a scenario needs expect: or forbid: (or both)"]
    with pytest.raises(RulesetError) as raised:
        check_ruleset(REPO / "rulesets" / "armar3.yaml", scenarios=bad)
    assert len(raised.value.problems) == 4


def test_the_text_report_shows_the_counterexample_and_the_exit_status_says_what_happened(capsys):
    assert main(["rules", "check", str(BROKEN / "unit-slip.yaml"), "--property", "boundaries"]) == 1
    out = capsys.readouterr().out
    assert "  FAIL boundaries: hold_cylinder: length min 40" in out
    assert "       rule:      hold_cylinder" in out and "       primitive: shape cylinder" in out
    assert out.rstrip().endswith("1 property fails")
    assert main(["rules", "check", str(REPO / "rulesets" / "armar3.yaml"), "--property", "no-dead-rule"]) == 0
    assert main(["rules", "check", str(BROKEN / "missing.yaml")]) == 2
    assert main(["rules", "check", str(REPO / "rulesets" / "armar3.yaml"), "--property", "speed"]) == 2
    assert "unknown property speed" in capsys.readouterr().err
    with pytest.raises(ParameterError, match="examples must be a whole number"):
        check_ruleset(REPO / "rulesets" / "armar3.yaml", examples=0)


def test_the_same_seed_gives_the_same_report():
    first, again = (check_ruleset(BROKEN / "shadowed.yaml", properties=("invariance", "monotone"), examples=40,
                                  seed=3).to_json() for _ in range(2))
    assert first == again


def test_the_readme_failure_is_what_the_command_prints(capsys, monkeypatch):
    import re
    import shlex

    section = (REPO / "README.md").read_text().split("## Testing a ruleset", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"^```(\w*)\n(.*?)^```", section, re.S | re.M)
    (command,) = [body.strip() for kind, body in blocks if kind == "sh"]
    (shown,) = [body for kind, body in blocks if kind == ""]
    monkeypatch.chdir(REPO)
    assert main(shlex.split(command)[1:]) == 1
    assert capsys.readouterr().out == shown


def test_without_java_25_the_swrl_form_is_reported_unchecked_not_passed(monkeypatch, capsys):
    from wba_rules.errors import KnowledgeBaseError
    from wba_rules.kb import reasoning

    def no_java(minimum):
        raise KnowledgeBaseError(f"needs Java {minimum} or newer, found Java 17 (PATH: /usr/bin/java)", source="reason")

    monkeypatch.setattr(reasoning, "find_java", no_java)
    (result,) = check_ruleset(REPO / "rulesets" / "armar3.yaml", properties=("swrl",), examples=10).results
    assert result.holds is None and result.detail == "not checked: Pellet needs Java 25 or newer, found Java 17 " \
                                                     "(PATH: /usr/bin/java)"
    assert main(["rules", "check", str(REPO / "rulesets" / "armar3.yaml"), "--property", "swrl",
                 "--examples", "10"]) == 0
    out = capsys.readouterr().out
    assert "  n/a  swrl: not checked: Pellet needs Java 25" in out and out.rstrip().endswith("swrl not checked")


def test_a_bound_at_the_floor_is_of_the_body_scale(tmp_path):
    """Height 0 is the floor, not a unit slip: a rule for what lies above it passes the boundary check."""
    path = tmp_path / "above-floor.yaml"
    path.write_text(f"""format: wba-rules/ruleset
format_version: 1
extends: {REPO / 'rulesets' / 'base.yaml'}
name: above-floor
version: 1.0.0
robot: a test of wba rules check
rules:
  push_plane:
    conditions:
      - {{direction: normal, perpendicular_to: up, tolerance_deg: 20, margin_deg: 10}}
      - {{measure: area, max: lambda_13, margin: 0.5 * lambda_13}}
      - {{measure: height, min: 0.0, margin: 0.05}}
""")
    (result,) = check_ruleset(path, properties=("boundaries",)).results
    assert result.holds is True, result
