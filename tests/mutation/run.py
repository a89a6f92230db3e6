"""Mutation testing of the rules, the knowledge base and the primitives format (``make mutation``).

For each group, the working tree is copied into ``build/mutation/GROUP`` and mutmut 3 runs
there over the group's modules with the group's tests (mutmut then runs, per mutant, only the
tests that reach the mutated function). Results are kept between runs, so a second run only
re-tests what changed. The report counts each module's mutants and lists every survivor,
classified by ``tests/mutation/equivalent/*.yaml``: a survivor listed there is equivalent (no test
can tell it from the original, for the reason given); any other survivor is a gap in the tests.

    python -m tests.mutation.run [GROUP...] [--sample N --seed S] [--write-docs] [--jobs J]

The score is killed / (mutants - equivalent); timeouts count as killed. Exit status 1 when a
group's score is below the target (``--target``, default 0.9).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
WORK = REPO / "build" / "mutation"
EQUIVALENT_DIR = Path(__file__).with_name("equivalent")  # one YAML list per group
DOCS = REPO / "docs" / "testing.md"
DOCS_START, DOCS_END = "<!-- mutation-report:start -->", "<!-- mutation-report:end -->"
# What the copied tests read besides the package: ontology, rulesets, bundled data, docs checked by tests.
ALSO_COPY = ("ontology/", "rulesets/", "examples/", "README.md", "docs/", "mkdocs.yml", "Makefile", ".ci/",
             "benchmarks/")
KILLED = {1, 3, 36, -24, 24, 152, 255}  # failed, pytest internal error, timeouts (mutmut's exit codes)
SURVIVED = {0}
NO_TESTS = {5, 33}


@dataclass(frozen=True)
class Group:
    mutate: tuple[str, ...]
    tests: tuple[str, ...]


# Changing a group's test list makes mutmut forget the group's results and re-test every mutant:
# put new tests into these files where they belong, or add a file and expect a full run.
GROUPS = {
    "records": Group(
        mutate=("wba_rules/perception/records.py",),
        tests=("tests/unit/test_primitives_format.py", "tests/fuzz/test_document_fuzz.py",
               "tests/integration/test_inlier_indices.py", "tests/integration/test_atomic_writes.py",
               "tests/integration/test_kb_round_trip.py", "tests/unit/test_clustering_and_records.py",
               "tests/unit/test_hostile_input.py", "tests/property/test_kb_document_round_trip.py")),
    "rules": Group(
        mutate=("wba_rules/rules/*.py",),
        tests=("tests/unit/test_expressions.py", "tests/unit/test_ruleset_causes.py", "tests/unit/test_ruleset_lint.py",
               "tests/integration/test_rules_engine.py", "tests/integration/test_rule_oracles.py",
               "tests/integration/test_rules_cli.py", "tests/integration/test_hypotheses_json.py",
               "tests/integration/test_reasoning.py", "tests/fuzz/test_document_fuzz.py",
               "examples/test_ruleset_properties.py")),
    "kb": Group(
        mutate=("wba_rules/kb/*.py",),
        tests=("tests/unit/test_ontology.py", "tests/unit/test_sparql_text.py", "tests/integration/test_kb.py",
               "tests/integration/test_kb_bad_input.py", "tests/integration/test_kb_cli.py",
               "tests/integration/test_kb_durability.py", "tests/integration/test_kb_remote.py",
               "tests/integration/test_kb_round_trip.py", "tests/integration/test_kb_document.py",
               "tests/integration/test_kb_primitives_cli.py", "tests/integration/test_soma_alignment.py",
               "tests/integration/test_reasoning.py", "tests/property/test_query_routes.py",
               "tests/property/test_kb_document_round_trip.py", "tests/fuzz/test_query_fuzz.py",
               "tests/conformance/test_w3c_sparql.py", "tests/unit/test_kb_inlier_ranges.py")),
}


def _tracked_files() -> list[Path]:
    """The working tree as git sees it (tracked and new files, not ignored ones)."""
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=REPO,
                         capture_output=True, check=True).stdout.decode()
    return [Path(p) for p in out.split("\0")
            if p and (REPO / p).is_file() and not p.startswith(("mutants/", "build/"))]


def prepare(name: str, group: Group) -> Path:
    """Sync the working tree into the group's folder and write its mutmut configuration."""
    work = WORK / name
    work.mkdir(parents=True, exist_ok=True)
    for rel in _tracked_files():
        source, target = REPO / rel, work / rel
        if not target.exists() or target.stat().st_mtime_ns != source.stat().st_mtime_ns:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    missing = [t for t in group.tests if not (REPO / t).exists()]
    if missing:
        raise SystemExit(f"tests/mutation/run.py: group {name} names missing test files: {', '.join(missing)}")
    tests = list(group.tests)
    config = {"source_paths": ["wba_rules/"], "only_mutate": list(group.mutate), "also_copy": list(ALSO_COPY),
              "pytest_add_cli_args_test_selection": tests}
    text = (REPO / "pyproject.toml").read_text(encoding="utf-8")
    lines = ["", "[tool.mutmut]", *(f"{key} = {json.dumps(value)}" for key, value in config.items())]
    (work / "pyproject.toml").write_text(text + "\n".join(lines) + "\n", encoding="utf-8")
    return work


def run_mutmut(work: Path, jobs: int, names: list[str] | None = None, *, generate_only: bool = False) -> None:
    # CLI tests' subprocesses import the mutants too. The folder must exist before Python starts, or the
    # import system caches it as missing and the tests cannot import their own package.
    (work / "mutants").mkdir(exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(work / "mutants")}
    env.pop("CI", None)  # a mutant that makes a test skip is a survivor here, not a broken CI run
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs), *(names or [])]
    if generate_only:  # mutmut refuses a filter that matches nothing, after generating mutants and stats
        subprocess.run([*command, "generate-only-no-such-mutant"], cwd=work, env=env, capture_output=True)
        return
    subprocess.run(command, cwd=work, env=env, check=True)


def mutant_names(work: Path) -> list[str]:
    """Every mutant mutmut generated, after a run (or a generation-only run)."""
    return sorted(results(work))


def results(work: Path) -> dict[str, int | None]:
    found: dict[str, int | None] = {}
    for meta in sorted((work / "mutants").rglob("*.py.meta")):
        found.update(json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"])
    return found


def module_of(mutant: str) -> str:
    """``wba_rules.rules.engine.x_derive__mutmut_3`` -> ``wba_rules/rules/engine.py``."""
    path = mutant.split(".x")[0].replace(".", "/")
    return f"{path}/__init__.py" if (REPO / path).is_dir() else f"{path}.py"


def function_of(mutant: str) -> str:
    """``...xǁDerivationǁrecords__mutmut_2`` -> ``Derivation.records``; ``...x_derive__mutmut_3`` -> ``derive``."""
    tail = mutant.rsplit(".", 1)[1]
    tail = re.sub(r"__mutmut_\d+$", "", tail)
    if tail.startswith("xǁ"):
        return ".".join(tail[2:].split("ǁ"))
    return tail[2:]


def mutated_lines(work: Path, mutant: str) -> list[str]:
    """The lines the mutant adds, stripped: the stable key of a mutant across renumbering."""
    from mutmut.configuration import reset_config
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    here = Path.cwd()
    os.chdir(work)  # mutmut reads its configuration and the mutants from the current folder
    try:
        reset_config()
        lines = get_diff_for_mutant(mutant, path=module_of(mutant)).splitlines()
    finally:
        os.chdir(here)
    added = [line[1:].strip() for line in lines if line.startswith("+") and not line.startswith("+++")]
    return added or [f"deleted: {line[1:].strip()}" for line in lines if line.startswith("-")
                     and not line.startswith("---")]


def load_equivalent() -> list[dict[str, str]]:
    entries = []
    for path in sorted(EQUIVALENT_DIR.glob("*.yaml")):
        found = yaml.safe_load(path.read_text(encoding="utf-8")) or []
        for entry in found:
            missing = {"module", "function", "mutant", "reason"} - set(entry)
            if missing:
                raise SystemExit(f"{path}: entry {entry!r} lacks {', '.join(sorted(missing))}")
        entries += found
    return entries


def classify(work: Path, found: dict[str, int | None], equivalent: list[dict[str, str]]) -> list[dict]:
    rows = []
    for mutant, code in sorted(found.items()):
        status = ("killed" if code in KILLED else "survived" if code in SURVIVED
                  else "no tests" if code in NO_TESTS else "not run" if code is None else f"exit {code}")
        row = {"mutant": mutant, "module": module_of(mutant), "function": function_of(mutant), "status": status}
        if status in ("survived", "no tests"):
            row["lines"] = mutated_lines(work, mutant)
            match = next((e for e in equivalent if e["module"] == row["module"] and e["function"] == row["function"]
                          and e["mutant"] in row["lines"]), None)
            if match:
                row["status"], row["reason"] = "equivalent", match["reason"]
        rows.append(row)
    return rows


def summary(rows: list[dict]) -> list[dict]:
    by_module: dict[str, dict] = {}
    for row in rows:
        counts = by_module.setdefault(row["module"], {"module": row["module"], "mutants": 0, "killed": 0,
                                                      "equivalent": 0, "survived": 0, "no tests": 0,
                                                      "not run": 0})
        counts["mutants"] += 1
        if row["status"] in counts:
            counts[row["status"]] += 1
    for counts in by_module.values():  # a run stopped part way reports on the mutants it tested
        relevant = counts["mutants"] - counts["equivalent"] - counts["not run"]
        counts["score"] = counts["killed"] / relevant if relevant else None
    return list(by_module.values())


def report(name: str, rows: list[dict]) -> str:
    table = summary(rows)
    keys = ("mutants", "killed", "equivalent", "survived", "no tests", "not run")
    total = {key: sum(c[key] for c in table) for key in keys}
    relevant = total["mutants"] - total["equivalent"] - total["not run"]
    score = f"{total['killed'] / relevant:.1%}" if relevant else "–"
    out = [f"### {name}", "", "| module | mutants | killed | equivalent | survived | no tests | not run | score |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for c in table:
        shown = "–" if c["score"] is None else f"{c['score']:.1%}"
        out.append(f"| `{c['module']}` | " + " | ".join(str(c[k]) for k in keys) + f" | {shown} |")
    out.append("| **all** | " + " | ".join(str(total[k]) for k in keys) + f" | **{score}** |")
    gaps = [r for r in rows if r["status"] in ("survived", "no tests")]
    if gaps:
        out += ["", f"Surviving mutants not known to be equivalent ({len(gaps)}):", ""]
        out += [f"- `{r['function']}` ({r['module']}, {r['status']}): `{' / '.join(r['lines'])[:160]}`" for r in gaps]
    return "\n".join(out) + "\n"


def write_docs(text: str) -> None:
    docs = DOCS.read_text(encoding="utf-8")
    start, end = docs.index(DOCS_START) + len(DOCS_START), docs.index(DOCS_END)
    DOCS.write_text(docs[:start] + "\n" + text + docs[end:], encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.mutation.run", description=__doc__.split("\n\n")[0])
    parser.add_argument("groups", nargs="*", default=[], metavar="GROUP", help=f"of {', '.join(GROUPS)} (default: all)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--sample", type=int, default=None, metavar="N",
                        help="report on N mutants of each group drawn at random (seeded), testing those not yet tested")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--retest-survivors", action="store_true",
                        help="re-test the mutants that survived or had no tests (after adding tests); with --sample, "
                             "also test the sample's untested mutants")
    parser.add_argument("--report-only", action="store_true", help="classify the stored results, run nothing")
    parser.add_argument("--target", type=float, default=0.9)
    parser.add_argument("--write-docs", action="store_true", help=f"put the report into {DOCS.relative_to(REPO)}")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.groups) - set(GROUPS))
    if unknown:
        parser.error(f"unknown group {', '.join(unknown)}; the groups are {', '.join(GROUPS)}")
    equivalent = load_equivalent()
    texts, failing = [], []
    for name in args.groups or list(GROUPS):
        work = prepare(name, GROUPS[name])
        names, chosen = None, None
        if args.sample:
            if not results(work):
                run_mutmut(work, args.jobs, generate_only=True)
            everything = mutant_names(work)
            chosen = random.Random(args.seed).sample(everything, min(args.sample, len(everything)))
            names = [k for k in chosen if results(work)[k] is None]  # a result from an earlier run stands
        if args.retest_survivors:  # an equivalent mutant survives every test: re-testing it costs time only
            gaps = [k for k, code in results(work).items() if code in SURVIVED | NO_TESTS
                    and (chosen is None or k in chosen)]
            names = (names or []) + [row["mutant"] for row in classify(work, {k: 0 for k in gaps}, equivalent)
                                     if row["status"] != "equivalent"]
        if not args.report_only and names != []:
            run_mutmut(work, args.jobs, names)
        found = results(work)
        if chosen is not None:
            found = {k: found[k] for k in chosen}
        rows = classify(work, found, equivalent)
        (work / "report.json").write_text(json.dumps(rows, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        texts.append(report(name, rows))
        table = summary(rows)
        relevant = sum(c["mutants"] - c["equivalent"] - c["not run"] for c in table)
        if relevant and sum(c["killed"] for c in table) / relevant < args.target:
            failing.append(name)
    text = "\n".join(texts)
    print(text)
    if args.write_docs:
        write_docs(text)
    if failing:
        print(f"below the target of {args.target:.0%}: {', '.join(failing)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
