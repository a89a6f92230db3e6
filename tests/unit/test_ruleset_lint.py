"""Bad rulesets: each problem as file:line:col: key.path: message, with a did-you-mean."""

from __future__ import annotations

import sys
import textwrap

import pytest

from wba_rules import RulesetError
from wba_rules.rules import lint_ruleset, load_ruleset

GOOD = """\
format: wba-rules/ruleset
format_version: 1
name: test
version: 0.1.0
robot: test robot
body:
  hand_span: 0.2
  body_mass: 50
constants:
  lambda_1:
    value: 2 * hand_span
    unit: m
    reason: two hands
rules:
  grasp_cylinder:
    affordance: Grasp
    shape: cylinder
    confidence: 0.8
    conditions:
      - {measure: radius, max: lambda_1, margin: 0.01}
    validation: {strategy: 1b, force_threshold: body_mass * gravity}
"""


def _lint(tmp_path, text, name="r.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return lint_ruleset(path)


def _first(tmp_path, text):
    ruleset, problems = _lint(tmp_path, text)
    assert ruleset is None and problems
    return problems[0]


def test_the_good_one_lints(tmp_path):
    ruleset, problems = _lint(tmp_path, GOOD)
    assert problems == [] and ruleset.constants["lambda_1"].value == pytest.approx(0.4)
    assert ruleset.rules[0].force_threshold_n == pytest.approx(50 * 9.80665)


@pytest.mark.parametrize("old, new, expected", [
    # a YAML syntax error
    ("robot: test robot", "robot: [test", r"r\.yaml:\d+:\d+: YAML syntax error"),
    # unknown keys, with did-you-mean
    ("constants:", "constans:", r"r\.yaml:9:1: constans: unknown key 'constans'; expected one of .*"
                                r"\(did you mean 'constants'\?\)"),
    ("    confidence: 0.8", "    confidense: 0.8", r"r\.yaml:18:5: rules\.grasp_cylinder\.confidense: unknown key "
                                                    r".*\(did you mean 'confidence'\?\)"),
    # an unknown shape, affordance or parameter
    ("shape: cylinder", "shape: cylindre", r"r\.yaml:17:12: rules\.grasp_cylinder\.shape: unknown shape "
                                           r"'cylindre'; expected one of plane, cylinder, sphere \(did you mean "
                                           r"'cylinder'\?\)"),
    ("affordance: Grasp", "affordance: Gasp", r"r\.yaml:16:17: rules\.grasp_cylinder\.affordance: unknown "
                                              r"affordance 'Gasp'.*\(did you mean 'Grasp'\?\)"),
    ("  hand_span: 0.2", "  hand_spam: 0.2", r"r\.yaml:7:3: body\.hand_spam: unknown key 'hand_spam'.*"
                                             r"\(did you mean 'hand_span'\?\)"),
    ("{measure: radius,", "{measure: radios,", r"r\.yaml:20:19: .*measure: unknown measure 'radios'.*"
                                               r"\(did you mean 'radius'\?\)"),
    # a range with min > max
    ("max: lambda_1, margin: 0.01", "min: 0.5, max: lambda_1, margin: 0.01",
     r"r\.yaml:20:\d+: .*min: empty range: min 0\.5 > max 0\.4 m"),
    # an expression with an unknown name (did-you-mean), or a division by zero
    ("max: lambda_1,", "max: lamda_1,", r"r\.yaml:20:\d+: .*max: unknown name 'lamda_1'.*"
                                        r"\(did you mean 'lambda_1'\?\)"),
    ("value: 2 * hand_span", "value: 2 * hand_span / (hand_span - hand_span)",
     r"r\.yaml:11:\d+: constants\.lambda_1\.value: division by zero"),
    # a body value that is not a positive finite number
    ("  hand_span: 0.2", "  hand_span: .nan", r"r\.yaml:7:14: body\.hand_span: expected a finite number in m .*got nan"),
    ("  hand_span: 0.2", "  hand_span: -0.2", r"r\.yaml:7:14: body\.hand_span: hand_span must be positive"),
    ("  hand_span: 0.2", "  hand_span: {value: 0.2, plausible: 1}",
     r"r\.yaml:7:\d+: body\.hand_span\.plausible: plausible: expected true or false, got 1"),
    # units that do not match
    ("force_threshold: body_mass * gravity", "force_threshold: body_mass",
     r"r\.yaml:21:\d+: .*force_threshold: expected a force in N, got kg"),
    ("max: lambda_1,", "max: lambda_1 * lambda_1,", r"expected radius in m, got m\^2"),
    # an object-constructing tag
    ("robot: test robot", "robot: !!python/object:os.system ls", r"r\.yaml:5:8: robot: tag .* is not allowed"),
    ("robot: test robot", "robot: !include other.yaml", r"r\.yaml:5:8: robot: tag !include is not allowed \(plain "
                                                         r"YAML values only\)$"),
    ("format_version: 1", "format_version: 2", r"r\.yaml:2:17: format_version: expected format_version: 1"),
    ("strategy: 1b", "strategy: 4", r"unknown validation strategy '4'"),
])
def test_each_problem_is_located_and_explained(tmp_path, old, new, expected):
    assert old in GOOD
    problem = _first(tmp_path, GOOD.replace(old, new, 1))
    assert __import__("re").search(expected, problem), problem


def test_circular_extends(tmp_path):
    (tmp_path / "a.yaml").write_text(GOOD.replace("name: test", "extends: b.yaml\nname: a"))
    (tmp_path / "b.yaml").write_text(GOOD.replace("name: test", "extends: a.yaml\nname: b"))
    ruleset, problems = lint_ruleset(tmp_path / "a.yaml")
    assert ruleset is None
    assert any("extends: circular extends: a.yaml -> b.yaml -> a.yaml" in p for p in problems), problems


def test_alias_expansion_is_bounded(tmp_path):
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefg", "bcdefgh"))
    problem = _first(tmp_path, GOOD + bomb)
    assert "alias expansion is bounded" in problem


def test_several_problems_are_all_reported_and_load_raises(tmp_path):
    text = GOOD.replace("shape: cylinder", "shape: cone").replace("constants:", "constantz:")
    (tmp_path / "r.yaml").write_text(text)
    with pytest.raises(RulesetError) as caught:
        load_ruleset(tmp_path / "r.yaml")
    assert len(caught.value.problems) == 2 and "(and 1 more problems)" in str(caught.value)


def test_extends_overrides_body_and_merges_rules(tmp_path):
    (tmp_path / "base.yaml").write_text(GOOD)
    (tmp_path / "child.yaml").write_text(textwrap.dedent("""\
        format: wba-rules/ruleset
        format_version: 1
        extends: base.yaml
        name: child
        version: 1.0.0
        robot: a bigger hand
        body: {hand_span: 0.3}
        rules:
          grasp_cylinder: {confidence: 0.5}
        """))
    ruleset = load_ruleset(tmp_path / "child.yaml")
    assert ruleset.constants["lambda_1"].value == pytest.approx(0.6)  # recomputed from the child's body
    assert ruleset.body["body_mass"] == 50  # inherited
    assert ruleset.rules[0].prior == 0.5 and ruleset.rules[0].shape == "cylinder"
    assert ruleset.files == (str(tmp_path / "child.yaml"), str(tmp_path / "base.yaml"))


def test_the_digest_depends_on_content_not_on_the_path(tmp_path):
    (tmp_path / "a.yaml").write_text(GOOD)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.yaml").write_text(GOOD)
    (tmp_path / "c.yaml").write_text(GOOD.replace("confidence: 0.8", "confidence: 0.7"))
    a, b, c = (load_ruleset(tmp_path / n) for n in ("a.yaml", "sub/b.yaml", "c.yaml"))
    assert a.digest == b.digest != c.digest


CONDITION = "      - {measure: radius, max: lambda_1, margin: 0.01}"  # line 20 of GOOD
PATH = "rules.grasp_cylinder.conditions[0]"


# Each condition problem, where it is written: "^" marks the column reported (it is not part of the file).
@pytest.mark.parametrize("condition, path, message", [
    ("^[radius]", PATH, "expected a condition: {direction: ..., parallel_to: up, ...} or {measure: ..., min: ..., "
                        "max: ...}"),
    ("{direction: ^normal, parallel_to: up, tolerance_deg: 20}", PATH + ".direction",
     "a cylinder has no normal (it applies to plane)"),
    ("{direction: ^axes, parallel_to: up, tolerance_deg: 20}", PATH + ".direction",
     "unknown direction 'axes'; expected one of normal, axis (did you mean 'axis'?)"),
    ("{direction: axis, parallel_to: up, tolerance_deg: 20, ^margin: 5}", PATH + ".margin",
     "unknown key 'margin'; expected one of direction, parallel_to, perpendicular_to, tolerance_deg, margin_deg "
     "(did you mean 'margin_deg'?)"),
    ("^{direction: axis, tolerance_deg: 20}", PATH,
     "a direction condition needs exactly one of parallel_to: up or perpendicular_to: up"),
    ("^{direction: axis, parallel_to: up, perpendicular_to: up, tolerance_deg: 20}", PATH,
     "a direction condition needs exactly one of parallel_to: up or perpendicular_to: up"),
    ("{direction: axis, parallel_to: ^down, tolerance_deg: 20}", PATH + ".parallel_to",
     "unknown reference direction 'down'; expected one of up"),
    ("^{direction: axis, parallel_to: up}", PATH, "a direction condition needs tolerance_deg:"),
    ("{direction: axis, parallel_to: up, tolerance_deg: ^90}", PATH + ".tolerance_deg",
     "tolerance_deg must lie in (0, 90), got 90"),
    ("{direction: axis, parallel_to: up, tolerance_deg: ^0}", PATH + ".tolerance_deg",
     "tolerance_deg must lie in (0, 90), got 0"),
    ("{direction: axis, parallel_to: up, tolerance_deg: ^hand_span}", PATH + ".tolerance_deg",
     "expected an angle in degrees in 1, got m"),
    ("{direction: axis, parallel_to: up, tolerance_deg: 15, margin_deg: ^hand_span}", PATH + ".margin_deg",
     "expected an angle in degrees in 1, got m"),
    ("{direction: axis, parallel_to: up, tolerance_deg: 15, margin_deg: ^31}", PATH + ".margin_deg",
     "margin_deg must lie in (0, 30] for a tolerance of 15 deg, got 31"),
    ("{direction: axis, parallel_to: up, tolerance_deg: 80, margin_deg: ^21}", PATH + ".margin_deg",
     "margin_deg must lie in (0, 20] for a tolerance of 80 deg, got 21"),
    ("{direction: axis, parallel_to: up, tolerance_deg: 15, margin_deg: ^0}", PATH + ".margin_deg",
     "margin_deg must lie in (0, 30] for a tolerance of 15 deg, got 0"),
    # the default margin (10 degrees) is too wide for a tolerance of 2: reported on the condition
    ("^{direction: axis, parallel_to: up, tolerance_deg: 2}", PATH,
     "margin_deg must lie in (0, 4] for a tolerance of 2 deg, got 10"),
    ("^{measure: radius}", PATH, "a measure condition needs min:, max: or both"),
    ("{measure: ^radios, max: 0.1}", PATH + ".measure",
     "unknown measure 'radios'; expected one of area, radius, length, height, extent_major, extent_middle, "
     "extent_minor, coverage (did you mean 'radius'?)"),
    ("{measure: radius, max: ^[1]}", PATH + ".max", "expected a number or an expression"),
    ("{measure: radius, max: ^hand_span * hand_span}", PATH + ".max", "expected radius in m, got m^2"),
    ("{measure: radius, min: ^0.2, max: 0.1}", PATH + ".min", "empty range: min 0.2 > max 0.1 m"),
    ("{measure: radius, max: 0.1, margin: ^hand_span * hand_span}", PATH + ".margin",
     "expected a margin in m, got m^2"),
    ("{measure: radius, max: 0.1, margin: ^0}", PATH + ".margin", "margin must be positive, got 0"),
    ("{measure: radius, max: 0.1, margin: ^-0.01}", PATH + ".margin", "margin must be positive, got -0.01"),
    ("^{measure: radius, max: 0}", PATH, "a zero threshold needs an explicit margin:"),
    ("^{measure: radius, min: 0, max: 0}", PATH, "a zero threshold needs an explicit margin:"),
    ("{measure: radius, max: 0.1, ^mrgin: 0.01}", PATH + ".mrgin",
     "unknown key 'mrgin'; expected one of measure, min, max, margin (did you mean 'margin'?)"),
    ("^{measur: radius, max: 0.1}", PATH, "a condition starts with direction: or measure: (did you mean 'measure'?)"),
])
def test_each_condition_problem_is_reported_where_it_is_written(tmp_path, condition, path, message):
    column = CONDITION.index("{") + condition.index("^") + 1
    problems = _lint(tmp_path, GOOD.replace(CONDITION, "      - " + condition.replace("^", "")))[1]
    assert problems == [f"{tmp_path / 'r.yaml'}:20:{column}: {path}: {message}"]


def test_a_measure_must_apply_to_the_rules_shape(tmp_path):
    text = GOOD.replace("shape: cylinder", "shape: sphere").replace(CONDITION, "      - {measure: length, max: 0.1}")
    assert _lint(tmp_path, text)[1] == [f"{tmp_path / 'r.yaml'}:20:19: {PATH}.measure: a sphere has no length (it "
                                        "applies to cylinder)"]


def test_conditions_resolve_to_numbers_with_the_documented_defaults(tmp_path):
    conditions = "\n".join("      - " + c for c in (
        "{direction: axis, parallel_to: up, tolerance_deg: 20}",  # margin_deg defaults to 10
        "{direction: axis, perpendicular_to: up, tolerance_deg: 15, margin_deg: 30}",  # 2 min(T, 90 - T): allowed
        "{direction: axis, parallel_to: up, tolerance_deg: 89.5, margin_deg: 1}",
        "{direction: axis, parallel_to: up, tolerance_deg: 0.5, margin_deg: 0.5}",  # (0, 90): under a degree too
        "{measure: radius, max: lambda_1}",  # margin defaults to 0.2 times the larger bound
        "{measure: length, min: -0.5, max: 0.25}",  # ... in absolute value
        "{measure: area, min: 0.01, max: 0.01, margin: 0.002}",  # min = max is a range
        "{measure: coverage, min: 0.5, margin: 0.1}"))
    ruleset, problems = _lint(tmp_path, GOOD.replace(CONDITION, conditions))
    assert problems == []
    got = [(c.kind, c.subject, c.relation, c.tolerance_deg, c.margin_deg, c.lower, c.upper, c.margin)
           for c in ruleset.rules[0].conditions]
    assert got == [
        ("direction", "axis", "parallel_to", 20.0, 10.0, None, None, 0.0),
        ("direction", "axis", "perpendicular_to", 15.0, 30.0, None, None, 0.0),
        ("direction", "axis", "parallel_to", 89.5, 1.0, None, None, 0.0),
        ("direction", "axis", "parallel_to", 0.5, 0.5, None, None, 0.0),
        ("measure", "radius", "", 0.0, 0.0, None, pytest.approx(0.4), pytest.approx(0.2 * 0.4)),
        ("measure", "length", "", 0.0, 0.0, -0.5, 0.25, pytest.approx(0.2 * 0.5)),
        ("measure", "area", "", 0.0, 0.0, 0.01, 0.01, 0.002),
        ("measure", "coverage", "", 0.0, 0.0, 0.5, None, 0.1)]
    assert [c.label for c in ruleset.rules[0].conditions] == [
        "axis parallel to up", "axis perpendicular to up", "axis parallel to up", "axis parallel to up",
        "radius <= 0.4",
        "length >= -0.5 and <= 0.25", "area >= 0.01 and <= 0.01", "coverage >= 0.5"]


def _problems_marked(tmp_path, old, new, text=GOOD):
    """The problems of GOOD with ``old`` replaced by ``new``, and the line:col of ``@@`` in ``new`` (removed)."""
    assert old in text
    lines = text.replace(old, new, 1).splitlines()
    line = next(k for k, l in enumerate(lines, 1) if "@@" in l)
    column = lines[line - 1].index("@@") + 1
    problems = _lint(tmp_path, "\n".join(lines).replace("@@", "") + "\n")[1]
    return problems, f"{tmp_path / 'r.yaml'}:{line}:{column}"


RULE = "rules.grasp_cylinder"


# One cause, one problem, with its file:line:col (@@ marks it), key path and whole message.
@pytest.mark.parametrize("old, new, path, message", [
    # the ruleset's own keys
    ("format: wba-rules/ruleset", "format: @@wba-rules/rulesets", "format", "expected format: wba-rules/ruleset"),
    ("name: test", "name: @@[test]", "name", "name: expected a string"),
    ("version: 0.1.0", "version: @@true", "version", "version: expected a string"),
    ("robot: test robot", "robot: test robot\ndescription: @@{a: b}", "description", "description: expected a string"),
    ("robot: test robot", "robot: test robot\nextends: @@7", "extends",
     "extends: expected a file path (relative to this file)"),
    ("robot: test robot", "robot: test robot\nextends: @@missing.yaml", "extends",
     "extends: no such file 'missing.yaml'"),
    ("robot: test robot", "robot: test robot\nextends: @@r.yaml", "extends", "circular extends: r.yaml -> r.yaml"),
    ("robot: test robot", "robot: test robot\nfit_quality: {rms_limit: @@0}", "fit_quality.rms_limit",
     "rms_limit must be positive"),
    ("robot: test robot", "robot: test robot\nfit_quality: {rms_limit: @@hand_span * hand_span}",
     "fit_quality.rms_limit", "expected a length in m, got m^2"),
    ("robot: test robot", "robot: test robot\nfit_quality: {@@rms: 0.01}", "fit_quality.rms",
     "unknown key 'rms'; expected one of rms_limit"),
    ("robot: test robot", "robot: test robot\nfit_quality: @@0.01", "fit_quality",
     "expected a mapping of fit_quality keys"),
    # body
    ("body:\n  hand_span: 0.2\n  body_mass: 50", "body: @@[0.2, 50]", "body", "expected a mapping of body parameters"),
    ("  hand_span: 0.2", "  hand_span: @@{plausible: false}", "body.hand_span",
     "hand_span needs value: (a number in m)"),
    ("  hand_span: 0.2", "  hand_span: {value: 0.2, @@wide: true}", "body.hand_span.wide",
     "unknown key 'wide'; expected one of value, plausible"),
    ("  hand_span: 0.2", "  hand_span: @@1" + "0" * 400, "body.hand_span",
     "expected a finite number in m (widest opening of one hand (thumb to finger tips)), got 1" + "0" * 36 + "..."),
    # constants
    ("  lambda_1:\n", "  @@gravity: {value: 1, unit: m}\n  lambda_1:\n", "constants.gravity",
     "constant 'gravity' shadows a body parameter or built-in"),
    ("  lambda_1:\n", "  @@arm_reach: {value: 1, unit: m}\n  lambda_1:\n", "constants.arm_reach",
     "constant 'arm_reach' shadows a body parameter or built-in"),
    ("  lambda_1:\n", "  lambda_0: @@{value: 1}\n  lambda_1:\n", "constants.lambda_0",
     "a constant needs value: and unit:"),
    ("  lambda_1:\n", "  lambda_0: {value: 1, unit: @@furlong}\n  lambda_1:\n", "constants.lambda_0.unit",
     "unknown unit 'furlong' (known: 1, m, kg, s, N, rad)"),
    ("  lambda_1:\n", "  lambda_0: @@7\n  lambda_1:\n", "constants.lambda_0",
     "expected a mapping of constant keys (value, unit, reason, plausible)"),
    ("  lambda_1:\n", "  lambda_0: {value: 1, unit: m, @@reasons: x}\n  lambda_1:\n", "constants.lambda_0.reasons",
     "unknown key 'reasons'; expected one of value, unit, reason, plausible (did you mean 'reason'?)"),
    ("    value: 2 * hand_span", "    value: 2 * @@hand_spam", "constants.lambda_1.value",
     "unknown name 'hand_spam'; known: body parameters, constants and gravity (did you mean 'hand_span'?)"),
    ("    value: 2 * hand_span", "    value: @@10.0 ** 300 * 10.0 ** 300", "constants.lambda_1.value",
     "the value is not finite"),
    # a constant may use those above it, not those below
    ("  lambda_1:\n", "  lambda_0: {value: 2 * @@lambda_1, unit: m}\n  lambda_1:\n", "constants.lambda_0.value",
     "unknown name 'lambda_1'; known: body parameters, constants and gravity"),
    # rules
    ("  grasp_cylinder:\n", "  grasp_cylinder:\n    enabled: @@maybe\n", RULE + ".enabled",
     "enabled: expected true or false"),
    ("    shape: cylinder\n", "", RULE, None),  # located below: the rule's mapping
    ("  grasp_cylinder:\n", "  other: @@[1]\n  grasp_cylinder:\n", "rules.other", "expected a mapping of rule keys"),
    ("    confidence: 0.8", "    confidence: @@1.5", RULE + ".confidence", "confidence must lie in (0, 1], got 1.5"),
    ("    confidence: 0.8", "    confidence: @@0", RULE + ".confidence", "confidence must lie in (0, 1], got 0"),
    ("    confidence: 0.8", "    confidence: @@hand_span", RULE + ".confidence", "expected a confidence in 1, got m"),
    ("    conditions:\n      - {measure: radius, max: lambda_1, margin: 0.01}", "    conditions: @@[]",
     RULE + ".conditions", "conditions: expected a non-empty list"),
    ("    conditions:\n      - {measure: radius, max: lambda_1, margin: 0.01}",
     "    conditions: @@{measure: radius, max: 0.1}", RULE + ".conditions", "conditions: expected a non-empty list"),
    ("    validation: {strategy: 1b, force_threshold: body_mass * gravity}", "    validation: @@{strategy: 1b}",
     RULE + ".validation", "validation needs strategy: and force_threshold:"),
    ("    validation: {strategy: 1b, force_threshold: body_mass * gravity}", "    validation: @@1b",
     RULE + ".validation", "expected a mapping of validation keys (strategy, force_threshold)"),
    ("    validation: {strategy: 1b, force_threshold: body_mass * gravity}",
     "    validation: {strategy: 1b, force_threshold: 10, @@forse: 1}", RULE + ".validation.forse",
     "unknown key 'forse'; expected one of strategy, force_threshold"),
    ("    validation: {strategy: 1b, force_threshold: body_mass * gravity}",
     "    validation: {strategy: 1b, force_threshold: @@0}", RULE + ".validation.force_threshold",
     "force_threshold must be positive"),
    ("    validation: {strategy: 1b, force_threshold: body_mass * gravity}",
     "    validation: {strategy: @@1c, force_threshold: 10}", RULE + ".validation.strategy",
     "unknown validation strategy '1c'; expected one of 1a, 1b, 2a, 2b, 3"),
])
def test_each_problem_names_its_place_and_says_what_was_expected(tmp_path, old, new, path, message):
    if message is None:  # a missing key is reported on the rule's mapping, at its first key
        problems = _lint(tmp_path, GOOD.replace(old, new, 1))[1]
        assert problems == [f"{tmp_path / 'r.yaml'}:16:5: {RULE}: rule 'grasp_cylinder' needs shape:"]
        return
    problems, where = _problems_marked(tmp_path, old, new)
    assert problems == [f"{where}: {path}: {message}"]


@pytest.mark.parametrize("old, new, message", [
    ("format: wba-rules/ruleset\n", "", "1:1: expected format: wba-rules/ruleset"),
    ("format_version: 1\n", "", "1:1: expected format_version: 1 (this wba-rules reads version 1)"),
    ("name: test\n", "", "1:1: missing name: (a string)"),
    ("robot: test robot\n", "", "1:1: missing robot: (a string)"),
    ("rules:\n", "rulez:\n", "14:1: rulez: unknown key 'rulez'; expected one of format, format_version, name, version, "
                             "robot, description, extends, body, constants, fit_quality, affordances, rules (did you "
                             "mean 'rules'?)"),
])
def test_a_missing_top_level_key_is_reported_at_the_start_of_the_file(tmp_path, old, new, message):
    problems = _lint(tmp_path, GOOD.replace(old, new, 1))[1]
    assert problems[0] == f"{tmp_path / 'r.yaml'}:{message}"


def test_a_ruleset_without_rules_says_so(tmp_path):
    text = GOOD[:GOOD.index("rules:")]
    assert _lint(tmp_path, text)[1] == [f"{tmp_path / 'r.yaml'}:1:1: rules: expected rules: a mapping of named rules"]
    assert _lint(tmp_path, text + "rules: {}\n")[1] == [
        f"{tmp_path / 'r.yaml'}:14:8: rules: expected rules: a mapping of named rules"]


def test_constants_that_are_not_a_mapping_are_reported_and_their_names_stay_unknown(tmp_path):
    text = GOOD.replace("constants:\n  lambda_1:\n    value: 2 * hand_span\n    unit: m\n    reason: two hands",
                        "constants: [2]")
    assert _lint(tmp_path, text)[1] == [
        f"{tmp_path / 'r.yaml'}:9:12: constants: expected a mapping of constants (name: {{value, unit, reason}})",
        f"{tmp_path / 'r.yaml'}:16:32: {RULE}.conditions[0].max: unknown name 'lambda_1'; known: body parameters, "
        "constants and gravity"]


def test_a_file_that_is_not_a_mapping_is_refused(tmp_path):
    assert _lint(tmp_path, "- a\n- b\n")[1] == [
        f"{tmp_path / 'r.yaml'}:1:1: a ruleset must be a mapping (name:, rules:, ...)"]


def test_optional_keys_resolve_to_their_values_or_defaults(tmp_path):
    ruleset, problems = _lint(tmp_path, GOOD)
    assert problems == [] and ruleset.rms_limit_m == 0.02 and ruleset.description == ""
    ruleset, problems = _lint(tmp_path, GOOD.replace("robot: test robot", "robot: test robot\nfit_quality: {}"))
    assert problems == [] and ruleset.rms_limit_m == 0.02
    assert ruleset.rules[0].description == "" and ruleset.version == "0.1.0"
    text = GOOD.replace("robot: test robot", "robot: test robot\ndescription: a test\nfit_quality: {rms_limit: 0.01}")
    text = text.replace("version: 0.1.0", "version: 2").replace(
        "    confidence: 0.8", "    confidence: 1\n    enabled: true\n    description: small ones")
    ruleset, problems = _lint(tmp_path, text)
    assert problems == []
    assert (ruleset.rms_limit_m, ruleset.description, ruleset.version) == (0.01, "a test", "2")
    assert (ruleset.rules[0].prior, ruleset.rules[0].description) == (1.0, "small ones")


def test_the_resolved_ruleset_as_json_is_what_the_file_says(tmp_path):
    # what `wba rules show --format json` prints: every value evaluated, units as text, defaults filled in
    text = GOOD.replace(CONDITION, "      - {direction: axis, parallel_to: up, tolerance_deg: 20, margin_deg: 5}\n"
                                   "      - {measure: radius, max: lambda_1, margin: 0.01}\n"
                                   "      - {measure: length, min: 0.1}").replace(
        "rules:", "affordances:\n  Heavy: {parent: Lift}\nrules:")
    ruleset, problems = _lint(tmp_path, text)
    assert problems == []
    assert ruleset.to_json() == {
        "name": "test", "version": "0.1.0", "robot": "test robot", "description": "",
        "files": [str(tmp_path / "r.yaml")], "body": {"hand_span": 0.2, "body_mass": 50.0},
        "constants": {"lambda_1": {"expression": "2 * hand_span", "value": 0.4, "unit": "m", "reason": "two hands"}},
        "fit_quality": {"rms_limit": 0.02}, "affordances": {"Heavy": "Lift"},
        "rules": {"grasp_cylinder": {
            "affordance": "Grasp", "shape": "cylinder", "confidence": 0.8,
            "validation": {"strategy": "1b", "force_threshold_N": pytest.approx(50 * 9.80665)},
            "conditions": [{"direction": "axis", "parallel_to": "up", "tolerance_deg": 20.0, "margin_deg": 5.0},
                           {"measure": "radius", "max": 0.4, "margin": 0.01},
                           {"measure": "length", "min": 0.1, "margin": pytest.approx(0.02)}]}}}


# YAML that is refused (docs/formats/rulesets.md), each with where it is and why.
@pytest.mark.parametrize("text, expected", [
    ("a: 1\nb: 2\na: 3\n", "3:1: a: duplicate key 'a'"),
    ("base: &b {x: 1}\nother:\n  <<: *b\n", "3:3: other.<<: merge keys (<<) are not supported; use extends:"),
    ("? [a, b]\n: 1\n", "1:3: a key must be a plain name"),
    ("a:\n  ? [b]\n  : 1\n", "2:5: a: a key must be a plain name"),
    ("s: !!set {a, b}\n", "1:4: s: tag !!set is not allowed (plain YAML values only)"),
    ("s: [1, !thing [1]]\n", "1:8: s[1]: tag !thing is not allowed (plain YAML values only)"),
    ("s: {t: !!binary aGVsbG8=}\n", "1:8: s.t: tag !!binary is not allowed (plain YAML values only)"),
    ("version: 2024-01-01\n", "1:10: version: tag !!timestamp is not allowed (plain YAML values only)"),
    ("n: 1" + "0" * 5000 + "\n", "1:4: n: not a usable value: Exceeds the limit (4300 digits) for integer string "
                                 "conversion: value has 5001 digits; use sys.set_int_max_str_digits() to increase the "
                                 "limit"),
    ("a: [1, 2\nb: 3\n", "2:2: YAML syntax error: expected ',' or ']', but got ':'"),
    ("a: b: c\n", "1:5: YAML syntax error: mapping values are not allowed here"),
    ("a: \x00\n", "1:1: YAML error: unacceptable character #x0000: special characters are not allowed"),
    ("", "1:1: the file is empty"),
    ("# only a comment\n", "1:1: the file is empty"),
    ("[" * 600 + "]" * 600 + "\n", "1:1: nested too deeply"),
])
def test_refused_yaml_is_one_problem_with_its_place(tmp_path, text, expected):
    assert _lint(tmp_path, text)[1] == [f"{tmp_path / 'r.yaml'}:{expected}"]


def test_a_file_that_cannot_be_read_is_one_problem(tmp_path):
    (tmp_path / "latin1.yaml").write_bytes(b"name: caf\xe9\n")
    (problem,) = lint_ruleset(tmp_path / "latin1.yaml")[1]
    assert problem.startswith(f"{tmp_path / 'latin1.yaml'}:1:1: cannot read: 'utf-8' codec can't decode byte 0xe9 "
                              "in position 9"), problem
    assert lint_ruleset(tmp_path / "missing.yaml")[1] == [f"{tmp_path / 'missing.yaml'}:1:1: no such file"]
    assert lint_ruleset(tmp_path)[1] == [f"{tmp_path}:1:1: cannot read: [Errno 21] Is a directory: '{tmp_path}'"]


def test_the_number_of_values_is_bounded_at_20000(tmp_path):
    # a mapping, its list and the list's items: 2 + n values
    values = lambda n: "a: [" + ", ".join(["1"] * n) + "]\n"  # noqa: E731
    assert "unknown key 'a'" in _lint(tmp_path, values(19998))[1][0]  # 20000 values: read
    assert _lint(tmp_path, values(19999))[1] == [
        f"{tmp_path / 'r.yaml'}:1:{5 + 3 * 19998}: a[19998]: more than 20000 values (alias expansion is bounded)"]


def test_every_value_keeps_its_place_and_key_path():
    from wba_rules.rules.source import load_located

    tree = load_located("x.yaml", "a:\n  b: [1, {c: 2}]\n")
    c = tree.value["a"].value["b"].value[1].value["c"]
    assert (str(c.where), c.where.path, str(c.key_where), c.key_where.path) == ("x.yaml:2:14", "a.b[1].c",
                                                                                "x.yaml:2:11", "a.b[1].c")
    assert (str(tree.value["a"].key_where), tree.value["a"].where.path) == ("x.yaml:1:1", "a")
    assert tree.plain() == {"a": {"b": [1, {"c": 2}]}}


def test_a_disabled_rule_is_left_out_and_the_rules_after_it_are_kept(tmp_path):
    disabled = "  off_rule:\n    enabled: false\n    affordance: Gasp\n"  # not checked: it is dropped
    ruleset, problems = _lint(tmp_path, GOOD.replace("  grasp_cylinder:\n", disabled + "  grasp_cylinder:\n"))
    assert problems == [] and [r.name for r in ruleset.rules] == ["grasp_cylinder"]


def test_every_rule_is_checked_after_one_that_is_not_a_mapping(tmp_path):
    problems = _lint(tmp_path, GOOD.replace("  grasp_cylinder:\n", "  other: [1]\n  grasp_cylinder:\n").replace(
        "shape: cylinder", "shape: cone"))[1]
    assert [p.split(": ", 2)[1] for p in problems] == ["rules.other", f"{RULE}.shape"], problems


SECOND = ("  second:\n    affordance: Grasp\n    shape: cone\n    confidence: 0.5\n"
          "    conditions: [{measure: radius, max: 0.1}]\n    validation: {strategy: 1b, force_threshold: 10}\n")


# A problem in one rule does not stop the check of the next: each is reported.
@pytest.mark.parametrize("old, new, path", [
    ("    shape: cylinder\n", "", RULE),
    ("    conditions:\n      - {measure: radius, max: lambda_1, margin: 0.01}", "    conditions: []", RULE + ".conditions"),
    ("affordance: Grasp", "affordance: Gasp", RULE + ".affordance"),
    ("confidence: 0.8", "confidence: 2", RULE + ".confidence"),
    ("{measure: radius, max: lambda_1, margin: 0.01}", "{measure: radius, max: 0}", RULE + ".conditions[0]"),
])
def test_a_problem_in_one_rule_does_not_hide_those_of_the_next(tmp_path, old, new, path):
    problems = _lint(tmp_path, GOOD.replace(old, new, 1) + SECOND)[1]
    assert [p.split(": ", 2)[1] for p in problems] == [path, "rules.second.shape"], problems


def test_a_misspelled_body_parameter_does_not_hide_the_next_problem(tmp_path):
    # hand_span (what hand_spam meant) and body_mass are refused, so what uses them is not reported again
    text = GOOD.replace("  hand_span: 0.2", "  hand_spam: 0.2").replace("body_mass: 50", "body_mass: -1")
    problems = _lint(tmp_path, text)[1]
    assert [p.split(": ", 2)[1] for p in problems] == ["body.hand_spam", "body.body_mass"], problems


def test_nesting_through_aliases_is_refused_too(tmp_path):
    # 120 lists written nested (which the YAML parser takes), then 100 aliases each wrapping the one before:
    # converting it goes deeper than the parser did. The stack is made short for the test so that the depth is
    # reached with few values.
    text = "a: &a0 " + "[" * 120 + "1" + "]" * 120 + "\n" + "".join(f"b{k}: &a{k} [*a{k - 1}]\n" for k in range(1, 101))
    frame, depth = sys._getframe(), 0
    while frame:
        frame, depth = frame.f_back, depth + 1
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(depth + 400)
    try:
        problems = _lint(tmp_path, text)[1]
    finally:
        sys.setrecursionlimit(limit)
    assert problems == [f"{tmp_path / 'r.yaml'}:1:1: nested too deeply"]
