"""The README documents every extraction parameter with its current default."""

from __future__ import annotations

from tests.conftest import REPO
from wba_rules.params import describe_params
from wba_rules.perception import ExtractionParams


def test_every_parameter_is_in_the_readme_with_its_default():
    readme = (REPO / "README.md").read_text()
    for spec in describe_params(ExtractionParams):
        row = f"| `--{spec['name'].replace('_', '-')}` | {spec['default']} |"
        assert row in readme, row


def test_readme_opens_with_the_two_commands():
    head = (REPO / "README.md").read_text()[:1500]
    assert "make demo" in head and "make test" in head


def test_every_body_parameter_measure_and_base_constant_is_in_the_readme():
    from wba_rules.rules import load_ruleset
    from wba_rules.rules.ruleset import BODY_PARAMETERS, MEASURES

    readme = (REPO / "README.md").read_text()
    for name, (unit, (low, high), meaning) in BODY_PARAMETERS.items():
        assert f"| `{name}` | {unit} | {low:g} to {high:g} | {meaning} |" in readme, name
    for name, (unit, shapes, meaning) in MEASURES.items():
        assert f"| `{name}` | {unit} | {', '.join(shapes)} | {meaning} |" in readme, name
    rulesets = [load_ruleset(REPO / "rulesets" / f"{n}.yaml") for n in ("base", "armar3", "small-humanoid")]
    for name, c in rulesets[0].constants.items():
        values = " | ".join(f"{r.constants[name].value:.4g}" for r in rulesets)
        assert f"| `{name}` | `{c.expression}` | {c.unit} | {values} | {c.reason} |" in readme, name
