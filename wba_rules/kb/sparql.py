"""SPARQL 1.1 for the knowledge base: checked parsing, bound values, and result formats.

Every query is parsed by rdflib first, with the project's prefixes predeclared, so that a
malformed query fails with its line and column before any engine sees it. Values are bound
(``initBindings``), never spliced into the text.
"""

from __future__ import annotations

import csv
import functools
import io
import re
from dataclasses import dataclass
from typing import Any, Mapping

import rdflib
from pyparsing import ParseException
from rdflib import XSD, BNode, Literal, URIRef
from rdflib.plugins.sparql import prepareQuery, prepareUpdate

from wba_rules.errors import QueryError
from wba_rules.kb.namespace import PREFIXES

__all__ = ["QueryResult", "check_query", "check_update", "check_bindable_update", "with_bindings", "to_term",
           "prefix_header", "exact_doubles"]

Term = URIRef | Literal | BNode


def prefix_header() -> str:
    return "".join(f"PREFIX {name}: <{iri}>\n" for name, iri in PREFIXES.items())


def _query_error(exc: Exception, source: str) -> QueryError:
    if isinstance(exc, ParseException):
        return QueryError(f"line {exc.lineno}, column {exc.col}: syntax error: {exc.msg}", source=source)
    message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if "Unknown namespace prefix" in message:
        prefix = message.rsplit(":", 1)[-1].strip()
        known = ", ".join(PREFIXES)
        return QueryError(f"unknown prefix {prefix!r} (predeclared: {known})", source=source)
    return QueryError(f"invalid SPARQL: {message}", source=source)


@functools.lru_cache(maxsize=256)
def _prepared_query(text: str):
    return prepareQuery(text, initNs=PREFIXES)


def check_query(text: str, source: str = "query"):
    """Parse a SPARQL query (prefixes predeclared); QueryError with line and column if malformed.

    Parsed queries are cached by text, so a query run again is prepared only once.
    """
    try:
        return _prepared_query(text)
    except Exception as exc:  # rdflib raises plain Exceptions for some semantic errors
        raise _query_error(exc, source) from None


def check_update(text: str, source: str = "update"):
    """Parse a SPARQL update (prefixes predeclared); QueryError with line and column if malformed."""
    try:
        return prepareUpdate(text, initNs=PREFIXES)
    except Exception as exc:
        raise _query_error(exc, source) from None


# Tokens that may hold the text "WHERE {" without being it: strings, IRIs, comments.
_SKIPPED = re.compile("|".join((
    r'"""(?:[^"\\]|\\.|"(?!""))*"""', r"'''(?:[^'\\]|\\.|'(?!''))*'''",  # long strings
    r'"(?:[^"\\\n]|\\.)*"', r"'(?:[^'\\\n]|\\.)*'",  # strings
    r'<[^<>"{}|^`\\\s]*>', r"#[^\n]*")))  # IRIs, comments
_WHERE_GROUP = re.compile(r"\bWHERE\s*\{", re.IGNORECASE)


def with_bindings(text: str, bindings: Mapping[str, Any] | None, source: str = "query") -> str:
    """``text`` with each bound value as a ``BIND(term AS ?name)`` opening its outermost WHERE group.

    This is how values reach an engine that takes no ``initBindings`` (a remote endpoint,
    owlready2's update engine, whose VALUES support in updates writes invalid SQL). The
    terms are written by rdflib (``n3()``, escaped), so a value is always one RDF term, never
    SPARQL. A BIND opening a group joins the single solution it makes with the rest of the
    group, before the group's filters, which is what ``initBindings`` means. Strings, IRIs
    and comments are skipped when looking for ``WHERE {``.
    """
    terms = bindings_of(bindings)
    if not terms:
        return text
    position, match = 0, None
    while position < len(text):
        skipped = _SKIPPED.search(text, position)
        end = skipped.start() if skipped else len(text)
        match = _WHERE_GROUP.search(text, position, end)
        if match or skipped is None:
            break
        position = skipped.end()
    if match is None:
        raise QueryError("bound values need an explicit WHERE { ... } to bind into", source=source)
    binds = "".join(f" BIND({term.n3()} AS ?{name})" for name, term in terms.items())
    return text[:match.end()] + binds + " " + text[match.end():]


def check_bindable_update(text: str, bindings: Mapping[str, Any] | None, source: str = "update"):
    """Parse an update; with bindings, it must be one operation with a WHERE clause."""
    prepared = check_update(text, source)
    if bindings:
        operations = list(prepared.algebra)
        if len(operations) != 1 or operations[0].name not in ("Modify", "DeleteWhere"):
            raise QueryError("bound values apply to a single DELETE/INSERT ... WHERE update", source=source)
    return prepared


def to_term(value: Any) -> Term:
    """A Python value as an RDF term for binding: IRIs stay IRIs, numbers become typed literals."""
    if isinstance(value, (URIRef, Literal, BNode)):
        return value
    return Literal(value)


def bindings_of(values: Mapping[str, Any] | None) -> dict[str, Term]:
    return {name.lstrip("?$"): to_term(v) for name, v in (values or {}).items()}


@dataclass(frozen=True, eq=False)
class QueryResult:
    """A SPARQL result: rows of terms for SELECT, a boolean for ASK, a graph for CONSTRUCT/DESCRIBE."""

    kind: str  # "select", "ask" or "graph"
    variables: tuple[str, ...] = ()
    rows: tuple[tuple[Term | None, ...], ...] = ()
    boolean: bool | None = None
    graph: rdflib.Graph | None = None
    engine: str = "rdflib"

    @classmethod
    def from_rdflib(cls, result, engine: str = "rdflib") -> "QueryResult":
        if result.type == "SELECT":
            variables = tuple(str(v) for v in result.vars)
            return cls("select", variables, tuple(tuple(row) for row in result), engine=engine)
        if result.type == "ASK":
            return cls("ask", boolean=bool(result.askAnswer), engine=engine)
        graph = rdflib.Graph()
        for name, iri in PREFIXES.items():
            graph.bind(name, iri)
        for triple in result.graph if result.graph is not None else result:
            graph.add(triple)
        return cls("graph", graph=graph, engine=engine)

    def column(self, name: str) -> list[Any]:
        """One variable's values as Python values (None where unbound)."""
        index = self.variables.index(name)
        return [None if row[index] is None else (row[index].toPython() if isinstance(row[index], Literal)
                                                 else str(row[index])) for row in self.rows]

    def to_json(self) -> dict[str, Any]:
        """SPARQL 1.1 Query Results JSON (SELECT and ASK)."""
        if self.kind == "ask":
            return {"head": {}, "boolean": self.boolean}
        if self.kind != "select":
            raise QueryError("a CONSTRUCT or DESCRIBE result is a graph: export it as ttl, nt or jsonld")
        return {"head": {"vars": list(self.variables)},
                "results": {"bindings": [{v: _json_term(t) for v, t in zip(self.variables, row) if t is not None}
                                         for row in self.rows]}}

    def to_csv(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        if self.kind == "ask":
            writer.writerow(["boolean"])
            writer.writerow([str(self.boolean).lower()])
        else:
            writer.writerow(self.variables)
            for row in self.rows:
                writer.writerow(["" if t is None else str(t) for t in row])
        return out.getvalue()

    def to_table(self) -> str:
        if self.kind == "ask":
            return "yes" if self.boolean else "no"
        if self.kind == "graph":
            return self.graph.serialize(format="turtle")
        cells = [list(self.variables)] + [[_short(t) for t in row] for row in self.rows]
        widths = [max(len(r[k]) for r in cells) for k in range(len(self.variables))]
        lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(lines) + f"\n({len(self.rows)} rows)"


def _json_term(term: Term) -> dict[str, str]:
    if isinstance(term, URIRef):
        return {"type": "uri", "value": str(term)}
    if isinstance(term, BNode):
        return {"type": "bnode", "value": str(term)}
    out = {"type": "literal", "value": str(term)}
    if term.language:
        out["xml:lang"] = term.language
    elif term.datatype:
        out["datatype"] = str(term.datatype)
    return out


def _short(term: Term | None) -> str:
    if term is None:
        return ""
    text = str(term)
    for name, iri in PREFIXES.items():
        if isinstance(term, URIRef) and text.startswith(iri):
            return f"{name}:{text[len(iri):]}"
    return text


class _ExactLiteral(rdflib.Literal):
    """A literal that Turtle writes in full: rdflib shortens xsd:double to six digits."""

    def _literal_n3(self, use_plain: bool = False, qname_callback=None) -> str:
        return super()._literal_n3(False, qname_callback)


def exact_doubles(graph: rdflib.Graph) -> rdflib.Graph:
    """A copy of ``graph`` whose doubles Turtle writes in full."""
    out = rdflib.Graph(namespace_manager=graph.namespace_manager)
    for s, p, o in graph:
        if isinstance(o, rdflib.Literal) and o.datatype == XSD.double:
            o = _ExactLiteral(str(o), datatype=XSD.double)
        out.add((s, p, o))
    return out
