"""The W3C SPARQL test suites (SPARQL 1.0 "data-r2" and SPARQL 1.1) run against our stores.

The manifests are read with rdflib; each test becomes a :class:`Case`. A case is run through
the public API of a store (``query()``, ``update()``, ``import_rdf``-style loading), so the
embedded store's router decides which engine answers, exactly as for the CLI. Results are
compared as SPARQL defines them: solution multisets with blank nodes matched up to renaming
(by graph isomorphism, see :func:`same_solutions`), in order where ORDER BY makes order
matter, and graphs (CONSTRUCT, DESCRIBE, the store after an update) by isomorphism.

Outcomes: ``passed``, ``failed`` (with a one-line reason), or ``n/a`` when the case needs
something the store does not offer by design (named graphs in the embedded KB, SERVICE, an
entailment regime, a result format other than the store's own). A store may also refuse a
case with a typed error that says so; that refusal is its answer and is compared too.
"""

from __future__ import annotations

import re
import urllib.parse
from collections import Counter
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import rdflib
from rdflib import RDF, BNode, Namespace, URIRef
from rdflib.compare import isomorphic
from rdflib.query import Result

SUITE = Path(__file__).resolve().parents[1] / "data" / "w3c-sparql"
ROOT_MANIFESTS = (SUITE / "data-r2" / "manifest-evaluation.ttl", SUITE / "data-r2" / "manifest-syntax.ttl",
                  SUITE / "sparql11" / "manifest-all.ttl")

MF = Namespace("http://www.w3.org/2001/sw/DataAccess/tests/test-manifest#")
QT = Namespace("http://www.w3.org/2001/sw/DataAccess/tests/test-query#")
UT = Namespace("http://www.w3.org/2009/sparql/tests/test-update#")
DAWGT = Namespace("http://www.w3.org/2001/sw/DataAccess/tests/test-dawg#")
RS = Namespace("http://www.w3.org/2001/sw/DataAccess/tests/result-set#")
MFX = Namespace("http://jena.hpl.hp.com/2005/05/test-manifest-extra#")

QUERY_SYNTAX = {MF.PositiveSyntaxTest: True, MF.NegativeSyntaxTest: False,
                MF.PositiveSyntaxTest11: True, MF.NegativeSyntaxTest11: False}
UPDATE_SYNTAX = {MF.PositiveUpdateSyntaxTest11: True, MF.NegativeUpdateSyntaxTest11: False}
KINDS = {MF.QueryEvaluationTest: "query", MF.UpdateEvaluationTest: "update",
         **{t: "query-syntax" for t in QUERY_SYNTAX}, **{t: "update-syntax" for t in UPDATE_SYNTAX}}


@dataclass(frozen=True)
class Case:
    """One test of a manifest: what to load, what to run, what to expect."""

    iri: str
    name: str
    folder: str  # e.g. "sparql11/aggregates"
    kind: str  # "query", "update", "query-syntax" or "update-syntax"
    request: Path | None  # the .rq or .ru file
    data: tuple[Path, ...] = ()  # default graph
    graph_data: tuple[tuple[str, Path], ...] = ()  # named graphs: (name, file)
    result: Path | None = None
    result_graph_data: tuple[tuple[str, Path], ...] = ()
    positive: bool | None = None  # syntax tests: should it parse?
    approved: bool = True

    @property
    def short(self) -> str:
        return f"{self.folder}/{self.iri.rsplit('#', 1)[-1]}"


@dataclass
class Outcome:
    case: Case
    status: str  # "passed", "failed", "n/a"
    reason: str = ""


def _file(term) -> Path | None:
    if term is None:
        return None
    return Path(urllib.request.url2pathname(urllib.parse.urlparse(str(term)).path))


def _named(graph: rdflib.Graph, node, predicate) -> tuple[tuple[str, Path], ...]:
    out = []
    for g in graph.objects(node, predicate):
        if isinstance(g, BNode):  # ut:graphData [ ut:graph <file> ; rdfs:label "name" ]
            file_term = graph.value(g, UT.graph)
            label = graph.value(g, rdflib.RDFS.label)
            out.append((str(label) if label is not None else str(file_term), _file(file_term)))
        else:
            out.append((str(g), _file(g)))
    return tuple(sorted(out))


def _read_manifest(path: Path, seen: set[Path]) -> list[Case]:
    if path in seen:
        return []
    seen.add(path)
    graph = rdflib.Graph().parse(path, format="turtle", publicID=path.as_uri())
    cases: list[Case] = []
    manifest = URIRef(path.as_uri())
    for included in graph.objects(manifest, MF.include):
        for item in rdflib.collection.Collection(graph, included):
            cases += _read_manifest(_file(item), seen)
    folder = str(path.parent.relative_to(SUITE))
    for entries in graph.objects(manifest, MF.entries):
        for test in rdflib.collection.Collection(graph, entries):
            case = _case(graph, test, folder)
            if case is not None:
                cases.append(case)
    return cases


def _case(graph: rdflib.Graph, test, folder: str) -> Case | None:
    types = set(graph.objects(test, RDF.type))
    kind = next((KINDS[t] for t in types if t in KINDS), None)
    if kind is None:  # protocol, service-description, CSV/TSV format, entailment tests: other test types
        return None
    name = str(graph.value(test, MF.name) or test)
    approval = graph.value(test, DAWGT.approval)
    approved = approval not in (DAWGT.Withdrawn, DAWGT.Rejected)
    action = graph.value(test, MF.action)
    result = graph.value(test, MF.result)
    common = dict(iri=str(test), name=name, folder=folder, kind=kind, approved=approved)
    if kind.endswith("syntax"):
        positive = {**QUERY_SYNTAX, **UPDATE_SYNTAX}[next(t for t in types if t in KINDS)]
        return Case(request=_file(action), positive=positive, **common)
    if kind == "query":
        return Case(request=_file(graph.value(action, QT.query)),
                    data=tuple(sorted(_file(d) for d in graph.objects(action, QT.data))),
                    graph_data=tuple(sorted((str(g), _file(g)) for g in graph.objects(action, QT.graphData))),
                    result=_file(result), **common)
    return Case(request=_file(graph.value(action, UT.request)),
                data=tuple(sorted(_file(d) for d in graph.objects(action, UT.data))),
                graph_data=_named(graph, action, UT.graphData),
                result=_file(graph.value(result, UT.data)) if result is not None else None,
                result_graph_data=_named(graph, result, UT.graphData) if result is not None else (), **common)


def load_cases() -> list[Case]:
    """Every query-evaluation, update-evaluation and syntax test of both suites, in manifest order."""
    seen: set[Path] = set()
    cases = []
    for manifest in ROOT_MANIFESTS:
        cases += _read_manifest(manifest, seen)
    return cases


# ------------------------------------------------------------------ expected results
@dataclass(frozen=True)
class Expected:
    kind: str  # "select", "ask" or "graph"
    variables: tuple[str, ...] = ()
    rows: tuple[tuple, ...] = ()
    boolean: bool | None = None
    graph: rdflib.Graph | None = None


RESULT_FORMATS = {".srx": "xml", ".srj": "json", ".tsv": "tsv", ".csv": "csv"}
RDF_FORMATS = {".ttl": "turtle", ".rdf": "xml", ".nt": "nt", ".n3": "n3"}


def rdf_format(path: Path) -> str:
    return RDF_FORMATS[path.suffix]


def read_expected(path: Path) -> Expected:
    if path.suffix in RESULT_FORMATS:
        with open(path, "rb") as f:
            result = Result.parse(f, format=RESULT_FORMATS[path.suffix])
        if result.type == "ASK":
            return Expected("ask", boolean=bool(result.askAnswer))
        variables = tuple(str(v) for v in result.vars)
        # the solutions, not the iteration: rdflib's drops a solution that binds none of the variables
        return Expected("select", variables, tuple(tuple(solution.get(v) for v in result.vars)
                                                   for solution in result.bindings))
    graph = rdflib.Graph().parse(path, format=rdf_format(path), publicID=path.as_uri())
    result_set = next(graph.subjects(RDF.type, RS.ResultSet), None)
    if result_set is None:
        return Expected("graph", graph=graph)
    boolean = graph.value(result_set, RS.boolean)
    if boolean is not None:
        return Expected("ask", boolean=bool(boolean.toPython()))
    variables = tuple(sorted(str(v) for v in graph.objects(result_set, RS.resultVariable)))
    rows, order = [], []
    for solution in graph.objects(result_set, RS.solution):
        values = {str(graph.value(b, RS.variable)): graph.value(b, RS.value)
                  for b in graph.objects(solution, RS.binding)}
        rows.append(tuple(values.get(v) for v in variables))
        index = graph.value(solution, RS.index)
        order.append(int(index) if index is not None else len(order))
    rows = [row for _, row in sorted(zip(order, rows), key=lambda pair: pair[0])]
    return Expected("select", variables, tuple(rows))


# ------------------------------------------------------------------ comparison
_SOLUTION = URIRef("urn:wba-conformance:Solution")


def rdf11(term):
    """RDF 1.1 term identity: a simple literal and an xsd:string literal are one term."""
    if isinstance(term, rdflib.Literal) and term.datatype == rdflib.XSD.string and not term.language:
        return rdflib.Literal(str(term))
    return term


def rdf11_graph(graph: rdflib.Graph) -> rdflib.Graph:
    out = rdflib.Graph()
    for s, p, o in graph:
        out.add((s, p, rdf11(o)))
    return out


def _solutions_graph(variables, rows) -> rdflib.Graph:
    """Solutions as a graph (one blank node per solution), so that isomorphism is multiset equality.

    Blank nodes in the results stay blank nodes of the graph, shared where a label repeats,
    so a bijection of labels between two result sets is a graph isomorphism.
    """
    graph = rdflib.Graph()
    for row in rows:
        node = BNode()
        graph.add((node, RDF.type, _SOLUTION))
        for name, term in zip(variables, row):
            if term is not None:
                graph.add((node, URIRef(f"urn:wba-conformance:var:{name}"), term))
    return graph


def same_solutions(expected_vars, expected_rows, actual_vars, actual_rows) -> str:
    """'' when the two are the same multiset of solutions (blank nodes up to renaming), else why not."""
    if set(expected_vars) != set(actual_vars):
        return f"variables {sorted(actual_vars)}, expected {sorted(expected_vars)}"
    index = [list(actual_vars).index(v) for v in expected_vars]
    actual_rows = [tuple(rdf11(row[i]) for i in index) for row in actual_rows]
    expected_rows = [tuple(rdf11(t) for t in row) for row in expected_rows]
    if len(actual_rows) != len(expected_rows):
        return f"{len(actual_rows)} solutions, expected {len(expected_rows)}"

    def has_bnode(row) -> bool:
        return any(isinstance(t, BNode) for t in row)

    # Solutions without blank nodes compare as multisets directly; only those with blank nodes
    # need the (expensive) isomorphism, which finds a bijection of their labels.
    plain_expected = Counter(r for r in expected_rows if not has_bnode(r))
    plain_actual = Counter(r for r in actual_rows if not has_bnode(r))
    if plain_expected != plain_actual:
        missing = list((plain_expected - plain_actual).elements())
        hint = f"; e.g. missing {tuple(t.n3() if t is not None else None for t in missing[0])}" if missing else ""
        return f"different solutions{hint}"
    blank_expected = [r for r in expected_rows if has_bnode(r)]
    blank_actual = [r for r in actual_rows if has_bnode(r)]
    if blank_expected and not isomorphic(_solutions_graph(expected_vars, blank_expected),
                                         _solutions_graph(expected_vars, blank_actual)):
        return "different solutions (those with blank nodes)"
    return ""


def same_order(expected_vars, expected_rows, actual_vars, actual_rows, keys: list[str]) -> str:
    """'' when the ORDER BY keys that are projected come in the same sequence (ties may permute)."""
    keys = [k for k in keys if k in expected_vars and k in actual_vars]
    if not keys:
        return ""

    def sequence(variables, rows):
        at = [list(variables).index(k) for k in keys]
        return [tuple(None if isinstance(row[i], BNode) else rdf11(row[i]) for i in at) for row in rows]

    if sequence(expected_vars, expected_rows) != sequence(actual_vars, actual_rows):
        return f"solutions in another order (ORDER BY {' '.join('?' + k for k in keys)})"
    return ""


def order_keys(algebra) -> list[str] | None:
    """The variables of the outermost ORDER BY, or None when the query does not order its solutions."""
    node = algebra
    while node is not None and getattr(node, "name", None) in ("SelectQuery", "Project", "Distinct", "Reduced",
                                                                "Slice", "ToMultiSet"):
        node = node.get("p")
    if getattr(node, "name", None) != "OrderBy":
        return None
    keys = []
    for condition in node.expr:
        expr = condition.get("expr") if hasattr(condition, "get") and "expr" in condition else condition
        keys += [str(v) for v in _variables(expr)]
    return keys


def _variables(expr):
    if isinstance(expr, rdflib.Variable):
        yield expr
    elif isinstance(expr, dict):
        for value in expr.values():
            yield from _variables(value)
    elif isinstance(expr, (list, tuple)):
        for value in expr:
            yield from _variables(value)


# ------------------------------------------------------------------ features a store may lack
_SERVICE = re.compile(r"\bSERVICE\b", re.IGNORECASE)
_GRAPH_KEYWORDS = re.compile(r"\b(FROM|GRAPH|NAMED|USING|WITH|LOAD|CLEAR|DROP|CREATE|ADD|MOVE|COPY)\b", re.IGNORECASE)


def strip_comments_and_strings(text: str) -> str:
    text = re.sub(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'(?:[^\'\\\n]|\\.)*\'', '""', text)
    text = re.sub(r"<[^<>\s]*>", "<>", text)
    return re.sub(r"#[^\n]*", "", text)


def needs_named_graphs(case: Case, text: str) -> bool:
    """Whether the case uses a dataset beyond one default graph (FROM, GRAPH, named graph data)."""
    return bool(case.graph_data or case.result_graph_data or _GRAPH_KEYWORDS.search(strip_comments_and_strings(text)))


def needs_service(text: str) -> bool:
    return bool(_SERVICE.search(strip_comments_and_strings(text)))


_RELATIVE_IRI = re.compile(r"<(?![A-Za-z][A-Za-z0-9+.-]*:)[^<>\s]*>")


def with_base(text: str, path: Path) -> str:
    """The request with its retrieval IRI as the base, as a SPARQL processor reading it from ``path`` has.

    Only where the text has relative IRIs, so that the other queries reach the router as written.
    """
    if not _RELATIVE_IRI.search(re.sub(r'"(?:[^"\\\n]|\\.)*"|#[^\n]*', "", text)):
        return text
    return f"BASE <{path.as_uri()}>\n{text}"


def to_ntriples(graph: rdflib.Graph) -> str:
    return graph.serialize(format="nt")


__all__ = ["Case", "Outcome", "Expected", "load_cases", "read_expected", "same_solutions", "same_order",
           "order_keys", "needs_named_graphs", "needs_service", "with_base", "rdf_format", "SUITE"]
