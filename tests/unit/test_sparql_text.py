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
