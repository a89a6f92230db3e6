"""Rulesets: one problem per cause, plausible ranges as warnings with an override, IRI-safe names."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import warnings

import jsonschema
import pytest
import yaml

from tests.conftest import REPO
from wba_rules.errors import PlausibilityWarning
from wba_rules.rules import lint_ruleset, load_ruleset
from wba_rules.rules.schema import ruleset_schema

BASE = REPO / "rulesets" / "base.yaml"
HEAD = "format: wba-rules/ruleset\nformat_version: 1\nextends: {base}\nname: child\nversion: 1.0.0\nrobot: r\n"


def _child(tmp_path, body: str, name: str = "child.yaml"):
    """A ruleset extending the shipped base.yaml; ``body`` starts on line 7."""
    path = tmp_path / name
    path.write_text(HEAD.format(base=BASE) + body)
    return path


def _problems(path):
    ruleset, problems = lint_ruleset(path)
    assert ruleset is None
    return problems


# base.yaml uses hand_span in lambda_2, lambda_3 and lambda_5, and through them in six rules:
# before, each of those was reported as well ("unknown name 'hand_span'" in base.yaml).
@pytest.mark.parametrize("value, expected", [
    ("!!python/object/apply:os.system [ls]", r"child\.yaml:8:14: body\.hand_span: tag "
                                             r"!!python/object/apply:os\.system is not allowed"),
    (".nan", r"child\.yaml:8:14: body\.hand_span: expected a finite number in m .*, got nan"),
    (".inf", r"child\.yaml:8:14: body\.hand_span: expected a finite number in m .*, got inf"),
    ("[0.1, 0.2]", r"child\.yaml:8:14: body\.hand_span: expected a number in m .*, got \[0\.1, 0\.2\]"),
    ("0", r"child\.yaml:8:14: body\.hand_span: hand_span must be positive"),
    ("{value: wide}", r"child\.yaml:8:\d+: body\.hand_span\.value: expected a number in m"),
    # a value is shown as written up to 40 characters, and cut to 37 and "..." beyond
    ("a" * 38, r"child\.yaml:8:14: body\.hand_span: expected a number in m .*, got 'a{38}'$"),
    ("a" * 39, r"child\.yaml:8:14: body\.hand_span: expected a number in m .*, got 'a{36}\.\.\.$"),
    ("{value: 0.2, plausible: " + "b" * 38 + "}", r"child\.yaml:8:38: body\.hand_span\.plausible: plausible: "
                                                  r"expected true or false, got 'b{38}'$"),
])
def test_a_bad_body_value_is_one_problem_naming_it(tmp_path, value, expected):
    problems = _problems(_child(tmp_path, f"body:\n  hand_span: {value}\n"))
    assert len(problems) == 1, problems
    assert re.search(expected, problems[0]), problems[0]


def test_a_bad_constant_is_not_reported_again_by_the_rules_that_use_it(tmp_path):
    # lambda_3 bounds grasp_cylinder, grasp_sphere and hold_cylinder in base.yaml.
    path = _child(tmp_path, "constants:\n  lambda_3: {value: 0.25 * hand_span, unit: kg}\n")
    problems = _problems(path)
    assert len(problems) == 1 and "constants.lambda_3.value: expected lambda_3 in kg, got m" in problems[0], problems


def test_a_misspelled_body_parameter_is_reported_once(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text("format: wba-rules/ruleset\nformat_version: 1\nname: r\nversion: '1'\nrobot: r\n"
                    "body: {hand_spam: 0.2}\nconstants:\n  lambda_1: {value: 2 * hand_span, unit: m}\n"
                    "rules:\n  grasp:\n    affordance: Grasp\n    shape: sphere\n    confidence: 0.5\n"
                    "    conditions: [{measure: radius, max: lambda_1}]\n"
                    "    validation: {strategy: 1b, force_threshold: 10}\n")
    problems = _problems(path)
    assert len(problems) == 1 and "did you mean 'hand_span'?" in problems[0], problems


def test_an_implausible_body_value_warns_once_and_the_ruleset_loads(tmp_path):
    path = _child(tmp_path, "body:\n  foot_width: 0.54\n")  # a wheeled base, not a unit slip
    with pytest.warns(PlausibilityWarning) as caught:
        ruleset = load_ruleset(path)
    assert ruleset.body["foot_width"] == 0.54
    # lambda_1 = foot_length * foot_width comes from the warned value: no second warning for it.
    assert ruleset.constants["lambda_1"].value == pytest.approx(0.26 * 0.54)
    assert len(caught) == 1
    assert re.fullmatch(rf"{re.escape(str(path))}:8:15: body\.foot_width: 0\.54 m is implausible for foot_width "
                        r".*plausible: false\}", str(caught[0].message)), str(caught[0].message)


def test_plausible_false_silences_the_warning_and_changes_nothing_else(tmp_path):
    plain = _child(tmp_path, "body:\n  foot_width: 0.54\n", "plain.yaml")
    declared = _child(tmp_path, "body:\n  foot_width: {value: 0.54, plausible: false}\n", "declared.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quiet = load_ruleset(declared)
    with pytest.warns(PlausibilityWarning):
        loud = load_ruleset(plain)
    assert quiet.body == loud.body and quiet.digest == loud.digest


def test_an_implausible_constant_warns_and_plausible_false_silences_it(tmp_path):
    path = _child(tmp_path, "constants:\n  lambda_7: {value: 40 * arm_reach, unit: m}\n")
    with pytest.warns(PlausibilityWarning, match=r"child\.yaml:8:21: constants\.lambda_7\.value: lambda_7 = 28 m "
                                                 r"is implausible for a length"):
        assert load_ruleset(path).constants["lambda_7"].value == pytest.approx(28.0)
    path = _child(tmp_path, "constants:\n  lambda_7: {value: 40 * arm_reach, unit: m, plausible: false}\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_ruleset(path)


def test_lint_prints_a_warning_as_one_line_and_passes(tmp_path):
    path = _child(tmp_path, "body:\n  foot_width: 0.54\n")
    result = subprocess.run([sys.executable, "-m", "wba_rules.cli.main", "rules", "lint", str(path)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"wba: warning: {path}:8:15: body.foot_width: 0.54 m"), lines


RULE = ("  {name}:\n    affordance: {affordance}\n    shape: plane\n    confidence: 0.5\n"
        "    conditions: [{{measure: area, max: 1}}]\n    validation: {{strategy: 1b, force_threshold: 10}}\n")


@pytest.mark.parametrize("section, expected", [
    ("rules:\n" + RULE.format(name='bad rule "> <x', affordance="Grasp"),
     r"child\.yaml:8:3: rules\.bad rule \"> <x: rule name 'bad rule \"> <x' must be letters, digits and _"),
    ("rules:\n" + RULE.format(name="9lives", affordance="Grasp"), r"child\.yaml:8:3: .*rule name '9lives'"),
    # A bad type name is one problem: the rule using it is not reported again.
    ("affordances:\n  Bad-Type: {parent: Grasp}\nrules:\n" + RULE.format(name="r1", affordance="Bad-Type"),
     r"child\.yaml:8:3: affordances\.Bad-Type: affordance type 'Bad-Type' must be a CamelCase name"),
    ("affordances:\n  Grüß: {parent: Grasp}\n", r"child\.yaml:8:3: .*affordance type 'Grüß'"),
])
def test_names_that_go_into_iris_are_checked_where_written(tmp_path, section, expected):
    problems = _problems(_child(tmp_path, section))
    assert len(problems) == 1, problems
    assert re.search(expected, problems[0]), problems[0]


@pytest.mark.parametrize("key, value", [("name", "my robot"), ("version", "1.0 <beta>")])
def test_the_ruleset_name_and_version_are_iri_safe(tmp_path, key, value):
    path = tmp_path / "r.yaml"
    text = BASE.read_text().replace("name: base", "name: base" if key != "name" else f"name: {value}")
    path.write_text(re.sub(r"^version: .*$", f"version: {value}", text, flags=re.M) if key == "version" else text)
    problems = _problems(path)
    assert len(problems) == 1 and f"{key}: {value!r} must be letters, digits and _ . - only" in problems[0], problems


def test_the_schema_takes_the_override_and_refuses_unsafe_names():
    schema = ruleset_schema()
    document = yaml.safe_load(BASE.read_text())
    document["body"]["foot_width"] = {"value": 0.54, "plausible": False}
    jsonschema.validate(document, schema)
    document["body"]["foot_width"] = 0.54  # what lint warns about, the schema flags for editors
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(document, schema)
    document["body"]["foot_width"] = 0.1
    document["rules"]['bad rule "> <x'] = document["rules"]["lift_plane"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(document, schema)
    assert json.loads(json.dumps(schema)) == schema


# New affordance types: each problem once, where it is written, and what uses a refused type is not reported again.
@pytest.mark.parametrize("section, expected", [
    ("affordances:\n  Bad-Type: {parent: Grasp}\n  Child: {parent: Bad-Type}\nrules:\n"
     + RULE.format(name="r1", affordance="Child"),
     "8:3: affordances.Bad-Type: affordance type 'Bad-Type' must be a CamelCase name"),
    ("affordances:\n  Grasp: {parent: Lift}\n", "8:3: affordances.Grasp: Grasp is already an affordance type"),
    ("affordances:\n  Heavy: {parent: Lift, colour: red}\nrules:\n" + RULE.format(name="r1", affordance="Heavy"),
     "8:25: affordances.Heavy.colour: unknown key 'colour'; expected one of parent, description"),
    ("affordances:\n  Heavy: {description: no parent}\n",
     "8:10: affordances.Heavy: unknown parent affordance ''; expected one of Support, Lean, Grasp, Hold, Push, Lift"),
    ("affordances:\n  Heavy: {parent: Lfit}\n", "8:19: affordances.Heavy.parent: unknown parent affordance 'Lfit'; "
                                               "expected one of Support, Lean, Grasp, Hold, Push, Lift (did you "
                                               "mean 'Lift'?)"),
    # a parent must be declared before its children
    ("affordances:\n  Heavier: {parent: Heavy}\n  Heavy: {parent: Lift}\n",
     "8:21: affordances.Heavier.parent: unknown parent affordance 'Heavy'; expected one of Support, Lean, Grasp, "
     "Hold, Push, Lift"),
    # a mapping where the parent's name belongs is shown as written
    ("affordances:\n  Heavy: {parent: {kind: Lift}}\nrules:\n" + RULE.format(name="r1", affordance="Heavy"),
     "8:19: affordances.Heavy.parent: unknown parent affordance {'kind': 'Lift'}; expected one of Support, Lean, "
     "Grasp, Hold, Push, Lift"),
    ("affordances:\n  Heavy: 7\n", "8:10: affordances.Heavy: expected a mapping of affordance keys (parent, "
                                   "description)"),
    ("affordances: [Heavy]\n", "7:14: affordances: expected a mapping of new affordance types"),
    ("affordances: 7\n", "7:14: affordances: expected a mapping of new affordance types"),
    ("rules:\n" + RULE.format(name="r1", affordance="[Grasp]"),
     "9:17: rules.r1.affordance: unknown affordance ['Grasp']; expected one of Support, Lean, Grasp, Hold, Push, Lift "
     "(did you mean 'Grasp'?)"),
])
def test_each_affordance_type_problem_is_one_problem_where_it_is_written(tmp_path, section, expected):
    path = _child(tmp_path, section)
    problems = _problems(path)
    assert len(problems) == 1, problems
    assert problems[0].startswith(f"{path}:{expected}"), problems[0]


def test_declared_affordance_types_extend_and_merge_with_the_base(tmp_path):
    base = tmp_path / "types.yaml"
    base.write_text(HEAD.format(base=BASE).replace("name: child", "name: types")
                    + "affordances:\n  Heavy: {parent: Lift, description: needs both arms}\n")
    child = tmp_path / "child.yaml"
    child.write_text(HEAD.format(base=base) + "affordances:\n  Heavier: {parent: Heavy}\nrules:\n"
                     + RULE.format(name="lift_heavier", affordance="Heavier"))
    ruleset = load_ruleset(child)
    assert ruleset.affordances == {"Heavy": "Lift", "Heavier": "Heavy"}
    assert ruleset.rule("lift_heavier").affordance == "Heavier"
    assert ruleset.files == (str(child), str(base), str(BASE))


def test_a_constant_computed_from_an_implausible_one_is_not_warned_again(tmp_path):
    # 40 arm reaches is implausible for a length; twice that and four times that are too, but their cause is
    # already reported
    path = _child(tmp_path, "constants:\n  lambda_7: {value: 40 * arm_reach, unit: m}\n"
                            "  lambda_8: {value: 2 * lambda_7, unit: m}\n  lambda_9: {value: 2 * lambda_8, unit: m}\n")
    with pytest.warns(PlausibilityWarning) as caught:
        ruleset = load_ruleset(path)
    assert ruleset.constants["lambda_9"].value == pytest.approx(112.0)
    assert [str(w.message).split(": ")[1] for w in caught] == ["constants.lambda_7.value"]


def test_a_bad_rule_name_overridden_by_a_child_is_reported_where_the_child_names_it(tmp_path):
    base = tmp_path / "named.yaml"
    base.write_text(HEAD.format(base=BASE).replace("name: child", "name: named") + "rules:\n"
                    + RULE.format(name="9lives", affordance="Grasp"))
    child = tmp_path / "child.yaml"
    child.write_text(HEAD.format(base=base) + "rules:\n  9lives: {confidence: 0.4}\n")
    problems = _problems(child)
    assert len(problems) == 1 and problems[0].startswith(f"{child}:8:3: rules.9lives: rule name '9lives'"), problems


def test_the_key_makes_any_name_and_version_iri_safe_and_the_digest_hashes_the_content():
    import dataclasses
    import hashlib

    ruleset = load_ruleset(BASE)
    assert ruleset.key == "base/1.1.0"
    assert dataclasses.replace(ruleset, name="my robot", version="1.0 <beta>").key == "my_robot/1.0__beta_"
    content = {k: v for k, v in ruleset.to_json().items() if k != "files"}
    assert ruleset.digest == hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]
    assert dataclasses.replace(ruleset, files=("elsewhere.yaml",)).digest == ruleset.digest
    assert dataclasses.replace(ruleset, rms_limit_m=0.03).digest != ruleset.digest


# A problem in one affordance type does not stop the check of the next one.
@pytest.mark.parametrize("first, path", [
    ("Bad-Type: {parent: Grasp}", "affordances.Bad-Type"),
    ("Grasp: {parent: Lift}", "affordances.Grasp"),
    ("Heavy: 7", "affordances.Heavy"),
    ("Heavy: {parent: Lfit}", "affordances.Heavy.parent"),
    ("Bad-Type: {parent: Grasp}\n  Child: {parent: Bad-Type}", "affordances.Bad-Type"),  # Child: not again
])
def test_a_problem_in_one_affordance_type_does_not_hide_the_next(tmp_path, first, path):
    problems = _problems(_child(tmp_path, f"affordances:\n  {first}\n  Second: {{parent: Lfit}}\n"))
    assert [p.split(": ", 2)[1] for p in problems] == [path, "affordances.Second.parent"], problems


def test_a_ruleset_is_read_as_utf8_whatever_the_locale(tmp_path):
    path = _child(tmp_path, "description: Grüße aus München, 20 °C\n")
    env = {**os.environ, "LC_ALL": "C", "PYTHONUTF8": "0"}  # an ASCII locale
    result = subprocess.run([sys.executable, "-m", "wba_rules.cli.main", "rules", "show", str(path), "--format",
                             "json"], capture_output=True, env=env)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["description"] == "Grüße aus München, 20 °C"


def test_rules_left_empty_by_a_ruleset_and_its_base_are_reported_where_the_child_writes_them(tmp_path):
    """The merged rules mapping is located at the extending file's ``rules:``, the last one written."""
    (tmp_path / "empty-base.yaml").write_text("format: wba-rules/ruleset\nformat_version: 1\nname: base\n"
                                              "version: 1.0.0\nrobot: r\nrules: {}\n")
    path = tmp_path / "child.yaml"
    path.write_text(HEAD.format(base="empty-base.yaml") + "rules: {}\n")
    assert _problems(path) == [f"{path}:7:8: rules: expected rules: a mapping of named rules"]


def test_every_problem_of_an_empty_document_names_its_file(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("{}\n")
    problems = _problems(path)
    assert len(problems) == 6 and all(p.startswith(f"{path}:1:1: ") for p in problems), problems
    assert problems[-1] == f"{path}:1:1: rules: expected rules: a mapping of named rules"

