"""Bad input to the KB commands: one line on stderr, exit 2, and the KB file exactly as it was."""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
import sqlite3

import pytest

from tests.helpers import synthetic_document
from wba_rules.cli.main import main
from wba_rules.perception.records import write_primitives

QUERIES = "examples/queries"


@pytest.fixture(scope="module")
def primitives_json(tmp_path_factory):
    path = tmp_path_factory.mktemp("bad") / "p.json"
    write_primitives(synthetic_document(1), path)
    return path


@pytest.fixture
def kb_file(tmp_path, primitives_json):
    path = tmp_path / "kb.sqlite"
    assert main(["kb", "assert", str(primitives_json), "--kb", str(path)]) == 0
    return path


def digest(path) -> str:
    """The KB's content, row by row; not the query planner's statistics, which owlready2 refreshes on close."""
    try:
        with contextlib.closing(sqlite3.connect(path)) as db:
            rows = [line for line in db.iterdump() if "sqlite_stat" not in line]
            return hashlib.sha256("\n".join(rows).encode()).hexdigest()
    except sqlite3.DatabaseError:
        return hashlib.sha256(path.read_bytes()).hexdigest()


def refused(argv, capsys, *words) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("wba: error: ") and "\n" not in err, err
    for word in words:
        assert word in err, err
    return err


@pytest.mark.parametrize("argv, words", [
    # the error names the query file, as docs/guide/knowledge-base.md shows it
    ([f"{QUERIES}/large-support-surfaces.rq"],
     [f"{QUERIES}/large-support-surfaces.rq: parameter min_area (xsd:double) is not bound"]),
    ([f"{QUERIES}/large-support-surfaces.rq", "--bind", "min_area=big"],
     [f"{QUERIES}/large-support-surfaces.rq: parameter min_area is xsd:double, got 'big'"]),
    ([f"{QUERIES}/large-support-surfaces.rq", "--bind", "min_area=0.1", "--bind", "min_aera=1"], ["min_aera"]),
    (["SELECT ?p WHERE { ?p a wba:Plane }", "--bind", "x y=1"], ["not a variable name"]),
    (["SELECT ?p WHERE { ?p wba:onPrimitive ?q }", "--bind", "q=<a b>"], ["not a valid IRI"]),
    ([f"{QUERIES}/affordances-of-primitive.rq", "--bind", "primitive=P999"], ["no primitive 'P999'"]),
    ([f"{QUERIES}/affordances-of-primitive.rq", "--bind", "primitive=12"], ["primitive is an IRI"]),
    ([f"{QUERIES}/affordances-of-primitive.rq", "--bind", "primitive=<a b>"], ["not a valid IRI", "a b"]),
    (["SELECT * FROM <file:///etc/passwd> WHERE { ?s ?p ?o }"], ["FROM"]),
    (["SELECT * WHERE { SERVICE <http://example.org/sparql> { ?s ?p ?o } }"], ["SERVICE"]),
])
def test_bad_queries_are_refused_and_the_kb_is_untouched(kb_file, capsys, argv, words):
    before = digest(kb_file)
    refused(["query", *argv, "--kb", str(kb_file)], capsys, *words)
    assert digest(kb_file) == before


def test_a_read_with_a_bound_iri_never_writes(kb_file, capsys):
    before = digest(kb_file)
    iri = "<https://w3id.org/wba-rules/data/scene/nowhere/P999>"
    assert main(["query", f"{QUERIES}/affordances-of-primitive.rq", "--bind", f"primitive={iri}",
                 "--kb", str(kb_file)]) == 0
    assert "(0 rows)" in capsys.readouterr().out
    assert main(["query", "SELECT ?x WHERE { ?x a wba:NeverSeenClass }", "--kb", str(kb_file)]) == 0
    assert digest(kb_file) == before


def test_describe_lists_the_declared_parameters(capsys):
    assert main(["query", "--describe", f"{QUERIES}/large-support-surfaces.rq"]) == 0
    name, datatype, doc = capsys.readouterr().out.strip().split("\t")
    assert (name, datatype) == ("min_area", "xsd:double") and "m^2" in doc


def test_declared_parameter_bound_runs(kb_file, capsys):
    assert main(["query", f"{QUERIES}/large-support-surfaces.rq", "--bind", "min_area=0.01",
                 "--kb", str(kb_file), "--format", "csv"]) == 0
    assert capsys.readouterr().out.startswith("plane,area,height")


def test_load_and_named_graph_updates_are_refused(kb_file, capsys):
    before = digest(kb_file)
    refused(["update", "LOAD <file:///etc/passwd>", "--kb", str(kb_file)], capsys, "LOAD")
    refused(["update", "INSERT DATA { GRAPH <http://g> { <http://a> <http://b> <http://c> } }",
             "--kb", str(kb_file)], capsys, "GRAPH")
    assert digest(kb_file) == before


def test_a_query_file_that_is_not_utf8(kb_file, tmp_path, capsys):
    bad = tmp_path / "latin1.rq"
    bad.write_bytes("SELECT ?s WHERE { ?s rdfs:label \"caf\xe9\" }".encode("latin-1"))
    refused(["query", str(bad), "--kb", str(kb_file)], capsys, "latin1.rq", "UTF-8")


def test_kb_paths_that_cannot_be_a_kb(tmp_path, primitives_json, capsys):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    refused(["kb", "assert", str(primitives_json), "--kb", str(tmp_path / "nowhere" / "kb.sqlite")], capsys,
            "no such folder")
    refused(["kb", "assert", str(primitives_json), "--kb", str(tmp_path)], capsys, "directory")
    refused(["kb", "assert", str(primitives_json), "--kb", str(a_file / "kb.sqlite")], capsys, "not a folder")
    (tmp_path / "locked.sqlite.lock").mkdir()
    refused(["kb", "assert", str(primitives_json), "--kb", str(tmp_path / "locked.sqlite")], capsys, "lock")
    refused(["kb", "stats", "--kb", str(tmp_path)], capsys, "directory")
    assert a_file.read_text() == "x"


def test_an_empty_file_is_not_turned_into_a_kb_by_a_read(tmp_path, capsys):
    empty = tmp_path / "empty.sqlite"
    empty.touch()
    refused(["kb", "stats", "--kb", str(empty)], capsys, "empty")
    refused(["query", "SELECT * WHERE { ?s ?p ?o }", "--kb", str(empty)], capsys, "empty")
    assert empty.stat().st_size == 0


def test_a_corrupted_kb_is_refused_by_reads_and_writes(kb_file, primitives_json, capsys):
    data = bytearray(kb_file.read_bytes())
    page = int.from_bytes(data[16:18], "big")  # the page size, from the SQLite header
    assert len(data) >= 4 * page
    data[2 * page:4 * page] = b"\xa5" * (2 * page)  # the third and fourth pages scribbled over, headers too
    kb_file.write_bytes(bytes(data))
    before = hashlib.sha256(kb_file.read_bytes()).hexdigest()
    refused(["kb", "stats", "--kb", str(kb_file)], capsys, "corrupted")
    refused(["kb", "assert", str(primitives_json), "--kb", str(kb_file)], capsys, "corrupted")
    assert hashlib.sha256(kb_file.read_bytes()).hexdigest() == before


def test_a_format_version_that_is_not_a_number(kb_file, capsys):
    with sqlite3.connect(kb_file) as db:
        db.execute("UPDATE wba_meta SET value = 'one' WHERE key = 'format_version'")
    refused(["kb", "stats", "--kb", str(kb_file)], capsys, "'one'", "not a number")


def test_an_endpoint_that_is_not_a_url(capsys):
    refused(["query", "ASK { ?s ?p ?o }", "--endpoint", "not a url"], capsys, "not a url", "http")


def test_export_to_a_path_that_cannot_be_written(kb_file, tmp_path, capsys):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    for target, word in ((tmp_path / "nowhere" / "kb.ttl", "no such folder"), (tmp_path, "directory"),
                         (a_file / "kb.ttl", "")):
        refused(["kb", "export", "--kb", str(kb_file), "-o", str(target)], capsys, word)
    assert a_file.read_text() == "x" and [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []
    assert main(["kb", "export", "--kb", str(kb_file), "--format", "nt", "-o", "-"]) == 0
    assert "<https://w3id.org/wba-rules/ontology#Plane>" in capsys.readouterr().out


@pytest.mark.parametrize("update, words", [
    ("DELETE DATA { ?s wba:area 1 }", ["variable in DELETE DATA"]),
    ("INSERT DATA { wbad:s wba:area ?x }", ["variable in INSERT DATA"]),
    ("DELETE DATA { _:b wba:area 1 }", ["blank node in DELETE DATA"]),
    ("DELETE { _:b wba:area ?o } WHERE { ?s wba:area ?o }", ["blank node in a DELETE template"]),
])
def test_updates_the_grammar_forbids_are_syntax_errors(kb_file, capsys, update, words):
    before = digest(kb_file)
    refused(["update", update, "--kb", str(kb_file)], capsys, *words)
    assert digest(kb_file) == before


def test_evaluation_failures_do_not_leak_the_evaluators_internals():
    from wba_rules.kb.sparql import evaluation_error

    internal = TypeError("'>' not supported between instances of 'Literal' and 'int'")
    message = str(evaluation_error(internal, "update", "u.ru"))
    assert message.startswith("u.ru: update failed:") and "Literal" not in message and "--debug" in message
    plain = str(evaluation_error(ValueError("a date out of range\nsecond line"), "query", "q.rq"))
    assert plain == "q.rq: query failed: a date out of range"


def test_derive_to_a_device_that_fails_leaves_the_kb_as_it_was(kb_file, capsys):
    """/dev/full accepts the open and fails the write: the file is written before the KB commits."""
    before = digest(kb_file)
    ruleset = "rulesets/armar3.yaml"
    refused(["derive", "--kb", str(kb_file), "--ruleset", ruleset, "-o", "/dev/full"], capsys, "No space left")
    assert digest(kb_file) == before
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # still the device, not a file renamed over it


def _scenes(kb_file, capsys) -> list[str]:
    """The KB's scene IRIs, read with a query written here, sorted."""
    assert main(["query", "SELECT ?s WHERE { ?s a wba:Scene }", "--kb", str(kb_file), "--format", "csv"]) == 0
    return sorted(capsys.readouterr().out.splitlines()[1:])


def test_a_scene_lacking_a_fact_is_named_with_the_fact_in_full(kb_file, capsys):
    (scene,) = _scenes(kb_file, capsys)
    assert main(["update", "DELETE WHERE { ?s wba:worldFromInput ?m }", "--kb", str(kb_file)]) == 0
    before = digest(kb_file)
    err = refused(["kb", "primitives", "--kb", str(kb_file)], capsys)
    assert err == f"wba: error: {kb_file}: scene <{scene}> lacks facts a primitives document needs: " \
                  "wba:worldFromInput on the scene"
    assert digest(kb_file) == before


def _z1(deltas: list[int]) -> str:
    """A wba:inlierRanges value as docs/formats/kb.md describes it: z1: and base64 of zlib of <i8 deltas."""
    import base64
    import zlib

    packed = b"".join(d.to_bytes(8, "little", signed=True) for d in deltas)
    return "z1:" + base64.b64encode(zlib.compress(packed)).decode("ascii")


@pytest.mark.parametrize("subject, name, value, problem", [
    ("scene", "extractionParameters", "[1]", "wba:extractionParameters is not a JSON object"),
    ("scene", "skippedSegments", '{"a": 1}', "wba:skippedSegments is not a JSON array"),
    ("P001", "inlierRanges", _z1([4, 0]), "wba:inlierRanges has a range with start >= stop"),
    ("P001", "inlierRanges", _z1([4, 3, 0, 0, 2, 1]), "wba:inlierRanges has a range with start >= stop"),
    ("P001", "inlierRanges", _z1([4, 3, 2]), "wba:inlierRanges holds 24 bytes, not pairs of 8-byte integers"),
])
def test_a_malformed_fact_is_one_line_naming_its_subject_and_what_is_wrong(kb_file, capsys, subject, name, value,
                                                                          problem):
    (scene,) = _scenes(kb_file, capsys)
    where = "?s a wba:Scene" if subject == "scene" else f"?s wba:primitiveId '{subject}'"
    assert main(["update", f"DELETE {{ ?s wba:{name} ?old }} INSERT {{ ?s wba:{name} ?value }} WHERE {{ {where} ; "
                 f"wba:{name} ?old }}", "--bind", f"value={value}", "--kb", str(kb_file)]) == 0
    before = digest(kb_file)
    err = refused(["kb", "primitives", "--kb", str(kb_file)], capsys)
    named = f"<{scene}>" if subject == "scene" else f"<{scene}/{subject}>"
    assert err == f"wba: error: {kb_file}: {named}: a malformed fact, not a primitives document: {problem}"
    assert digest(kb_file) == before


def test_a_scene_not_in_the_kb_lists_five_scenes_and_how_many_more(kb_file, primitives_json, tmp_path, capsys):
    import dataclasses

    from wba_rules.perception.records import read_primitives

    document = read_primitives(primitives_json)
    for k in range(5):  # six scenes in all: five listed, "and 1 more"
        path = tmp_path / f"scene-{k}.json"
        write_primitives(dataclasses.replace(document, source={**document.source, "path": f"scene-{k}.xyz"}), path)
        assert main(["kb", "assert", str(path), "--kb", str(kb_file)]) == 0
    scenes = _scenes(kb_file, capsys)
    assert len(scenes) == 6
    listed = ", ".join(scenes[:5]) + " and 1 more"
    err = refused(["kb", "primitives", "--kb", str(kb_file), "--scene", "nope"], capsys)
    assert err == f"wba: error: {kb_file}: no scene 'nope' in the KB (it has {listed})"
    err = refused(["kb", "primitives", "--kb", str(kb_file)], capsys)
    assert err == f"wba: error: {kb_file}: the KB has 6 scenes ({listed}): give the scene"
    assert main(["update", f"DELETE WHERE {{ <{scenes[5]}> ?p ?o }}", "--kb", str(kb_file)]) == 0
    err = refused(["kb", "primitives", "--kb", str(kb_file), "--scene", "nope"], capsys)
    assert err == f"wba: error: {kb_file}: no scene 'nope' in the KB (it has {', '.join(scenes[:5])})"


def test_an_unknown_prefix_names_the_query_file_and_every_predeclared_prefix(kb_file, tmp_path, capsys):
    query = tmp_path / "typo.rq"
    query.write_text("SELECT ?s WHERE { ?s a wab:Plane }")
    # the prefixes docs/guide/knowledge-base.md says are predeclared, in its order
    err = refused(["query", str(query), "--kb", str(kb_file)], capsys)
    assert err == f"wba: error: {query}: unknown prefix 'wab' (predeclared: wba, wbad, rdf, rdfs, owl, xsd, prov, " \
                  "soma, dul)"
