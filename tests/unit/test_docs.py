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
