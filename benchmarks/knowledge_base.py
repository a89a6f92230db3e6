"""Knowledge-base throughput and query latency, embedded store beside Oxigraph and rdflib.

For 10^3 to 10^5 primitives (copies of a synthetic scene's primitives with distinct ids and
sizes) it times asserting one scene of that many primitives into:

* the embedded KB (owlready2 quadstore in an SQLite file, ``KnowledgeBase.assert_primitives``),
* an Oxigraph server on loopback (``RemoteKnowledgeBase``; one INSERT DATA per 20k triples),
* rdflib's own in-memory graph (``Graph.addN``), the engine the embedded KB falls back to,

then, at the largest size, the p50 and p95 latency of a selective query (one primitive by
id) and an aggregate query (count and mean area by type) on each. Run it with
``.venv/bin/python benchmarks/knowledge_base.py [--quick] [--markdown FILE]``.
"""

from __future__ import annotations

import argparse
import sqlite3
import statistics
import sys
import tempfile
import time
from pathlib import Path

import rdflib

from extraction import Table, machine_lines, markdown_table, text_table  # noqa: E402  (same folder)

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.helpers import many_primitives  # noqa: E402
from wba_rules.kb import KnowledgeBase  # noqa: E402
from wba_rules.kb.facts import fact_to_ntriples, scene_facts, scene_triples  # noqa: E402
from wba_rules.kb.oxigraph import serve  # noqa: E402
from wba_rules.kb.remote import RemoteKnowledgeBase  # noqa: E402
from wba_rules.kb.sparql import prefix_header  # noqa: E402
from wba_rules.rules import derive_into, load_ruleset  # noqa: E402

REPO = Path(__file__).resolve().parents[1]

SIZES = (1_000, 10_000, 100_000)
QUICK_SIZES = (1_000, 10_000)
QUERY_RUNS = 30
CHUNK_TRIPLES = 20_000
SELECTIVE = 'SELECT ?p ?a WHERE { ?p wba:primitiveId "P000777" ; wba:area ?a }'
AFFORDANCES = (REPO / "examples" / "queries" / "affordances-of-primitive.rq").read_text()
AGGREGATE = "SELECT ?type (COUNT(?p) AS ?n) (AVG(?a) AS ?mean) WHERE { ?p a ?type ; wba:area ?a } GROUP BY ?type"


def timed(run) -> float:
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def latencies(run) -> tuple[float, float]:
    run()  # warm: the first run pays for caches and query preparation
    samples = sorted(timed(run) for _ in range(QUERY_RUNS))
    return statistics.median(samples), samples[int(0.95 * (len(samples) - 1))]


def assert_remote(remote: RemoteKnowledgeBase, document) -> None:
    _, facts = scene_facts(document)
    for start in range(0, len(facts), CHUNK_TRIPLES):
        body = "\n".join(fact_to_ntriples(f) for f in facts[start:start + CHUNK_TRIPLES])
        remote._send_update(f"INSERT DATA {{\n{body}\n}}", "benchmark")


def sqlite_floor(kb_path: Path, folder: Path) -> float:
    """Seconds to write the KB's quad rows into a fresh file with owlready2's schema and no Python
    work per row: rows already abbreviated, one executemany per table, indexes built once after."""
    source = sqlite3.connect(kb_path)
    tables = {name: source.execute(f"SELECT * FROM {name}").fetchall() for name in ("objs", "datas")}
    schema = source.execute("SELECT type, sql FROM sqlite_master WHERE tbl_name IN ('objs', 'datas') "
                            "AND sql IS NOT NULL").fetchall()
    source.close()
    target = sqlite3.connect(folder / "floor.sqlite", isolation_level=None)
    target.execute("PRAGMA page_size = 32768")
    target.execute("PRAGMA cache_size = -200000")
    for kind, sql in schema:
        if kind == "table":
            target.execute(sql)
    start = time.perf_counter()
    target.execute("BEGIN")
    for name, rows in tables.items():
        target.executemany(f"INSERT INTO {name} VALUES ({', '.join('?' * len(rows[0]))})", rows)
    for kind, sql in schema:
        if kind == "index":
            target.execute(sql)
    target.execute("COMMIT")
    seconds = time.perf_counter() - start
    target.close()
    (folder / "floor.sqlite").unlink()
    return seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only 10^3 and 10^4 primitives")
    parser.add_argument("--markdown", metavar="FILE", default=None)
    args = parser.parse_args(argv)
    sizes = QUICK_SIZES if args.quick else SIZES
    print("\n".join(machine_lines()) + "\n")
    throughput = Table("Assertion of one scene", ["primitives", "triples", "embedded s", "embedded triples/s",
                                                  "SQLite floor s", "Oxigraph s", "rdflib s"], [],
                       ["embedded: KnowledgeBase.assert_primitives into an SQLite file (committed); SQLite floor: "
                        "the same rows written into owlready2's tables with no Python per row and the indexes "
                        "built once (the least any assertion into this schema can take); Oxigraph: "
                        f"INSERT DATA over HTTP in chunks of {CHUNK_TRIPLES} triples; rdflib: Graph.addN in memory"])
    latency = Table(f"Query latency at {sizes[-1]:,} primitives ({QUERY_RUNS} runs)",
                    ["store", "selective p50 ms", "selective p95 ms", "aggregate p50 ms", "aggregate p95 ms"], [],
                    ["selective: one primitive by id; aggregate: count and mean area by type"])
    affordance = Table(f"Selective affordance query at {sizes[-1]:,} primitives ({QUERY_RUNS} runs)",
                       ["query", "engine", "hypotheses in the KB", "rows", "p50 ms", "p95 ms"], [],
                       ["examples/queries/affordances-of-primitive.rq for one primitive, after deriving "
                        "rulesets/armar3.yaml over all primitives"])
    with tempfile.TemporaryDirectory() as folder:
        for size in sizes:
            print(f"  {size:,} primitives ...", file=sys.stderr)
            document = many_primitives(size)
            _, triples = scene_triples(document)
            kb_path = Path(folder) / f"kb-{size}.sqlite"
            kb = KnowledgeBase.open(kb_path)
            embedded_s = timed(lambda: kb.assert_primitives(document))
            floor_s = sqlite_floor(kb_path, Path(folder))  # before any hypotheses join the primitives
            graph = rdflib.Graph()
            rdflib_s = timed(lambda: graph.addN((s, p, o, graph) for s, p, o in triples))
            with serve(Path(folder) / f"oxigraph-{size}") as url:
                remote = RemoteKnowledgeBase.open(url)
                oxigraph_s = timed(lambda: assert_remote(remote, document))
                if size == sizes[-1]:
                    print("  deriving hypotheses for the affordance query ...", file=sys.stderr)
                    derivation = derive_into(kb, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
                    primitive = rdflib.URIRef(str(derivation.table["iri"][777]))
                    inline = "\n".join(line for line in AFFORDANCES.replace("?primitive ;", f"<{primitive}> ;")
                                        .splitlines() if "# param:" not in line)  # nothing left to bind
                    forms = (("embedded, IRI in the text", lambda: kb.query(inline)),
                             ("embedded, IRI bound", lambda: kb.query(AFFORDANCES, {"primitive": primitive})),
                             ("embedded, forced onto owlready2's native engine", lambda: kb._native_select(inline)))
                    for name, run in forms:
                        p50, p95 = latencies(run)
                        result = run()
                        affordance.rows.append([name, result.engine, f"{len(derivation):,}", f"{len(result.rows)}",
                                                f"{1000 * p50:.1f}", f"{1000 * p95:.1f}"])
                    routes = f"embedded (router: selective on {kb.route(SELECTIVE)[0]}, aggregate on " \
                             f"{kb.route(AGGREGATE)[0]})"
                    for name, run in ((routes, kb.query), ("Oxigraph", remote.query),
                                      ("rdflib in memory", lambda q: graph.query(prefix_header() + q))):
                        sel = latencies(lambda: run(SELECTIVE))
                        agg = latencies(lambda: run(AGGREGATE))
                        latency.rows.append([name, *(f"{1000 * v:.1f}" for v in (*sel, *agg))])
            kb.close()
            throughput.rows.append([f"{size:,}", f"{len(triples):,}", f"{embedded_s:.2f}",
                                    f"{len(triples) / embedded_s:,.0f}", f"{floor_s:.2f}", f"{oxigraph_s:.2f}",
                                    f"{rdflib_s:.2f}"])
    tables = [throughput, latency, affordance]
    print("\n\n".join(text_table(t) for t in tables))
    target_assert = next((float(r[2]) for r in throughput.rows if r[0] == "100,000"), None)
    forms = "; ".join(f"{row[0]}: {'met' if float(row[4]) < 20 else 'MISSED'} ({float(row[4]):.1f} ms)"
                      for row in affordance.rows[:2])
    targets = ["10^5 primitives asserted in under 3 s: "
               + ("not measured (--quick)" if target_assert is None else
                  ("met" if target_assert < 3 else "MISSED") + f" ({target_assert:.2f} s)"),
               f"selective affordance query p50 under 20 ms at {sizes[-1]:,}: {forms}"]
    print("\nTargets\n" + "\n".join(f"  {t}" for t in targets))
    if args.markdown:
        Path(args.markdown).write_text("\n\n".join(markdown_table(t) for t in tables) + "\n\n### Targets\n\n"
                                       + "\n".join(f"- {t}" for t in targets) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
