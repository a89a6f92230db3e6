"""The same KB API against a real SPARQL 1.1 Protocol server: Oxigraph on loopback."""

from __future__ import annotations

import json

import pytest

from wba_rules import KnowledgeBaseError, QueryError
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.oxigraph import free_port, serve
from wba_rules.kb.remote import RemoteKnowledgeBase
from tests.helpers import synthetic_document


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("oxigraph")) as url:
        yield url


@pytest.fixture(scope="module")
def document():
    return synthetic_document(2)


@pytest.fixture
def remote(server):
    with RemoteKnowledgeBase.open(server) as kb:
        kb.update("DELETE WHERE { ?s ?p ?o }")
        yield kb


def test_assert_and_count_remotely_without_duplicates(remote, document):
    remote.assert_primitives(document)
    first = remote.stats()
    remote.assert_primitives(document)
    assert remote.stats() == first
    assert first["scenes"] == 1 and first["primitives"] == len(document.primitives)


def test_remote_and_embedded_give_the_same_answers(remote, document):
    remote.assert_primitives(document)
    with KnowledgeBase.open() as local:
        local.assert_primitives(document)
        text = "SELECT ?p ?r WHERE { ?p a wba:Cylinder ; wba:radius ?r FILTER(?r < ?max) } ORDER BY ?p"
        there = remote.query(text, {"max": 0.1})
        here = local.query(text, {"max": 0.1})
        assert there.engine == "remote" and there.rows and [tuple(map(str, r)) for r in there.rows] == \
            [tuple(map(str, r)) for r in here.rows]
        remote_table, local_table = remote.primitives(), local.primitives()
        assert list(remote_table["iri"]) == list(local_table["iri"])
        assert (remote_table["centroid"] == local_table["centroid"]).all()


def test_remote_update_ask_and_export(remote, document):
    remote.assert_primitives(document)
    remote.update("INSERT DATA { wbad:h1 a wba:AffordanceHypothesis , wba:Hold ; wba:confidence 0.9 }")
    assert remote.query("ASK { wbad:h1 a wba:Hold }").boolean
    assert "wba-rules/data/h1" in remote.export("nt")


def test_malformed_query_is_caught_before_the_server(remote):
    with pytest.raises(QueryError, match="line 1"):
        remote.query("SELECT ?s WHERE { ?s a wba:Plane ")


def test_an_endpoint_that_is_not_there():
    url = f"http://127.0.0.1:{free_port()}"
    with pytest.raises(KnowledgeBaseError) as error:
        RemoteKnowledgeBase.open(url)
    # the endpoint, and why the connection failed (the OS's words, not urllib's wrapper around them)
    message = str(error.value)
    assert message.startswith(f"{url}/query: cannot reach the SPARQL endpoint: [Errno ") and "urlopen" not in message


@pytest.mark.parametrize("url, query, update", [
    ("http://h:1", "http://h:1/query", "http://h:1/update"),
    ("http://h:1/", "http://h:1/query", "http://h:1/update"),  # a trailing slash adds no empty path segment
    ("https://h/sparql/query", "https://h/sparql/query", "https://h/sparql/update"),
    ("http://h/DATASETX/", "http://h/DATASETX/query", "http://h/DATASETX/update"),  # only the slash goes
])
def test_the_endpoints_derived_from_a_url(url, query, update):
    kb = RemoteKnowledgeBase(url)
    assert (kb.location, kb._update_endpoint) == (query, update)


@pytest.mark.parametrize("query, update", [("", None), ("ftp://h/query", None), ("http://h/query", ""),
                                           ("http://h/query", "h/update")])
def test_an_endpoint_that_is_no_http_url_is_refused_naming_it(query, update):
    with pytest.raises(KnowledgeBaseError) as error:
        RemoteKnowledgeBase(query, update)
    named = query if update is None else update
    assert str(error.value) == f"{named or repr(named)}: not an http(s) URL of a SPARQL endpoint"


def test_cli_against_the_endpoint(server, tmp_path, document, capsys):
    from wba_rules.cli.main import main
    from wba_rules.perception.records import write_primitives

    path = tmp_path / "p.json"
    write_primitives(document, path)
    with RemoteKnowledgeBase.open(server) as kb:
        kb.update("DELETE WHERE { ?s ?p ?o }")
    assert main(["kb", "assert", str(path), "--endpoint", server]) == 0
    capsys.readouterr()
    assert main(["kb", "stats", "--endpoint", server, "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["primitives"] == len(document.primitives)
    assert main(["query", "--endpoint", server, "SELECT ?s WHERE { ?s a wba:Sphere }", "--format", "csv"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3  # header and the two balls


def test_the_remote_store_checks_bound_values_as_the_embedded_one_does(remote):
    from tests.conftest import REPO

    text = (REPO / "examples" / "queries" / "large-support-surfaces.rq").read_text()
    with pytest.raises(QueryError, match="min_area .xsd:double. is not bound"):
        remote.query(text)
    with pytest.raises(QueryError, match="no variable \\?nope"):
        remote.query(text, {"min_area": 0.1, "nope": 1})
    assert remote.query(text, {"min_area": 0.1}).kind == "select"



@pytest.mark.parametrize("text, bindings, message", [
    ("INSERT DATA { wbad:x a wba:Scene }", {"id": "P001"},
     "bound values apply to a single DELETE/INSERT ... WHERE update"),
    ("INSERT DATTA { wbad:x a wba:Scene }", None, None),
    ("DELETE DATA { _:b wba:area 1 }", None, "a blank node in DELETE DATA is not allowed"),
])
def test_the_remote_store_refuses_the_updates_the_embedded_one_does_naming_their_file(remote, text, bindings, message):
    with KnowledgeBase.open() as local, pytest.raises(QueryError) as here:
        local.update(text, bindings, source="fix.ru")
    with pytest.raises(QueryError) as there:
        remote.update(text, bindings, source="fix.ru")
    assert str(there.value) == str(here.value)
    assert str(there.value).startswith("fix.ru: ") and (message is None or str(there.value) == f"fix.ru: {message}")


def test_requests_are_sparql_protocol_posts_with_its_media_types():
    """SPARQL 1.1 Protocol 2.1.3 and 2.2.2: a query POSTed directly is application/sparql-query, an update
    application/sparql-update; the results are asked for in the formats the store parses."""
    import http.server
    import threading

    seen = []

    class Endpoint(http.server.BaseHTTPRequestHandler):
        def do_POST(self):
            body = self.rfile.read(int(self.headers["Content-Length"])).decode("utf-8")
            seen.append((self.path, self.headers["Content-Type"], self.headers["Accept"]))
            if self.path == "/update":
                kind, data = None, b""
            elif "CONSTRUCT {" in body:
                kind, data = "application/n-triples", b""
            elif "ASK {" in body:
                kind, data = "application/sparql-results+json", b'{"head": {}, "boolean": true}'
            else:
                kind, data = "application/sparql-results+json", b'{"head": {"vars": ["s"]}, "results": ' \
                    b'{"bindings": []}}'
            self.send_response(200 if data or kind else 204)
            if kind:
                self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, *args):
            pass

    endpoint = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Endpoint)
    threading.Thread(target=endpoint.serve_forever, daemon=True).start()
    try:
        with RemoteKnowledgeBase.open(f"http://127.0.0.1:{endpoint.server_port}") as kb:  # an ASK first
            assert kb.query("SELECT ?s WHERE { ?s ?p ?o }").rows == ()
            assert len(kb.query("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }").graph) == 0
            kb.update("INSERT DATA { wbad:x a wba:Scene }")
    finally:
        endpoint.shutdown()
        endpoint.server_close()
    results = ("/query", "application/sparql-query", "application/sparql-results+json")
    assert seen == [results, results, ("/query", "application/sparql-query", "application/n-triples"),
                    ("/update", "application/sparql-update", "*/*")]


def test_serving_without_oxigraph_installed_says_how_to_install_it(monkeypatch, tmp_path):
    import sys
    import tomllib

    from tests.conftest import REPO

    extra = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    (requirement,) = [r for r in extra if r.startswith("oxigraph")]  # the version range the tests install
    monkeypatch.setattr(sys, "executable", str(tmp_path / "python"))
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(KnowledgeBaseError) as error, serve(tmp_path / "data"):
        pass
    assert str(error.value) == f"oxigraph: the oxigraph server is not installed: pip install '{requirement}'"


# ----------------------------------------------------------------------------- documents and hypotheses
def test_a_document_survives_the_remote_store_field_by_field(remote, document, tmp_path):
    import dataclasses

    from tests.property.test_kb_document_round_trip import check_columns
    from wba_rules.perception.records import read_primitives, write_primitives

    # nulls and keys left out as well as values: a second scene, with another key
    sparse = dataclasses.replace(document, source={"path": None, "points": document.source["points"], "width": None},
                                 frame={"detail": "a \"quoted\"\\ detail\nover two lines, é 😀"}, seed=None)
    for doc in (document, sparse):
        first = tmp_path / "first.json"
        write_primitives(doc, first)
        scene = remote.assert_primitives(read_primitives(first))
        back = remote.document(scene)
        assert back.to_json() == doc.to_json()
        write_primitives(back, tmp_path / "second.json")
        assert (tmp_path / "second.json").read_bytes() == first.read_bytes()
        check_columns(remote.primitives(scene), doc)
    with pytest.raises(KnowledgeBaseError, match="has 2 scenes"):
        remote.document()


def test_random_documents_survive_the_remote_store(server):
    from hypothesis import given, settings

    from tests.strategies import documents

    @settings(max_examples=30)
    @given(documents())
    def check(doc):
        with RemoteKnowledgeBase.open(server) as kb:
            kb.update("DELETE WHERE { ?s ?p ?o }")
            scene = kb.assert_primitives(doc)
            assert kb.document().to_json() == doc.to_json()  # the one scene, found without its name
            assert kb.document(scene).to_json() == doc.to_json()

    check()


def test_kb_primitives_against_the_endpoint(server, tmp_path, document, capsys):
    from wba_rules.cli.main import main
    from wba_rules.perception.records import write_primitives

    path = tmp_path / "p.json"
    write_primitives(document, path)
    with RemoteKnowledgeBase.open(server) as kb:
        kb.update("DELETE WHERE { ?s ?p ?o }")
    assert main(["kb", "assert", str(path), "--endpoint", server]) == 0
    capsys.readouterr()
    assert main(["kb", "primitives", "--endpoint", server, "-o", str(tmp_path / "back.json")]) == 0
    assert (tmp_path / "back.json").read_bytes() == path.read_bytes()
    assert main(["kb", "primitives", "--endpoint", server, "--scene", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"wba: error: {server}/query: no scene 'nope'") and "\n" not in err


def test_hypotheses_survive_the_remote_store(remote, document):
    from tests.property.test_hypotheses_kb_round_trip import GENERATED_AT, RULESETS, check_hypotheses
    from wba_rules.rules import derive_into

    remote.assert_primitives(document)
    derivation = derive_into(remote, RULESETS["armar3"], generated_at=GENERATED_AT)
    assert check_hypotheses(remote, derivation, document) == len(derivation) > 0


def test_remote_replace_derived_removes_exactly_the_stale_derived_facts(remote, document):
    from tests.integration.test_kb import check_replace_derived

    check_replace_derived(remote, document)


def test_remote_primitives_are_the_embedded_stores_columns_to_the_dtype(remote, document):
    """Code written against one store's table (a longer id written into the id column, say) works on the other."""
    import numpy as np

    with KnowledgeBase.open() as local:
        for _ in range(2):  # empty, then with a scene
            there, here = remote.primitives(), local.primitives()
            assert there.keys() == here.keys()
            for key in here:
                assert (there[key].dtype, there[key].shape) == (here[key].dtype, here[key].shape), key
                if here[key].dtype == object:
                    assert [str(v) for v in there[key]] == [str(v) for v in here[key]], key
                else:
                    np.testing.assert_array_equal(there[key], here[key], err_msg=key)
            remote.assert_primitives(document)
            local.assert_primitives(document)


def test_remote_export_refuses_a_format_it_cannot_write_and_keeps_every_double(remote, document):
    import rdflib

    remote.assert_primitives(document)
    with pytest.raises(KnowledgeBaseError) as error:
        remote.export("xml")
    assert str(error.value) == "unknown export format 'xml': expected one of ttl, nt, jsonld"
    # rdflib writes doubles in Turtle with six digits unless told otherwise, N-Triples in full
    exact = set(rdflib.Graph().parse(data=remote.export("nt"), format="nt"))
    assert any(str(o) == repr(document.primitives[0].area) for _, _, o in exact)
    assert set(rdflib.Graph().parse(data=remote.export("ttl"), format="turtle")) == exact


def test_remote_align_adds_the_module_once_beside_other_ontologies(remote):
    """Beside the wba ontology's header (as an endpoint shared with other tools holds it), the alignment is added
    whole, and adding it again changes nothing."""
    import rdflib
    from rdflib.compare import isomorphic

    from wba_rules.kb import ONTOLOGY_IRI
    from wba_rules.kb.base import alignment_file

    remote.update(f"INSERT DATA {{ <{ONTOLOGY_IRI}> a owl:Ontology }}")
    iri, path = alignment_file("soma")
    assert remote.align("soma") == iri
    everything = "CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }"
    held = remote.query(everything).graph
    held.remove((rdflib.URIRef(ONTOLOGY_IRI), None, None))
    assert isomorphic(held, rdflib.Graph().parse(path, format="turtle"))
    count = len(remote.query(everything).graph)
    assert remote.align("soma") == iri and len(remote.query(everything).graph) == count


def test_describe_on_the_remote_store_gives_the_resources_triples_as_a_graph(remote, document):
    remote.assert_primitives(document)
    (iri,) = remote.query("SELECT ?p WHERE { ?p wba:primitiveId 'P000' } LIMIT 1").rows[0]
    described = remote.query(f"DESCRIBE <{iri}>")
    expected = remote.query(f"CONSTRUCT {{ <{iri}> ?p ?o }} WHERE {{ <{iri}> ?p ?o }}").graph
    assert described.kind == "graph" and len(expected) > 5
    assert set(expected) <= set(described.graph)


# the prefixes docs/guide/knowledge-base.md says a query may use, and the namespaces each names
PREDECLARED = {"wba": "https://w3id.org/wba-rules/ontology#", "wbad": "https://w3id.org/wba-rules/data/",
               "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#", "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
               "owl": "http://www.w3.org/2002/07/owl#", "xsd": "http://www.w3.org/2001/XMLSchema#",
               "prov": "http://www.w3.org/ns/prov#", "soma": "http://www.ease-crc.org/ont/SOMA.owl#",
               "dul": "http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#"}


@pytest.mark.parametrize("text", ["CONSTRUCT { ?p a wba:Sphere ; wba:radius ?r } WHERE { ?p a wba:Sphere ; "
                                  "wba:radius ?r }", "DESCRIBE ?p WHERE { ?p a wba:Sphere }"])
def test_a_graph_result_names_its_terms_with_the_predeclared_prefixes_on_either_store(remote, document, text):
    """A graph result is printed as Turtle (`wba query` with CONSTRUCT): with the prefixes the query could use, bound
    to their namespaces, whichever store answered."""
    remote.assert_primitives(document)
    with KnowledgeBase.open() as local:
        local.assert_primitives(document)
        for store in (remote, local):
            result = store.query(text)
            assert result.engine == ("remote" if store is remote else "rdflib")
            bound = {name: str(iri) for name, iri in result.graph.namespaces()}
            assert {name: bound.get(name) for name in PREDECLARED} == PREDECLARED, store
            turtle = result.to_table()
            assert "@prefix wba: <https://w3id.org/wba-rules/ontology#> ." in turtle and " a wba:Sphere " in turtle


def test_json_results_from_the_remote_store_keep_each_kind_of_term(remote):
    """SPARQL 1.1 Query Results JSON Format ("Encoding RDF terms"), as the remote store writes what the endpoint
    answered."""
    remote.update('INSERT DATA { wbad:a wba:segment [ rdfs:label "chat"@fr , "x" ; wba:area 1.5 ] }')
    text = ("SELECT ?s ?b ?label ?area ?none WHERE { ?s wba:segment ?b . ?b rdfs:label ?label ; wba:area ?area "
            "OPTIONAL { ?b wba:radius ?none } } ORDER BY ?label")
    data = remote.query(text).to_json()
    assert data["head"] == {"vars": ["s", "b", "label", "area", "none"]}
    first, second = data["results"]["bindings"]
    assert first["s"] == {"type": "uri", "value": "https://w3id.org/wba-rules/data/a"}
    assert first["label"] == {"type": "literal", "value": "chat", "xml:lang": "fr"}
    assert second["label"] == {"type": "literal", "value": "x"}
    assert first["area"] == {"type": "literal", "value": "1.5", "datatype": "http://www.w3.org/2001/XMLSchema#decimal"}
    assert first["b"]["type"] == "bnode" and set(first["b"]) == {"type", "value"} and first["b"] == second["b"]
    assert "none" not in first and "none" not in second


def test_an_endpoint_that_refuses_a_request_is_quoted_naming_what_was_sent(document):
    """SPARQL 1.1 Protocol 2.1.4 and 2.2.4: a request the service cannot parse is HTTP 400, another failure a 5xx; the
    error gives the first line the service sent, or the status's reason phrase when it sent nothing, after the name of
    what was sent: the file, or the command's own update (assert, derive)."""
    import http.server
    import threading

    from wba_rules import QuerySyntaxError
    from wba_rules.kb.base import alignment_file
    from wba_rules.kb.facts import Column, SceneFacts

    class Refusing(http.server.BaseHTTPRequestHandler):
        def do_POST(self):
            asked = self.rfile.read(int(self.headers["Content-Length"]))
            status, body = (400, b"") if self.path == "/query" else (500, b"the store is read-only\xff\nas configured")
            if b"ASK" in asked:  # align asks first whether the module is there: no
                status, body = 200, b'{"head": {}, "boolean": false}'
            self.send_response(status)
            if status == 200:
                self.send_header("Content-Type", "application/sparql-results+json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    endpoint = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Refusing)
    threading.Thread(target=endpoint.serve_forever, daemon=True).start()
    refused = "the endpoint refused it (HTTP 500): the store is read-only\ufffd"  # a byte that is no UTF-8, replaced
    try:
        kb = RemoteKnowledgeBase(f"http://127.0.0.1:{endpoint.server_port}")
        with pytest.raises(QuerySyntaxError) as error:
            kb.query("SELECT ?s WHERE { ?s ?p ?o }", source="q.rq")
        assert str(error.value) == "q.rq: the endpoint refused it (HTTP 400): Bad Request"
        calls = [(lambda: kb.update("INSERT DATA { wbad:x a wba:Scene }", source="u.ru"), f"u.ru: {refused}"),
                 (lambda: kb.assert_primitives(document), f"assert: {refused}"),
                 (lambda: kb.replace_derived("urn:r", ["urn:s"], SceneFacts("urn:r", ["urn:r"], [
                     Column("urn:p", "", [0], ["x"])]), []), f"derive: {refused}"),
                 (lambda: kb.align("soma"), f"{alignment_file('soma')[1]}: {refused}")]
        for call, message in calls:
            with pytest.raises(QueryError) as error:
                call()
            assert type(error.value) is QueryError and str(error.value) == message
    finally:
        endpoint.shutdown()
        endpoint.server_close()


def test_the_remote_store_names_the_kind_of_text_when_no_file_is_given_and_exports_turtle_by_default(remote):
    import rdflib

    from tests.conftest import REPO

    text = (REPO / "examples" / "queries" / "large-support-surfaces.rq").read_text()
    with pytest.raises(QueryError) as error:
        remote.query(text)
    assert str(error.value).startswith("query: parameter min_area (xsd:double) is not bound")
    with pytest.raises(QueryError) as error:
        remote.update("INSERT DATA { wbad:x a wba:Scene }", {"id": "P001"})
    assert str(error.value) == "update: bound values apply to a single DELETE/INSERT ... WHERE update"
    remote.update('INSERT DATA { wbad:x a wba:Scene ; wba:area "0.123456789"^^xsd:double }')
    exported = rdflib.Graph().parse(data=remote.export(), format="turtle")
    assert set(exported) == set(rdflib.Graph().parse(data=remote.export("nt"), format="nt"))


def test_grasp_points_survive_the_remote_store_and_asserting_again_replaces_them(remote, document):
    import dataclasses

    remote.assert_primitives(document)
    with KnowledgeBase.open() as local:
        local.assert_primitives(document)
        assert remote.grasp_points() == local.grasp_points() and len(remote.grasp_points()) > 10
    fewer = dataclasses.replace(document, primitives=tuple(
        dataclasses.replace(p, grasp_points=p.grasp_points[-1:]) for p in document.primitives))
    remote.assert_primitives(fewer)
    assert remote.document().to_json() == fewer.to_json()
    count = remote.query("SELECT (COUNT(?g) AS ?n) WHERE { ?g a wba:GraspPoint }").rows[0][0].toPython()
    assert count == len(document.primitives)
