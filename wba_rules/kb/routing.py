"""Which SELECT queries owlready2's native SQL engine may answer: the shapes where it gives SPARQL's answer.

owlready2 translates SPARQL into SQL over its quadstore. That is 10 to 100 times faster than
rdflib over the same store for scans and aggregates, but SQL's semantics are not SPARQL's:
a FILTER on an unbound variable is true in SQL, values compare by storage order across
types, sub-selects lose their rows, and a variable predicate comes back as a storage id.
So a query runs natively only when its whole algebra is one of the shapes below, and on
rdflib otherwise:

* a basic graph pattern whose predicates are IRIs (no paths, no variables) and whose
  subjects and objects are variables or IRIs, optionally with OPTIONAL basic graph patterns
  (no FILTER inside them);
* FILTERs that are ``&&``/``||`` of comparisons (``< <= > >= = !=``) between numeric
  variables and numeric literals, a numeric variable being the object of a property whose
  every stored value is an ``xsd:double`` (checked on the store, not assumed) and which is
  bound outside any OPTIONAL;
* projection of variables, DISTINCT, LIMIT/OFFSET, ORDER BY numeric variables;
* COUNT, SUM, MIN, MAX, AVG of numeric variables (COUNT of anything) with GROUP BY
  variables.

The shapes are those the property test ``tests/property/test_query_routes.py`` compares
with rdflib over the exported graph and with Oxigraph; the W3C suites, whose data use other
predicates, all run on rdflib (see docs/sparql-conformance.md).

An update runs natively when it is DELETE/INSERT ... WHERE operations only, each WHERE one of
the shapes above (a pattern and its FILTERs: nothing to project or aggregate) and each
template made of IRIs and variables that WHERE binds outside OPTIONAL (no blank nodes, no
literals, no GRAPH); the same property test compares the store it leaves with rdflib's.
"""

from __future__ import annotations

from typing import Callable, Iterable

from rdflib import BNode, Literal, URIRef, Variable
from rdflib.paths import Path
from rdflib.namespace import XSD

__all__ = ["native_refusal", "native_update_refusal", "NUMERIC_DATATYPES"]

NUMERIC_DATATYPES = frozenset({XSD.double, XSD.float, XSD.decimal, XSD.integer, XSD.int, XSD.long})
_WRAPPERS = ("Slice", "Distinct", "Reduced", "Project", "OrderBy")
_COMPARISONS = {"<", "<=", ">", ">=", "=", "!="}
_AGGREGATES = {"Aggregate_Count", "Aggregate_Sum", "Aggregate_Min", "Aggregate_Max", "Aggregate_Avg"}


class _Refused(Exception):
    """The algebra leaves the native shapes; the message says where."""


def native_refusal(algebra, is_numeric_predicate: Callable[[URIRef], bool], data_prefix: str,
                   prologue=None) -> str:
    """'' when owlready2's native engine gives SPARQL's answer for this query, else why not.

    Parameters
    ----------
    algebra : rdflib algebra of a prepared query
    is_numeric_predicate : callable
        Whether every stored value of a predicate is numeric (asked of the store).
    data_prefix : str
        IRIs starting with it are asserted individuals: a query naming one starts from it,
        which rdflib does in milliseconds where the native engine scans (docs/benchmarks.md).
    """
    try:
        _check_query(algebra, is_numeric_predicate, data_prefix, prologue)
    except _Refused as exc:
        return str(exc)
    return ""


def native_update_refusal(operations, is_numeric_predicate: Callable[[URIRef], bool], data_prefix: str) -> str:
    """'' when owlready2's native engine makes the change SPARQL defines for this update, else why not.

    ``operations`` is the algebra of a prepared update; the other parameters are
    :func:`native_refusal`'s.
    """
    try:
        for operation in operations:
            _check_modify(operation, is_numeric_predicate, data_prefix)
    except _Refused as exc:
        return str(exc)
    return ""


def _check_modify(operation, is_numeric_predicate, data_prefix) -> None:
    if operation.name != "Modify":
        raise _Refused(f"{operation.name} (only DELETE/INSERT ... WHERE runs natively)")
    # a CompValue's get() returns the key itself for a missing key: ask with `in`
    if ("using" in operation and operation["using"]) or ("withClause" in operation and operation["withClause"]):
        raise _Refused("USING or WITH")
    node, filters = operation.where, []
    while getattr(node, "name", None) == "Filter":
        filters.append(node.expr)
        node = node.p
    bound, _, numeric = _pattern(node, is_numeric_predicate, data_prefix)
    for expr in filters:
        _check_filter(expr, bound & numeric)
    for clause in (operation[key] for key in ("delete", "insert") if key in operation and operation[key]):
        if "quads" in clause and any(clause["quads"].values()):
            raise _Refused("GRAPH in a template")
        for triple in clause["triples"] if "triples" in clause and clause["triples"] else ():
            for term in triple:
                if isinstance(term, Variable) and term not in bound:
                    raise _Refused(f"?{term} in a template is not bound outside OPTIONAL")
                if not isinstance(term, (Variable, URIRef)):
                    raise _Refused(f"a {type(term).__name__.lower()} in a template")


def _check_query(algebra, is_numeric_predicate, data_prefix, prologue) -> None:
    if algebra.name != "SelectQuery":
        raise _Refused(f"{algebra.name} (only SELECT runs natively)")
    if algebra.get("datasetClause"):
        raise _Refused("FROM clause")
    if prologue is not None and prologue.base:
        raise _Refused("BASE (owlready2 resolves no relative IRIs)")
    node, order, projected = algebra.p, [], None
    while getattr(node, "name", None) in _WRAPPERS:
        if node.name == "OrderBy":
            order = [c.expr if getattr(c, "name", None) == "OrderCondition" else c for c in node.expr]
        if node.name == "Project":
            projected = list(node.PV)
        node = node.p
    aggregated: set[Variable] = set()
    aggregate_inputs: list[tuple[str, object]] = []
    group_keys: list[Variable] = []
    while getattr(node, "name", None) == "Extend":  # (COUNT(?x) AS ?n): the aggregate's result renamed
        if not isinstance(node.expr, Variable):
            raise _Refused("an expression in SELECT or BIND")
        aggregated.add(node.var)
        node = node.p
    if node.name == "Filter" and _over_aggregates(node.p):
        raise _Refused("HAVING")
    if node.name == "AggregateJoin":
        for aggregate in node.A:
            kind = aggregate.name.rstrip("_")
            if kind == "Aggregate_Sample":  # the implicit SAMPLE of a GROUP BY key
                continue
            if kind not in _AGGREGATES or aggregate.get("distinct"):
                distinct = " DISTINCT" if aggregate.get("distinct") else ""
                raise _Refused(f"{kind.replace('Aggregate_', '').upper()}{distinct}")
            if not (isinstance(aggregate.vars, Variable) or aggregate.vars == "*"):
                raise _Refused("an aggregate of an expression")
            aggregate_inputs.append((kind, aggregate.vars))
        group = node.p  # rdflib builds an AggregateJoin over a Group only (GROUP BY, or implicit)
        group_keys = list(group.expr or [])
        if not all(isinstance(k, Variable) for k in group_keys):
            raise _Refused("GROUP BY an expression")
        node = group.p
    elif aggregated:
        raise _Refused("an expression in SELECT or BIND")
    filters = []
    while getattr(node, "name", None) == "Filter":
        filters.append(node.expr)
        node = node.p
    bound, maybe, numeric = _pattern(node, is_numeric_predicate, data_prefix)
    scope = bound | maybe
    for expr in filters:
        _check_filter(expr, bound & numeric)
    for variable in order:
        if not (isinstance(variable, Variable) and variable in bound and variable in numeric):
            raise _Refused("ORDER BY other than numeric variables bound outside OPTIONAL")
    for kind, variable in aggregate_inputs:
        if kind == "Aggregate_Count":
            if variable != "*" and variable not in scope:
                raise _Refused("COUNT of a variable the pattern does not bind")
        elif not (variable in bound and variable in numeric):
            raise _Refused(f"{kind.replace('Aggregate_', '').upper()} of a non-numeric or optional variable")
    for key in group_keys:
        if key not in bound:
            raise _Refused("GROUP BY a variable bound only in OPTIONAL")
    if aggregate_inputs and not group_keys:
        # Without GROUP BY an empty match is one solution in SPARQL (COUNT 0, SUM 0, AVG 0)
        # and a row of NULLs in SQL: only COUNT agrees.
        if any(kind != "Aggregate_Count" for kind, _ in aggregate_inputs):
            raise _Refused("an aggregate other than COUNT without GROUP BY")
    for variable in projected or []:
        if variable not in scope and variable not in aggregated:
            raise _Refused(f"?{variable} is projected but never bound")


def _over_aggregates(node) -> bool:
    """Whether ``node`` is the aggregates, under their renamings: a FILTER over it is a HAVING."""
    while node.name == "Extend":
        node = node.p
    return node.name == "AggregateJoin"


def _pattern(node, is_numeric_predicate, data_prefix) -> tuple[set, set, set]:
    """(variables bound in every solution, variables bound by OPTIONAL only, numeric variables)."""
    name = getattr(node, "name", None)
    if name == "BGP":
        return _bgp(node.triples, is_numeric_predicate, data_prefix)
    if name == "LeftJoin":
        if getattr(node.expr, "name", None) != "TrueFilter":
            raise _Refused("a FILTER inside OPTIONAL")
        optional = _unjoined(node.p2)
        if getattr(optional, "name", None) != "BGP":
            raise _Refused("OPTIONAL of a non-basic pattern")
        bound, maybe, numeric = _pattern(node.p1, is_numeric_predicate, data_prefix)
        inner, _, _ = _bgp(optional.triples, is_numeric_predicate, data_prefix)
        if inner & maybe:
            # a second OPTIONAL joining on a variable the first may leave unbound: NULL in SQL
            raise _Refused("an OPTIONAL joining on a variable bound only in another OPTIONAL")
        # The OPTIONAL adds no numbers: a variable bound outside it keeps the values bound there (a text,
        # say), and one bound only inside it is never compared, ordered or summed natively.
        return bound, maybe | (inner - bound), numeric
    if name == "Join" and node is not _unjoined(node):
        return _pattern(_unjoined(node), is_numeric_predicate, data_prefix)
    if name == "Join":  # { A OPTIONAL { B } C }: C joins what A and B gave
        left = _pattern(node.p1, is_numeric_predicate, data_prefix)
        right = _pattern(node.p2, is_numeric_predicate, data_prefix)
        if right[1] or (right[0] & left[1]):
            # SQL joins a NULL with nothing, SPARQL joins an unbound variable with anything
            raise _Refused("a join on a variable bound only in OPTIONAL")
        return left[0] | right[0], left[1], left[2] | right[2]
    raise _Refused(f"{name or type(node).__name__} pattern")


def _empty(node) -> bool:
    return getattr(node, "name", None) == "BGP" and not node.triples


def _unjoined(node):
    """``node`` without its joins to empty patterns: an update's WHERE, unlike a query's, is not simplified."""
    while getattr(node, "name", None) == "Join" and (_empty(node.p1) or _empty(node.p2)):
        node = node.p2 if _empty(node.p1) else node.p1
    return node


def _bgp(triples: Iterable, is_numeric_predicate, data_prefix) -> tuple[set, set, set]:
    bound, numeric, other_use = set(), set(), set()
    triples = list(triples)
    if not triples:
        raise _Refused("an empty pattern")
    for s, p, o in triples:
        if isinstance(p, (Variable, Path)) or not isinstance(p, URIRef):
            raise _Refused("a variable or path in predicate position")
        for term in (s, o):
            if isinstance(term, BNode):
                raise _Refused("a blank node in a pattern")
            if isinstance(term, Literal):
                raise _Refused("a literal in a pattern")
            if isinstance(term, URIRef) and term.startswith(data_prefix):
                raise _Refused("names an asserted individual (rdflib starts from it)")
        for term in (s, o):
            if isinstance(term, Variable):
                bound.add(term)
        other_use.add(s)
        if isinstance(o, Variable):
            (numeric if is_numeric_predicate(p) else other_use).add(o)
    if not bound:
        raise _Refused("a pattern without variables")
    return bound, set(), numeric - other_use


def _check_filter(expr, numeric: set) -> None:
    name = getattr(expr, "name", None)
    if name in ("ConditionalAndExpression", "ConditionalOrExpression"):
        for part in [expr.expr, *(expr.other or [])]:
            _check_filter(part, numeric)
        return
    if name == "RelationalExpression" and expr.op in _COMPARISONS:
        sides = (expr.expr, expr.other)
        if all(_numeric_operand(side, numeric) for side in sides) and any(isinstance(s, Variable) for s in sides):
            return
        raise _Refused("a FILTER comparing other than numeric variables bound outside OPTIONAL and numbers")
    raise _Refused("a FILTER other than comparisons of numbers")


def _numeric_operand(term, numeric: set) -> bool:
    if isinstance(term, Variable):
        return term in numeric
    if getattr(term, "name", None) in ("UnaryMinus", "UnaryPlus"):  # how the parser reads -1.5
        term = term.expr
    return isinstance(term, Literal) and term.datatype in NUMERIC_DATATYPES
