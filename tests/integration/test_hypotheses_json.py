"""The hypotheses JSON: what both engines write follows the published schema and reads back."""

from __future__ import annotations

import json

import jsonschema
import pytest

from tests.conftest import REPO
from tests.helpers import random_document
from wba_rules.cli.main import main
from wba_rules.errors import FormatError
from wba_rules.perception.records import write_primitives
from wba_rules.rules import read_hypotheses
from wba_rules.rules.hypotheses import SCHEMA_FILE
from wba_rules.rules.hypotheses_schema import hypotheses_schema

ARMAR = str(REPO / "rulesets" / "armar3.yaml")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The hypotheses JSON of the NumPy engine (from a primitives JSON) and of the SPARQL engine (in a KB)."""
    folder = tmp_path_factory.mktemp("hypotheses")
    primitives = folder / "p.json"
    write_primitives(random_document(5, 30), primitives)
    kb = folder / "kb.sqlite"
    assert main(["kb", "assert", str(primitives), "--kb", str(kb)]) == 0
    assert main(["derive", str(primitives), "--ruleset", ARMAR, "-o", str(folder / "numpy.json")]) == 0
    assert main(["derive", "--kb", str(kb), "--ruleset", ARMAR, "--engine", "sparql",
                 "-o", str(folder / "sparql.json")]) == 0
    return folder


def test_the_shipped_schema_is_published_versioned_and_generated():
    shipped = json.loads(SCHEMA_FILE.read_text())
    assert shipped == hypotheses_schema()  # regenerate with: wba rules schema hypotheses -o <SCHEMA_FILE>
    jsonschema.Draft202012Validator.check_schema(shipped)
    assert shipped["$id"] == "https://w3id.org/wba-rules/schema/hypotheses/1"


@pytest.mark.parametrize("name", ["numpy.json", "sparql.json"])
def test_both_engines_write_what_the_schema_describes_and_the_reader_returns_it(written, name):
    data = json.loads((written / name).read_text())
    assert data["hypotheses"]
    jsonschema.validate(data, json.loads(SCHEMA_FILE.read_text()))  # jsonschema itself, not the reader
    assert read_hypotheses(written / name) == data


@pytest.mark.parametrize("change, expected", [
    (lambda d: d["hypotheses"][0].update(confidence=1.5), "hypotheses[0].confidence: must be <= 1, got 1.5"),
    (lambda d: d["hypotheses"][0].update(rule='bad rule "> <x'), "hypotheses[0].rule: must match"),
    (lambda d: d["hypotheses"][0].pop("primitive"), "hypotheses[0]: missing key 'primitive'"),
    (lambda d: d["ruleset"].update(digest=7), "ruleset.digest: expected a string, got 7"),
    (lambda d: d.update(format_version=2), "format_version 2 is not supported"),
    (lambda d: d.update(format="wba-rules/primitives"), "not a hypotheses file"),
])
def test_a_bad_hypotheses_file_is_one_line_with_the_json_path(written, tmp_path, change, expected):
    data = json.loads((written / "numpy.json").read_text())
    change(data)
    path = tmp_path / "h.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FormatError) as caught:
        read_hypotheses(path)
    assert str(caught.value).startswith(f"{path}: {expected}"), str(caught.value)
