"""Running the W3C cases on a store: the embedded KB (router deciding) or Oxigraph through RemoteKnowledgeBase.

Each target offers ``reset()``, ``load(case)``, ``query(text)``, ``update(text)`` and
``default_graph()``; everything goes through the stores' public API, as the CLI does.
"""

from __future__ import annotations

import contextlib
import urllib.parse
import urllib.request
from pathlib import Path

import rdflib
from rdflib import URIRef

from tests.conformance.w3c import (SUITE, Case, Outcome, needs_named_graphs, needs_service, order_keys, rdf_format,
                                   rdf11_graph, read_expected, same_order, same_solutions, with_base)
from wba_rules.errors import QuerySyntaxError, UnsupportedQueryError, WbaError
from wba_rules.kb.sparql import check_query


def _graph(path: Path) -> rdflib.Graph:
    return rdflib.Graph().parse(path, format=rdf_format(path), publicID=path.as_uri())


class EmbeddedTarget:
    """One in-memory KnowledgeBase, emptied (ontology included) before each case."""

    name = "embedded"
    named_graphs = False

    def __init__(self) -> None:
        from wba_rules.kb import KnowledgeBase

        self.kb = KnowledgeBase.open()

    def reset(self) -> None:
        self.kb.update("DELETE WHERE { ?s ?p ?o }")

    def load(self, case: Case) -> None:
        for path in case.data:
            self.kb.import_rdf(path, rdf_format(path))

    def default_graph(self) -> rdflib.Graph:
        return self.kb.to_graph()

    def close(self) -> None:
        self.kb.close()


class RemoteTarget:
    """An Oxigraph server; named graphs are loaded under their file IRIs, as FROM names them."""

    name = "oxigraph"
    named_graphs = True

    def __init__(self, url: str) -> None:
        from wba_rules.kb.remote import RemoteKnowledgeBase

        self.url = url
        self.kb = RemoteKnowledgeBase.open(url)

    def reset(self) -> None:
        self.kb.update("DROP SILENT ALL")

    def _insert(self, graph: rdflib.Graph, name: str | None) -> None:
        """Test data in through Oxigraph's Graph Store endpoint: setup, not the API under test."""
        body = graph.serialize(format="nt")
        if not body.strip():
            return
        target = "default" if name is None else "graph=" + urllib.parse.quote(name, safe="")
        request = urllib.request.Request(f"{self.url}/store?{target}", data=body.encode("utf-8"), method="POST",
                                         headers={"Content-Type": "application/n-triples"})
        urllib.request.urlopen(request, timeout=30).read()

    def load(self, case: Case, text: str = "") -> None:
        for path in case.data:
            self._insert(_graph(path), None)
        names = dict(case.graph_data)
        if text:
            algebra = check_query(with_base(text, case.request)).algebra if case.kind == "query" else None
            for clause in (algebra.get("datasetClause") or []) if algebra is not None else []:
                iri = clause.get("default") or clause.get("named")
                names.setdefault(str(iri), None)
        for name, path in names.items():
            path = path or _local(name)
            if path is not None and path.is_file():
                self._insert(_graph(path), name)

    def default_graph(self) -> rdflib.Graph:
        return self.kb.query("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }").graph

    def named_graph(self, name: str) -> rdflib.Graph:
        return self.kb.query(f"CONSTRUCT {{ ?s ?p ?o }} WHERE {{ GRAPH <{name}> {{ ?s ?p ?o }} }}").graph

    def graph_names(self) -> set[str]:
        return {str(g) for g in self.kb.query("SELECT DISTINCT ?g WHERE { GRAPH ?g { ?s ?p ?o } }").column("g")}

    def close(self) -> None:
        self.kb.close()


def _local(iri: str) -> Path | None:
    if not iri.startswith("file://"):
        return None
    from tests.conformance.w3c import _file

    path = _file(URIRef(iri))
    return path if SUITE in path.parents else None


def _fetches(text: str) -> bool:
    """Whether the request would make the server fetch something: LOAD or SERVICE (never run here)."""
    from tests.conformance.w3c import strip_comments_and_strings
    import re

    return bool(re.search(r"\b(LOAD|SERVICE)\b", strip_comments_and_strings(text), re.IGNORECASE))


@contextlib.contextmanager
def lexical_forms_kept():
    """rdflib normalises literals on parsing ("01"^^xsd:integer becomes "1"), which would merge terms
    the suites keep apart, in the data loaded and in the expected results alike."""
    before = rdflib.NORMALIZE_LITERALS
    rdflib.NORMALIZE_LITERALS = False
    try:
        yield
    finally:
        rdflib.NORMALIZE_LITERALS = before


def run_case(target, case: Case) -> Outcome:
    if not case.approved:
        return Outcome(case, "n/a", "withdrawn by the working group")
    if case.folder == "sparql11/entailment":
        return Outcome(case, "n/a", "entailment regimes: query() evaluates simple entailment (run a reasoner first)")
    text = case.request.read_text(encoding="utf-8", errors="surrogateescape")
    if needs_service(text) or _fetches(text):
        return Outcome(case, "n/a", "SERVICE or LOAD would reach out to the network")
    if case.kind.endswith("syntax"):
        return _syntax(target, case, text)
    if not target.named_graphs and needs_named_graphs(case, text):
        return Outcome(case, "n/a", "named graphs: the embedded KB is one default graph")
    target.reset()
    try:
        if target.name == "oxigraph":
            target.load(case, text)
        else:
            target.load(case)
    except WbaError as exc:
        return Outcome(case, "failed", f"data not loaded: {exc}")
    request = with_base(text, case.request)
    try:
        if case.kind == "query":
            return _compare_query(target, case, request)
        target.update(request) if hasattr(target, "update") else target.kb.update(request)
        return _compare_update(target, case)
    except UnsupportedQueryError as exc:
        return Outcome(case, "n/a", f"refused as unsupported: {exc.message}")
    except WbaError as exc:
        return Outcome(case, "failed", f"{type(exc).__name__}: {exc.message}")
    except Exception as exc:  # noqa: BLE001 - a crash of the public API is a failure to report
        return Outcome(case, "failed", f"crashed: {type(exc).__name__}: {str(exc).splitlines()[0][:120]}")


def _syntax(target, case: Case, text: str) -> Outcome:
    request = with_base(text, case.request)
    if case.kind == "update-syntax":
        target.reset()
    try:
        if case.kind == "query-syntax":
            target.kb.query(request)
        else:
            target.kb.update(request)
    except QuerySyntaxError as exc:
        if case.positive:
            return Outcome(case, "failed", f"rejected valid syntax: {exc.message}")
        return Outcome(case, "passed")
    except WbaError as exc:
        # Parsed, then refused or failed while running: the syntax was accepted.
        if case.positive:
            return Outcome(case, "passed", f"parsed; then {type(exc).__name__}")
        return Outcome(case, "failed", f"accepted invalid syntax, then {type(exc).__name__}: {exc.message}")
    except Exception as exc:  # noqa: BLE001
        return Outcome(case, "failed", f"crashed: {type(exc).__name__}: {str(exc).splitlines()[0][:120]}")
    return Outcome(case, "passed") if case.positive else Outcome(case, "failed", "accepted invalid syntax")


def _compare_query(target, case: Case, request: str) -> Outcome:
    result = target.kb.query(request)
    expected = read_expected(case.result)
    if expected.kind == "ask":
        if result.kind != "ask":
            return Outcome(case, "failed", f"a {result.kind} result, expected a boolean")
        ok = result.boolean == expected.boolean
        return Outcome(case, "passed" if ok else "failed", "" if ok else f"{result.boolean}, expected {expected.boolean}")
    if expected.kind == "graph":
        if result.kind != "graph":
            return Outcome(case, "failed", f"a {result.kind} result, expected a graph")
        ok = rdflib.compare.isomorphic(rdf11_graph(result.graph), rdf11_graph(expected.graph))
        return Outcome(case, "passed" if ok else "failed",
                       "" if ok else f"graph of {len(result.graph)} triples, expected {len(expected.graph)}")
    if result.kind != "select":
        return Outcome(case, "failed", f"a {result.kind} result, expected solutions")
    problem = same_solutions(expected.variables, expected.rows, result.variables, result.rows)
    keys = order_keys(check_query(request).algebra)
    if not problem and keys:
        problem = same_order(expected.variables, expected.rows, result.variables, result.rows, keys)
    engine = f" [{result.engine}]"
    return Outcome(case, "failed", problem + engine) if problem else Outcome(case, "passed", engine.strip(" []"))


def _compare_update(target, case: Case) -> Outcome:
    expected = _graph(case.result) if case.result is not None else rdflib.Graph()
    actual = target.default_graph()
    if not rdflib.compare.isomorphic(rdf11_graph(actual), rdf11_graph(expected)):
        return Outcome(case, "failed", f"default graph of {len(actual)} triples, expected {len(expected)}")
    if target.named_graphs:
        wanted = dict(case.result_graph_data)
        present = target.graph_names()
        for name, path in wanted.items():
            if not rdflib.compare.isomorphic(rdf11_graph(target.named_graph(name)), rdf11_graph(_graph(path))):
                return Outcome(case, "failed", f"graph <{name}> differs from its expected content")
        extra = present - set(wanted)
        if extra:
            return Outcome(case, "failed", f"unexpected graphs {sorted(extra)}")
    return Outcome(case, "passed")


class _RdflibStore:
    """rdflib's own in-memory graph behind the query()/update() surface: the reference column of the report."""

    def __init__(self) -> None:
        self.graph = rdflib.Graph()

    def query(self, text: str):
        from wba_rules.kb.sparql import QueryResult, check_query as parse, refuse_datasets

        prepared = parse(text)
        refuse_datasets(prepared)  # rdflib would fetch FROM and SERVICE IRIs from the network
        try:
            return QueryResult.from_rdflib(self.graph.query(prepared), algebra=prepared.algebra)
        except WbaError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise WbaError(f"query failed: {exc}") from None

    def update(self, text: str) -> None:
        from wba_rules.kb.sparql import check_update, refuse_update_datasets

        prepared = check_update(text)
        refuse_update_datasets(prepared)  # LOAD would fetch from the network
        self.graph.update(prepared)


class RdflibTarget:
    """Not a store of ours: rdflib alone, to tell the store's failures from the engine's in the report."""

    name = "rdflib"
    named_graphs = False

    def __init__(self) -> None:
        self.kb = _RdflibStore()

    def reset(self) -> None:
        self.kb.graph = rdflib.Graph()

    def load(self, case: Case) -> None:
        for path in case.data:
            self.kb.graph += _graph(path)

    def default_graph(self) -> rdflib.Graph:
        return self.kb.graph

    def close(self) -> None:
        pass
