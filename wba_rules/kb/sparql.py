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
from pathlib import Path
from typing import Any, Mapping

import rdflib
from pyparsing import ParseException
from rdflib import XSD, BNode, Literal, URIRef
from rdflib.plugins.sparql import prepareQuery, prepareUpdate

from wba_rules.errors import QueryError, QuerySyntaxError, UnsupportedQueryError
from wba_rules.kb.namespace import PREFIXES

__all__ = ["QueryResult", "Parameter", "check_query", "check_update", "check_bindable_update", "with_bindings",
           "to_term", "prefix_header", "exact_doubles", "declared_parameters", "checked_bindings", "refuse_datasets",
           "refuse_update_datasets", "valid_iri", "read_sparql_file", "pasteable", "evaluation_error", "inline_numbers"]

Term = URIRef | Literal | BNode


def prefix_header() -> str:
    return "".join(f"PREFIX {name}: <{iri}>\n" for name, iri in PREFIXES.items())


def _query_error(exc: Exception, source: str) -> QueryError:
    if isinstance(exc, ParseException):
        return QuerySyntaxError(f"line {exc.lineno}, column {exc.col}: syntax error: {exc.msg}", source=source)
    message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if "Unknown namespace prefix" in message:
        prefix = message.rsplit(":", 1)[-1].strip()
        known = ", ".join(PREFIXES)
        return QuerySyntaxError(f"unknown prefix {prefix!r} (predeclared: {known})", source=source)
    return QuerySyntaxError(f"invalid SPARQL: {message}", source=source)


def read_sparql_file(path: str | Path, kind: str = "query") -> str:
    """The text of a .rq/.ru file; QueryError naming the file when it is missing or not UTF-8."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise QueryError(f"not UTF-8 text (byte {exc.start}): a SPARQL {kind} file must be UTF-8",
                         source=str(path)) from None
    except IsADirectoryError:
        article = "an" if kind == "update" else "a"
        raise QueryError(f"is a directory, not {article} {kind} file", source=str(path)) from None
    except FileNotFoundError:
        raise QueryError(f"no such {kind} file", source=str(path)) from None
    except OSError as exc:
        raise QueryError(f"cannot read: {exc.strerror}", source=str(path)) from None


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


@functools.lru_cache(maxsize=256)
def _prepared_update(text: str):
    return prepareUpdate(text, initNs=PREFIXES)


def check_update(text: str, source: str = "update"):
    """Parse a SPARQL update (prefixes predeclared); QueryError with line and column if malformed.

    Beyond rdflib's parser, the grammar's rules on data blocks are enforced: no variables in
    INSERT DATA or DELETE DATA, and no blank nodes in DELETE DATA or a DELETE template.

    Parsed updates are cached by text, as queries are: rdflib took a third of a second to parse
    one compiled rule, and the tests and a derivation repeated over scenes send the same text
    again. The prepared update is shared, so it must not be changed by whoever runs it.
    """
    try:
        prepared = _prepared_update(text)
    except Exception as exc:
        raise _query_error(exc, source) from None
    for operation in prepared.algebra:
        _check_data_blocks(operation, source)
    return prepared


def _terms_of(clause) -> list:
    if clause is None:
        return []
    terms = [t for triple in (dict.get(clause, "triples") or []) for t in triple]
    for graph, triples in (dict.get(clause, "quads") or {}).items():
        terms += [graph] + [t for triple in triples for t in triple]
    return terms


def _check_data_blocks(operation, source: str) -> None:
    name = operation.name
    if name in ("InsertData", "DeleteData"):
        keyword = "INSERT DATA" if name == "InsertData" else "DELETE DATA"
        if any(isinstance(t, rdflib.Variable) for t in _terms_of(operation)):
            raise QuerySyntaxError(f"a variable in {keyword}: data blocks hold terms only", source=source)
        if name == "DeleteData" and any(isinstance(t, BNode) for t in _terms_of(operation)):
            raise QuerySyntaxError("a blank node in DELETE DATA is not allowed", source=source)
    if name == "Modify" and any(isinstance(t, BNode) for t in _terms_of(dict.get(operation, "delete"))):
        raise QuerySyntaxError("a blank node in a DELETE template is not allowed", source=source)
    if name == "DeleteWhere" and any(isinstance(t, BNode) for t in _terms_of(operation)):
        raise QuerySyntaxError("a blank node in DELETE WHERE is not allowed", source=source)


def evaluation_error(exc: Exception, kind: str, source: str) -> QueryError:
    """A one-line error for a failure inside the evaluator, without its internals.

    rdflib reports some evaluation failures as TypeErrors between its own classes; the
    user learns that evaluation failed and how to see the detail (``wba --debug``).
    """
    if isinstance(exc, (TypeError, AttributeError, KeyError, IndexError, AssertionError)):
        return QueryError(f"{kind} failed: rdflib could not evaluate it ({type(exc).__name__} inside the "
                          "evaluator; wba --debug shows where)", source=source)
    text = str(exc).strip().splitlines()
    return QueryError(f"{kind} failed: {text[0] if text else type(exc).__name__}", source=source)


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


_VARIABLE = re.compile(r"[?$]([A-Za-z_][A-Za-z0-9_]*)")


def inline_numbers(text: str, terms: Mapping[str, Term], projected: set[str]) -> str | None:
    """``text`` with each bound number written in place of its variable, or None when that would change it.

    For owlready2's engine, which takes no bindings: a number bound to a variable that the
    query does not project means the same as that number in the text. Anything else bound
    (IRIs, strings, projected variables) leaves the query to rdflib. Strings, IRIs and
    comments are skipped when looking for the variables.
    """
    numbers = {}
    for name, term in terms.items():
        if name in projected or not (isinstance(term, Literal) and term.datatype in (XSD.double, XSD.integer,
                                                                                      XSD.decimal, XSD.float)):
            return None
        value = term.toPython()
        if not isinstance(value, (int, float)) or isinstance(value, bool) or value != value:
            return None
        numbers[name] = repr(float(value)) if isinstance(value, float) else str(int(value))
    out, position = [], 0
    while position < len(text):
        skipped = _SKIPPED.search(text, position)
        end = skipped.start() if skipped else len(text)
        out.append(_VARIABLE.sub(lambda m: numbers.get(m.group(1), m.group(0)), text[position:end]))
        if skipped is None:
            break
        out.append(skipped.group(0))
        position = skipped.end()
    return "".join(out)


def check_bindable_update(text: str, bindings: Mapping[str, Any] | None, source: str = "update"):
    """Parse an update; with bindings, it must be one operation with a WHERE clause."""
    prepared = check_update(text, source)
    if bindings:
        operations = list(prepared.algebra)
        if len(operations) != 1 or operations[0].name not in ("Modify", "DeleteWhere"):
            raise QueryError("bound values apply to a single DELETE/INSERT ... WHERE update", source=source)
    return prepared


# ----------------------------------------------------------------- datasets the embedded KB lacks
def _walk(node):
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            yield item
            stack.extend(v for v in item.values() if isinstance(v, (dict, list, tuple)))
        elif isinstance(item, (list, tuple)):
            stack.extend(v for v in item if isinstance(v, (dict, list, tuple)))


def refuse_datasets(prepared, source: str = "query") -> None:
    """UnsupportedQueryError for FROM, GRAPH and SERVICE: the embedded KB is one default graph.

    rdflib would otherwise load a FROM IRI from the web or the file system, and SERVICE
    sends the query elsewhere: a query of the KB reads the KB only.
    """
    if prepared.algebra.get("datasetClause"):
        raise UnsupportedQueryError("FROM and FROM NAMED are not supported: the embedded KB is one default "
                                    "graph", source=source)
    for node in _walk(prepared.algebra):
        name = getattr(node, "name", "")
        if name == "ServiceGraphPattern":
            raise UnsupportedQueryError("SERVICE is not supported: a query of the KB reads the KB only",
                                        source=source)
        if name == "Graph":
            raise UnsupportedQueryError("GRAPH is not supported: the embedded KB is one default graph", source=source)


_WHOLE_STORE = ("DEFAULT", "ALL")


def refuse_update_datasets(prepared, source: str = "update") -> None:
    """UnsupportedQueryError for LOAD, named-graph management and graph templates in an update."""
    for operation in prepared.algebra:
        name = operation.name
        if name == "Load":
            raise UnsupportedQueryError("LOAD is not supported: the KB does not fetch documents "
                                        "(use wba kb import)", source=source)
        if name in ("Clear", "Drop") and str(operation.get("graphiri")) not in _WHOLE_STORE:
            raise UnsupportedQueryError(f"{name.upper()} of a named graph is not supported: the embedded KB is "
                                        "one default graph", source=source)
        if name in ("Create", "Add", "Move", "Copy"):
            raise UnsupportedQueryError(f"{name.upper()} is not supported: the embedded KB is one default graph",
                                        source=source)
        if dict.get(operation, "withClause") or dict.get(operation, "using"):
            raise UnsupportedQueryError("WITH and USING are not supported: the embedded KB is one default graph",
                                        source=source)
        clauses = [operation] + [dict.get(operation, k) for k in ("insert", "delete")
                                 if dict.get(operation, k) is not None]
        where = [getattr(node, "name", "") for node in _walk(dict.get(operation, "where"))]
        if "ServiceGraphPattern" in where:
            raise UnsupportedQueryError("SERVICE is not supported: an update of the KB reads the KB only",
                                        source=source)
        if any(dict.get(clause, "quads") for clause in clauses) or "Graph" in where:
            raise UnsupportedQueryError("GRAPH is not supported: the embedded KB is one default graph", source=source)


# ----------------------------------------------------------------- parameters
# [ \t], not \s, after the name: a declaration without a doc must not take the next line as its doc
_PARAMETER = re.compile(r"^[ \t]*#[ \t]*param:[ \t]*\??([A-Za-z_][A-Za-z0-9_]*)[ \t]*(?:\(([^)]*)\))?[ \t]*(.*)$",
                        re.MULTILINE)
_VARNAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
PARAMETER_TYPES = {"xsd:double": XSD.double, "xsd:decimal": XSD.decimal, "xsd:integer": XSD.integer,
                   "xsd:string": XSD.string, "xsd:boolean": XSD.boolean, "iri": None}


@dataclass(frozen=True)
class Parameter:
    """A value a query expects to be bound, declared as ``# param: NAME (TYPE) what it means``."""

    name: str
    datatype: str  # a key of PARAMETER_TYPES
    doc: str = ""


def declared_parameters(text: str, source: str = "query") -> dict[str, Parameter]:
    """The parameters a query declares in ``# param:`` comments, by name, in order.

    ``# param: min_area (xsd:double) smallest area in m^2``; the type is one of
    ``xsd:double``, ``xsd:decimal``, ``xsd:integer``, ``xsd:string``, ``xsd:boolean`` or
    ``iri``, ``xsd:string`` when omitted.
    """
    out: dict[str, Parameter] = {}
    for match in _PARAMETER.finditer(text):
        name, datatype, doc = match.group(1), (match.group(2) or "xsd:string").strip(), match.group(3).strip()
        if datatype not in PARAMETER_TYPES:
            line = text.count("\n", 0, match.start()) + 1
            raise QueryError(f"line {line}: parameter {name}: unknown type {datatype!r} (expected one of "
                             f"{', '.join(PARAMETER_TYPES)})", source=source)
        out[name] = Parameter(name, datatype, doc)
    return out


def _query_variables(prepared) -> set[str]:
    names = set()
    for node in _walk(prepared.algebra):
        names.update(str(v) for v in node.get("_vars", ()) if isinstance(v, rdflib.Variable))
    for node in _walk(prepared.algebra):
        for value in node.values():
            if isinstance(value, rdflib.Variable):
                names.add(str(value))
    return names


def valid_iri(text: str) -> bool:
    """An absolute IRI with none of the characters SPARQL and N-Triples forbid inside ``<...>``."""
    return bool(re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:[^\x00-\x20<>\"{}|^`\\]*$", text))


def _typed(value: Any, parameter: Parameter, source: str) -> Term:
    datatype = PARAMETER_TYPES[parameter.datatype]
    if parameter.datatype == "iri":
        if not (isinstance(value, URIRef) or (isinstance(value, str) and valid_iri(value))):
            raise QueryError(f"parameter {parameter.name} is an IRI, got {value!r}", source=source)
        return URIRef(str(value))
    if isinstance(value, (URIRef, BNode)):
        raise QueryError(f"parameter {parameter.name} is {parameter.datatype}, got the IRI <{value}>", source=source)
    lexical = str(value.toPython() if isinstance(value, Literal) else value)
    if parameter.datatype in ("xsd:double", "xsd:decimal", "xsd:integer"):
        try:
            number = int(lexical) if parameter.datatype == "xsd:integer" else float(lexical)
        except (TypeError, ValueError):
            raise QueryError(f"parameter {parameter.name} is {parameter.datatype}, got {value!r}",
                             source=source) from None
        if isinstance(number, float) and number != number:
            raise QueryError(f"parameter {parameter.name} is NaN", source=source)
        return Literal(number, datatype=datatype)
    if parameter.datatype == "xsd:boolean":
        if lexical.lower() not in ("true", "false", "1", "0"):
            raise QueryError(f"parameter {parameter.name} is xsd:boolean, got {value!r}", source=source)
        return Literal(lexical.lower() in ("true", "1"))
    return Literal(lexical)


def checked_bindings(prepared, bindings: Mapping[str, Any] | None, source: str = "query",
                     text: str | None = None) -> dict[str, Term]:
    """Bound values as RDF terms, after checking them against the query.

    Refused, each with a one-line QueryError: a name that is not a SPARQL variable name, a
    name the query does not use, an IRI that is not valid, and, for a query that declares
    parameters (``# param:``), a declared parameter left unbound or a value that is not of
    its declared type.
    """
    values = {str(name).lstrip("?$"): value for name, value in (bindings or {}).items()}
    declared = declared_parameters(text, source) if text is not None else {}
    used = _query_variables(prepared)
    for name in values:
        if not _VARNAME.match(name):
            raise QueryError(f"--bind {name!r}: not a variable name", source=source)
        if name not in used:
            hint = f"; it declares {', '.join(declared)}" if declared else ""
            raise QueryError(f"--bind {name}: the query has no variable ?{name}{hint}", source=source)
    missing = [p for name, p in declared.items() if name not in values]
    if missing:
        p = missing[0]
        raise QueryError(f"parameter {p.name} ({p.datatype}) is not bound: give --bind {p.name}=VALUE"
                         + (f" ({p.doc})" if p.doc else ""), source=source)
    terms = {}
    for name, value in values.items():
        term = _typed(value, declared[name], source) if name in declared else to_term(value)
        if isinstance(term, URIRef) and not valid_iri(str(term)):
            raise QueryError(f"--bind {name}: {str(term)!r} is not a valid IRI", source=source)
        terms[name] = term
    return terms


def to_term(value: Any) -> Term:
    """A Python value as an RDF term for binding: IRIs stay IRIs, numbers become typed literals."""
    if isinstance(value, (URIRef, Literal, BNode)):
        return value
    return Literal(value)


def bindings_of(values: Mapping[str, Any] | None) -> dict[str, Term]:
    return {name.lstrip("?$"): to_term(v) for name, v in (values or {}).items()}


def _aggregates(node) -> bool:
    """Whether a query's algebra aggregates (GROUP BY, COUNT, ...) anywhere."""
    if getattr(node, "name", None) == "AggregateJoin":
        return True
    children = node.values() if isinstance(node, dict) else node if isinstance(node, (list, tuple)) else ()
    return any(_aggregates(child) for child in children if isinstance(child, (dict, list, tuple)))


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
    def from_rdflib(cls, result, engine: str = "rdflib", *, algebra=None) -> "QueryResult":
        """A result rdflib evaluated (``algebra``: its query's) or parsed from a results document (no ``algebra``).

        The rows come from the solutions, not from iterating the result: rdflib's iteration drops
        every solution that binds none of the projected variables (``SELECT ?x`` where an OPTIONAL
        matched nothing), which SPARQL keeps. It does so for the empty group its evaluator gives an
        aggregate grouped over no solutions, which SPARQL has no row for; so of an evaluated
        aggregate query the empty solutions are dropped, as rdflib does.
        """
        if result.type == "SELECT":
            variables = tuple(str(v) for v in result.vars)
            grouped = algebra is not None and _aggregates(algebra)
            rows = tuple(tuple(solution.get(v) for v in result.vars) for solution in result.bindings
                         if solution or not grouped)
            return cls("select", variables, rows, engine=engine)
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
                writer.writerow([_csv_term(t) for t in row])
        return out.getvalue()

    def to_table(self) -> str:
        if self.kind == "ask":
            return "yes" if self.boolean else "no"
        if self.kind == "graph":
            return self.graph.serialize(format="turtle")
        cells = [list(self.variables)] + [[_display(t) for t in row] for row in self.rows]
        widths = [max(len(r[k]) for r in cells) for k in range(len(self.variables))]
        lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(lines) + f"\n({len(self.rows)} rows)"


def _csv_term(term: Term | None) -> str:
    """A CSV cell (SPARQL 1.1 Query Results CSV, "CSV Terms"): IRIs bare, blank nodes ``_:label``, literals'
    lexical forms."""
    if term is None:
        return ""
    return f"_:{term}" if isinstance(term, BNode) else str(term)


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


# A conservative PN_LOCAL: what any SPARQL parser reads back without escapes.
_LOCAL_NAME = re.compile(r"^[A-Za-z0-9_]([A-Za-z0-9_.-]*[A-Za-z0-9_-])?$")


def pasteable(term: Term | None) -> str:
    """A term as a person can paste it back into a query: ``wba:Plane``, ``<full IRI>``, ``_:b0``, a literal."""
    if term is None:
        return ""
    if isinstance(term, BNode):
        return f"_:{term}"
    text = str(term)
    if isinstance(term, URIRef):
        for name, iri in PREFIXES.items():
            if text.startswith(iri) and _LOCAL_NAME.match(text[len(iri):]):
                return f"{name}:{text[len(iri):]}"
        return f"<{text}>"
    return text


_ROUNDED = {XSD.double, XSD.float, XSD.decimal}


def _display(term: Term | None) -> str:
    """A table cell: IRIs pasteable, doubles and decimals to four significant digits (CSV and JSON are exact)."""
    if isinstance(term, Literal) and term.datatype in _ROUNDED:
        try:
            return f"{float(term):.4g}"
        except ValueError:  # an ill-typed literal keeps its lexical form
            return str(term)
    return pasteable(term)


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
