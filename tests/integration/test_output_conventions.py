"""Conventions every command shares: --version, -q/-v, --format, rounding in tables only, py.typed."""

from __future__ import annotations

import importlib.resources
import json
import re

import pytest

from tests.conftest import REPO
from tests.helpers import synthetic_document
from wba_rules.cli.main import main
from wba_rules.perception.records import write_primitives


@pytest.fixture
def kb_file(tmp_path):
    primitives = tmp_path / "p.json"
    write_primitives(synthetic_document(1), primitives)
    path = tmp_path / "kb.sqlite"
    assert main(["-q", "kb", "assert", str(primitives), "--kb", str(path)]) == 0
    return path


def test_version_is_the_packages(capsys):
    with pytest.raises(SystemExit) as stop:
        from wba_rules.cli.main import build_parser

        build_parser().parse_args(["--version"])
    assert stop.value.code == 0
    declared = re.search(r'^version = "([^"]+)"', (REPO / "pyproject.toml").read_text(), re.MULTILINE).group(1)
    assert capsys.readouterr().out.strip() == f"wba-rules {declared}"


def test_quiet_prints_nothing_but_results_and_verbose_says_how(kb_file, tmp_path, capsys):
    primitives = tmp_path / "p.json"
    capsys.readouterr()
    assert main(["-q", "kb", "assert", str(primitives), "--kb", str(kb_file)]) == 0
    assert capsys.readouterr().err == ""
    assert main(["kb", "assert", str(primitives), "--kb", str(kb_file)]) == 0
    assert f"asserted {len(synthetic_document(1).primitives)} primitives" in capsys.readouterr().err
    assert main(["-v", "query", "SELECT ?p WHERE { ?p a wba:Plane }", "--kb", str(kb_file)]) == 0
    err = capsys.readouterr().err
    assert "engine: owlready2" in err and "3 rows in" in err
    assert main(["-v", "query", "SELECT ?p WHERE { ?p ?q wba:Plane }", "--kb", str(kb_file)]) == 0
    assert "engine: rdflib (a variable or path in predicate position)" in capsys.readouterr().err
    # an update says its engine too: a literal in a template keeps it from the native one (kb/routing.py)
    assert main(["-v", "update", 'INSERT { ?p wba:primitiveId "x" } WHERE { ?p a wba:Plane }', "--kb",
                 str(kb_file)]) == 0
    assert "engine: rdflib (a literal in a template)" in capsys.readouterr().err
    assert main(["-v", "update", "DELETE { ?p a wba:Plane } INSERT { ?p a wba:Sphere } WHERE { ?p a wba:Plane }",
                 "--kb", str(kb_file)]) == 0
    assert "engine: owlready2" in capsys.readouterr().err
    assert main(["-q", "query", "SELECT ?p WHERE { ?p a wba:Plane }", "--kb", str(kb_file), "--format", "csv"]) == 0
    assert capsys.readouterr().out.splitlines() == ["p"]  # the three planes were retyped


def test_tables_round_numbers_and_csv_and_json_keep_every_digit(kb_file, capsys):
    assert main(["update", 'INSERT DATA { wbad:x wba:confidence "0.23370000000000002"^^xsd:double }',
                 "--kb", str(kb_file)]) == 0
    query = "SELECT ?c WHERE { wbad:x wba:confidence ?c }"
    capsys.readouterr()
    assert main(["query", query, "--kb", str(kb_file)]) == 0
    assert capsys.readouterr().out.splitlines()[2] == "0.2337"
    assert main(["query", query, "--kb", str(kb_file), "--format", "csv"]) == 0
    assert float(capsys.readouterr().out.splitlines()[1]) == 0.23370000000000002
    assert main(["query", query, "--kb", str(kb_file), "--format", "json"]) == 0
    value = json.loads(capsys.readouterr().out)["results"]["bindings"][0]["c"]["value"]
    assert float(value) == 0.23370000000000002


def test_explain_in_every_format(kb_file, capsys):
    ruleset = str(REPO / "rulesets" / "armar3.yaml")
    assert main(["-q", "derive", "--kb", str(kb_file), "--ruleset", ruleset]) == 0
    capsys.readouterr()
    assert main(["rules", "explain", "P000", "--kb", str(kb_file), "--format", "json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["primitive"].endswith("/P000") and document["type"] in ("plane", "cylinder", "sphere")
    assert main(["rules", "explain", "P000", "--kb", str(kb_file), "--format", "csv", "--ruleset", ruleset]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("primitive,type,affordance,rule,ruleset,fired")
    # one row per condition of every rule of the primitive's shape, fired or not
    rules_of_shape = {line.split(",")[3] for line in lines[1:]}
    assert len(rules_of_shape) >= 2


def test_the_package_says_it_is_typed():
    assert importlib.resources.files("wba_rules").joinpath("py.typed").is_file()


def test_extract_prints_csv_and_json_exactly(tmp_path, capsys):
    import csv
    import io

    from tests.helpers import plane_points, write_pcd
    from wba_rules.perception.records import read_primitives

    import numpy as np

    cloud = write_pcd(tmp_path / "plane.pcd", plane_points(np.random.default_rng(3)))
    assert main(["extract", str(cloud), "--up", "0,0,1", "-o", str(tmp_path / "p.json")]) == 0
    reference = read_primitives(tmp_path / "p.json").primitives
    capsys.readouterr()
    assert main(["extract", str(cloud), "--up", "0,0,1", "--output-format", "csv"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert [r["id"] for r in rows] == [p.id for p in reference]
    assert float(rows[0]["area"]) == reference[0].area and float(rows[0]["normal_z"]) == reference[0].normal[2]
    assert float(rows[0]["extent_major"]) == reference[0].extent[0]
    assert main(["extract", str(cloud), "--up", "0,0,1", "--output-format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["format"] == "wba-rules/primitives"
