"""The W3C SPARQL 1.0 and 1.1 test suites on the embedded store and on Oxigraph.

Every query-evaluation, update-evaluation and syntax test of the manifests runs through the
stores' public ``query()``/``update()``. The outcome of each must be the one checked in:
``expected-failures.yaml`` lists the cases a store fails, each with the reason. A listed
case that passes fails this test too (so the list shrinks when a fix lands), as does an
unlisted failure. ``python -m tests.conformance.report`` writes docs/sparql-conformance.md.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
import rdflib
import yaml
from rdflib import BNode, Literal, URIRef

from tests.conformance.runner import EmbeddedTarget, RemoteTarget, lexical_forms_kept, run_case
from tests.conformance.w3c import load_cases, order_keys, same_order, same_solutions
from tests.helpers import own_parse_caches
from wba_rules.kb.oxigraph import serve
from wba_rules.kb.sparql import check_query

EXPECTED = Path(__file__).with_name("expected-failures.yaml")


def expected_failures() -> dict[str, dict[str, str]]:
    return yaml.safe_load(EXPECTED.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def cases():
    return load_cases()


@pytest.fixture(scope="module", autouse=True)
def _parses_kept_for_both_stores():
    """Both stores' runs parse the same 949 texts, more than the library keeps (256): kept for this module, the
    second run reuses the first's parses (12 s of a worker's time), and the library's caches are back after it."""
    with pytest.MonkeyPatch.context() as patch:
        own_parse_caches(patch, maxsize=None)
        yield


def _quiet():
    # rdflib logs a warning per odd IRI or literal of the suites (they are there on purpose)
    logging.getLogger("rdflib").setLevel(logging.ERROR)


def _compare(outcomes, store: str):
    expected = expected_failures()
    listed = expected[store]
    unstable = expected.get("unstable", {}).get(store, {})
    failed = {o.case.short: o.reason for o in outcomes if o.status == "failed" and o.case.short not in unstable}
    unexpected = {k: v for k, v in failed.items() if k not in listed}
    fixed = sorted(k for k in listed if k not in failed)
    lines = [f"  newly failing {k}: {v}" for k, v in sorted(unexpected.items())]
    lines += [f"  now passing (remove from expected-failures.yaml): {k}" for k in fixed]
    assert not lines, f"{store}: outcomes differ from {EXPECTED.name}:\n" + "\n".join(lines)


def test_the_suites_are_all_read(cases):
    kinds = {c.kind for c in cases}
    assert kinds == {"query", "update", "query-syntax", "update-syntax"}
    # the manifests of both suites hold 949 such tests; a reader that drops a manifest gives fewer
    assert len(cases) == 949
    assert all(c.request.is_file() for c in cases)
    assert all(c.result.is_file() for c in cases if c.kind == "query")


def test_embedded_store_conformance(cases):
    _quiet()
    target = EmbeddedTarget()
    try:
        with lexical_forms_kept():
            outcomes = [run_case(target, c) for c in cases]
    finally:
        target.close()
    assert sum(o.status == "passed" for o in outcomes) > 600
    _compare(outcomes, "embedded")


def test_remote_store_conformance_on_oxigraph(cases, tmp_path):
    _quiet()
    with serve(tmp_path / "oxigraph") as url:
        target = RemoteTarget(url)
        with lexical_forms_kept():
            outcomes = [run_case(target, c) for c in cases]
    assert sum(o.status == "passed" for o in outcomes) > 700
    _compare(outcomes, "oxigraph")


# --------------------------------------------------------------- the comparison itself
X, Y = URIRef("http://example/x"), URIRef("http://example/y")


def test_blank_nodes_match_up_to_renaming_only():
    a, b, c = BNode("a"), BNode("b"), BNode("c")
    expected = [(a, X), (b, X), (a, Y)]
    assert same_solutions(("s", "o"), expected, ("s", "o"), [(c, X), (b, X), (c, Y)]) == ""
    # one node in two solutions must stay one node: a bijection of labels is required
    assert same_solutions(("s", "o"), [(a, X), (a, Y)], ("s", "o"), [(a, X), (b, Y)]) != ""


def test_solutions_are_multisets_and_variables_are_unordered():
    one = Literal(1)
    assert same_solutions(("n",), [(one,), (one,)], ("n",), [(one,)]) != ""
    assert same_solutions(("a", "b"), [(X, one)], ("b", "a"), [(one, X)]) == ""
    assert same_solutions(("a",), [(None,)], ("a",), [(X,)]) != ""


def test_order_matters_only_for_order_by_keys():
    keys = order_keys(check_query("SELECT ?x ?y WHERE { ?x ?p ?y } ORDER BY ?y").algebra)
    assert keys == ["y"]
    rows = [(X, Literal(1)), (Y, Literal(2))]
    assert same_order(("x", "y"), rows, ("x", "y"), rows[::-1], keys) != ""
    tied = [(X, Literal(1)), (Y, Literal(1))]
    assert same_order(("x", "y"), tied, ("x", "y"), tied[::-1], keys) == ""
    assert order_keys(check_query("SELECT ?x WHERE { ?x ?p ?y }").algebra) is None


def test_simple_and_xsd_string_literals_are_one_term():
    plain, typed = Literal("abc"), Literal("abc", datatype=rdflib.XSD.string)
    assert same_solutions(("v",), [(plain,)], ("v",), [(typed,)]) == ""
