"""Bad rulesets: each problem as file:line:col: key.path: message, with a did-you-mean."""

from __future__ import annotations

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
