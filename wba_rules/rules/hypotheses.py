"""Hypotheses out of the engine: IRIs, RDF facts with provenance, and the JSON format.

IRIs are derived from the ruleset (name and version), the rule and the primitive, so
deriving again yields the same IRIs (idempotent), and two rulesets never share one:

* ruleset ``wbad:ruleset/NAME/VERSION``, its rules ``.../rule/RULE``, the derivation activity
  ``.../derivation``, affordance types it declares ``.../affordance/NAME``;
* a hypothesis ``.../hypothesis/RULE/<the primitive's IRI after wbad:>``.
"""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path
from typing import Any

from rdflib import OWL, RDF, RDFS
from rdflib.namespace import PROV, XSD

from wba_rules.documents import read_versioned
from wba_rules.files import write_text_safely
from wba_rules.kb.facts import Column, SceneFacts
from wba_rules.kb.namespace import DATA, WBA
from wba_rules.rules.engine import Derivation
from wba_rules.rules.ruleset import AFFORDANCES, Ruleset

__all__ = ["ruleset_iri", "hypothesis_iri", "affordance_class", "derivation_facts", "hypotheses_document",
           "write_hypotheses", "read_hypotheses", "FORMAT_NAME", "FORMAT_VERSION", "SCHEMA_FILE"]

FORMAT_NAME = "wba-rules/hypotheses"
FORMAT_VERSION = 2  # 2: fit_quality.expected_rms_m
SCHEMA_FILE = Path(__file__).with_name("hypotheses.schema.json")
_DOUBLE, _DATETIME = str(XSD.double), str(XSD.dateTime)


def ruleset_iri(ruleset: Ruleset) -> str:
    return f"{DATA}ruleset/{ruleset.key}"


def hypothesis_iri(ruleset: Ruleset, rule: str, primitive: str) -> str:
    suffix = primitive[len(str(DATA)):] if primitive.startswith(str(DATA)) else primitive.replace("://", "/")
    return f"{ruleset_iri(ruleset)}/hypothesis/{rule}/{suffix}"


def affordance_class(ruleset: Ruleset, name: str) -> str:
    """The class of an affordance type: the ontology's, or one the ruleset declares."""
    return str(WBA[name]) if name in AFFORDANCES else f"{ruleset_iri(ruleset)}/affordance/{name}"


def now() -> str:
    return dt.datetime.now(dt.timezone.utc).replace(microsecond=0).isoformat()


def derivation_facts(derivation: Derivation, generated_at: str | None = None,
                     beliefs: dict[str, dict[str, Any]] | None = None) -> tuple[SceneFacts, list[str]]:
    """The facts of a derivation, and the subjects that describe the ruleset itself.

    Subjects: the ruleset first, then its rules, the derivation, declared affordance types,
    then one subject per hypothesis. A hypothesis starts with its confidence as its belief and
    the status ``hypothesized``, unless ``beliefs`` (hypothesis IRI -> ``belief``,
    ``plausibility``, ``conflict``, ``model``, ``status``; see
    :func:`wba_rules.validation.rederived_beliefs`) gives what its observations make of it.
    """
    beliefs = beliefs or {}
    ruleset = derivation.ruleset
    base = ruleset_iri(ruleset)
    generated_at = generated_at or now()
    rules = [r.name for r in ruleset.rules]
    declared = list(ruleset.affordances)
    subjects = [base, *(f"{base}/rule/{r}" for r in rules), f"{base}/derivation",
                *(affordance_class(ruleset, a) for a in declared)]
    described = list(subjects)
    rule_rows = list(range(1, 1 + len(rules)))
    derivation_row = 1 + len(rules)
    class_rows = list(range(derivation_row + 1, derivation_row + 1 + len(declared)))
    columns = [
        Column(str(RDF.type), None, [0], [str(WBA.Ruleset)]),
        Column(str(RDFS.label), "", [0], [ruleset.name]),
        Column(str(WBA.rulesetVersion), "", [0], [ruleset.version]),
        Column(str(WBA.rulesetDigest), "", [0], [ruleset.digest]),
        Column(str(RDFS.comment), "", [0], [f"{ruleset.description} Robot: {ruleset.robot}.".strip()]),
        Column(str(RDF.type), None, rule_rows, [str(WBA.Rule)] * len(rules)),
        Column(str(WBA.ruleName), "", rule_rows, rules),
        Column(str(WBA.inRuleset), None, rule_rows, [base] * len(rules)),
        Column(str(WBA.ruleForceThresholdN), _DOUBLE, rule_rows, [r.force_threshold_n for r in ruleset.rules]),
        Column(str(RDF.type), None, [derivation_row], [str(WBA.Derivation)]),
        Column(str(RDF.type), None, class_rows, [str(OWL.Class)] * len(declared)),
        Column(str(RDFS.subClassOf), None, class_rows, [affordance_class(ruleset, ruleset.affordances[a])
                                                         for a in declared]),
        Column(str(RDFS.label), "", class_rows, declared),
    ]
    table = derivation.table
    hyp_rows: list[int] = []
    per_rule: list[tuple] = []
    for result in derivation.results:
        start = len(subjects)
        iris = [hypothesis_iri(ruleset, result.rule.name, str(table["iri"][row])) for row in result.rows]
        subjects.extend(iris)
        rows = list(range(start, start + len(iris)))
        hyp_rows.extend(rows)
        per_rule.append((result, rows))
    n = len(hyp_rows)
    primitives = [str(table["iri"][row]) for result, _ in per_rule for row in result.rows]
    hyp_iris = [subjects[row] for row in hyp_rows]
    confidences = [float(c) for result, _ in per_rule for c in result.confidence]
    observed = [(row, beliefs[iri]) for row, iri in zip(hyp_rows, hyp_iris) if iri in beliefs]
    records = {(r["rule"], r["primitive"]): r for r in derivation.records()}
    columns += [
        Column(str(RDF.type), None, hyp_rows, [str(WBA.AffordanceHypothesis)] * n),
        Column(str(RDF.type), None, hyp_rows, [affordance_class(ruleset, result.rule.affordance)
                                               for result, rows in per_rule for _ in rows]),
        Column(str(WBA.onPrimitive), None, hyp_rows, primitives),
        Column(str(PROV.wasDerivedFrom), None, hyp_rows, primitives),
        Column(str(WBA.confidence), _DOUBLE, hyp_rows, confidences),
        Column(str(WBA.belief), _DOUBLE, hyp_rows, [float(beliefs[iri]["belief"]) if iri in beliefs else c
                                                    for iri, c in zip(hyp_iris, confidences)]),
        Column(str(WBA.hasStatus), None, hyp_rows, [str(WBA[beliefs[iri]["status"]]) if iri in beliefs
                                                    else str(WBA.hypothesized) for iri in hyp_iris]),
        Column(str(WBA.plausibility), _DOUBLE, [r for r, _ in observed],
               [float(b["plausibility"]) for _, b in observed]),
        Column(str(WBA.conflict), _DOUBLE, [r for r, _ in observed], [float(b["conflict"]) for _, b in observed]),
        Column(str(WBA.beliefModel), "", [r for r, _ in observed], [str(b["model"]) for _, b in observed]),
        Column(str(WBA.derivedByRule), None, hyp_rows, [f"{base}/rule/{result.rule.name}"
                                                        for result, rows in per_rule for _ in rows]),
        Column(str(WBA.derivedWithRuleset), None, hyp_rows, [base] * n),
        Column(str(WBA.validatedBy), None, hyp_rows, [str(WBA["strategy" + result.rule.strategy])
                                                      for result, rows in per_rule for _ in rows]),
        Column(str(PROV.wasGeneratedBy), None, hyp_rows, [f"{base}/derivation"] * n),
        Column(str(PROV.generatedAtTime), _DATETIME, hyp_rows, [generated_at] * n),
        Column(str(WBA.explanation), "", hyp_rows, [
            json.dumps(records[(result.rule.name, p)]["explanation"], sort_keys=True)
            for result, _ in per_rule for p in (str(table["iri"][row]) for row in result.rows)]),
    ]
    return SceneFacts(base, subjects, [c for c in columns if c.subjects]), described


def hypotheses_document(derivation: Derivation, source: str, generated_at: str | None = None) -> dict[str, Any]:
    """The versioned JSON document ``wba derive -o`` writes."""
    ruleset = derivation.ruleset
    records = [{**record, "iri": hypothesis_iri(ruleset, record["rule"], record["primitive"])}
               for record in derivation.records()]
    return {"format": FORMAT_NAME, "format_version": FORMAT_VERSION, "generated_at": generated_at or now(),
            "source": source,
            "ruleset": {"name": ruleset.name, "version": ruleset.version, "iri": ruleset_iri(ruleset),
                        "digest": ruleset.digest, "robot": ruleset.robot, "files": list(ruleset.files)},
            "hypotheses": records}


def write_hypotheses(document: dict[str, Any], path: str | Path) -> None:
    """Write the document (``-`` for stdout) with :func:`~wba_rules.files.write_text_safely`.

    An existing file is replaced atomically, so a failed run leaves it as it was; OutputError
    names a path that cannot be written.
    """
    write_text_safely(path, json.dumps(document, indent=1) + "\n")


def read_hypotheses(path: str | Path) -> dict[str, Any]:
    """A hypotheses file as written by ``wba derive -o``, checked against ``hypotheses.schema.json``.

    FormatError names the file, the JSON path and the problem; a newer ``format_version`` is
    refused, not misread.
    """
    return read_versioned(path, FORMAT_NAME, FORMAT_VERSION, SCHEMA_FILE, "a hypotheses")
