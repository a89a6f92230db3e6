"""``wba grasp`` and the example query: grasp points out of a KB as a table and as JSON, and the bad input."""

from __future__ import annotations

import dataclasses
import json

import pytest

from tests.conftest import REPO
from tests.helpers import synthetic_document
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase

QUERY = str(REPO / "examples" / "queries" / "grasp-points.rq")


@pytest.fixture(scope="module")
def document():
    return synthetic_document(0)


@pytest.fixture(scope="module")
def kb_file(tmp_path_factory, document):
    path = tmp_path_factory.mktemp("grasp") / "kb.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(document)
    return path


def _cylinder(document):
    return next(p for p in document.primitives if p.type == "cylinder")


def test_json_lists_every_grasp_point_with_its_iri_primitive_position_and_approach(kb_file, document, capsys):
    assert main(["grasp", "--kb", str(kb_file), "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    expected = [(p.id, list(g.position), list(g.approach)) for p in document.primitives for g in p.grasp_points]
    assert [(r["primitive"], r["position"], r["approach"]) for r in rows] == expected  # exact, in document order
    assert all(set(r) == {"id", "primitive", "position", "approach"} for r in rows)
    with KnowledgeBase.open(kb_file) as kb:
        scene = kb.scenes()[0]
    counters: dict[str, int] = {}
    for r in rows:  # <primitive IRI>/grasp/K, K counting along each primitive's boundary
        k = counters[r["primitive"]] = counters.get(r["primitive"], -1) + 1
        assert r["id"] == f"{scene}/{r['primitive']}/grasp/{k}"


def test_one_primitives_as_a_table_by_its_short_id_and_by_its_iri(kb_file, document, capsys):
    cylinder = _cylinder(document)
    assert main(["grasp", "--kb", str(kb_file), "--primitive", cylinder.id]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split() == ["grasp", "point", "primitive", "position", "m", "approach"]
    assert len(lines) == 2 + len(cylinder.grasp_points) + 2
    x, y, z = cylinder.grasp_points[0].position
    assert lines[2].startswith(f"{cylinder.id}/grasp/0") and f"({x:+.3f}, {y:+.3f}, {z:+.3f})" in lines[2]
    assert lines[-1].startswith(f"{len(cylinder.grasp_points)} grasp points of 1 primitive in scene <")
    scene = lines[-1].rsplit("<", 1)[1].rstrip(">")
    assert main(["grasp", "--kb", str(kb_file), "--primitive", f"<{scene}/{cylinder.id}>", "--scene",
                 scene.rsplit("/", 1)[1]]) == 0
    assert capsys.readouterr().out == out


def test_an_unknown_primitive_is_one_line_naming_it(kb_file, capsys):
    assert main(["grasp", "--kb", str(kb_file), "--primitive", "P999"]) == 2
    assert capsys.readouterr().err == f"wba: error: {kb_file}: no primitive 'P999'\n"


def test_a_kb_without_grasp_points_says_how_to_get_them(tmp_path, document, capsys):
    before = dataclasses.replace(document, primitives=tuple(dataclasses.replace(p, grasp_points=())
                                                            for p in document.primitives))
    path = tmp_path / "old.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(before)  # as from a primitives JSON of format_version 2
    with KnowledgeBase.open(path) as kb:
        key = kb.scenes()[0].rsplit("/", 1)[1]
    first = document.primitives[0].id
    for args, what in (([], "the KB holds no grasp points: its primitives were extracted before"),
                       (["--primitive", first], f"primitive {first} has no grasp points: it was extracted before"),
                       (["--scene", key], f"scene {key} holds no grasp points: its primitives were extracted")):
        assert main(["grasp", "--kb", str(path), *args]) == 2
        error = capsys.readouterr().err
        assert error.startswith(f"wba: error: {path}: {what}") and error.count("\n") == 1, error
        assert "extract the cloud again (wba extract CLOUD -o FILE) and assert the new file" in error


def test_no_kb_is_an_error_before_anything_is_created(tmp_path, capsys):
    assert main(["grasp", "--kb", str(tmp_path / "none.sqlite")]) == 2
    assert "no such knowledge base" in capsys.readouterr().err and not (tmp_path / "none.sqlite").exists()


def test_the_example_query_declares_its_primitive_and_returns_its_grasp_points(kb_file, document, capsys):
    assert main(["query", "--describe", QUERY]) == 0
    assert capsys.readouterr().out.startswith("primitive\tiri\tthe primitive")
    cylinder = _cylinder(document)
    assert main(["query", "--kb", str(kb_file), QUERY, "--bind", f"primitive={cylinder.id}", "--format", "json"]) == 0
    bindings = json.loads(capsys.readouterr().out)["results"]["bindings"]
    assert [int(b["index"]["value"]) for b in bindings] == list(range(len(cylinder.grasp_points)))
    assert [tuple(float(b[c]["value"]) for c in ("x", "y", "z")) for b in bindings] == \
        [g.position for g in cylinder.grasp_points]
    assert [tuple(float(b[c]["value"]) for c in ("ax", "ay", "az")) for b in bindings] == \
        [g.approach for g in cylinder.grasp_points]
