"""The rule engine as it was before it was made fast (issue 14, point 6), kept as the oracle its replacement must
agree with, and as the baseline of ``benchmarks/rules.py``: the table sorted by IRI and every column copied for
every rule, evaluated the straightforward way."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from wba_rules.rules.engine import evaluate_condition, fit_error
from wba_rules.rules.ruleset import Ruleset


def previous_derive(ruleset: Ruleset, table: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray], list[tuple]]:
    """The sorted table, and per rule (rule, rows, measured, degrees, confidence) as arrays."""
    order = np.argsort(np.asarray(table["iri"], dtype=str), kind="stable")
    table = {k: np.asarray(v)[order] for k, v in table.items()}
    types = np.asarray(table["type"], dtype=object)
    rms = np.asarray(table["rms"], dtype=np.float64)
    quality = np.clip(1.0 - fit_error(table) / ruleset.rms_limit_m, 0.0, 1.0)
    results = []
    for rule in ruleset.rules:
        candidates = np.flatnonzero(types == rule.shape)
        rows = {k: np.asarray(v)[candidates] for k, v in table.items()}
        passes = np.isfinite(rms[candidates])
        measured, degrees = [], []
        for c in rule.conditions:
            ok, degree, value = evaluate_condition(c, rows)
            passes &= ok
            measured.append(value)
            degrees.append(degree)
        keep = np.flatnonzero(passes)
        measured_m = np.column_stack(measured)[keep] if measured else np.zeros((len(keep), 0))
        degrees_m = np.column_stack(degrees)[keep] if degrees else np.zeros((len(keep), 0))
        confidence = rule.prior * degrees_m.min(axis=1, initial=1.0) * quality[candidates][keep]
        results.append((rule, candidates[keep], measured_m, degrees_m, confidence))
    return table, results


def reference_derive(ruleset: Ruleset, table: Mapping[str, np.ndarray]) -> list[tuple[str, str, float, tuple]]:
    """(primitive IRI, rule, confidence, (measured, degree) per condition) of each hypothesis, sorted."""
    sorted_table, results = previous_derive(ruleset, table)
    found: list[tuple[str, str, float, tuple[Any, ...]]] = []
    for rule, rows, measured, degrees, confidence in results:
        for k, row in enumerate(rows):
            found.append((str(sorted_table["iri"][row]), rule.name, float(confidence[k]),
                          tuple((float(m), float(d)) for m, d in zip(measured[k], degrees[k]))))
    return sorted(found, key=lambda h: (h[0], h[1]))
