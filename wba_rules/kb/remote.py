"""A knowledge base behind any SPARQL 1.1 Protocol endpoint: many robots, one shared map.

Tested against an Oxigraph server (``oxigraph serve``: query at ``/query``, update at
``/update``). For Apache Jena Fuseki use ``http://HOST:3030/DATASET/query`` and
``.../update``; for GraphDB ``http://HOST:7200/repositories/REPO`` and
``.../repositories/REPO/statements``. Requests follow the protocol directly (POST of
``application/sparql-query`` and ``application/sparql-update``); results are parsed by rdflib.
"""

from __future__ import annotations

import io
import urllib.parse
import urllib.request
from pathlib import Path
from typing import Any, Mapping
from urllib.error import HTTPError, URLError

import rdflib
from rdflib.query import Result

from wba_rules.errors import KnowledgeBaseError, QueryError, QuerySyntaxError
from wba_rules.kb.base import FactStore, alignment_file
from wba_rules.kb.facts import SceneFacts, fact_to_ntriples, scene_facts
from wba_rules.kb.namespace import PREFIXES, WBA
from wba_rules.kb.sparql import (QueryResult, check_bindable_update, check_query, checked_bindings, exact_doubles,
                                 prefix_header, with_bindings)
from wba_rules.kb.store import EXPORT_FORMATS
from wba_rules.perception.records import PrimitivesDocument, read_primitives

__all__ = ["RemoteKnowledgeBase"]

_TIMEOUT_S = 30.0


class RemoteKnowledgeBase(FactStore):
    """The :class:`~wba_rules.kb.store.KnowledgeBase` API over HTTP.

    Parameters
    ----------
    query_endpoint : str
        URL of the SPARQL query service; for a bare Oxigraph URL (``http://host:port``),
        ``/query`` and ``/update`` are appended.
    update_endpoint : str, optional
        URL of the SPARQL update service (default: derived as above).
    """

    def __init__(self, query_endpoint: str, update_endpoint: str | None = None, *,
                 timeout_s: float = _TIMEOUT_S) -> None:
        for url in (query_endpoint, update_endpoint) if update_endpoint is not None else (query_endpoint,):
            parts = urllib.parse.urlsplit(url if isinstance(url, str) else "")
            if parts.scheme not in ("http", "https") or not parts.netloc:
                raise KnowledgeBaseError("not an http(s) URL of a SPARQL endpoint", source=str(url) if url else repr(url))
        base = query_endpoint.rstrip("/")
        if update_endpoint is None and not base.endswith("/query"):
            query_endpoint, update_endpoint = base + "/query", base + "/update"
        self.location = query_endpoint
        self._update_endpoint = update_endpoint or base.rsplit("/", 1)[0] + "/update"
        self._timeout_s = timeout_s

    @classmethod
    def open(cls, endpoint: str, update_endpoint: str | None = None) -> "RemoteKnowledgeBase":
        kb = cls(endpoint, update_endpoint)
        kb.query("ASK { ?s ?p ?o }")  # fails now, with a clear message, if nothing answers
        return kb

    def close(self) -> None:
        """Nothing to release: every request is its own HTTP exchange."""

    def __enter__(self) -> "RemoteKnowledgeBase":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def _post(self, url: str, body: str, content_type: str, accept: str, source: str) -> bytes:
        request = urllib.request.Request(url, data=body.encode("utf-8"), method="POST",
                                         headers={"Content-Type": content_type, "Accept": accept})
        try:
            with urllib.request.urlopen(request, timeout=self._timeout_s) as response:
                return response.read()
        except HTTPError as exc:
            detail = exc.read().decode("utf-8", errors="replace").strip().splitlines()
            # The protocol's 400 is a request the service cannot parse (our check passed it)
            kind = QuerySyntaxError if exc.code == 400 else QueryError
            raise kind(f"the endpoint refused it (HTTP {exc.code}): {detail[0] if detail else exc.reason}",
                             source=source) from None
        except (URLError, OSError) as exc:
            raise KnowledgeBaseError(f"cannot reach the SPARQL endpoint: {getattr(exc, 'reason', exc)}",
                                     source=self.location) from None

    def query(self, text: str, bindings: Mapping[str, Any] | None = None, *, source: str = "query") -> QueryResult:
        """Run a query on the endpoint; it is checked locally first (line and column of errors).

        Bound values travel as BINDs of RDF terms written by rdflib, opening the outermost
        WHERE group (see :func:`~wba_rules.kb.sparql.with_bindings`): a remote endpoint has
        no other way to receive them.
        """
        prepared = check_query(text, source)
        terms = checked_bindings(prepared, bindings, source, text)  # the same checks as the embedded store's
        body = prefix_header() + with_bindings(text, terms, source)
        kind = prepared.algebra.name
        if kind in ("ConstructQuery", "DescribeQuery"):
            data = self._post(self.location, body, "application/sparql-query", "application/n-triples", source)
            graph = rdflib.Graph()
            for name, iri in PREFIXES.items():
                graph.bind(name, iri)
            graph.parse(data=data.decode("utf-8"), format="nt")
            return QueryResult("graph", graph=graph, engine="remote")
        data = self._post(self.location, body, "application/sparql-query", "application/sparql-results+json", source)
        return QueryResult.from_rdflib(Result.parse(io.BytesIO(data), format="json"), engine="remote")

    def update(self, text: str, bindings: Mapping[str, Any] | None = None, *, source: str = "update") -> None:
        """Run a SPARQL 1.1 Update on the endpoint (bound values as for :meth:`query`)."""
        check_bindable_update(text, bindings, source)
        self._send_update(with_bindings(text, bindings, source), source)

    def _send_update(self, text: str, source: str) -> None:
        # Unchecked: for updates this module writes itself from rdflib terms. rdflib's parser
        # takes quadratic time on a large INSERT DATA, so checking those would dominate.
        self._post(self._update_endpoint, prefix_header() + text, "application/sparql-update", "*/*", source)

    def assert_primitives(self, document: PrimitivesDocument | str | Path) -> rdflib.URIRef:
        """Replace the scene's facts in one update request (idempotent)."""
        if not isinstance(document, PrimitivesDocument):
            document = read_primitives(document)
        scene, facts = scene_facts(document)
        body = "\n".join(fact_to_ntriples(f) for f in facts)
        scene_term = f"<{scene}>"
        # the grasp points first, while their primitives still say which scene they are in
        self._send_update(f"DELETE {{ ?g ?gp ?go }} WHERE {{ ?p {WBA.inScene.n3()} {scene_term} . "
                          f"?g {WBA.graspPointOf.n3()} ?p ; ?gp ?go }} ;\n"
                          f"DELETE WHERE {{ ?p {WBA.inScene.n3()} {scene_term} ; ?pp ?o }} ;\n"
                          f"DELETE WHERE {{ {scene_term} ?sp ?so }} ;\n"
                          f"INSERT DATA {{\n{body}\n}}", source="assert")
        return rdflib.URIRef(scene)

    def replace_derived(self, ruleset: str, scenes: list[str], facts: SceneFacts, described: list[str]) -> None:
        """One update request: the stale hypotheses and descriptions out, the new facts in."""
        values = " ".join(f"<{s}>" for s in scenes)
        parts = [f"DELETE {{ ?h ?p ?o }} WHERE {{ VALUES ?scene {{ {values} }} ?prim {WBA.inScene.n3()} ?scene . "
                 f"?h {WBA.onPrimitive.n3()} ?prim ; {WBA.derivedWithRuleset.n3()} <{ruleset}> ; ?p ?o }}"] \
            if scenes else []
        parts += [f"DELETE WHERE {{ <{s}> ?p ?o }}" for s in described]
        body = "\n".join(fact_to_ntriples(f) for f in facts.facts())
        parts.append(f"INSERT DATA {{\n{body}\n}}")
        self._send_update(" ;\n".join(parts), source="derive")

    def align(self, name: str) -> str:
        iri, path = alignment_file(name)
        # WHERE written out: a remote store binds ?o with a BIND opening it (see query)
        if not self.query("ASK WHERE { ?o a owl:Ontology }", {"o": rdflib.URIRef(iri)}).boolean:
            body = rdflib.Graph().parse(path, format="turtle").serialize(format="nt")
            self._send_update(f"INSERT DATA {{\n{body}\n}}", source=str(path))
        return iri

    def export(self, file_format: str = "ttl") -> str:
        if file_format not in EXPORT_FORMATS:
            raise KnowledgeBaseError(f"unknown export format {file_format!r}: expected one of "
                                     f"{', '.join(EXPORT_FORMATS)}")
        graph = self.query("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }").graph
        if file_format == "ttl":
            graph = exact_doubles(graph)
        return graph.serialize(format=EXPORT_FORMATS[file_format])
