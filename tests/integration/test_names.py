"""Names a person can paste back: printed IRIs are valid SPARQL, short ids resolve when unique."""

from __future__ import annotations

import pytest

from tests.conftest import REPO
from tests.helpers import synthetic_document
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.perception.records import write_primitives

RULESET = str(REPO / "rulesets" / "armar3.yaml")


@pytest.fixture(scope="module")
def two_scenes(tmp_path_factory):
    """A KB with two scenes whose primitives share the ids P000, P001, ..., derived with armar3."""
    folder = tmp_path_factory.mktemp("names")
    kb = folder / "kb.sqlite"
    paths = []
    for seed in (1, 2):
        paths.append(folder / f"s{seed}.json")
        write_primitives(synthetic_document(seed), paths[-1])
    assert main(["kb", "assert", *map(str, paths), "--kb", str(kb)]) == 0
    assert main(["derive", "--kb", str(kb), "--ruleset", RULESET]) == 0
    with KnowledgeBase.open(kb) as store:
        scenes = store.scenes()
    assert len(scenes) == 2
    return kb, scenes


def test_every_iri_in_a_table_pastes_back_into_a_query(two_scenes, capsys):
    kb, _ = two_scenes
    capsys.readouterr()
    assert main(["query", "SELECT ?p ?t WHERE { ?p a ?t . ?p wba:primitiveId ?id } LIMIT 3", "--kb", str(kb)]) == 0
    rows = capsys.readouterr().out.splitlines()[2:-1]
    assert len(rows) == 3
    for row in rows:
        primitive, kind = row.split()
        assert main(["query", f"ASK {{ {primitive} a {kind} }}", "--kb", str(kb)]) == 0
        assert capsys.readouterr().out.strip() == "yes"


def test_a_short_id_in_two_scenes_lists_them(two_scenes, capsys):
    kb, scenes = two_scenes
    capsys.readouterr()
    assert main(["rules", "explain", "P000", "--kb", str(kb)]) == 2
    err = capsys.readouterr().err
    assert "2 scenes" in err and all(s in err for s in scenes)
    key = scenes[1].rsplit("/", 1)[-1]
    assert main(["rules", "explain", "P000", "--kb", str(kb), "--scene", key]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"<{scenes[1]}/P000>")


def test_explain_names_the_ruleset_of_each_stored_hypothesis(two_scenes, capsys):
    kb, scenes = two_scenes
    with KnowledgeBase.open(kb) as store:
        hypothesised = store.query("SELECT ?p WHERE { ?h wba:onPrimitive ?p } LIMIT 1").column("p")[0]
    capsys.readouterr()
    assert main(["rules", "explain", hypothesised, "--kb", str(kb)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if " by " in line]
    assert lines and all("(armar3" in line for line in lines)


def test_a_short_id_binds_an_iri_parameter(two_scenes, capsys):
    kb, scenes = two_scenes
    query = str(REPO / "examples" / "queries" / "affordances-of-primitive.rq")
    key = scenes[0]
    capsys.readouterr()
    assert main(["query", query, "--bind", "primitive=P000", "--kb", str(kb)]) == 2  # in both scenes
    assert "2 scenes" in capsys.readouterr().err
    assert main(["query", query, "--bind", f"primitive=<{key}/P000>", "--kb", str(kb), "--format", "csv"]) == 0
    assert capsys.readouterr().out.startswith("hypothesis,")


def test_derive_for_a_scene_the_kb_lacks_is_an_error(two_scenes, capsys):
    kb, _ = two_scenes
    assert main(["derive", "--kb", str(kb), "--ruleset", RULESET, "--scene", "https://example.org/nowhere"]) == 2
    assert "no scene" in capsys.readouterr().err
