"""Derivation speed: the NumPy engine, end to end with the KB, store-native SPARQL, and Pellet.

On random primitives spread across the thresholds of ``rulesets/armar3.yaml``:

* engine: :func:`wba_rules.rules.derive` on a table already in memory, 10^3 to 10^6 primitives
  (median of 3 runs);
* end to end with the KB (10^3 to 10^5): read the primitives from an SQLite KB, derive, and
  assert the hypotheses with provenance (:func:`derive_into`);
* store-native: the ruleset compiled to SPARQL Update, run by an Oxigraph server (10^3, 10^4)
  and by the embedded KB (10^3; rdflib evaluates it there, see the docs);
* Pellet: the crisp part of the same rules as SWRL, run by Pellet through owlready2 on the
  same KB (10^3, 10^4); its matches are compared with the engine's hypotheses.

Run ``.venv/bin/python benchmarks/rules.py [--quick] [--markdown FILE]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from extraction import Table, machine_lines, markdown_table, text_table  # noqa: E402  (same folder)

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.helpers import random_document, random_primitive_table  # noqa: E402
from tests.reference_engine import previous_derive  # noqa: E402
from wba_rules.kb import KnowledgeBase  # noqa: E402
from wba_rules.kb.oxigraph import serve  # noqa: E402
from wba_rules.kb.remote import RemoteKnowledgeBase  # noqa: E402
from wba_rules.rules import derive, derive_into, load_ruleset  # noqa: E402
from wba_rules.rules.sparql import derive_in_store  # noqa: E402
from wba_rules.rules.swrl import pellet_matches  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
ENGINE_SIZES, KB_SIZES, SPARQL_SIZES, PELLET_SIZES = (10**3, 10**4, 10**5, 10**6), (10**3, 10**4, 10**5), \
    (10**3, 10**4), (10**3, 10**4)
QUICK = {"engine": (10**3, 10**4), "kb": (10**3,), "sparql": (10**3,), "pellet": (10**3,)}


def random_table(size: int, seed: int = 0) -> dict[str, np.ndarray]:
    """The columns of ``size`` random primitives (as random_document, without Python objects)."""
    rng = np.random.default_rng(seed)
    kinds = np.array(["plane", "cylinder", "sphere"], dtype=object)[np.arange(size) % 3]
    return random_primitive_table(rng, kinds, "https://w3id.org/wba-rules/data/scene/b",
                                  [f"R{k:07d}" for k in range(size)], centroid_m=(-2, 2), extent_max_m=2.0,
                                  radius_max_m=0.5, length_max_m=1.5, area_max_m2=3.0)


def timed(run):
    start = time.perf_counter()
    value = run()
    return time.perf_counter() - start, value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only")
    parser.add_argument("--markdown", metavar="FILE", default=None)
    args = parser.parse_args(argv)
    sizes = QUICK if args.quick else {"engine": ENGINE_SIZES, "kb": KB_SIZES, "sparql": SPARQL_SIZES,
                                      "pellet": PELLET_SIZES}
    ruleset = load_ruleset(REPO / "rulesets" / "armar3.yaml")
    print("\n".join(machine_lines()) + "\n")

    engine = Table("NumPy engine (armar3 ruleset, 10 rules)", ["primitives", "hypotheses", "engine s",
                                                               "primitives/s", "previous engine s", "speed-up",
                                                               "identical"], [],
                   ["engine: derive() on a table in memory, median of 3 runs; previous engine: the one before "
                    "issue 14 (tests/reference_engine.py: the table sorted by IRI strings and every column "
                    "copied per rule), same table, same run; identical: same rows, confidences, measured values "
                    "and degrees, bit for bit"])
    engine_s: dict[int, float] = {}
    for size in sizes["engine"]:
        print(f"  engine, {size:,} primitives ...", file=sys.stderr)
        table = random_table(size)
        runs = [timed(lambda: derive(ruleset, table)) for _ in range(3)]
        engine_s[size] = statistics.median(t for t, _ in runs)
        before = [timed(lambda: previous_derive(ruleset, table)) for _ in range(3)]
        previous_s = statistics.median(t for t, _ in before)
        engine.rows.append([f"{size:,}", f"{len(runs[0][1]):,}", f"{engine_s[size]:.3f}",
                            f"{size / engine_s[size]:,.0f}", f"{previous_s:.3f}", f"{previous_s / engine_s[size]:.1f}x",
                            _identical(runs[0][1], before[0][1])])

    end_to_end = Table("End to end with the embedded KB", ["primitives", "hypotheses", "assert primitives s",
                                                           "read s", "engine s", "assert hypotheses s",
                                                           "derive_into s"], [],
                       ["derive_into = read the primitives from the SQLite KB + engine + write the hypotheses "
                        "with provenance (committed); assert primitives is the scene's assertion, for scale"])
    pellet = Table("Pellet with the crisp rules as SWRL, beside the engine",
                   ["primitives", "Pellet s", "engine s", "Pellet / engine", "derive_into s", "Pellet / derive_into",
                    "identical"], [],
                   ["Pellet: sync_reasoner_pellet through owlready2 (Java 25) on the KB with the SWRL rules; "
                    "engine and derive_into as in the tables above, on the same primitives"])
    store = Table("Store-native SPARQL Update beside the NumPy path", ["primitives", "store", "SPARQL s",
                                                                       "NumPy derive_into s", "identical"], [],
                  ["SPARQL: the ruleset compiled to one INSERT ... WHERE per rule, run in the store; identical: "
                   "same (primitive, rule) pairs and confidences within 1e-9"])
    with tempfile.TemporaryDirectory() as folder:
        for size in sorted(set(sizes["kb"]) | set(sizes["pellet"]) | set(sizes["sparql"])):
            print(f"  KB, {size:,} primitives ...", file=sys.stderr)
            document = random_document(0, size)
            path = Path(folder) / f"kb-{size}.sqlite"
            with KnowledgeBase.open(path) as kb:
                assert_s, _ = timed(lambda: kb.assert_primitives(document))
                read_s, table = timed(kb.primitives)
                run_s, derivation = timed(lambda: derive(ruleset, table))
                into_s, _ = timed(lambda: derive_into(kb, ruleset))
                expected = derivation.records()
                if size in sizes["kb"]:
                    end_to_end.rows.append([f"{size:,}", f"{len(expected):,}", f"{assert_s:.2f}", f"{read_s:.2f}",
                                            f"{run_s:.3f}", f"{into_s - read_s - run_s:.2f}", f"{into_s:.2f}"])
                if size in sizes["pellet"]:
                    snapshot = Path(folder) / f"pellet-{size}.sqlite"
                    kb.snapshot(snapshot)
            if size in sizes["pellet"]:
                print(f"  Pellet, {size:,} primitives ...", file=sys.stderr)
                with KnowledgeBase.open(snapshot) as copy:
                    pellet_s, matches = timed(lambda: pellet_matches(copy._world, ruleset))
                same = matches == {(r["primitive"], r["rule"]) for r in expected}
                pellet.rows.append([f"{size:,}", f"{pellet_s:.2f}", f"{run_s:.4f}", f"{pellet_s / run_s:,.0f}x",
                                    f"{into_s:.2f}", f"{pellet_s / into_s:,.0f}x", "yes" if same else "NO"])
            if size in sizes["sparql"]:
                print(f"  SPARQL, {size:,} primitives ...", file=sys.stderr)
                with serve(Path(folder) / f"oxigraph-{size}") as url, RemoteKnowledgeBase.open(url) as remote:
                    remote.assert_primitives(document)
                    remote_s, got = timed(lambda: derive_in_store(remote, ruleset))
                    numpy_remote_s, _ = timed(lambda: derive_into(remote, ruleset))
                    store.rows.append([f"{size:,}", "Oxigraph", f"{remote_s:.2f}", f"{numpy_remote_s:.2f}",
                                       _same(got, expected)])
                if size == min(sizes["sparql"]):
                    with KnowledgeBase.open() as kb:
                        kb.assert_primitives(document)
                        local_s, got = timed(lambda: derive_in_store(kb, ruleset))
                        numpy_local_s, _ = timed(lambda: derive_into(kb, ruleset))
                    store.rows.append([f"{size:,}", "embedded (rdflib)", f"{local_s:.2f}", f"{numpy_local_s:.2f}",
                                       _same(got, expected)])
    tables = [engine, end_to_end, pellet, store]
    print("\n\n".join(text_table(t) for t in tables))
    targets = []
    if 10**5 in engine_s:
        targets.append(f"10^5 primitives in under 1 s of engine time: {'met' if engine_s[10**5] < 1 else 'MISSED'} "
                       f"({engine_s[10**5]:.3f} s)")
    if 10**6 in engine_s:
        same = next(r[6] for r in engine.rows if r[0] == "1,000,000")
        targets.append(f"10^6 primitives in under 0.5 s of engine time, identical to the previous engine: "
                       f"{'met' if engine_s[10**6] < 0.5 and same == 'yes' else 'MISSED'} ({engine_s[10**6]:.3f} s, "
                       f"identical: {same})")
    row = next((r for r in pellet.rows if r[0] == "10,000"), None)
    if row:
        ratio = float(row[3].rstrip("x").replace(",", ""))
        targets.append(f"at least 100x faster than Pellet at 10^4 with identical crisp results: "
                       f"{'met' if ratio >= 100 and row[6] == 'yes' else 'MISSED'} ({row[3]} engine time, "
                       f"{row[5]} end to end, identical: {row[6]})")
    print("\nTargets\n" + "\n".join(f"  {t}" for t in targets))
    if args.markdown:
        Path(args.markdown).write_text("\n\n".join(markdown_table(t) for t in tables) + "\n\n### Targets\n\n"
                                       + "\n".join(f"- {t}" for t in targets) + "\n")
    return 0


def _identical(derivation, previous) -> str:
    """The engine's derivation against the previous engine's arrays: same rows of the same table, same numbers."""
    table, results = previous
    same = len(derivation.results) == len(results) and np.array_equal(derivation.table["iri"], table["iri"])
    for new, (_, rows, measured, degrees, confidence) in zip(derivation.results, results):
        same = same and np.array_equal(new.rows, rows) and np.array_equal(new.confidence, confidence) \
            and np.array_equal(new.measured, measured, equal_nan=True) and np.array_equal(new.degrees, degrees)
    return "yes" if same else "NO"


def _same(got, expected) -> str:
    pairs = [(g["primitive"], g["rule"]) for g in got] == [(e["primitive"], e["rule"]) for e in expected]
    close = pairs and max((abs(g["confidence"] - e["confidence"]) for g, e in zip(got, expected)), default=0) <= 1e-9
    return "yes" if close else "NO"


if __name__ == "__main__":
    sys.exit(main())
