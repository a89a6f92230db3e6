"""Bound values as BINDs: where they go, and what they never touch."""

from __future__ import annotations

import pytest
from rdflib import URIRef

from wba_rules import QueryError
from wba_rules.kb.sparql import check_query, declared_parameters, with_bindings


def test_binds_open_the_outermost_where_group():
    text = 'SELECT ?p WHERE { ?p wba:area ?a FILTER(?a > ?min) }'
    out = with_bindings(text, {"min": 0.5, "type": URIRef("https://example.org/T")})
    assert out.startswith('SELECT ?p WHERE { BIND("0.5"^^<http://www.w3.org/2001/XMLSchema#double> AS ?min)'
                          ' BIND(<https://example.org/T> AS ?type) ')
    check_query(out)


@pytest.mark.parametrize("decoy", ['"WHERE {"', "'where {'", '"""a\nWHERE { b"""', "# WHERE {\n",
                                   "<http://x/WHERE{>"])
def test_strings_iris_and_comments_are_skipped(decoy):
    text = f"SELECT ?p {decoy} WHERE {{ ?p ?q ?o }}" if decoy.startswith("#") else \
        f"SELECT ?p WHERE {{ ?p ?q {decoy} }}"
    out = with_bindings(text, {"q": 1})
    if decoy.startswith("#"):
        assert out.index("BIND") > out.index("\n")  # not inside the comment
    else:
        assert out.index("BIND") < out.index(decoy)
    assert out.count("BIND") == 1


def test_no_bindings_leave_the_text_alone():
    assert with_bindings("ASK { ?s ?p ?o }", {}) == "ASK { ?s ?p ?o }"


@pytest.mark.parametrize("source, named", [(("q.rq",), "q.rq"), ((), "query")])
def test_bindings_need_a_where_clause(source, named):
    """The error names the file, or the kind of text (as check_query does) when no file is given."""
    with pytest.raises(QueryError) as error:
        with_bindings("ASK { ?s ?p ?o }", {"s": 1}, *source)
    assert str(error.value) == f"{named}: bound values need an explicit WHERE {{ ... }} to bind into"


@pytest.mark.parametrize("source, named", [(("q.rq",), "q.rq"), ((), "query")])
def test_a_parameter_of_an_unknown_type_names_its_line_and_the_types_there_are(source, named):
    # the types docs/guide/knowledge-base.md lists for # param:
    text = "# Areas.\n# param: min_area (xsd:float) smallest area\nSELECT ?p WHERE { ?p wba:area ?a }"
    with pytest.raises(QueryError) as error:
        declared_parameters(text, *source)
    assert str(error.value) == f"{named}: line 2: parameter min_area: unknown type 'xsd:float' (expected one of " \
                               "xsd:double, xsd:decimal, xsd:integer, xsd:string, xsd:boolean, iri)"


def test_an_evil_string_stays_one_literal():
    out = with_bindings("SELECT ?s WHERE { ?s wba:primitiveId ?id }", {"id": 'x" ) } DROP ALL #'})
    assert 'BIND("x\\" ) } DROP ALL #" AS ?id)' in out
    check_query(out)


def test_a_dataset_clause_is_refused_as_the_query_when_no_file_is_named():
    from wba_rules.kb.sparql import refuse_datasets

    with pytest.raises(QueryError) as error:
        refuse_datasets(check_query("SELECT * FROM <urn:x> WHERE { ?s ?p ?o }"))
    assert str(error.value) == "query: FROM and FROM NAMED are not supported: the embedded KB is one default graph"


def test_a_graph_pattern_is_refused_in_full():
    from wba_rules.kb.sparql import refuse_datasets

    with pytest.raises(QueryError) as error:
        refuse_datasets(check_query("SELECT * WHERE { GRAPH <urn:g> { ?s ?p ?o } }"), "q.rq")
    assert str(error.value) == "q.rq: GRAPH is not supported: the embedded KB is one default graph"


def test_a_query_file_that_cannot_be_opened_says_why(tmp_path):
    from wba_rules.kb.sparql import read_sparql_file

    path = tmp_path / ("q" * 300 + ".rq")  # longer than a file name may be (ENAMETOOLONG)
    with pytest.raises(QueryError) as error:
        read_sparql_file(path)
    assert str(error.value) == f"{path}: cannot read: File name too long"


# ----------------------------------------------------------------------------- every message, with the file it names
def _message(call, *args, **kwargs) -> str:
    with pytest.raises(QueryError) as error:
        call(*args, **kwargs)
    return str(error.value)


def test_each_check_names_the_kind_of_text_when_no_file_is_given():
    """The default source of every check: "query" for a query, "update" for an update (as the CLI says for text
    given on its command line)."""
    from wba_rules.kb.sparql import (check_bindable_update, check_update, checked_bindings, refuse_update_datasets,
                                     read_sparql_file)

    assert _message(check_query, "SELEKT ?s WHERE { ?s ?p ?o }").startswith("query: line 1, column 1: syntax error: ")
    assert _message(check_update, "INSERT DATTA { wbad:x a wba:Scene }").startswith(
        "update: line 1, column 1: syntax error: ")
    assert _message(check_bindable_update, "INSERT DATA { wbad:x a wba:Scene }", {"id": "P001"}) == \
        "update: bound values apply to a single DELETE/INSERT ... WHERE update"
    assert _message(refuse_update_datasets, check_update("LOAD <http://example.org/x>")) == \
        "update: LOAD is not supported: the KB does not fetch documents (use wba kb import)"
    assert _message(checked_bindings, check_query("SELECT ?p WHERE { ?p a wba:Plane }"), {"x y": 1}) == \
        "query: --bind 'x y': not a variable name"
    assert _message(read_sparql_file, "/nonexistent/q.rq") == "/nonexistent/q.rq: no such query file"


def test_a_syntax_error_names_its_file_line_and_column():
    # the end of the text: line 2, one column past its 17 characters
    message = _message(check_query, "SELECT ?s\nWHERE { ?s ?p ?o ", "q.rq")
    assert message.startswith("q.rq: line 2, column 18: syntax error: Expected ") and "\n" not in message


def test_an_unknown_prefix_is_named_with_the_predeclared_ones():
    # the prefixes docs/guide/knowledge-base.md lists as predeclared
    assert _message(check_query, "SELECT ?s WHERE { ?s a nope:Plane }") == \
        "query: unknown prefix 'nope' (predeclared: wba, wbad, rdf, rdfs, owl, xsd, prov, soma, dul)"


@pytest.mark.parametrize("error, message", [(ValueError("a semantic error\nand its detail"), "a semantic error"),
                                            (ValueError(), "ValueError")])
def test_another_parser_failure_is_its_first_line_or_its_kind(monkeypatch, error, message):
    from wba_rules.kb import sparql

    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(sparql, "prepareQuery", fail)
    monkeypatch.setattr(sparql, "prepareUpdate", fail)
    text = f"SELECT ?s WHERE {{ ?s ?p ?o }} # {message}"  # a text not prepared before (the parse is cached)
    assert _message(sparql.check_query, text, "q.rq") == f"q.rq: invalid SPARQL: {message}"
    assert _message(sparql.check_update, "DELETE WHERE { ?s ?p ?o }", "u.ru") == f"u.ru: invalid SPARQL: {message}"


@pytest.mark.parametrize("content, kind, message", [
    (b"SELECT ?s WHERE { ?s rdfs:label \"caf\xe9\" }", "query",
     "not UTF-8 text (byte 36): a SPARQL query file must be UTF-8"),  # the offset of \xe9, from 0
    (b"\xffDELETE WHERE { ?s ?p ?o }", "update", "not UTF-8 text (byte 0): a SPARQL update file must be UTF-8"),
    (None, "update", "no such update file"),
    ("folder", "update", "is a directory, not an update file"),
    ("folder", "query", "is a directory, not a query file"),
])
def test_a_sparql_file_that_cannot_be_read_is_named_with_why(tmp_path, content, kind, message):
    from wba_rules.kb.sparql import read_sparql_file

    path = tmp_path / "f.ru"
    if content == "folder":
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    assert _message(read_sparql_file, path, kind) == f"{path}: {message}"


@pytest.mark.parametrize("update, message", [
    # SPARQL 1.1 Query, 19.6 and notes 8 and 9: no blank nodes where an update deletes
    ("DELETE WHERE { _:b wba:area ?o }", "a blank node in DELETE WHERE is not allowed"),
    ("DELETE { _:b wba:area ?o } WHERE { ?s wba:area ?o }", "a blank node in a DELETE template is not allowed"),
    ("DELETE DATA { _:b wba:area 1 }", "a blank node in DELETE DATA is not allowed"),
    ("INSERT DATA { wbad:s wba:area ?x }", "a variable in INSERT DATA: data blocks hold terms only"),
    ("DELETE DATA { ?s wba:area 1 }", "a variable in DELETE DATA: data blocks hold terms only"),
    # inside a GRAPH block of the data too (QuadData)
    ("DELETE DATA { GRAPH <http://g> { _:b wba:area 1 } }", "a blank node in DELETE DATA is not allowed"),
    ("INSERT DATA { GRAPH <http://g> { wbad:s wba:area ?x } }",
     "a variable in INSERT DATA: data blocks hold terms only"),
    ("INSERT DATA { GRAPH ?g { wbad:s wba:area 1 } }", "a variable in INSERT DATA: data blocks hold terms only"),
])
def test_updates_the_grammar_forbids_are_refused_naming_their_file(update, message):
    from wba_rules.kb.sparql import check_update

    assert _message(check_update, update, "fix.ru") == f"fix.ru: {message}"


@pytest.mark.parametrize("update, message", [
    ("ADD DEFAULT TO <http://g>", "ADD is not supported: the embedded KB is one default graph"),
    ("MOVE DEFAULT TO <http://g>", "MOVE is not supported: the embedded KB is one default graph"),
    ("COPY DEFAULT TO <http://g>", "COPY is not supported: the embedded KB is one default graph"),
    ("CREATE GRAPH <http://g>", "CREATE is not supported: the embedded KB is one default graph"),
    ("DROP SILENT NAMED", "DROP of a named graph is not supported: the embedded KB is one default graph"),
    ("CLEAR GRAPH <http://g>", "CLEAR of a named graph is not supported: the embedded KB is one default graph"),
    ("LOAD <http://example.org/x>", "LOAD is not supported: the KB does not fetch documents (use wba kb import)"),
    ("WITH <http://g> DELETE { ?s ?p ?o } WHERE { ?s ?p ?o }",
     "WITH and USING are not supported: the embedded KB is one default graph"),
    ("DELETE { ?s ?p ?o } USING <http://g> WHERE { ?s ?p ?o }",
     "WITH and USING are not supported: the embedded KB is one default graph"),
    ("INSERT { GRAPH <http://g> { ?s ?p ?o } } WHERE { ?s ?p ?o }",
     "GRAPH is not supported: the embedded KB is one default graph"),
    ("DELETE { GRAPH <http://g> { ?s ?p ?o } } WHERE { ?s ?p ?o }",
     "GRAPH is not supported: the embedded KB is one default graph"),
    ("DELETE WHERE { GRAPH <http://g> { ?s ?p ?o } }", "GRAPH is not supported: the embedded KB is one default graph"),
    ("DELETE { ?s ?p ?o } WHERE { GRAPH ?g { ?s ?p ?o } }",
     "GRAPH is not supported: the embedded KB is one default graph"),
    ("DELETE { ?s ?p ?o } WHERE { SERVICE <http://example.org/sparql> { ?s ?p ?o } }",
     "SERVICE is not supported: an update of the KB reads the KB only"),
])
def test_each_update_the_embedded_kb_cannot_run_is_refused_in_full_naming_its_file(update, message):
    from wba_rules import UnsupportedQueryError
    from wba_rules.kb.sparql import check_update, refuse_update_datasets

    with pytest.raises(UnsupportedQueryError) as error:
        refuse_update_datasets(check_update(update), "fix.ru")
    assert str(error.value) == f"fix.ru: {message}"


def test_a_service_pattern_is_refused_in_full():
    from wba_rules.kb.sparql import refuse_datasets

    text = "SELECT * WHERE { ?s ?p ?o SERVICE <http://example.org/sparql> { ?s ?p ?o } }"
    assert _message(refuse_datasets, check_query(text), "q.rq") == \
        "q.rq: SERVICE is not supported: a query of the KB reads the KB only"
    assert _message(refuse_datasets, check_query("SELECT * FROM NAMED <urn:x> WHERE { ?s ?p ?o }"), "q.rq") == \
        "q.rq: FROM and FROM NAMED are not supported: the embedded KB is one default graph"


# ----------------------------------------------------------------------------- bound values
TYPED = ("# param: n (xsd:integer) a count\n# param: x (xsd:double)\n# param: d (xsd:decimal)\n"
         "# param: flag (xsd:boolean)\n# param: p (iri)\n# param: s\n"
         "SELECT ?p WHERE { ?p wba:inlierCount ?n ; wba:area ?x ; wba:length ?d ; wba:flag ?flag ; wba:label ?s }")
GOOD = {"n": 2, "x": 0.5, "d": "0.25", "flag": "true", "p": "https://example.org/p", "s": "a"}


@pytest.mark.parametrize("name, value, message", [
    # the types docs/guide/knowledge-base.md gives for # param:, and what a user reads for a value of another
    ("n", "1.5", "parameter n is xsd:integer, got '1.5'"),
    ("x", "big", "parameter x is xsd:double, got 'big'"),
    ("d", "one", "parameter d is xsd:decimal, got 'one'"),
    ("x", URIRef("https://example.org/x"), "parameter x is xsd:double, got the IRI <https://example.org/x>"),
    ("s", URIRef("https://example.org/s"), "parameter s is xsd:string, got the IRI <https://example.org/s>"),
    ("d", "nan", "parameter d is NaN"),
    ("x", float("nan"), "parameter x is NaN"),
    ("flag", "yes", "parameter flag is xsd:boolean, got 'yes'"),
    ("p", 12, "parameter p is an IRI, got 12"),
    ("p", "a b", "parameter p is an IRI, got 'a b'"),
    ("p", URIRef("a b"), "--bind p: 'a b' is not a valid IRI"),
    ("nope", 1, "--bind nope: the query has no variable ?nope; it declares n, x, d, flag, p, s"),
    ("$x y", 1, "--bind 'x y': not a variable name"),
])
def test_each_bad_bound_value_is_one_line_naming_the_query_file(name, value, message):
    from wba_rules.kb.sparql import checked_bindings

    bindings = {**GOOD, name: value}
    assert _message(checked_bindings, check_query(TYPED), bindings, "q.rq", TYPED) == f"q.rq: {message}"


def test_an_iri_bound_to_an_undeclared_variable_must_be_valid():
    from wba_rules.kb.sparql import checked_bindings

    prepared = check_query("SELECT ?p WHERE { ?p wba:onPrimitive ?q }")
    assert _message(checked_bindings, prepared, {"q": URIRef("a b")}, "q.rq") == \
        "q.rq: --bind q: 'a b' is not a valid IRI"
    assert _message(checked_bindings, prepared, {"?q": URIRef("urn:x y")}) == \
        "query: --bind q: 'urn:x y' is not a valid IRI"
    assert checked_bindings(prepared, {"?q": URIRef("urn:x")}) == {"q": URIRef("urn:x")}


# ----------------------------------------------------------------------------- result formats
XSD_DOUBLE = "http://www.w3.org/2001/XMLSchema#double"


def _every_kind_of_term():
    from rdflib import BNode, Literal

    from wba_rules.kb.sparql import QueryResult

    variables = ("iri", "plain", "lang", "typed", "blank", "unbound")
    row = (URIRef("https://example.org/a"), Literal("x, \"y\""), Literal("chat", lang="fr"),
           Literal("1.5", datatype=URIRef(XSD_DOUBLE)), BNode("b0"), None)
    return QueryResult("select", variables, (row,))


def test_json_results_write_each_kind_of_term_as_the_sparql_results_json_format_says():
    """SPARQL 1.1 Query Results JSON Format, "Encoding RDF terms": an IRI is {"type": "uri"}, a literal
    {"type": "literal"} with "xml:lang" or "datatype", a blank node {"type": "bnode"}; an unbound variable has no
    member in its solution."""
    import io
    import json

    from rdflib.query import Result

    result = _every_kind_of_term()
    data = result.to_json()
    assert data == {"head": {"vars": ["iri", "plain", "lang", "typed", "blank", "unbound"]}, "results": {"bindings": [{
        "iri": {"type": "uri", "value": "https://example.org/a"},
        "plain": {"type": "literal", "value": "x, \"y\""},
        "lang": {"type": "literal", "value": "chat", "xml:lang": "fr"},
        "typed": {"type": "literal", "value": "1.5", "datatype": XSD_DOUBLE},
        "blank": {"type": "bnode", "value": "b0"}}]}}
    # and another reader of the format (rdflib's) gets the same terms back
    back = Result.parse(io.StringIO(json.dumps(data)), format="json")
    assert [tuple(r) for r in back] == list(result.rows)


def test_csv_results_write_each_kind_of_term_as_the_sparql_results_csv_format_says():
    """SPARQL 1.1 Query Results CSV and TSV Formats, "CSV Terms": IRIs without brackets, blank nodes as _:label,
    literals as their lexical form, an unbound variable as an empty field; fields quoted as RFC 4180 quotes them."""
    import csv

    lines = _every_kind_of_term().to_csv().splitlines()
    assert lines[1] == 'https://example.org/a,"x, ""y""",chat,1.5,_:b0,'
    assert list(csv.reader(lines)) == [["iri", "plain", "lang", "typed", "blank", "unbound"],
                                       ["https://example.org/a", 'x, "y"', "chat", "1.5", "_:b0", ""]]


def test_a_table_shows_each_term_as_a_user_pastes_it_back_and_an_unbound_value_as_nothing():
    from rdflib import BNode, Literal

    from wba_rules.kb.sparql import QueryResult

    rows = ((URIRef("https://w3id.org/wba-rules/ontology#Plane"), BNode("b0"), Literal(0.123456), None),
            (URIRef("https://example.org/a b"), Literal("x"), Literal("2.5", datatype=URIRef(XSD_DOUBLE)), None))
    table = QueryResult("select", ("t", "v", "n", "none"), rows).to_table()
    assert table.splitlines() == ["t                          v     n       none",
                                  "-------------------------  ----  ------  ----",
                                  "wba:Plane                  _:b0  0.1235",
                                  "<https://example.org/a b>  x     2.5",
                                  "(2 rows)"]


def test_a_graph_result_has_no_json_or_csv_rows():
    import rdflib

    from wba_rules.kb.sparql import QueryResult

    assert _message(QueryResult("graph", graph=rdflib.Graph()).to_json) == \
        "a CONSTRUCT or DESCRIBE result is a graph: export it as ttl, nt or jsonld"


def test_values_bind_to_updates_with_a_where_clause_whatever_their_form():
    """docs/guide/knowledge-base.md: bound values go into "a single DELETE/INSERT ... WHERE", DELETE WHERE included."""
    from wba_rules.kb.sparql import check_bindable_update

    for update in ("DELETE WHERE { ?p wba:primitiveId ?id }", "DELETE { ?p ?q ?o } WHERE { ?p wba:primitiveId ?id }",
                   "INSERT { ?p a wba:Plane } WHERE { ?p wba:primitiveId ?id }"):
        assert check_bindable_update(update, {"id": "P001"}, "u.ru") is not None, update


def test_a_variable_whose_name_starts_like_a_sigil_keeps_its_name():
    """Only the sigil (? or $) of a bound name is dropped: ?Xmin stays Xmin (and X is no sigil)."""
    from rdflib import Literal

    from wba_rules.kb.sparql import checked_bindings

    assert checked_bindings(check_query("SELECT ?p WHERE { ?p wba:area ?Xmin }"), {"$Xmin": 1}) == \
        {"Xmin": Literal(1)}
    assert " AS ?Xv) " in with_bindings("SELECT ?p WHERE { ?p wba:area ?Xv }", {"?Xv": 1})


def test_an_ask_result_as_a_table_csv_and_json_and_a_graph_as_turtle():
    """A table says yes or no; CSV, which the results format defines for SELECT only, has one column named boolean,
    as the JSON format (SPARQL 1.1 Query Results JSON) names its member; a graph is written as Turtle."""
    import rdflib

    from wba_rules.kb.sparql import QueryResult

    for answer, word in ((True, "yes"), (False, "no")):
        result = QueryResult("ask", boolean=answer)
        assert result.to_table() == word
        assert result.to_csv() == f"boolean\n{str(answer).lower()}\n"
        assert result.to_json() == {"head": {}, "boolean": answer}
    graph = rdflib.Graph()
    graph.add((URIRef("https://example.org/a"), rdflib.RDF.type, URIRef("https://example.org/T")))
    turtle = QueryResult("graph", graph=graph).to_table()
    assert set(rdflib.Graph().parse(data=turtle, format="turtle")) == set(graph)


@pytest.mark.parametrize("error, message", [
    (KeyError("x"), "query failed: rdflib could not evaluate it (KeyError inside the evaluator; wba --debug shows "
                    "where)"),
    (ValueError("  a date out of range\nits detail"), "query failed: a date out of range"),
    (ValueError(""), "query failed: ValueError"),
])
def test_an_evaluation_failure_is_its_first_line_or_its_kind_naming_the_file(error, message):
    from wba_rules.kb.sparql import evaluation_error

    assert str(evaluation_error(error, "query", "q.rq")) == f"q.rq: {message}"


@pytest.mark.parametrize("update", [
    "DELETE { ?s wba:area ?a } WHERE { VALUES ?s { wbad:a } ?s wba:area ?a }",  # VALUES rows: plain mappings
    "DELETE { ?s wba:area ?a } WHERE { ?s wba:area ?a OPTIONAL { ?s wba:radius ?r } MINUS { ?s a wba:Sphere } }",
    "CLEAR DEFAULT", "DROP ALL", "DELETE WHERE { ?s wba:area ?a }",
])
def test_an_update_of_the_default_graph_alone_is_let_through(update):
    from wba_rules.kb.sparql import check_update, refuse_update_datasets

    assert refuse_update_datasets(check_update(update), "fix.ru") is None
