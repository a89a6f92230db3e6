"""The hypotheses JSON: what both engines write follows the published schema and reads back."""

from __future__ import annotations

import json
import re

import jsonschema
import numpy as np
import pytest

from tests.conftest import REPO
from tests.helpers import random_document
from tests.integration.test_rules_engine import _table
from wba_rules.cli.main import main
from wba_rules.errors import FormatError
from wba_rules.perception.records import read_primitives, write_primitives
from wba_rules.rules import derive, hypotheses_document, load_ruleset, read_hypotheses, ruleset_iri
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
    assert shipped["$id"] == "https://w3id.org/wba-rules/schema/hypotheses/2"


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
    (lambda d: d.update(format_version=3), "format_version 3 is not supported (this is wba-rules reading version 2; "
                                           "upgrade wba-rules for newer files)"),
    (lambda d: d.update(format_version=0), "format_version 0 is not supported"),
    (lambda d: d.update(format_version=True), "format_version True is not supported"),
    (lambda d: d.update(format_version="1"), "format_version '1' is not supported"),
    (lambda d: d.pop("format_version"), "format_version None is not supported"),
    (lambda d: d.update(format="wba-rules/primitives"), 'not a hypotheses file (expected "format": '
                                                        '"wba-rules/hypotheses")'),
])
def test_a_bad_hypotheses_file_is_one_line_with_the_json_path(written, tmp_path, change, expected):
    data = json.loads((written / "numpy.json").read_text())
    change(data)
    path = tmp_path / "h.json"
    path.write_text(json.dumps(data))
    with pytest.raises(FormatError) as caught:
        read_hypotheses(path)
    assert str(caught.value).startswith(f"{path}: {expected}"), str(caught.value)


def test_each_hypothesis_iri_is_the_documented_one_and_both_engines_agree(written):
    # wbad:ruleset/NAME/VERSION/hypothesis/RULE/<the primitive's IRI after wbad:> (docs/guide/rulesets.md)
    data = "https://w3id.org/wba-rules/data/"
    numpy, sparql = (json.loads((written / name).read_text()) for name in ("numpy.json", "sparql.json"))
    assert numpy["ruleset"]["iri"] == f"{data}ruleset/armar3/1.1.0"
    for record in numpy["hypotheses"]:
        assert record["primitive"].startswith(f"{data}scene/")
        assert record["iri"] == (f"{data}ruleset/armar3/1.1.0/hypothesis/{record['rule']}/"
                                 f"{record['primitive'][len(data):]}")
    assert {(r["primitive"], r["rule"], r["iri"]) for r in sparql["hypotheses"]} == \
        {(r["primitive"], r["rule"], r["iri"]) for r in numpy["hypotheses"]}


def test_a_primitive_outside_wbad_keeps_its_iri_in_the_hypothesis_iri():
    # Primitives from elsewhere (a table a user builds) have no wbad: prefix to drop: their IRI follows the rule
    # with "://" turned into "/", so two primitives never share a hypothesis IRI.
    ruleset = load_ruleset(ARMAR)
    table = _table(p1=dict(type="plane", normal=(0, 0, 1), area=4.0, extent=(2.0, 2.0, 0.01)),
                   p2=dict(type="plane", normal=(0, 0, 1), area=4.0, extent=(2.0, 2.0, 0.01)))
    table["iri"] = np.array(["http://example.org/scan/p1", "urn://lab/scan/p2"], dtype=object)
    records = hypotheses_document(derive(ruleset, table), "a table")["hypotheses"]
    assert {(r["primitive"], r["iri"]) for r in records if r["rule"] == "support_plane"} == {
        ("http://example.org/scan/p1", f"{ruleset_iri(ruleset)}/hypothesis/support_plane/http/example.org/scan/p1"),
        ("urn://lab/scan/p2", f"{ruleset_iri(ruleset)}/hypothesis/support_plane/urn/lab/scan/p2")}


def test_a_json_that_is_not_an_object_is_not_a_hypotheses_file(tmp_path):
    path = tmp_path / "h.json"
    path.write_text("[1, 2]")
    with pytest.raises(FormatError, match=r"^.*h\.json: not a hypotheses file"):
        read_hypotheses(path)


def test_the_document_names_its_source_time_and_ruleset(written):
    ruleset = load_ruleset(ARMAR)
    data = json.loads((written / "numpy.json").read_text())
    assert data["source"] == str(written / "p.json")
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", data["generated_at"]), data["generated_at"]
    assert data["ruleset"] == {"name": "armar3", "version": "1.1.0", "iri": ruleset_iri(ruleset),
                               "digest": ruleset.digest, "robot": ruleset.robot, "files": list(ruleset.files)}
    derivation = derive(ruleset, read_primitives(written / "p.json"))
    document = hypotheses_document(derivation, "here", generated_at="2024-01-01T00:00:00+00:00")
    assert (document["source"], document["generated_at"]) == ("here", "2024-01-01T00:00:00+00:00")
    assert [{k: v for k, v in r.items() if k != "iri"} for r in document["hypotheses"]] == derivation.records()
    assert document["hypotheses"] == data["hypotheses"]
