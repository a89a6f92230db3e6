"""The answer to a query does not depend on the route: embedded router, rdflib on the export, Oxigraph.

Random small KBs (planes, cylinders and hypotheses with numeric properties, some missing) and
random queries in our own query shapes (basic patterns, FILTER, OPTIONAL, aggregates, ORDER BY,
DISTINCT) are answered three ways, and the solutions compared as SPARQL defines them. The
embedded store chooses its engine itself (native or rdflib), so a shape routed natively that
SQL answers differently fails here.
"""

from __future__ import annotations

import rdflib
import pytest
from hypothesis import Phase, given, settings, strategies as st

from tests.conformance.w3c import order_keys, same_order, same_solutions
from wba_rules import QueryError
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.namespace import PREFIXES
from wba_rules.kb.oxigraph import serve
from wba_rules.kb.remote import RemoteKnowledgeBase
from wba_rules.kb.sparql import QueryResult, check_query

CLASSES = ("wba:Plane", "wba:Cylinder", "wba:Sphere")
AFFORDANCES = ("wba:Grasp", "wba:Push", "wba:Support")
NUMBERS = ("wba:area", "wba:radius", "wba:normalZ", "wba:centroidZ")
# Multiples of 1/8 add up exactly in binary floating point, so SUM and AVG agree to the bit
# on every engine and a difference is a difference of semantics, not of rounding.
VALUES = st.integers(-16, 16).map(lambda k: k / 8)


@st.composite
def knowledge_bases(draw) -> str:
    """INSERT DATA for 1 to 6 primitives and some hypotheses about them."""
    lines = []
    n = draw(st.integers(1, 6))
    for i in range(n):
        lines.append(f"wbad:p{i} a {draw(st.sampled_from(CLASSES))} ; wba:inScene wbad:s .")
        for prop in NUMBERS:
            if draw(st.integers(0, 3)):
                lines.append(f'wbad:p{i} {prop} "{draw(VALUES)}"^^xsd:double .')
    for k in range(draw(st.integers(0, 4))):
        lines.append(f"wbad:h{k} a wba:AffordanceHypothesis, {draw(st.sampled_from(AFFORDANCES))} ; "
                     f"wba:onPrimitive wbad:p{draw(st.integers(0, n - 1))} ; "
                     f'wba:confidence "{abs(draw(VALUES)) / 2}"^^xsd:double .')
    return "INSERT DATA {\n" + "\n".join(lines) + "\n}"


def _comparison(var: str, draw, bound: dict | None = None) -> str:
    """``?var OP number``; with ``bound``, sometimes the number is a parameter bound to it instead."""
    value = draw(VALUES)
    if bound is not None and draw(st.booleans()):
        name = f"limit{len(bound)}"
        bound[name] = value
        value = f"?{name}"
    return f"?{var} {draw(st.sampled_from(['<', '<=', '>', '>=', '=', '!=']))} {value}"


@st.composite
def queries(draw) -> tuple[str, dict]:
    """A query in one of the shapes our examples and rules use, and the values bound to its parameters."""
    bound: dict = {}
    return draw(_query_text(bound)), bound


@st.composite
def _where(draw, bound: dict | None) -> tuple[str, list[str], str | None, str]:
    """A WHERE body in our shapes: its text, the numeric variables it binds (``conf`` when it has a
    hypothesis ``?h``), the property of its OPTIONAL ``?opt`` (or None) and the class of ``?p``."""
    subject_type = draw(st.sampled_from(["?type", *CLASSES]))
    props = draw(st.lists(st.sampled_from(NUMBERS), min_size=1, max_size=3, unique=True))
    names = [p.split(":")[1] for p in props]
    pattern = [f"?p a {subject_type}"] + [f"?p {p} ?{n}" for p, n in zip(props, names)]
    body = " .\n  ".join(pattern) + " ."
    optional = draw(st.sampled_from([None, *[n for n in NUMBERS if n not in props]]))
    if optional:
        body += f"\n  OPTIONAL {{ ?p {optional} ?opt }}"
    if draw(st.booleans()):
        hyp_class = draw(st.sampled_from(["wba:AffordanceHypothesis", *AFFORDANCES]))
        body += f"\n  ?h a {hyp_class} ; wba:onPrimitive ?p ; wba:confidence ?conf ."
        names.append("conf")
    filters = draw(st.lists(st.sampled_from(names), max_size=2))
    if filters:
        joiner = draw(st.sampled_from([" && ", " || "]))
        body += f"\n  FILTER({joiner.join(_comparison(v, draw, bound) for v in filters)})"
    if optional and draw(st.booleans()):  # a FILTER on a possibly unbound variable: SPARQL's error is false
        body += f"\n  FILTER({_comparison('opt', draw)})"
    if bound is None and draw(st.integers(0, 3)) == 0:  # a parameter nobody binds: SPARQL's error is false
        body += f"\n  FILTER(?{draw(st.sampled_from(names))} > ?unbound)"
    return body, names, optional, subject_type


@st.composite
def _query_text(draw, bound: dict) -> str:
    body, names, optional, subject_type = draw(_where(bound))
    if draw(st.booleans()):  # aggregate
        key = "?type" if subject_type == "?type" and draw(st.booleans()) else None
        target = draw(st.sampled_from(names))
        aggregates = draw(st.lists(st.sampled_from(["(COUNT(?p) AS ?n)", "(COUNT(*) AS ?all)",
                                                    f"(SUM(?{target}) AS ?sum)", f"(MIN(?{target}) AS ?min)",
                                                    f"(MAX(?{target}) AS ?max)", f"(AVG(?{target}) AS ?avg)",
                                                    "(COUNT(?opt) AS ?nopt)" if optional else "(COUNT(?p) AS ?n2)"]),
                                   min_size=1, max_size=3, unique=True))
        head = f"SELECT {key or ''} {' '.join(aggregates)}"
        return f"{head} WHERE {{\n  {body}\n}}" + (f" GROUP BY {key}" if key else "")
    projected = ["?p"] + [f"?{n}" for n in names] + (["?opt"] if optional else []) + \
        (["?type"] if subject_type == "?type" else [])
    projected = draw(st.lists(st.sampled_from(projected), min_size=1, max_size=4, unique=True))
    distinct = "DISTINCT " if draw(st.booleans()) else ""
    order = ""
    if draw(st.booleans()):
        order = f" ORDER BY {draw(st.sampled_from(['', 'DESC']))}(?{draw(st.sampled_from(names))})"
    return f"SELECT {distinct}{' '.join(projected)} WHERE {{\n  {body}\n}}{order}"


@pytest.fixture(scope="module")
def oxigraph(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("routes")) as url:
        with RemoteKnowledgeBase.open(url) as remote:
            yield remote


def _rows(result):
    return result.variables, result.rows


def _header() -> str:
    return "".join(f"PREFIX {k}: <{v}>\n" for k, v in PREFIXES.items())


@settings(max_examples=100, phases=[Phase.explicit, Phase.generate])
@given(data=knowledge_bases(), query_and_values=queries())
def test_every_route_gives_the_same_solutions(oxigraph, data, query_and_values):
    query, bound = query_and_values
    with KnowledgeBase.open() as kb:
        kb.update(data)
        embedded = kb.query(query, bound)
        exported = kb.to_graph()  # the triples export writes, without serialising the ontology per example
    reference = exported.query(_header() + query,
                               initBindings={rdflib.Variable(k): rdflib.Literal(v) for k, v in bound.items()})
    reference_vars = tuple(str(v) for v in reference.vars)
    reference_rows = list(QueryResult.from_rdflib(reference, algebra=check_query(query).algebra).rows)
    oxigraph.update("DELETE WHERE { ?s ?p ?o }")
    oxigraph.update(data)
    remote = oxigraph.query(query, bound)
    keys = order_keys(check_query(query).algebra)
    for name, result in (("embedded via " + embedded.engine, embedded), ("oxigraph", remote)):
        problem = same_solutions(reference_vars, reference_rows, *_rows(result))
        if not problem and keys:
            problem = same_order(reference_vars, reference_rows, *_rows(result), keys)
        assert not problem, f"{name}: {problem}\n{query}"


@st.composite
def updates(draw) -> str:
    """A DELETE/INSERT ... WHERE over a WHERE of :func:`_where`: it moves, copies or retypes what it matches."""
    body, names, optional, _ = draw(_where(None))
    number = draw(st.sampled_from([n for n in names if n != "conf"] or names))
    source = f"?h wba:confidence ?{number}" if number == "conf" else f"?p wba:{number} ?{number}"
    target = draw(st.sampled_from(NUMBERS))
    inserts = draw(st.lists(st.sampled_from([f"?p {target} ?{number}", "?p a wba:Sphere", f"?p {target} ?opt",
                                             f'?p {target} "0.25"^^xsd:double', "_:b wba:onPrimitive ?p",
                                             "?p wba:primitiveId ?type"]),
                            max_size=2, unique=True))
    inserts = [t for t in inserts if ("?opt" not in t or optional) and ("?type" not in t or "?type" in body)]
    deletes = [source] if draw(st.booleans()) or not inserts else []
    if optional and draw(st.booleans()):
        deletes.append(f"?p {optional} ?opt")
    head = (f"DELETE {{ {' . '.join(deletes)} }}\n" if deletes else "") + \
        (f"INSERT {{ {' . '.join(inserts)} }}\n" if inserts else "")
    return f"{head}WHERE {{\n  {body}\n}}"


def _data_triples(graph: rdflib.Graph) -> set:
    """The triples about wbad: individuals (and blank nodes), numbers compared by value."""
    def term(t):
        if isinstance(t, rdflib.BNode):
            return "_:"
        if isinstance(t, rdflib.Literal):
            numeric = t.datatype in (rdflib.XSD.double, rdflib.XSD.decimal, rdflib.XSD.integer)
            return ("literal", float(t) if numeric else str(t), "number" if numeric else "text")
        return str(t)

    data = PREFIXES["wbad"]
    return {tuple(map(term, triple)) for triple in graph
            if isinstance(triple[0], rdflib.BNode) or str(triple[0]).startswith(data)}


@settings(max_examples=60, phases=[Phase.explicit, Phase.generate])
@given(data=knowledge_bases(), update=updates())
def test_every_route_of_an_update_leaves_the_same_store(data, update):
    """An update routed natively (owlready2's SQL) or to rdflib leaves the triples that rdflib's update of a
    copy of the KB in memory leaves: a shape the router lets through where SQL's semantics differ fails here."""
    with KnowledgeBase.open() as kb:
        kb.update(data)
        reference = kb.to_graph()
        engine, _ = kb.update_route(update)
        kb.update(update)
        after = kb.to_graph()
    reference.update(_header() + update)
    expected, got = _data_triples(reference), _data_triples(after)
    assert got == expected, f"{engine}: {sorted(got - expected, key=str)} more, {sorted(expected - got, key=str)} " \
                            f"fewer\n{update}"


def test_an_update_routes_as_documented_and_a_filter_on_an_unbound_parameter_matches_nothing():
    """owlready2 runs a FILTER on an unbound variable as true: natively, this update gave both planes a type."""
    with KnowledgeBase.open() as kb:
        kb.update('INSERT DATA { wbad:a a wba:Plane ; wba:area "0.5"^^xsd:double ; wba:normalZ "1.0"^^xsd:double . '
                  'wbad:b a wba:Plane ; wba:area "2.0"^^xsd:double ; wba:normalZ "1.0"^^xsd:double }')
        unbound = "INSERT { ?p a wba:Sphere } WHERE { ?p a wba:Plane ; wba:normalZ ?nz ; wba:area ?a " \
                  "FILTER(?nz > 0.9 && ?a > ?min_area) }"
        assert kb.update_route(unbound)[0] == "rdflib"
        kb.update(unbound)
        assert kb.query("SELECT ?p WHERE { ?p a wba:Sphere }").rows == ()
        moved = "DELETE { ?p wba:area ?a } INSERT { ?p wba:radius ?a } WHERE { ?p a wba:Plane ; wba:area ?a " \
                "FILTER(?a > 1) }"
        assert kb.update_route(moved) == ("owlready2", "")
        kb.update(moved)
        assert kb.query("SELECT ?p ?r WHERE { ?p wba:radius ?r }").column("p") == [PREFIXES["wbad"] + "b"]
        for text, words in (('INSERT { ?p wba:radius "1.0"^^xsd:double } WHERE { ?p a wba:Plane }', "literal"),
                            ("INSERT { ?p wba:radius ?r } WHERE { ?p a wba:Plane OPTIONAL { ?p wba:area ?r } }",
                             "OPTIONAL"),
                            ("DELETE WHERE { ?p wba:area ?a }", "DeleteWhere"),
                            ("INSERT DATA { wbad:c a wba:Plane }", "InsertData")):
            engine, why = kb.update_route(text)
            assert engine == "rdflib" and words in why, (text, why)
        assert kb.update_route(moved, {"a": 1.0})[0] == "rdflib"  # bindings: rdflib's initBindings


def test_a_solution_that_binds_no_projected_variable_is_a_row_on_every_route(oxigraph):
    """Two planes without a radius: ``SELECT ?r ... OPTIONAL { ?s wba:radius ?r }`` has two solutions, ?r unbound in
    both. rdflib's result iteration drops such solutions (it did so on the rdflib route and in Oxigraph's parsed
    results); an aggregate grouped over no solutions still has no row."""
    data = "INSERT DATA { wbad:a a wba:Plane . wbad:b a wba:Plane }"
    optional = "SELECT ?r WHERE { ?s a wba:Plane OPTIONAL { ?s wba:radius ?r } %s}"
    grouped = "SELECT ?t (COUNT(?s) AS ?n) WHERE { ?s a wba:Sphere ; a ?t %s} GROUP BY ?t"
    oxigraph.update("DELETE WHERE { ?s ?p ?o }")
    oxigraph.update(data)
    with KnowledgeBase.open() as kb:
        kb.update(data)
        for filter_, engine in (("", "owlready2"), ("FILTER(isIRI(?s)) ", "rdflib")):
            for store, expected in ((kb, engine), (oxigraph, "remote")):
                result = store.query(optional % filter_)
                assert (result.engine, result.rows) == (expected, ((None,), (None,))), (filter_, result.engine)
                assert store.query(grouped % filter_).rows == (), (filter_, expected)


def test_the_issue_examples_give_sparqls_answer():
    """The three wrong native answers that were reported, each with the answer SPARQL defines."""
    with KnowledgeBase.open() as kb:
        kb.update('INSERT DATA { wbad:a a wba:Plane ; wba:area "0.5"^^xsd:double ; wba:normalZ "1.0"^^xsd:double . '
                  'wbad:b a wba:Plane ; wba:area "2.0"^^xsd:double ; wba:normalZ "1.0"^^xsd:double . '
                  'wbad:s a wba:Scene . }')
        unbound = kb.query("SELECT ?p WHERE { ?p a wba:Plane ; wba:normalZ ?nz ; wba:area ?a "
                           "FILTER(?nz > 0.9 && ?a > ?min_area) }")
        assert unbound.rows == ()  # FILTER on an unbound variable is an error, hence false
        predicates = kb.query("SELECT ?p WHERE { wbad:s ?p ?o }").column("p")
        assert predicates == [str(rdflib.RDF.type)]
        types = kb.query("SELECT ?t (COUNT(?s) AS ?n) WHERE { ?s rdf:type ?t } GROUP BY ?t")
        assert all(isinstance(t, rdflib.URIRef) for t in (row[0] for row in types.rows))
        assert str(rdflib.OWL.Class) in types.column("t")
        largest = kb.query("SELECT ?p ?a WHERE { { SELECT (MAX(?b) AS ?a) WHERE { ?q wba:area ?b } } ?p wba:area ?a }")
        assert largest.column("p") == [PREFIXES["wbad"] + "b"]


def test_route_types_the_declared_parameters_and_refuses_what_query_refuses():
    """route() names the engine query() uses; a declared parameter is typed first, so a number given as text (read
    from a config file, say) keeps the parameterised scan native, as docs/guide/knowledge-base.md says it does."""
    from tests.conftest import REPO

    text = (REPO / "examples" / "queries" / "large-support-surfaces.rq").read_text()
    with KnowledgeBase.open() as kb:
        kb.update('INSERT DATA { wbad:a a wba:Plane ; wba:area "0.5"^^xsd:double ; wba:normalZ "1.0"^^xsd:double ; '
                  'wba:centroidZ "0.0"^^xsd:double . wbad:b a wba:Plane ; wba:area "2.0"^^xsd:double ; '
                  'wba:normalZ "1.0"^^xsd:double ; wba:centroidZ "0.75"^^xsd:double }')
        for value in (0.1, "0.1", 1):
            result = kb.query(text, {"min_area": value})
            assert kb.route(text, {"min_area": value}) == (result.engine, "") == ("owlready2", ""), value
            assert len(result.rows) == (1 if value == 1 else 2), value
        for bindings, error in (({}, "parameter min_area (xsd:double) is not bound"),
                                ({"min_area": "big"}, "parameter min_area is xsd:double, got 'big'")):
            for call in (kb.query, kb.route):
                with pytest.raises(QueryError) as raised:
                    call(text, bindings, source="surfaces.rq")
                assert str(raised.value).startswith(f"surfaces.rq: {error}"), (call, str(raised.value))


@pytest.mark.parametrize("text, engine, words", [
    # docs/guide/knowledge-base.md: COUNT of anything, SUM/MIN/MAX/AVG of numeric variables, with GROUP BY, are native
    ("SELECT ?t (COUNT(?p) AS ?n) WHERE { ?p a ?t ; wba:primitiveId ?id } GROUP BY ?t", "owlready2", []),
    ("SELECT ?t (COUNT(?id) AS ?n) WHERE { ?p a ?t ; wba:primitiveId ?id } GROUP BY ?t", "owlready2", []),
    ("SELECT ?t (SUM(?a) AS ?s) (MAX(?a) AS ?m) WHERE { ?p a ?t ; wba:area ?a } GROUP BY ?t", "owlready2", []),
    ("SELECT ?t (MIN(?id) AS ?first) WHERE { ?p a ?t ; wba:primitiveId ?id } GROUP BY ?t", "rdflib", ["MIN"]),
    # everything else runs on rdflib, and route() says why
    ("SELECT ?p WHERE { ?p wba:area ?a FILTER(isIRI(?p)) }", "rdflib", ["FILTER"]),
    ("SELECT ?p ?id WHERE { ?p wba:area ?a OPTIONAL { ?p wba:primitiveId ?id FILTER(?a > 1) } }", "rdflib",
     ["FILTER", "OPTIONAL"]),
])
def test_route_sends_the_documented_shapes_to_the_native_engine_and_says_why_not_the_others(text, engine, words):
    with KnowledgeBase.open() as kb:
        kb.update('INSERT DATA { wbad:a a wba:Plane ; wba:area "0.5"^^xsd:double ; wba:primitiveId "A" . '
                  'wbad:b a wba:Plane ; wba:area "2.0"^^xsd:double ; wba:primitiveId "B" . '
                  'wbad:c a wba:Sphere ; wba:area "1.0"^^xsd:double ; wba:primitiveId "C" }')
        routed, why = kb.route(text)
        result = kb.query(text)
        exported = rdflib.Graph().parse(data=kb.export("nt"), format="nt")
    assert (routed, result.engine) == (engine, engine), why
    assert (why == "") == (engine == "owlready2") and all(word in why for word in words), why
    reference = exported.query(_header() + text)
    assert not same_solutions(tuple(str(v) for v in reference.vars), [tuple(r) for r in reference], *_rows(result))


# ----------------------------------------------------------------------------- every shape and every refusal
ROUTE_DATA = ('INSERT DATA { wbad:a a wba:Plane ; wba:area "0.5"^^xsd:double ; wba:radius "1.0"^^xsd:double ; '
              'wba:primitiveId "A" . wbad:b a wba:Plane ; wba:area "2.0"^^xsd:double ; wba:primitiveId "B" . '
              'wbad:c a wba:Sphere ; wba:area "1.0"^^xsd:double ; wba:radius "0.25"^^xsd:double ; '
              'wba:primitiveId "C" }')


@pytest.fixture(scope="module")
def routed():
    """One KB for the route tests (route() and query() write nothing), and its export read by rdflib."""
    with KnowledgeBase.open() as kb:
        kb.update(ROUTE_DATA)
        yield kb, rdflib.Graph().parse(data=kb.export("nt"), format="nt")


AREA = "SELECT ?p WHERE { ?p wba:area ?a FILTER(%s) }"
GROUPED = "SELECT ?t (%s AS ?x) WHERE { ?p a ?t ; wba:area ?a } GROUP BY ?t"


@pytest.mark.parametrize("text", [
    # the module docstring of wba_rules/kb/routing.py lists these shapes as the native ones
    *(AREA % f"?a {op} 1.0" for op in ("<", "<=", ">", ">=", "=", "!=")),
    AREA % "?a > 0.25 && ?a < 1.5", AREA % "?a < 0.75 || ?a > 1.5", AREA % "?a > -0.5", AREA % "?a < +1.5",
    AREA % "1 < ?a",
    # a numeric literal of each numeric datatype
    *(AREA % f"?a > {number}" for number in ("1", "1.0", "1.0e0", '"1"^^xsd:float', '"1"^^xsd:int',
                                             '"1"^^xsd:long', '"1"^^xsd:decimal', '"1"^^xsd:integer')),
    "SELECT ?p ?a WHERE { ?p wba:area ?a } ORDER BY ?a LIMIT 2 OFFSET 1",
    "SELECT ?p ?a WHERE { ?p wba:area ?a } ORDER BY DESC(?a)",
    "SELECT ?p WHERE { ?p wba:area ?a } ORDER BY ASC(?a) LIMIT 1",
    "SELECT DISTINCT ?t WHERE { ?p a ?t ; wba:area ?a }",
    "SELECT REDUCED ?p WHERE { ?p wba:area ?a }",
    *(GROUPED % f"{aggregate}(?a)" for aggregate in ("COUNT", "SUM", "MIN", "MAX", "AVG")),
    GROUPED % "COUNT(*)",
    "SELECT (COUNT(*) AS ?n) WHERE { ?p wba:area ?a }",
    "SELECT (COUNT(?p) AS ?n) WHERE { ?p wba:area ?a }",
    "SELECT ?p ?r WHERE { ?p wba:area ?a OPTIONAL { ?p wba:radius ?r } }",
    "SELECT ?p ?r ?id WHERE { ?p wba:area ?a OPTIONAL { ?p wba:radius ?r } ?p wba:primitiveId ?id }",
    "SELECT ?t (COUNT(?r) AS ?n) WHERE { ?p a ?t OPTIONAL { ?p wba:radius ?r } } GROUP BY ?t",
    "SELECT ?p ?a WHERE { ?p a wba:Plane ; wba:area ?a }",
    "SELECT ?p ?id WHERE { ?p wba:area ?a OPTIONAL { ?p wba:primitiveId ?id } ?p wba:radius ?r FILTER(?r > 0.5) }",
])
def test_each_native_shape_runs_natively_and_gives_sparqls_answer(routed, text):
    kb, exported = routed
    assert kb.route(text) == ("owlready2", "")
    result = kb.query(text)
    reference = exported.query(_header() + text)
    reference_vars, reference_rows = tuple(str(v) for v in reference.vars), [tuple(r) for r in reference]
    assert result.engine == "owlready2"
    problem = same_solutions(reference_vars, reference_rows, *_rows(result))
    keys = order_keys(check_query(text).algebra)
    if not problem and keys:
        problem = same_order(reference_vars, reference_rows, *_rows(result), keys)
    assert not problem, problem


@pytest.mark.parametrize("text, reason", [
    # the reason is what `wba query -v` prints after "engine: rdflib", one per refusal of wba_rules/kb/routing.py
    ("ASK { ?p wba:area ?a }", "AskQuery (only SELECT runs natively)"),
    ("CONSTRUCT { ?p wba:area ?a } WHERE { ?p wba:area ?a }", "ConstructQuery (only SELECT runs natively)"),
    ("DESCRIBE ?p WHERE { ?p wba:area ?a }", "DescribeQuery (only SELECT runs natively)"),
    ("SELECT ?p FROM <urn:x> WHERE { ?p wba:area ?a }", "FROM clause"),
    ("BASE <http://example.org/> SELECT ?p WHERE { ?p wba:area ?a }", "BASE (owlready2 resolves no relative IRIs)"),
    ("SELECT ?p (?a * 2 AS ?b) WHERE { ?p wba:area ?a }", "an expression in SELECT or BIND"),
    ("SELECT ?p ?b WHERE { ?p wba:area ?a BIND(?a AS ?b) }", "an expression in SELECT or BIND"),
    (GROUPED % "COUNT(DISTINCT ?a)", "COUNT DISTINCT"),
    (GROUPED % "SUM(DISTINCT ?a)", "SUM DISTINCT"),
    (GROUPED % "GROUP_CONCAT(?a)", "GROUPCONCAT"),
    (GROUPED % "SUM(?a * 2)", "an aggregate of an expression"),
    ("SELECT (COUNT(?p) AS ?n) WHERE { ?p a ?t } GROUP BY (STR(?t))", "GROUP BY an expression"),
    # HAVING, with and without the aggregate it tests in SELECT (rdflib puts it above the aggregates' renamings)
    ("SELECT ?t (COUNT(?p) AS ?n) WHERE { ?p a ?t } GROUP BY ?t HAVING (COUNT(?p) > 1)", "HAVING"),
    ("SELECT ?t WHERE { ?p a ?t } GROUP BY ?t HAVING (COUNT(?p) > 1)", "HAVING"),
    ("SELECT ?t WHERE { ?p a ?t ; wba:area ?a } GROUP BY ?t HAVING (?t != wba:Plane)", "HAVING"),
    ("SELECT ?p WHERE { ?p wba:area ?a } ORDER BY ?p", "ORDER BY other than numeric variables bound outside OPTIONAL"),
    ("SELECT ?p WHERE { ?p wba:area ?a } ORDER BY STR(?a)",
     "ORDER BY other than numeric variables bound outside OPTIONAL"),
    ("SELECT ?p ?r WHERE { ?p wba:area ?a OPTIONAL { ?p wba:radius ?r } } ORDER BY ?r",
     "ORDER BY other than numeric variables bound outside OPTIONAL"),
    ("SELECT (COUNT(?z) AS ?n) WHERE { ?p a ?t }", "COUNT of a variable the pattern does not bind"),
    ("SELECT ?t (MIN(?id) AS ?n) WHERE { ?p a ?t ; wba:primitiveId ?id } GROUP BY ?t",
     "MIN of a non-numeric or optional variable"),
    ("SELECT ?t (AVG(?r) AS ?n) WHERE { ?p a ?t OPTIONAL { ?p wba:radius ?r } } GROUP BY ?t",
     "AVG of a non-numeric or optional variable"),
    ("SELECT ?r (COUNT(?p) AS ?n) WHERE { ?p a ?t OPTIONAL { ?p wba:radius ?r } } GROUP BY ?r",
     "GROUP BY a variable bound only in OPTIONAL"),
    ("SELECT (SUM(?a) AS ?s) WHERE { ?p wba:area ?a }", "an aggregate other than COUNT without GROUP BY"),
    ("SELECT (COUNT(?p) AS ?n) (MAX(?a) AS ?m) WHERE { ?p wba:area ?a }",
     "an aggregate other than COUNT without GROUP BY"),
    ("SELECT ?z WHERE { ?p wba:area ?a }", "?z is projected but never bound"),
    ("SELECT ?p WHERE { ?p wba:area ?a OPTIONAL { ?p wba:radius ?r FILTER(?r > 1) } }", "a FILTER inside OPTIONAL"),
    ("SELECT ?p WHERE { ?p wba:area ?a OPTIONAL { { ?p wba:radius ?r } UNION { ?p wba:length ?r } } }",
     "OPTIONAL of a non-basic pattern"),
    ("SELECT ?p WHERE { ?p a ?t OPTIONAL { ?p wba:area ?a } OPTIONAL { ?q wba:radius ?a } }",
     "an OPTIONAL joining on a variable bound only in another OPTIONAL"),
    ("SELECT ?p WHERE { ?p a ?t OPTIONAL { ?p wba:area ?a } ?q wba:radius ?a }",
     "a join on a variable bound only in OPTIONAL"),
    ("SELECT ?p WHERE { ?p a ?t OPTIONAL { ?p wba:area ?a } { ?q wba:radius ?r OPTIONAL { ?q wba:length ?l } } }",
     "a join on a variable bound only in OPTIONAL"),
    ("SELECT ?p WHERE { { ?p wba:area ?a } UNION { ?p wba:radius ?a } }", "Union pattern"),
    ("SELECT ?p WHERE { ?p wba:area ?a MINUS { ?p a wba:Sphere } }", "Minus pattern"),
    ("SELECT * WHERE { }", "an empty pattern"),
    ("SELECT ?p WHERE { ?p ?q ?a }", "a variable or path in predicate position"),
    ("SELECT ?p WHERE { ?p wba:area/wba:radius ?a }", "a variable or path in predicate position"),
    ("SELECT ?p WHERE { ?p wba:area [] }", "a blank node in a pattern"),
    ("SELECT ?p WHERE { _:b wba:area ?p }", "a blank node in a pattern"),
    ("SELECT ?p WHERE { ?p wba:primitiveId 'A' }", "a literal in a pattern"),
    ("SELECT ?a WHERE { wbad:a wba:area ?a }", "names an asserted individual (rdflib starts from it)"),
    ("SELECT ?p WHERE { ?p wba:onPrimitive wbad:a }", "names an asserted individual (rdflib starts from it)"),
    ("SELECT * WHERE { wba:Plane rdfs:subClassOf wba:Primitive }", "a pattern without variables"),
    (AREA % "?a > 'x'", "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    (AREA % "1 < 2", "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    (AREA % "?a > -?a", "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    (AREA % "?a > ?unbound", "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    (AREA % "?a > 1 && ?p = ?p", "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    (AREA % 'STR(?a) = "1"', "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    ("SELECT ?p WHERE { ?p wba:area ?a OPTIONAL { ?p wba:radius ?r } FILTER(?r > 0.5) }",
     "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    ("SELECT ?p WHERE { ?p wba:primitiveId ?id FILTER(?id > 1) }",
     "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    ("SELECT ?p WHERE { ?p wba:area ?a . ?a wba:radius ?r FILTER(?a > 1) }",  # ?a is also a subject: not a number
     "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    # a text bound outside an OPTIONAL that gives the same variable numbers: still a text (Oxigraph: no row, and SUM
    # unbound; the native engine gave every row, and 0.0)
    ("SELECT ?p WHERE { ?p wba:primitiveId ?x OPTIONAL { ?p wba:area ?x } FILTER(?x > 1) }",
     "a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers"),
    ("SELECT ?t (SUM(?x) AS ?s) WHERE { ?p a ?t ; wba:primitiveId ?x OPTIONAL { ?p wba:area ?x } } GROUP BY ?t",
     "SUM of a non-numeric or optional variable"),
    ("SELECT ?p WHERE { ?p wba:primitiveId ?x OPTIONAL { ?p wba:area ?x } } ORDER BY ?x",
     "ORDER BY other than numeric variables bound outside OPTIONAL"),
    (AREA % "isIRI(?p)", "a FILTER other than comparisons of numbers"),
    (AREA % "!(?a > 1)", "a FILTER other than comparisons of numbers"),
    (AREA % "?a IN (1, 2)", "a FILTER other than comparisons of numbers"),
    (AREA % "?a < 2 || isIRI(?p)", "a FILTER other than comparisons of numbers"),
])
def test_route_gives_the_whole_reason_for_each_shape_the_native_engine_may_not_answer(routed, text, reason):
    kb, _ = routed
    assert kb.route(text) == ("rdflib", reason)


def test_a_bound_value_other_than_an_unprojected_number_is_routed_to_rdflib_and_says_so(routed):
    kb, _ = routed
    text = "SELECT ?p WHERE { ?p wba:area ?a FILTER(?a > ?min) }"
    assert kb.route(text, {"min": 0.75}) == ("owlready2", "")
    for bindings in ({"min": "0.75"}, {"min": rdflib.URIRef("https://example.org/x")}):
        assert kb.route(text, bindings) == ("rdflib", "bound values other than unprojected numbers")
    assert kb.route("SELECT ?p ?a WHERE { ?p wba:area ?a }", {"a": 0.5}) == \
        ("rdflib", "bound values other than unprojected numbers")
