"""wba derive, run and rules lint/show/explain/schema/swrl from the command line."""

from __future__ import annotations

import json

import pytest

from tests.conftest import REPO
from tests.helpers import random_document
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.rules import load_ruleset
from wba_rules.perception.records import write_primitives

ARMAR = str(REPO / "rulesets" / "armar3.yaml")
SMALL = str(REPO / "rulesets" / "small-humanoid.yaml")


@pytest.fixture
def files(tmp_path):
    primitives = tmp_path / "p.json"
    write_primitives(random_document(5, 45), primitives)
    kb = tmp_path / "kb.sqlite"
    assert main(["kb", "assert", str(primitives), "--kb", str(kb)]) == 0
    return primitives, kb


def test_derive_json_to_json(files, tmp_path, capsys):
    primitives, _ = files
    out = tmp_path / "h.json"
    assert main(["derive", str(primitives), "--ruleset", ARMAR, "-o", str(out)]) == 0
    document = json.loads(out.read_text())
    assert document["format"] == "wba-rules/hypotheses" and document["format_version"] == 2
    record = document["hypotheses"][0]
    assert {"primitive", "affordance", "confidence", "rule", "explanation"} <= set(record)
    assert "hypotheses from 45 primitives with armar3" in capsys.readouterr().err


def test_derive_into_a_kb_then_explain(files, capsys):
    _, kb = files
    assert main(["derive", "--kb", str(kb), "--ruleset", ARMAR]) == 0
    assert main(["derive", "--kb", str(kb), "--ruleset", SMALL, "--engine", "sparql"]) == 0
    with KnowledgeBase.open(kb) as store:
        rows = store.query("SELECT ?rs (COUNT(?h) AS ?n) WHERE { ?h wba:derivedWithRuleset ?rs } GROUP BY ?rs").rows
        hypothesis = store.query("SELECT ?id WHERE { ?h wba:onPrimitive ?p ; wba:explanation ?e . "
                                 "?p wba:primitiveId ?id } LIMIT 1").rows[0][0]
    assert len(rows) == 2
    capsys.readouterr()
    assert main(["rules", "explain", str(hypothesis), "--kb", str(kb)]) == 0
    stored = capsys.readouterr().out
    assert "confidence" in stored and "degree" in stored
    assert main(["rules", "explain", str(hypothesis), "--kb", str(kb), "--ruleset", ARMAR]) == 0
    evaluated = capsys.readouterr().out
    shape = evaluated.splitlines()[0].rsplit(": ", 1)[1]
    verdicts = [line.strip() for line in evaluated.splitlines() if " by " in line]
    armar3 = load_ruleset(ARMAR)
    # every rule of the shape in the ruleset given, each with a verdict: fired with a confidence, or no
    assert [v.split(" by ", 1)[1].split(":")[0] for v in verdicts] == [r.name for r in armar3.rules
                                                                     if r.shape == shape]
    assert all(v.endswith(": no") or ": confidence " in v for v in verdicts)
    assert main(["rules", "explain", "P999", "--kb", str(kb)]) == 2


def test_run_extracts_asserts_and_derives(tmp_path, data_dir, capsys):
    kb = tmp_path / "kb.sqlite"
    cloud = data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd"
    assert main(["run", str(cloud), "--ruleset", ARMAR, "--kb", str(kb), "-o", str(tmp_path / "h.json")]) == 0
    err = capsys.readouterr().err
    assert "asserted" in err and "Grasp" in err
    assert json.loads((tmp_path / "h.json").read_text())["hypotheses"]


def test_rules_show_lint_schema_and_swrl(tmp_path, files, capsys):
    assert main(["rules", "show", SMALL]) == 0
    shown = capsys.readouterr().out
    assert "lambda_1  = foot_length * foot_width = 0.0144 m^2" in shown
    assert main(["rules", "show", SMALL, "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["constants"]["lambda_6"]["value"] == pytest.approx(0.0125)
    assert main(["rules", "lint", ARMAR, SMALL]) == 0
    assert main(["rules", "schema", "-o", str(tmp_path / "s.json")]) == 0
    assert json.loads((tmp_path / "s.json").read_text())["title"] == "wba-rules ruleset"
    assert main(["rules", "swrl", ARMAR]) == 0
    assert "-> grasp_cylinder(?p)" in capsys.readouterr().out
    assert main(["rules", "swrl", ARMAR, "--check", str(files[1])]) == 0
    assert "identical" in capsys.readouterr().out


def test_an_invalid_ruleset_is_refused_and_nothing_is_written(tmp_path, files, capsys):
    primitives, kb = files
    bad = tmp_path / "bad.yaml"
    bad.write_text((REPO / "rulesets" / "base.yaml").read_text().replace("shape: cylinder", "shape: cylindre", 1))
    out = tmp_path / "h.json"
    out.write_text("keep me")
    before = KnowledgeBase.open(kb)
    triples = before.stats()["triples"]
    before.close()
    assert main(["derive", str(primitives), "--ruleset", str(bad), "-o", str(out)]) == 2
    assert main(["derive", "--kb", str(kb), "--ruleset", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith(f"wba: error: {bad}:") and "did you mean 'cylinder'?" in err[0]
    assert out.read_text() == "keep me"
    with KnowledgeBase.open(kb) as after:
        assert after.stats()["triples"] == triples
    assert main(["rules", "lint", str(bad)]) == 2
    assert "unknown shape 'cylindre'" in capsys.readouterr().err


def test_derive_needs_one_source(files):
    primitives, kb = files
    assert main(["derive", "--ruleset", ARMAR]) == 2
    assert main(["derive", str(primitives), "--kb", str(kb), "--ruleset", ARMAR]) == 2
    assert main(["derive", str(primitives), "--ruleset", ARMAR, "--engine", "sparql"]) == 2


def test_run_uses_the_input_options_it_offers(tmp_path, data_dir, capsys):
    # --pose used to be accepted and then ignored; a scaling matrix is not a pose, so it must be refused.
    pose = tmp_path / "pose.txt"
    pose.write_text("2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n")
    cloud = data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd"
    kb = tmp_path / "kb.sqlite"
    assert main(["run", str(cloud), "--ruleset", ARMAR, "--kb", str(kb), "--pose", str(pose)]) == 2
    assert f"wba: error: {pose}: " in capsys.readouterr().err and not kb.exists()
