"""Bad input to the KB commands: one line on stderr, exit 2, and the KB file exactly as it was."""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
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


@pytest.mark.parametrize("argv, message", [
    ([f"{QUERIES}/large-support-surfaces.rq", "--bind", "min_area=0.1", "--bind", "min_aera=1"],
     f"{QUERIES}/large-support-surfaces.rq: --bind min_aera: the query has no variable ?min_aera; it declares "
     "min_area"),
    (["SELECT ?p WHERE { ?p a wba:Plane }", "--bind", "x=1"], "query: --bind x: the query has no variable ?x"),
])
def test_a_value_bound_to_no_variable_is_named_with_what_the_query_declares(kb_file, capsys, argv, message):
    assert refused(["query", *argv, "--kb", str(kb_file)], capsys) == f"wba: error: {message}"


def test_a_query_path_that_is_a_directory(kb_file, tmp_path, capsys):
    folder = tmp_path / "queries.rq"
    folder.mkdir()
    err = refused(["query", str(folder), "--kb", str(kb_file)], capsys)
    assert err == f"wba: error: {folder}: is a directory, not a query file"


def test_a_query_too_deeply_nested_for_the_parser_is_one_line_naming_its_file(kb_file, tmp_path, capsys):
    deep = tmp_path / "deep.rq"
    deep.write_text("SELECT ?p WHERE { ?p wba:area ?a FILTER(" + "(" * 300 + "?a > 1" + ")" * 300 + ") }")
    err = refused(["query", str(deep), "--kb", str(kb_file)], capsys)
    assert err.startswith(f"wba: error: {deep}: invalid SPARQL: ") and "recursion" in err, err


def test_a_query_or_update_rdflib_fails_to_evaluate_names_its_file(kb_file, tmp_path, capsys):
    """SUM over text: rdflib stops with a type error naming the text (a primitive id); the user gets its first line
    after the file's name."""
    query = tmp_path / "sum.rq"
    query.write_text("SELECT (SUM(?id) AS ?total) WHERE { ?p wba:primitiveId ?id }")
    err = refused(["query", str(query), "--kb", str(kb_file)], capsys)
    assert err.startswith(f"wba: error: {query}: query failed: ") and re.search(r"'P\d{3}'", err), err
    update = tmp_path / "sum.ru"
    update.write_text("INSERT { wbad:total wba:area ?total } WHERE { SELECT (SUM(?id) AS ?total) WHERE { "
                      "?p wba:primitiveId ?id } }")
    err = refused(["update", str(update), "--kb", str(kb_file)], capsys)
    assert err.startswith(f"wba: error: {update}: update failed: ") and re.search(r"'P\d{3}'", err), err
    assert main(["query", "ASK { wbad:total ?p ?o }", "--kb", str(kb_file)]) == 0
    assert capsys.readouterr().out.strip() == "no"


def test_a_failed_update_request_undoes_the_operations_before_the_failing_one(kb_file, capsys):
    """SPARQL 1.1 Update (section 2): a request is atomic. Its first operation succeeds, its second fails on rdflib
    (SUM over text); the KB keeps neither."""
    before = digest(kb_file)
    update = ("INSERT DATA { wbad:first wba:area 1.0 } ; INSERT { wbad:total wba:area ?total } WHERE { "
              "SELECT (SUM(?id) AS ?total) WHERE { ?p wba:primitiveId ?id } }")
    refused(["update", update, "--kb", str(kb_file)], capsys, "update failed")
    assert digest(kb_file) == before
    assert main(["query", "ASK { wbad:first ?p ?o }", "--kb", str(kb_file)]) == 0
    assert capsys.readouterr().out.strip() == "no"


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


@pytest.mark.parametrize("update, message", [
    ("LOAD <file:///etc/passwd>", "LOAD is not supported: the KB does not fetch documents (use wba kb import)"),
    ("INSERT DATA { GRAPH <http://g> { <http://a> <http://b> <http://c> } }",
     "GRAPH is not supported: the embedded KB is one default graph"),
    ("DROP GRAPH <http://g>", "DROP of a named graph is not supported: the embedded KB is one default graph"),
    ("CLEAR SILENT GRAPH <http://g>", "CLEAR of a named graph is not supported: the embedded KB is one default graph"),
    ("CREATE GRAPH <http://g>", "CREATE is not supported: the embedded KB is one default graph"),
    ("COPY DEFAULT TO <http://g>", "COPY is not supported: the embedded KB is one default graph"),
    ("WITH <http://g> DELETE { ?s ?p ?o } WHERE { ?s ?p ?o }",
     "WITH and USING are not supported: the embedded KB is one default graph"),
])
def test_load_and_named_graph_updates_are_refused(kb_file, capsys, update, message):
    before = digest(kb_file)
    assert refused(["update", update, "--kb", str(kb_file)], capsys) == f"wba: error: update: {message}"
    assert digest(kb_file) == before


@pytest.mark.parametrize("update", ["CLEAR DEFAULT", "CLEAR ALL", "CLEAR SILENT ALL", "DROP DEFAULT", "DROP ALL"])
def test_clear_and_drop_of_the_whole_store_empty_it(kb_file, capsys, update):
    """DEFAULT and ALL name the one graph the embedded KB is: SPARQL 1.1 Update (3.2.2, 3.2.3) removes every triple (the
    primitives with the rest; the ontology comes back when the KB opens again)."""
    assert main(["update", update, "--kb", str(kb_file)]) == 0
    assert main(["query", "ASK { ?s wba:primitiveId ?id }", "--kb", str(kb_file)]) == 0
    assert capsys.readouterr().out.strip() == "no"


def test_a_drop_run_twice_empties_the_store_twice_and_leaves_its_parse_as_it_was(kb_file, primitives_json):
    """Parsed updates are shared by text (``check_update``); running DROP ALL must not turn the shared parse into
    something else (the store runs it as CLEAR DEFAULT), nor may a second DROP ALL find it changed."""
    from wba_rules.kb import KnowledgeBase
    from wba_rules.kb.sparql import check_update

    with KnowledgeBase.open(kb_file) as kb:
        for _ in range(2):
            route = kb.update_route("DROP ALL")
            kb.update("DROP ALL")
            assert not kb.query("ASK { ?s wba:primitiveId ?id }").boolean
            assert kb.update_route("DROP ALL") == route
            (operation,) = check_update("DROP ALL").algebra
            assert operation.name == "Drop" and operation["graphiri"] == "ALL"
            kb.assert_primitives(primitives_json)
            assert kb.query("ASK { ?s wba:primitiveId ?id }").boolean


def test_a_query_file_that_is_not_utf8(kb_file, tmp_path, capsys):
    bad = tmp_path / "latin1.rq"
    bad.write_bytes("SELECT ?s WHERE { ?s rdfs:label \"caf\xe9\" }".encode("latin-1"))
    refused(["query", str(bad), "--kb", str(kb_file)], capsys, "latin1.rq", "UTF-8")


def test_kb_paths_that_cannot_be_a_kb(tmp_path, primitives_json, capsys):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    refused(["kb", "assert", str(primitives_json), "--kb", str(tmp_path / "nowhere" / "kb.sqlite")], capsys,
            "no such folder")
    err = refused(["kb", "assert", str(primitives_json), "--kb", str(tmp_path)], capsys)
    assert err == f"wba: error: {tmp_path}: is a directory, not a knowledge base file"
    refused(["kb", "assert", str(primitives_json), "--kb", str(a_file / "kb.sqlite")], capsys, "not a folder")
    (tmp_path / "locked.sqlite.lock").mkdir()
    refused(["kb", "assert", str(primitives_json), "--kb", str(tmp_path / "locked.sqlite")], capsys, "lock")
    err = refused(["kb", "stats", "--kb", str(tmp_path)], capsys)
    assert err == f"wba: error: {tmp_path}: is a directory, not a knowledge base"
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


def test_a_file_with_an_sqlite_header_and_no_database_after_it_is_named(tmp_path, capsys):
    """The 16 bytes every SQLite file starts with (sqlite.org/fileformat.html), then bytes that are no database."""
    bad = tmp_path / "kb.sqlite"
    bad.write_bytes(b"SQLite format 3\x00" + b"\xa5" * 4080)
    before = digest(bad)
    err = refused(["kb", "stats", "--kb", str(bad)], capsys)
    assert err == f"wba: error: {bad}: not a readable SQLite database: file is not a database"
    assert digest(bad) == before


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


@pytest.mark.parametrize("update, message", [  # SPARQL 1.1 Query, 19.6 (data blocks) and notes 8 and 9
    ("DELETE DATA { ?s wba:area 1 }", "a variable in DELETE DATA: data blocks hold terms only"),
    ("INSERT DATA { wbad:s wba:area ?x }", "a variable in INSERT DATA: data blocks hold terms only"),
    ("DELETE DATA { _:b wba:area 1 }", "a blank node in DELETE DATA is not allowed"),
    ("DELETE { _:b wba:area ?o } WHERE { ?s wba:area ?o }", "a blank node in a DELETE template is not allowed"),
])
def test_updates_the_grammar_forbids_are_syntax_errors(kb_file, tmp_path, capsys, update, message):
    before = digest(kb_file)
    assert refused(["update", update, "--kb", str(kb_file)], capsys) == f"wba: error: update: {message}"
    path = tmp_path / "fix.ru"
    path.write_text(update)
    assert refused(["update", str(path), "--kb", str(kb_file)], capsys) == f"wba: error: {path}: {message}"
    assert digest(kb_file) == before


def test_evaluation_failures_do_not_leak_the_evaluators_internals():
    from wba_rules.kb.sparql import evaluation_error

    internal = TypeError("'>' not supported between instances of 'Literal' and 'int'")
    message = str(evaluation_error(internal, "update", "u.ru"))
    assert message == "u.ru: update failed: rdflib could not evaluate it (TypeError inside the evaluator; " \
                      "wba --debug shows where)"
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


@pytest.mark.parametrize("updates, problem", [
    (["DELETE WHERE { ?s wba:worldFromInput ?m }"], "lacks facts a primitives document needs: wba:worldFromInput on "
     "the scene"),
    # the facts lacking on most primitives first
    (["DELETE { ?p wba:segment ?s } WHERE { ?p wba:primitiveId 'P000' ; wba:segment ?s }",
      "DELETE WHERE { ?p wba:extentAxes ?a }"],
     "lacks facts a primitives document needs: wba:extentAxes on all its {n} primitives; wba:segment on 1 of its {n} "
     "primitives"),
    (["INSERT { ?p wba:segment 99 } WHERE { ?p wba:primitiveId 'P000' }"],
     "has several values of wba:segment, which hold one value each: not a document"),
])
def test_a_scene_lacking_a_fact_is_named_with_the_fact_in_full(kb_file, primitives_json, capsys, updates, problem):
    from wba_rules.perception.records import read_primitives

    (scene,) = _scenes(kb_file, capsys)
    for update in updates:
        assert main(["update", update, "--kb", str(kb_file)]) == 0
    before = digest(kb_file)
    err = refused(["kb", "primitives", "--kb", str(kb_file)], capsys)
    n = len(read_primitives(primitives_json).primitives)
    assert err == f"wba: error: {kb_file}: scene <{scene}> {problem.format(n=n)}"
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
    # docs/formats/kb.md: indices are below 2^63 (64-bit signed)
    ("P001", "inlierRanges", _z1([2 ** 63 - 2, 1, 0, 1]), "wba:inlierRanges runs past 2^63"),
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
