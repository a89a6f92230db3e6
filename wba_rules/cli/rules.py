"""``wba derive``, ``wba run`` and ``wba rules lint|show|explain``: rulesets from the command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from wba_rules.cli.common import add_extraction_options, add_input_options, extraction_from_args
from wba_rules.files import STDOUT, check_writable, write_text_safely

from wba_rules.cli.output import RESULT_FORMATS, info

__all__ = ["register"]

SCHEMAS = ("ruleset", "primitives", "hypotheses")


def register(commands) -> None:
    derive = commands.add_parser(
        "derive", help="derive affordance hypotheses with a ruleset",
        description="Evaluate a ruleset over the primitives of a KB (hypotheses asserted there) or of a "
        "primitives JSON (hypotheses written with -o). An invalid ruleset is refused (exit 2) and nothing "
        "is written.")
    derive.add_argument("primitives", nargs="?", default=None, help="a primitives JSON (instead of --kb)")
    derive.add_argument("--ruleset", required=True, help="the ruleset YAML")
    derive.add_argument("--kb", default=None, help="the KB whose primitives to use; hypotheses are asserted there")
    derive.add_argument("--endpoint", metavar="URL", default=None, help="a SPARQL endpoint instead of --kb")
    derive.add_argument("--update-endpoint", metavar="URL", default=None)
    derive.add_argument("--scene", default=None, help="only this scene's primitives (its IRI, or its key)")
    derive.add_argument("--engine", choices=("numpy", "sparql"), default="numpy",
                        help="numpy (default), or sparql: run the ruleset compiled to SPARQL Update in the store")
    derive.add_argument("-o", "--output", default=None, metavar="FILE", help="write the hypotheses JSON here")
    derive.set_defaults(handler=_derive)

    run = commands.add_parser("run", help="extract, assert and derive in one go",
                              description="Extract primitives from a cloud, assert them into a KB and derive "
                              "hypotheses with a ruleset.")
    run.add_argument("cloud", help="the point cloud file or depth image")
    run.add_argument("--ruleset", required=True)
    run.add_argument("--kb", required=True)
    run.add_argument("-o", "--output", default=None, metavar="FILE", help="also write the hypotheses JSON")
    add_input_options(run)
    add_extraction_options(run)
    run.set_defaults(handler=_run)

    rules = commands.add_parser("rules", help="lint, show and explain rulesets")
    actions = rules.add_subparsers(dest="action", required=True, metavar="ACTION")
    lint = actions.add_parser("lint", help="check rulesets; every problem as file:line:col: key: message")
    lint.add_argument("files", nargs="+")
    lint.set_defaults(handler=_lint)
    check = actions.add_parser(
        "check", help="property-based tests of rulesets: determinism, invariance, bounds, dead and shadowed "
        "rules, boundaries, extends, SPARQL and SWRL forms, scenarios",
        description="Check the properties every ruleset must have with Hypothesis (see docs/guide/rulesets.md, "
        "'Checking a ruleset'); each failure prints the smallest counterexample found. Exit 0 when every "
        "property holds, 1 when one fails, 2 when a ruleset or the scenario file is invalid.")
    check.add_argument("files", nargs="+")
    check.add_argument("--examples", type=int, default=200, metavar="N",
                       help="primitives per searched property, and for the SPARQL and SWRL forms (default 200)")
    check.add_argument("--seed", type=int, default=0, metavar="S", help="the search's seed (default 0)")
    check.add_argument("--scenarios", default=None, metavar="FILE",
                       help="also check a scenario file: primitives with the affordances expected or forbidden")
    check.add_argument("--property", dest="properties", action="append", default=None, metavar="NAME",
                       help="check only this property (repeat for more)")
    check.add_argument("--format", dest="result_format", choices=("text", "json"), default="text")
    check.set_defaults(handler=_check)
    show = actions.add_parser("show", help="the resolved constants and rules, after extends")
    show.add_argument("file")
    show.add_argument("--format", dest="out_format", choices=("table", "text", "json"), default="table",
                      help="table (text, rounded) or json (exact); text is table's old name")
    show.set_defaults(handler=_show)
    schema = actions.add_parser("schema", help="print a JSON Schema: rulesets (for editors), primitives or "
                                "hypotheses JSON", description="Print the JSON Schema of a format wba-rules "
                                "reads: ruleset (the default), primitives (wba extract -o) or hypotheses "
                                "(wba derive -o).")
    schema.add_argument("format", nargs="?", default="ruleset", choices=SCHEMAS)
    schema.add_argument("-o", "--output", default=None, metavar="FILE", help="default: stdout")
    schema.set_defaults(handler=_schema)
    swrl = actions.add_parser("swrl", help="the crisp part of a ruleset as SWRL rules",
                              description="Print the crisp part of each rule as SWRL (owlready2 syntax). With "
                              "--check, run the rules with Pellet on the primitives of a KB (on a copy) and compare "
                              "the matches with the NumPy engine's; exit 1 if they differ.")
    swrl.add_argument("file")
    swrl.add_argument("--check", metavar="KB", default=None)
    swrl.set_defaults(handler=_swrl)
    explain = actions.add_parser("explain", help="why a primitive has (or lacks) each affordance")
    explain.add_argument("primitive", help="a primitive id (P003, when unique in the KB) or IRI")
    explain.add_argument("--kb", required=True)
    explain.add_argument("--ruleset", default=None, help="evaluate this ruleset on the primitive, including the "
                         "rules that do not fire (default: the hypotheses stored in the KB)")
    explain.add_argument("--scene", default=None, help="the scene IRI, when the id is in several scenes")
    explain.add_argument("--format", dest="result_format", default="table", choices=RESULT_FORMATS,
                         help="table (text, rounded), csv (one row per condition) or json (exact)")
    explain.set_defaults(handler=_explain)


def _open(args, create=False):
    from wba_rules.cli.kb import _open_store

    return _open_store(args, create=create)


def _report(derivation, where: str) -> None:
    from collections import Counter

    counts = Counter(r.rule.affordance for r in derivation.results for _ in r.rows)
    summary = ", ".join(f"{n} {a}" for a, n in sorted(counts.items())) or "none"
    info(f"{len(derivation)} hypotheses from {len(derivation.table['iri'])} primitives with "
          f"{derivation.ruleset.name} {derivation.ruleset.version} ({summary}){where}")


def _derive(args: argparse.Namespace) -> int:
    from wba_rules.errors import ParameterError
    from wba_rules.perception.records import read_primitives
    from wba_rules.rules import derive, derive_into, hypotheses_document, load_ruleset, write_hypotheses

    ruleset = load_ruleset(args.ruleset)  # refused before anything is read or written
    if (args.primitives is None) == (args.kb is None and args.endpoint is None):
        raise ParameterError("give either a primitives JSON or --kb/--endpoint", source="derive")
    if args.primitives is not None and args.engine == "sparql":
        raise ParameterError("--engine sparql runs in a store: give --kb or --endpoint", source="derive")
    if args.output:
        check_writable(args.output)  # a path that cannot be written fails before any work
    if args.primitives is not None:
        derivation = derive(ruleset, read_primitives(args.primitives))
        source = str(args.primitives)
        where = ""
    else:
        with _open(args) as kb:
            if args.scene is not None:  # a scene the KB lacks is an error, not "0 hypotheses"
                args.scene = str(kb.resolve_scene(args.scene))
            if args.engine == "sparql":
                from wba_rules.rules.hypotheses import FORMAT_NAME, FORMAT_VERSION, now, ruleset_iri
                from wba_rules.rules.sparql import derive_in_store

                records = derive_in_store(kb, ruleset, args.scene)
                info(f"{len(records)} hypotheses with {ruleset.name} {ruleset.version}, derived by SPARQL Update "
                      f"in {kb.location}")
                if args.output:
                    write_hypotheses({"format": FORMAT_NAME, "format_version": FORMAT_VERSION, "generated_at": now(),
                                      "source": kb.location, "engine": "sparql",
                                      "ruleset": {"name": ruleset.name, "version": ruleset.version,
                                                  "iri": ruleset_iri(ruleset), "digest": ruleset.digest},
                                      "hypotheses": records}, args.output)
                return 0
            source = kb.location

            def write_first(derivation):  # a full disk or a failing device leaves the KB untouched
                if args.output:
                    write_hypotheses(hypotheses_document(derivation, source), args.output)

            derivation = derive_into(kb, ruleset, args.scene, before_commit=write_first)
        _report(derivation, f", asserted into {source}")
        if args.output and args.output != STDOUT:
            info(f"wrote {args.output}")
        return 0
    _report(derivation, where)
    if args.output:
        write_hypotheses(hypotheses_document(derivation, source), args.output)
        if args.output != STDOUT:
            info(f"wrote {args.output}")
    elif args.primitives is not None:
        write_hypotheses(hypotheses_document(derivation, source), STDOUT)
    return 0


def _run(args: argparse.Namespace) -> int:
    from wba_rules.kb import KnowledgeBase
    from wba_rules.perception.records import PrimitivesDocument
    from wba_rules.rules import derive_into, hypotheses_document, load_ruleset, write_hypotheses

    ruleset = load_ruleset(args.ruleset)
    if args.output:
        check_writable(args.output)  # a path that cannot be written fails before the extraction
    extraction = extraction_from_args(args)
    document = PrimitivesDocument.from_extraction(extraction)

    def write_first(derivation):  # the file before the hypotheses are committed
        if args.output:
            write_hypotheses(hypotheses_document(derivation, args.kb), args.output)

    with KnowledgeBase.open(args.kb) as kb:
        scene = kb.assert_primitives(document)
        info(f"asserted {len(document.primitives)} primitives of {args.cloud} as <{scene}>")
        derivation = derive_into(kb, ruleset, str(scene), before_commit=write_first)
    _report(derivation, f", asserted into {args.kb}")
    return 0


def _lint(args: argparse.Namespace) -> int:
    from wba_rules.rules import lint_ruleset

    failed = 0
    for path in args.files:
        ruleset, problems = lint_ruleset(path)
        for problem in problems:
            print(problem, file=sys.stderr)
        if ruleset is not None:
            print(f"{path}: ok ({ruleset.name} {ruleset.version}: {len(ruleset.rules)} rules, "
                  f"{len(ruleset.constants)} constants)")
        failed += ruleset is None
    return 2 if failed else 0


def _check(args: argparse.Namespace) -> int:
    from wba_rules.errors import RulesetError
    from wba_rules.rules import lint_ruleset
    from wba_rules.rules.checks import PROPERTIES, check_ruleset
    from wba_rules.rules.scenarios import load_scenarios

    invalid = False
    for path in args.files:  # every file and the scenarios checked before any property is run
        ruleset, problems = lint_ruleset(path)
        for problem in problems:
            print(problem, file=sys.stderr)
        invalid |= ruleset is None
        if ruleset is not None and args.scenarios is not None:
            try:
                load_scenarios(args.scenarios, ruleset)
            except RulesetError as exc:
                for problem in exc.problems:
                    print(problem, file=sys.stderr)
                invalid = True
    if invalid:
        return 2
    reports = []
    for path in args.files:
        report = check_ruleset(path, examples=args.examples, seed=args.seed, scenarios=args.scenarios,
                               properties=tuple(args.properties or PROPERTIES),
                               progress=(lambda name, path=path: info(f"{path}: {name} ...")) if sys.stderr.isatty()
                               else None)
        reports.append(report)
        if args.result_format == "text":
            _print_check(report)
    if args.result_format == "json":
        print(json.dumps({"format": "wba-rules/rules-check", "format_version": 1,
                          "rulesets": [r.to_json() for r in reports]}, indent=1))
    return 0 if all(r.ok for r in reports) else 1


def _print_check(report) -> None:
    marks = {True: "ok  ", False: "FAIL", None: "n/a "}
    print(f"{report.path}: {report.ruleset.name} {report.ruleset.version}, {len(report.ruleset.rules)} rules "
          f"({report.examples} examples, seed {report.seed})")
    for r in report.results:
        print(f"  {marks[r.holds]} {r.name}: {r.detail}")
        if r.counterexample is not None:
            c = r.counterexample
            if c.primitive:
                shown = ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
                                  for k, v in c.primitive.items())
                print(f"       primitive: {shown}")
            if c.rule:
                print(f"       rule:      {c.rule}")
            print(f"       expected:  {c.expected}")
            print(f"       got:       {c.got}")
    failed = sum(r.holds is False for r in report.results)
    verdict = "all properties hold" if not failed else f"{failed} propert{'y fails' if failed == 1 else 'ies fail'}"
    print(f"  {verdict}" + "".join(f"; {r.name} not checked" for r in report.results if r.holds is None))


def _show(args: argparse.Namespace) -> int:
    from wba_rules.rules import load_ruleset

    ruleset = load_ruleset(args.file)
    if args.out_format == "json":
        print(json.dumps(ruleset.to_json(), indent=1))
        return 0
    print(f"{ruleset.name} {ruleset.version}: {ruleset.robot}")
    print(f"files: {' <- '.join(ruleset.files)}   digest: {ruleset.digest}\n")
    print("body:")
    for name, value in ruleset.body.items():
        from wba_rules.rules.ruleset import BODY_PARAMETERS

        print(f"  {name:16s} {value:g} {BODY_PARAMETERS[name][0]}")
    print("\nconstants:")
    for c in ruleset.constants.values():
        print(f"  {c.name:9s} = {c.expression} = {c.value:.6g} {c.unit}   ({c.reason})")
    print(f"\nfit quality: q = clip(1 - max(rms, expected rms) / {ruleset.rms_limit_m:g} m, 0, 1)")
    print("confidence = prior * min(condition degrees) * q\n\nrules:")
    for r in ruleset.rules:
        print(f"  {r.name}: {r.affordance} on a {r.shape}, prior {r.prior:g}, validation {r.strategy} at "
              f"{r.force_threshold_n:.4g} N")
        for c in r.conditions:
            detail = f"within {c.tolerance_deg:g} deg (margin {c.margin_deg:g} deg)" if c.kind == "direction" \
                else f"(margin {c.margin:.4g})"
            print(f"    - {c.label} {detail}")
    return 0


def _schema(args: argparse.Namespace) -> int:
    from wba_rules.perception.records_schema import primitives_schema
    from wba_rules.rules.hypotheses_schema import hypotheses_schema
    from wba_rules.rules.schema import ruleset_schema

    # From the generators, so that -o regenerates the shipped file (a test keeps the two equal).
    schema = {"ruleset": ruleset_schema, "primitives": primitives_schema, "hypotheses": hypotheses_schema}[args.format]
    write_text_safely(args.output or STDOUT, json.dumps(schema(), indent=1) + "\n")
    return 0


def _swrl(args: argparse.Namespace) -> int:
    from wba_rules.rules import derive, load_ruleset
    from wba_rules.rules.swrl import pellet_matches, swrl_rules

    ruleset = load_ruleset(args.file)
    if args.check is None:
        sys.stdout.write(swrl_rules(ruleset))
        return 0
    import tempfile

    from wba_rules.cli.kb import _open_store
    from wba_rules.kb import KnowledgeBase

    with tempfile.TemporaryDirectory() as folder:
        copy_path = Path(folder) / "copy.sqlite"
        args.kb = args.check
        with _open_store(args) as kb:
            crisp = {(r["primitive"], r["rule"]) for r in derive(ruleset, kb.primitives()).records()}
            kb.snapshot(copy_path)
        with KnowledgeBase.open(copy_path) as copy:
            matches = pellet_matches(copy._world, ruleset)
    print(f"Pellet: {len(matches)} matches; NumPy engine: {len(crisp)} hypotheses; "
          + ("identical" if matches == crisp else f"DIFFERENT ({len(matches - crisp)} only Pellet, "
                                                  f"{len(crisp - matches)} only NumPy)"))
    return 0 if matches == crisp else 1


def _explain(args: argparse.Namespace) -> int:
    from wba_rules.rules import load_ruleset

    ruleset = load_ruleset(args.ruleset) if args.ruleset else None
    with _open(args) as kb:
        iri = str(kb.resolve_primitive(args.primitive, args.scene))
        table = kb.primitives()
        row = [str(i) for i in table["iri"]].index(iri)
        single = {k: v[row:row + 1] for k, v in table.items()}
        entries = _stored_entries(kb, iri) if ruleset is None else _evaluated_entries(ruleset, single)
    kind = str(table["type"][row])
    if args.result_format == "json":
        print(json.dumps({"primitive": iri, "type": kind, "hypotheses": entries}, indent=1))
    elif args.result_format == "csv":
        _explain_csv(iri, kind, entries)
    else:
        _explain_text(iri, kind, entries, stored=ruleset is None)
    return 0


def _stored_entries(kb, iri: str) -> list[dict]:
    """The hypotheses the KB holds about a primitive, with their explanations and rulesets."""
    stored = kb.query("SELECT ?h ?type ?rule ?c ?e ?ruleset WHERE { ?h wba:onPrimitive ?p ; "
                      "wba:confidence ?c ; wba:derivedByRule ?r ; wba:explanation ?e ; a ?type . "
                      "?r wba:ruleName ?rule . ?type rdfs:subClassOf* wba:Affordance . "
                      "OPTIONAL { ?h wba:derivedWithRuleset ?rs . ?rs rdfs:label ?ruleset } } "
                      "ORDER BY ?ruleset ?rule", {"p": _iri(iri)})
    return [{"hypothesis": str(h), "affordance": str(kind).rsplit("#", 1)[-1].rsplit("/", 1)[-1],
             "rule": str(rule), "ruleset": None if name is None else str(name), "fired": True,
             "confidence": float(confidence), **json.loads(str(explanation))}
            for h, kind, rule, confidence, explanation, name in stored.rows]


def _evaluated_entries(ruleset, single) -> list[dict]:
    """Every rule of the primitive's shape evaluated on it: those that fire with their explanation."""
    from wba_rules.rules import derive
    from wba_rules.rules.engine import evaluate_condition, explain_condition

    fired = {r["rule"]: r for r in derive(ruleset, single).records()}
    entries = []
    for rule in ruleset.rules:
        if rule.shape != single["type"][0]:
            continue
        entry = {"affordance": rule.affordance, "rule": rule.name, "ruleset": f"{ruleset.name} {ruleset.version}"}
        if rule.name in fired:
            entries.append({**entry, "fired": True, "confidence": fired[rule.name]["confidence"],
                            **fired[rule.name]["explanation"]})
            continue
        conditions = []
        for c in rule.conditions:
            ok, degree, value = evaluate_condition(c, single)
            conditions.append({**explain_condition(c, float(value[0]), float(degree[0])), "holds": bool(ok[0])})
        entries.append({**entry, "fired": False, "confidence": 0.0, "conditions": conditions})
    return entries


def _explain_text(iri: str, kind: str, entries: list[dict], stored: bool) -> None:
    print(f"<{iri}>: {kind}")
    if stored and not entries:
        print("  no hypotheses stored (derive first, or give --ruleset)")
    for e in entries:
        by = f"{e['affordance']} by {e['rule']}" + (f" ({e['ruleset']})" if stored and e["ruleset"] else "")
        if not e["fired"]:
            print(f"  {by}: no")
            for c in e["conditions"]:
                print(f"      {'ok  ' if c['holds'] else 'FAIL'} {c['condition']}: measured {_measured(c)}, "
                      f"threshold {_threshold(c)}")
            continue
        print(f"  {by}: confidence {e['confidence']:.3f}")
        _print_explanation(e)


def _explain_csv(iri: str, kind: str, entries: list[dict]) -> None:
    import csv

    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(["primitive", "type", "affordance", "rule", "ruleset", "fired", "confidence", "condition",
                     "measured", "threshold", "degree"])
    for e in entries:
        for c in e.get("conditions", []):
            writer.writerow([iri, kind, e["affordance"], e["rule"], e["ruleset"] or "", str(e["fired"]).lower(),
                             repr(e["confidence"]), c["condition"], json.dumps(c["measured"]),
                             json.dumps(c["threshold"]), repr(c.get("degree", ""))])


def _iri(text: str):
    from rdflib import URIRef

    return URIRef(text)


def _print_explanation(explanation: dict) -> None:
    for c in explanation["conditions"]:
        print(f"      {c['condition']}: measured {_measured(c)}, threshold {_threshold(c)}, degree {c['degree']:.3f}")
    q = explanation["fit_quality"]
    expected = q.get("expected_rms_m", 0.0)  # a version 1 file has none
    noise = f" (the sensor's noise there: {expected * 1000:.2f} mm)" if expected else ""
    print(f"      fit: rms {q['rms_m'] * 1000:.2f} mm{noise} of {q['rms_limit_m'] * 1000:g} mm, "
          f"quality {q['quality']:.3f}")


def _print_failures(rule, single) -> None:
    from wba_rules.rules.engine import evaluate_condition, explain_condition

    for c in rule.conditions:
        ok, degree, value = evaluate_condition(c, single)
        text = explain_condition(c, float(value[0]), float(degree[0]))
        print(f"      {'ok  ' if ok[0] else 'FAIL'} {text['condition']}: measured {_measured(text)}, "
              f"threshold {_threshold(text)}")


def _measured(c: dict) -> str:
    m = c["measured"]
    if isinstance(m, dict):
        return f"{m['deviation_deg']:.1f} deg off"
    return f"{m:.4g} {c['unit']}"


def _threshold(c: dict) -> str:
    t = c["threshold"]
    if "max_deviation_deg" in t:
        return f"<= {t['max_deviation_deg']:g} deg"
    return " and ".join(f"{'>=' if k == 'min' else '<='} {v:.4g}" for k, v in t.items() if k != "margin")
