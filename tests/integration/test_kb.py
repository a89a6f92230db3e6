"""The embedded knowledge base: facts in, SPARQL out, formats, SHACL, persistence, bad input."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest
import rdflib

from wba_rules import KnowledgeBaseError, QueryError
from wba_rules.kb import KnowledgeBase
from tests.helpers import synthetic_document


@pytest.fixture(scope="module")
def document():
    return synthetic_document(0)


@pytest.fixture
def kb(document):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        yield kb


def test_assert_twice_creates_no_duplicates(kb, document):
    before = kb.stats()
    kb.assert_primitives(document)
    assert kb.stats() == before
    assert before["scenes"] == 1 and before["primitives"] == len(document.primitives)


def test_primitives_read_back_as_arrays(kb, document):
    table = kb.primitives()
    by_id = {iri.rsplit("/", 1)[1]: k for k, iri in enumerate(table["iri"])}
    for p in document.primitives:
        k = by_id[p.id]
        assert table["type"][k] == p.type
        np.testing.assert_array_equal(table["centroid"][k], p.centroid)
        assert table["area"][k] == p.area
        if p.type == "plane":
            np.testing.assert_array_equal(table["normal"][k], p.normal)
            assert np.isnan(table["radius"][k])
        else:
            assert table["radius"][k] == p.radius


def test_select_runs_natively_and_bound_numbers_too_but_not_bound_iris(kb):
    native = kb.query("SELECT ?p ?r WHERE { ?p a wba:Cylinder ; wba:radius ?r }")
    assert native.engine == "owlready2" and len(native.rows) >= 3
    bound = kb.query("SELECT ?p WHERE { ?p a wba:Cylinder ; wba:radius ?r FILTER(?r < ?max) }", {"max": 0.06})
    assert bound.engine == "owlready2"  # an unprojected number is written into the native text
    radii = sorted(float(row[1]) for row in native.rows)
    assert len(bound.rows) == sum(r < 0.06 for r in radii)
    projected = kb.query("SELECT ?p ?max WHERE { ?p a wba:Cylinder ; wba:radius ?r FILTER(?r < ?max) }",
                         {"max": 0.06})
    assert projected.engine == "rdflib" and set(projected.column("max")) == {0.06}
    iri = kb.query("SELECT ?r WHERE { ?p wba:radius ?r }", {"p": native.rows[0][0]})
    assert iri.engine == "rdflib" and float(iri.rows[0][0]) == float(native.rows[0][1])


def test_a_bound_decimal_is_compared_as_a_decimal_never_truncated(kb):
    """owlready2's native engine takes no bindings, so bound numbers are written into its text; an xsd:decimal
    (Python's Decimal) is not one it writes, and must not become the integer below it."""
    from decimal import Decimal

    radii = [float(row[0]) for row in kb.query("SELECT ?r WHERE { ?p a wba:Cylinder ; wba:radius ?r }").rows]
    bound = kb.query("SELECT ?p WHERE { ?p a wba:Cylinder ; wba:radius ?r FILTER(?r < ?max) }",
                     {"max": Decimal("0.06")})
    assert bound.engine == "rdflib"
    assert len(bound.rows) == sum(r < 0.06 for r in radii) > 0


def test_a_failed_update_is_undone_and_a_later_write_does_not_commit_it(tmp_path, document):
    path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(document)
        with pytest.raises(QueryError, match="update failed"):
            kb.update("INSERT DATA { wbad:first wba:area 1.0 } ; INSERT { wbad:total wba:area ?t } WHERE { "
                      "SELECT (SUM(?id) AS ?t) WHERE { ?p wba:primitiveId ?id } }")
        assert not kb.query("ASK { wbad:first ?p ?o }").boolean
        kb.update("INSERT DATA { wbad:second wba:area 2.0 }")
    with KnowledgeBase.open(path) as kb:
        assert not kb.query("ASK { wbad:first ?p ?o }").boolean
        assert kb.query("ASK { wbad:second wba:area 2.0 }").boolean


@pytest.mark.parametrize("text, check", [
    ("ASK { ?s a wba:Sphere }", lambda r: r.kind == "ask" and r.boolean is True),
    ("CONSTRUCT { ?s a wba:Thing } WHERE { ?s a wba:Sphere }", lambda r: r.kind == "graph" and len(r.graph) == 2),
    ("DESCRIBE ?s WHERE { ?s a wba:Sphere }", lambda r: r.kind == "graph" and len(r.graph) > 10),
    ("SELECT ?s WHERE { ?s a wba:Plane MINUS { ?s wba:area ?a FILTER(?a > 0.5) } }",
     lambda r: len(r.rows) >= 1),
    ("SELECT (COUNT(?s) AS ?n) WHERE { ?s a/rdfs:subClassOf* wba:EnvironmentalPrimitive }",
     lambda r: int(r.rows[0][0]) >= 8),
    ("SELECT ?type (MAX(?a) AS ?largest) WHERE { ?s a ?type ; wba:area ?a } GROUP BY ?type",
     lambda r: len(r.rows) == 3),
])
def test_full_sparql_1_1(kb, text, check):
    assert check(kb.query(text))


def test_bound_values_are_never_code(kb):
    evil = 'x" } ; DROP ALL ; SELECT * WHERE { "'
    result = kb.query("SELECT ?s WHERE { ?s wba:primitiveId ?id }", {"id": evil})
    assert result.rows == ()
    assert kb.stats()["primitives"] > 0


def test_update_inserts_and_deletes(kb):
    kb.update("INSERT DATA { wbad:h1 a wba:AffordanceHypothesis , wba:Grasp ; wba:confidence 0.8 }")
    assert kb.query("ASK { wbad:h1 a wba:Grasp }").boolean
    kb.update("DELETE WHERE { wbad:h1 ?p ?o }")
    assert not kb.query("ASK { wbad:h1 ?p ?o }").boolean


BOUND_UPDATES = [
    ('INSERT { ?p rdfs:comment "large" } WHERE { ?p wba:area ?a FILTER(?a > ?min) }', {"min": 0.05}),
    ('DELETE { ?p wba:radius ?r } INSERT { ?p wba:radius ?new } WHERE { ?p a ?type ; wba:radius ?r }',
     {"type": rdflib.URIRef("https://w3id.org/wba-rules/ontology#Sphere"), "new": 0.5}),
    ('DELETE { ?p ?q ?o } WHERE { ?p wba:primitiveId ?id ; ?q ?o }', {"id": "P001"}),
]


@pytest.mark.parametrize("text, bindings", BOUND_UPDATES)
def test_bound_updates_do_what_rdflib_initbindings_do(kb, text, bindings):
    from wba_rules.kb.namespace import PREFIXES
    from wba_rules.kb.sparql import bindings_of

    before = set(kb.to_graph())
    expected = kb.to_graph()
    expected.update(text, initNs=PREFIXES, initBindings=bindings_of(bindings))
    assert set(expected) != before  # each of these updates changes something
    kb.update(text, bindings)
    after = set(kb.to_graph())
    assert after - before == set(expected) - before and before - after == before - set(expected)


def test_bound_values_in_updates_are_never_code(kb):
    before = kb.stats()
    evil = 'x" } ; DELETE WHERE { ?s ?p ?o } ; INSERT DATA { wbad:y a wba:Scene } #'
    kb.update('DELETE { ?p ?q ?o } WHERE { ?p wba:primitiveId ?id ; ?q ?o }', {"id": evil})
    assert kb.stats() == before


@pytest.mark.parametrize("text, message", [
    ("INSERT DATA { wbad:x a wba:Scene }", "single DELETE/INSERT ... WHERE"),
    ("DELETE WHERE { ?s wba:primitiveId ?id } ; DELETE WHERE { ?s wba:area ?id }", "single DELETE/INSERT"),
])
def test_bindings_need_one_update_with_a_where_clause(kb, text, message):
    with pytest.raises(QueryError, match=message):
        kb.update(text, {"id": "P001"})


@pytest.mark.parametrize("fmt", ["ttl", "nt", "jsonld"])
def test_export_and_import_round_trip(kb, tmp_path, fmt):
    path = tmp_path / f"kb.{fmt}"
    path.write_text(kb.export(fmt))
    with KnowledgeBase.open() as other:
        other.import_rdf(path)
        assert other.stats()["primitives"] == kb.stats()["primitives"]
        assert _facts(other) == _facts(kb)


def _facts(kb):
    """The asserted facts (subjects in the data namespace), as a set of triples."""
    from wba_rules.kb import DATA

    return {t for t in kb.to_graph() if str(t[0]).startswith(str(DATA))}


def test_result_formats(kb):
    result = kb.query("SELECT ?s ?a WHERE { ?s a wba:Sphere ; wba:area ?a }")
    data = result.to_json()
    assert data["head"]["vars"] == ["s", "a"]
    first = data["results"]["bindings"][0]
    assert first["s"]["type"] == "uri" and first["a"]["datatype"].endswith("#double")
    assert result.to_csv().splitlines()[0] == "s,a"
    assert kb.query("ASK { ?s a wba:Sphere }").to_json() == {"head": {}, "boolean": True}


def test_shacl_shapes_accept_the_kb_and_reject_a_broken_one(kb):
    conforms, report = kb.validate()
    assert conforms, report
    kb.update('DELETE { ?p wba:radius ?r } INSERT { ?p wba:radius "-1.0"^^xsd:double } '
              "WHERE { ?p a wba:Sphere ; wba:radius ?r }")
    conforms, report = kb.validate()
    assert not conforms and "MinExclusive" in report


def test_persistence_across_reopening(tmp_path, document):
    path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(document)
        count = kb.stats()["primitives"]
    with KnowledgeBase.open(path) as kb:
        assert kb.stats()["primitives"] == count
        kb.assert_primitives(document)
        assert kb.stats()["primitives"] == count


@pytest.mark.parametrize("text, message", [
    ("SELECT ?s WHERE {\n  ?s a wba:Plane .\n  FILTER(?x > }", "line 3"),
    ("SELECT ?s WHERE { ?s a nope:Plane }", "unknown prefix 'nope'"),
    ("SELEKT ?s WHERE { ?s ?p ?o }", "syntax error"),
])
def test_malformed_queries(kb, text, message):
    with pytest.raises(QueryError, match=message):
        kb.query(text)


def test_malformed_update(kb):
    with pytest.raises(QueryError, match="syntax error"):
        kb.update("INSERT DATTA { wbad:x a wba:Scene }")


def test_a_file_that_is_not_a_kb(tmp_path):
    path = tmp_path / "notes.sqlite"
    path.write_text("hello")
    with pytest.raises(KnowledgeBaseError, match="notes.sqlite: not a wba-rules knowledge base"):
        KnowledgeBase.open(path)
    other = tmp_path / "other.sqlite"
    sqlite3.connect(other).execute("CREATE TABLE t (x)").connection.commit()
    with pytest.raises(KnowledgeBaseError, match="no wba_meta table"):
        KnowledgeBase.open(other)
    with pytest.raises(KnowledgeBaseError) as error:
        KnowledgeBase.open(tmp_path)
    assert str(error.value) == f"{tmp_path}: is a directory, not a knowledge base file"


def test_a_newer_kb_format_is_refused(tmp_path):
    path = tmp_path / "kb.sqlite"
    KnowledgeBase.open(path).close()
    with sqlite3.connect(path) as db:
        db.execute("UPDATE wba_meta SET value = '99' WHERE key = 'format_version'")
    with pytest.raises(KnowledgeBaseError, match="format version 99 is newer"):
        KnowledgeBase.open(path)


def test_example_queries_run(kb, data_dir):
    from tests.conftest import REPO

    kb.update("INSERT DATA { wbad:h2 a wba:AffordanceHypothesis , wba:Push ; wba:confidence 0.7 ; "
              "wba:hasStatus wba:hypothesized ; wba:onPrimitive wbad:nothing }")
    for path in sorted((REPO / "examples" / "queries").glob("*.rq")):
        bindings = {"min_area": 0.5} if "support" in path.name else \
            {"primitive": rdflib.URIRef("https://w3id.org/wba-rules/data/nothing")} \
            if "of-primitive" in path.name or path.name == "grasp-points.rq" \
            else None
        result = kb.query(path.read_text(), bindings, source=str(path))
        assert result.kind == "select", path
    floors = kb.query((REPO / "examples/queries/large-support-surfaces.rq").read_text(), {"min_area": 1.5})
    assert len(floors.rows) == 1  # the floor, and nothing else that large
    waiting = kb.query((REPO / "examples/queries/awaiting-validation.rq").read_text())
    assert [str(r[0]).rsplit("/", 1)[1] for r in waiting.rows] == ["h2"]


def test_bulk_writes_store_exactly_what_owlready2s_rdflib_store_would(document):
    from wba_rules.kb.facts import scene_triples

    _, triples = scene_triples(document)
    with KnowledgeBase.open() as bulk, KnowledgeBase.open() as slow:
        bulk.assert_primitives(document)
        with slow._data:
            slow._graph.addN((s, p, o, slow._graph) for s, p, o in triples)
        assert _facts(bulk) == _facts(slow)
        assert set(triples) == _facts(bulk)  # scene_triples are the very terms rdflib reads back (plain strings plain)
        text = "SELECT ?p ?a WHERE { ?p wba:area ?a } ORDER BY ?p"
        assert bulk.query(text).rows == slow.query(text).rows
        # both writers start from the same facts module, so the facts are checked against the document too
        for name in ("coverage", "rms", "area", "inlierCount"):
            stored = {str(r[0]).rsplit("/", 1)[1]: float(r[1]) for r in
                      bulk.query(f"SELECT ?p ?v WHERE {{ ?p wba:{name} ?v }}").rows}
            key = "inlier_count" if name == "inlierCount" else name
            assert stored == {p.id: float(getattr(p, key)) for p in document.primitives}, name


def _indexes(kb):
    return sorted(kb._world.graph.db.execute("SELECT name, sql FROM sqlite_master WHERE type = 'index'"))


def test_a_large_write_rebuilds_the_indexes_it_dropped(tmp_path):
    """Over 10^4 rows in one write take the drop-and-rebuild path; the result is the same."""
    from tests.helpers import many_primitives

    from wba_rules.kb.facts import scene_triples

    document = many_primitives(1500)
    _, triples = scene_triples(document)
    with KnowledgeBase.open(tmp_path / "bulk.sqlite") as bulk, KnowledgeBase.open() as slow:
        before = _indexes(bulk)
        bulk.assert_primitives(document)
        assert _indexes(bulk) == before
        with slow._data:
            slow._graph.addN((s, p, o, slow._graph) for s, p, o in triples)
        assert _facts(bulk) == _facts(slow)
        text = 'SELECT ?a WHERE { ?p wba:primitiveId "P001234" ; wba:area ?a }'
        assert bulk.query(text).rows == slow.query(text).rows != ()


def test_a_failed_write_leaves_the_kb_as_committed(tmp_path, document, monkeypatch):
    from tests.helpers import many_primitives

    from wba_rules.kb import bulk

    path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(document)
        before, indexes = _facts(kb), _indexes(kb)
        real = bulk._indexes_rebuilt_if_larger.__exit__

        def fail_after_rebuild(self, *exc_info):
            real(self, *exc_info)
            if self.table == "datas":
                raise OSError("disk full")

        monkeypatch.setattr(bulk._indexes_rebuilt_if_larger, "__exit__", fail_after_rebuild)
        with pytest.raises(OSError):
            kb.assert_primitives(many_primitives(1500))
    with KnowledgeBase.open(path) as kb:
        assert _facts(kb) == before
        assert _indexes(kb) == indexes


def test_the_embedded_table_read_equals_the_generic_sparql_read(document):
    from tests.helpers import random_document
    from wba_rules.kb.base import FactStore

    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.assert_primitives(random_document(0, 40))
        for scene in (None, *kb.scenes()):
            fast, generic = kb.primitives(scene), FactStore.primitives(kb, scene)
            assert fast.keys() == generic.keys()
            for key in fast:
                a, b = fast[key], generic[key]
                if a.dtype == object:
                    assert [str(v) for v in a] == [str(v) for v in b], key
                else:
                    np.testing.assert_array_equal(a, b, err_msg=key)


def test_a_query_about_one_individual_runs_where_bound_queries_run(kb):
    """Naming a wbad: individual in the text routes the query to rdflib, with the native engine's answer."""
    from tests.conftest import REPO

    kb.update("INSERT DATA { wbad:h1 a wba:AffordanceHypothesis , wba:Grasp ; wba:confidence 0.8 ; "
              "wba:hasStatus wba:hypothesized ; wba:onPrimitive wbad:thing ; wba:derivedWithRuleset wbad:r }")
    text = (REPO / "examples/queries/affordances-of-primitive.rq").read_text().replace("?primitive ;", "wbad:thing ;")
    text = "\n".join(line for line in text.splitlines() if "# param:" not in line)  # nothing left to bind
    routed, native = kb.query(text), kb._native_select(text)
    assert routed.engine == "rdflib" and native.engine == "owlready2"
    assert [tuple(map(str, r)) for r in routed.rows] == [tuple(map(str, r)) for r in native.rows] != []
    assert kb.query("SELECT ?s WHERE { ?s a wba:Plane }").engine == "owlready2"  # classes only: native


def check_replace_derived(store, document) -> None:
    """FactStore.replace_derived as its docstring promises, on any store: this ruleset's hypotheses on
    these scenes and every fact of the described subjects go, then the new facts come; hypotheses of
    other rulesets, and of this one on other scenes, stay."""
    import dataclasses

    from rdflib import RDFS

    from wba_rules.kb import DATA, WBA
    from wba_rules.kb.facts import Column, SceneFacts

    ruleset, other_ruleset = f"{DATA}ruleset/check/1", f"{DATA}ruleset/other/1"
    here = store.assert_primitives(document)
    there = store.assert_primitives(dataclasses.replace(document, source={**document.source, "path": "there.xyz"}))
    on_here, on_there = (f"{scene}/{document.primitives[0].id}" for scene in (here, there))
    store.update(f"""INSERT DATA {{
      <{ruleset}> a wba:Ruleset ; rdfs:label "check" ; wba:rulesetDigest "old" .
      wbad:stale wba:onPrimitive <{on_here}> ; wba:derivedWithRuleset <{ruleset}> ; wba:confidence 0.5 .
      wbad:elsewhere wba:onPrimitive <{on_there}> ; wba:derivedWithRuleset <{ruleset}> ; wba:confidence 0.25 .
      wbad:theirs wba:onPrimitive <{on_here}> ; wba:derivedWithRuleset <{other_ruleset}> ; wba:confidence 0.75 .
    }}""")
    subjects = {name: f"{DATA}{name}" for name in ("stale", "elsewhere", "theirs", "fresh")}

    def facts_of_interest() -> set[tuple[str, str, str]]:
        wanted = ", ".join(f"<{s}>" for s in (ruleset, *subjects.values()))
        return {tuple(map(str, row)) for row in store.query(
            f"SELECT ?s ?p ?o WHERE {{ ?s ?p ?o FILTER(?s IN ({wanted})) }}").rows}

    before = facts_of_interest()
    kept = {f for f in before if f[0] in (subjects["elsewhere"], subjects["theirs"])}
    assert len(kept) == 6
    label, digest, on, with_ruleset = (str(p) for p in (RDFS.label, WBA.rulesetDigest, WBA.onPrimitive,
                                                        WBA.derivedWithRuleset))
    new = SceneFacts(ruleset, [ruleset, subjects["fresh"]], [
        Column(label, "", [0], ["check"]), Column(digest, "", [0], ["new"]),
        Column(on, None, [1], [on_here]), Column(with_ruleset, None, [1], [ruleset])])
    store.replace_derived(ruleset, [str(here)], new, [ruleset, f"{ruleset}/rule/never-stored"])
    fresh = {(subjects["fresh"], on, on_here), (subjects["fresh"], with_ruleset, ruleset)}
    assert facts_of_interest() == kept | fresh | {(ruleset, label, "check"), (ruleset, digest, "new")}
    # No scenes: no hypothesis goes, the described subjects are replaced all the same
    again = SceneFacts(ruleset, [ruleset], [Column(label, "", [0], ["check, again"])])
    store.replace_derived(ruleset, [], again, [ruleset])
    assert facts_of_interest() == kept | fresh | {(ruleset, label, "check, again")}
    # Two scenes at once: this ruleset's hypotheses on either go, the other ruleset's stay
    store.replace_derived(ruleset, [str(here), str(there)], again, [ruleset])
    theirs = {f for f in kept if f[0] == subjects["theirs"]}
    assert len(theirs) == 3 and facts_of_interest() == theirs | {(ruleset, label, "check, again")}


def test_replace_derived_removes_exactly_the_stale_derived_facts(kb, document):
    check_replace_derived(kb, document)


def test_import_reads_a_format_named_as_rdflib_names_it_whatever_the_file_is_called(kb, tmp_path):
    """An RDF/XML file saved without a suffix that says so, imported with rdflib's name for the format."""
    from rdflib.compare import isomorphic

    incoming = rdflib.Graph()
    incoming.add((rdflib.URIRef("https://w3id.org/wba-rules/data/lab"), rdflib.RDFS.label, rdflib.Literal("lab")))
    incoming.add((rdflib.URIRef("https://w3id.org/wba-rules/data/lab"), rdflib.RDFS.comment,
                  rdflib.Literal("the room, before the move")))
    path = tmp_path / "lab-notes.txt"
    path.write_text(incoming.serialize(format="xml"))
    assert kb.import_rdf(path, "xml") == 2
    back = kb.query("CONSTRUCT { wbad:lab ?p ?o } WHERE { wbad:lab ?p ?o }").graph
    assert isomorphic(back, incoming)


@pytest.mark.parametrize("text", ["SELECT ?s WHERE { ?s ?p ?o }", "ASK { ?s ?p ?o }",
                                  "CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }"])
def test_a_result_from_rdflib_keeps_the_engine_it_is_given_whatever_its_kind(text):
    from wba_rules.kb.sparql import QueryResult

    graph = rdflib.Graph()
    graph.add((rdflib.URIRef("https://example.org/a"), rdflib.RDFS.label, rdflib.Literal("a")))
    result = QueryResult.from_rdflib(graph.query(text), engine="remote")
    assert result.engine == "remote" and result.kind == ("graph" if "CONSTRUCT" in text else text.split()[0].lower())


@pytest.mark.parametrize("value, expected", [("true", True), ("1", True), (True, True), ("false", False), ("0", False),
                                             (False, False)])
def test_a_boolean_parameter_takes_the_lexical_forms_of_xsd_boolean(value, expected):
    """XML Schema 1.1 Part 2, 3.3.2: xsd:boolean's lexical space is true, false, 1 and 0."""
    with KnowledgeBase.open() as kb:
        result = kb.query("# param: flag (xsd:boolean) a switch\nSELECT ?flag WHERE { BIND(?flag AS ?was) }",
                          {"flag": value})
    assert result.rows == ((rdflib.Literal(expected),),)


def test_a_scene_is_named_by_its_content_not_by_the_order_of_its_keys(kb, document):
    """docs/formats/kb.md: the scene IRI is derived from the content (source, world_from_input, parameters, seed), so
    a hand-written file with its keys in another order is the same scene."""
    import dataclasses

    reordered = dataclasses.replace(document, source=dict(reversed(list(document.source.items()))),
                                    parameters=dict(reversed(list(document.parameters.items()))))
    assert list(reordered.source) != list(document.source) and list(reordered.parameters) != list(document.parameters)
    (scene,) = kb.scenes()
    assert str(kb.assert_primitives(reordered)) == str(scene) and len(kb.scenes()) == 1


def test_an_empty_kb_counts_zero_of_everything():
    with KnowledgeBase.open() as kb:
        stats = kb.stats()
    assert {k: stats[k] for k in ("scenes", "primitives", "planes", "cylinders", "spheres")} == dict.fromkeys(
        ("scenes", "primitives", "planes", "cylinders", "spheres"), 0)


def test_an_iri_parameter_takes_an_iri_whose_scheme_is_in_capitals():
    """RFC 3987: a scheme is letters, digits, + - . starting with a letter, of either case."""
    text = "# param: p (iri)\nSELECT ?o WHERE { ?p ?q ?o }"
    with KnowledgeBase.open() as kb:
        kb.update("INSERT DATA { <HTTPS://EXAMPLE.ORG/P1> rdfs:label 'one' }")
        rows = kb.query(text, {"p": "HTTPS://EXAMPLE.ORG/P1"}, source="q.rq").rows
        with pytest.raises(QueryError, match=r"^q\.rq: parameter p is an IRI, got '1https://example.org/p'$"):
            kb.query(text, {"p": "1https://example.org/p"}, source="q.rq")
    assert [str(o) for (o,) in rows] == ["one"]


def test_a_nan_bound_to_a_double_is_refused_naming_the_query_file():
    with KnowledgeBase.open() as kb, pytest.raises(QueryError) as error:
        kb.query("# param: x (xsd:double)\nSELECT ?s WHERE { ?s ?p ?o FILTER(?o > ?x) }", {"x": float("nan")},
                 source="q.rq")
    assert str(error.value) == "q.rq: parameter x is NaN"


def test_an_rdf_file_that_cannot_be_read_is_named_in_the_error(tmp_path):
    path = tmp_path / "broken.ttl"
    path.write_text("<a> <b> .\n")
    with KnowledgeBase.open() as kb, pytest.raises(KnowledgeBaseError) as error:
        kb.import_rdf(path)
    assert str(error.value).startswith(f"{path}: cannot read RDF: ")


def test_blank_nodes_come_back_from_the_native_engine_as_blank_nodes():
    """The ontology's lists (owl:unionOf, owl:members) are blank nodes; rdflib over the exported graph says so too."""
    query = "SELECT ?s WHERE { ?s rdf:first ?o }"
    with KnowledgeBase.open() as kb:
        assert kb.route(query) == ("owlready2", "")
        native = kb.query(query).rows
        exported = rdflib.Graph().parse(data=kb.export("nt"), format="nt")
    expected = [s for s, _, _ in exported.triples((None, rdflib.RDF.first, None))]
    assert len(native) == len(expected) > 0
    assert all(isinstance(s, rdflib.BNode) for (s,) in native) and all(isinstance(s, rdflib.BNode) for s in expected)


def test_an_update_reading_a_named_graph_is_refused_naming_its_file():
    with KnowledgeBase.open() as kb, pytest.raises(QueryError) as error:
        kb.update("DELETE { ?s ?p ?o } WHERE { GRAPH <urn:g> { ?s ?p ?o } }", source="u.ru")
    assert str(error.value) == "u.ru: GRAPH is not supported: the embedded KB is one default graph"


@pytest.mark.parametrize("declaration, message", [
    ("# param: x (xsd:double)", "q.rq: parameter x (xsd:double) is not bound: give --bind x=VALUE"),
    ("# param: x (xsd:double) smallest area in m^2",
     "q.rq: parameter x (xsd:double) is not bound: give --bind x=VALUE (smallest area in m^2)"),
])
def test_a_parameter_left_unbound_is_named_with_its_type_and_what_it_means(declaration, message):
    with KnowledgeBase.open() as kb, pytest.raises(QueryError) as error:
        kb.query(f"{declaration}\nSELECT ?s WHERE {{ ?s ?p ?o FILTER(?o > ?x) }}", source="q.rq")
    assert str(error.value) == message
