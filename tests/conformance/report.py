"""Write docs/sparql-conformance.md: the W3C suites per folder on the embedded store, Oxigraph and rdflib alone.

``python -m tests.conformance.report [--write-expected]``: with ``--write-expected`` the
failures are also written to expected-failures.yaml, each with the reason of its category
(review the diff before committing it).
"""

from __future__ import annotations

import argparse
import collections
import logging
import platform
import tempfile
from pathlib import Path

import yaml

from tests.conformance.runner import EmbeddedTarget, RdflibTarget, RemoteTarget, lexical_forms_kept, run_case
from tests.conformance.w3c import load_cases
from wba_rules.kb.oxigraph import serve

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "sparql-conformance.md"
EXPECTED = Path(__file__).with_name("expected-failures.yaml")

PARSER = ("rdflib's SPARQL parser, which checks every query and update before any engine sees it, "
          "decides this syntax test the wrong way (upstream rdflib)")
ENGINE = "rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)"
STORE = ("the embedded store answers otherwise than rdflib on its own graph: owlready2's quadstore keeps "
         "literals by value (\"01\" and \"1\" become one term), or the router's engine differs")
REMOTE = "Oxigraph's answer differs from the W3C result"


def reason(store: str, case_short: str, outcome_reason: str, reference: dict[str, str]) -> str:
    if "syntax" in outcome_reason:
        return PARSER
    if store == "embedded":
        return ENGINE if case_short in reference else STORE
    return f"{REMOTE}: {outcome_reason}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--write-expected", action="store_true")
    args = parser.parse_args()
    logging.getLogger("rdflib").setLevel(logging.ERROR)
    cases = load_cases()
    with lexical_forms_kept():
        results = run_all(cases)
    failed = {name: {o.case.short: o.reason for o in outs if o.status == "failed"} for name, outs in results.items()}
    expected = {store: {k: reason(store, k, v, failed["rdflib"]) for k, v in sorted(failed[store].items())}
                for store in ("embedded", "oxigraph")}
    if args.write_expected and EXPECTED.exists():  # keep the hand-written list of unstable cases
        unstable = yaml.safe_load(EXPECTED.read_text(encoding="utf-8")).get("unstable", {})
        expected_out = {store: {k: v for k, v in entries.items() if k not in unstable.get(store, {})}
                        for store, entries in expected.items()}
        expected_out["unstable"] = unstable
    else:
        expected_out = expected
    if args.write_expected:
        header = ("# Cases of the W3C SPARQL suites that a store fails, each with the reason.\n"
                  "# tests/conformance/test_w3c_sparql.py fails when a listed case passes or an unlisted\n"
                  "# one fails. Regenerate with: python -m tests.conformance.report --write-expected\n")
        EXPECTED.write_text(header + yaml.safe_dump(expected_out, sort_keys=True, width=1000), encoding="utf-8")
    DOC.write_text(render(cases, results, expected), encoding="utf-8")
    print(f"wrote {DOC}")


def run_all(cases) -> dict:
    results = {}
    for name, make in (("embedded", EmbeddedTarget), ("rdflib", RdflibTarget)):
        target = make()
        results[name] = [run_case(target, c) for c in cases]
    with tempfile.TemporaryDirectory() as folder, serve(folder) as url:
        target = RemoteTarget(url)
        results["oxigraph"] = [run_case(target, c) for c in cases]
    return results


def render(cases, results, expected) -> str:
    folders = list(dict.fromkeys(c.folder for c in cases))
    counts = {name: collections.defaultdict(collections.Counter) for name in results}
    for name, outs in results.items():
        for o in outs:
            counts[name][o.case.folder][o.status] += 1
    lines = ["# SPARQL conformance", "",
             "The W3C SPARQL 1.0 (DAWG `data-r2`) and SPARQL 1.1 test suites, copied into",
             "`tests/data/w3c-sparql/` (W3C Software Notice and License, `LICENSE` there), run through the",
             "public `query()` and `update()` of each store: the embedded KB (its router choosing owlready2's",
             "native engine or rdflib per query) and `RemoteKnowledgeBase` on an Oxigraph server. rdflib on its",
             "own in-memory graph is a reference column, to tell the store's failures from the engine's.",
             "Results are compared as SPARQL defines them: solution multisets with blank nodes matched up to",
             "renaming, in order where ORDER BY makes order matter, graphs by isomorphism; a simple literal and",
             "an `xsd:string` literal are one term (RDF 1.1).", "",
             "`make test` runs the suites on both stores and checks every outcome against",
             "`tests/conformance/expected-failures.yaml`. Regenerate this page with",
             "`.venv/bin/python -m tests.conformance.report`.", "",
             f"Machine: {platform.platform()}, Python {platform.python_version()}.", "",
             "Passed / failed / not applicable per folder:", "",
             "| folder | embedded | oxigraph | rdflib alone |", "|---|---|---|---|"]
    for folder in folders:
        cells = []
        for name in ("embedded", "oxigraph", "rdflib"):
            c = counts[name][folder]
            cells.append(f"{c['passed']} / {c['failed']} / {c['n/a']}")
        lines.append(f"| {folder} | " + " | ".join(cells) + " |")
    totals = []
    for name in ("embedded", "oxigraph", "rdflib"):
        c = collections.Counter(o.status for o in results[name])
        totals.append(f"**{c['passed']} / {c['failed']} / {c['n/a']}**")
    lines.append("| **all** | " + " | ".join(totals) + " |")
    lines += ["", "## Not applicable", ""]
    na = collections.Counter((name, o.reason.split(":")[0]) for name, outs in results.items()
                             for o in outs if o.status == "n/a")
    for (name, why), n in sorted(na.items()):
        lines.append(f"- {name}: {n} cases: {why}")
    lines += ["", "## Failures and why", ""]
    for store, entries in expected.items():
        by_reason = collections.defaultdict(list)
        for case, why in entries.items():
            by_reason[why.split(":")[0] if store == "oxigraph" else why].append(case)
        lines.append(f"### {store}")
        lines.append("")
        for why, names in sorted(by_reason.items(), key=lambda kv: -len(kv[1])):
            lines.append(f"- {len(names)} cases: {why}: " + ", ".join(f"`{n}`" for n in names))
        lines.append("")
    engine = collections.Counter(o.reason for o in results["embedded"] if o.status == "passed" and o.reason)
    lines += ["## Which engine answered (embedded store, passed evaluation tests)", ""]
    for engine_name, n in engine.most_common():
        lines.append(f"- {engine_name}: {n}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
