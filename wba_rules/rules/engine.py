"""The rule engine: a ruleset over all primitives at once, as NumPy arrays.

For each rule, over the N primitives of its shape:

* every condition is a **crisp test** (the hypothesis exists only where all of them hold) and
  a **degree** in [0, 1], a linear ramp of width ``margin`` centred on the threshold (0.5 at
  the threshold, 1 at half a margin inside it, 0 at half a margin outside):

  - measure ``x >= lo``: ``clip(0.5 + (x - lo) / margin, 0, 1)``; ``x <= hi``:
    ``clip(0.5 + (hi - x) / margin, 0, 1)``; both bounds: the smaller degree;
  - direction parallel to up within ``tol`` (c = v . z_world, the z component of the unit
    normal or axis): test ``c >= cos(tol)``, degree ``clip(0.5 + (c - cos tol) / w, 0, 1)``
    with ``w = cos(tol - m/2) - cos(tol + m/2)``, the margin ``m`` (degrees) turned into the
    same ramp on the cosine;
  - direction perpendicular to up: test ``|c| <= sin(tol)``, degree
    ``clip(0.5 + (sin tol - |c|) / w, 0, 1)`` with ``w = sin(tol + m/2) - sin(tol - m/2)``;

* the fit quality ``q = clip(1 - max(rms, expected_rms) / rms_limit, 0, 1)``: a fit is judged
  by its error, which is never less than the sensor's noise at that range (``expected_rms``,
  0 without a noise model), so an rms below the sensor's resolution (a slab of one depth
  step, flat to the millimetre) is not a perfect fit;
* the confidence ``confidence = prior * min(degrees) * q``: a hypothesis is as strong as its
  weakest condition (Goedel t-norm), scaled by the rule's prior and the primitive's fit.

All of it is arithmetic and comparisons on the cosine, so it compiles to SPARQL (no
``acos`` needed) and gives the same numbers there (:mod:`wba_rules.rules.sparql`). The angle
in degrees is reported in explanations only.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from wba_rules.kb.facts import primitive_iri, scene_iri, scene_key
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.rules.ruleset import MEASURES, Condition, Rule, Ruleset

__all__ = ["derive", "Derivation", "RuleResult", "table_from_document", "condition_terms", "evaluate_condition",
           "explain_condition", "MEASURE_COLUMNS"]

# Measure -> (table column, component or None).
MEASURE_COLUMNS = {"area": ("area", None), "radius": ("radius", None), "length": ("length", None),
                   "height": ("centroid", 2), "extent_major": ("extent", 0), "extent_middle": ("extent", 1),
                   "extent_minor": ("extent", 2), "coverage": ("coverage", None)}


def table_from_document(document: PrimitivesDocument) -> dict[str, np.ndarray]:
    """A primitives document as the columns :meth:`~wba_rules.kb.base.FactStore.primitives` returns (same IRIs)."""
    key = scene_key(document)
    prims = document.primitives

    def vectors(name: str) -> np.ndarray:
        return np.array([getattr(p, name) if getattr(p, name) is not None else (np.nan,) * 3 for p in prims],
                        dtype=np.float64).reshape(-1, 3)

    def scalars(name: str) -> np.ndarray:
        return np.array([np.nan if getattr(p, name) is None else getattr(p, name) for p in prims], dtype=np.float64)

    table = {"iri": np.array([str(primitive_iri(key, p.id)) for p in prims], dtype=object),
             "scene": np.array([str(scene_iri(key))] * len(prims), dtype=object),
             "id": np.array([p.id for p in prims], dtype=object),
             "type": np.array([p.type for p in prims], dtype=object)}
    for name in ("normal", "point", "axis", "center", "centroid", "extent"):
        table[name] = vectors(name)
    for name in ("offset", "radius", "length", "area", "rms", "expected_rms", "coverage"):
        table[name] = scalars(name)
    return table


def expected_rms(table: Mapping[str, np.ndarray]) -> np.ndarray:
    """The expected_rms column, 0 where it is missing (a primitive asserted before it existed, or no column)."""
    if "expected_rms" not in table:
        return np.zeros(len(table["rms"]))
    return np.nan_to_num(np.asarray(table["expected_rms"], dtype=np.float64), nan=0.0)


def fit_error(table: Mapping[str, np.ndarray]) -> np.ndarray:
    """max(rms, expected_rms) per row: the error the fit quality is judged by."""
    return np.fmax(np.asarray(table["rms"], dtype=np.float64), expected_rms(table))


def _sorted(table: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The table in IRI order: as given when it already is (a KB and :func:`table_from_document` give them so;
    checking takes a comparison per row), else sorted, every column copied."""
    iris = np.asarray(table["iri"], dtype=object)
    if len(iris) < 2 or bool(np.all(iris[1:] >= iris[:-1])):
        return {k: np.asarray(v) for k, v in table.items()}
    order = np.argsort(np.asarray(iris, dtype=str), kind="stable")
    return {k: np.asarray(v)[order] for k, v in table.items()}


class _ShapeRows(Mapping):
    """The table's rows of one shape, by column, gathered the first time a rule reads a column and kept for
    the shape's other rules: per rule, only the numbers its conditions read are touched."""

    def __init__(self, table: Mapping[str, np.ndarray], rows: np.ndarray) -> None:
        self._table, self.rows, self._columns = table, rows, {}

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._columns:
            self._columns[key] = np.asarray(self._table[key])[self.rows]
        return self._columns[key]

    def __iter__(self):
        return iter(self._table)

    def __len__(self) -> int:
        return len(self._table)


def measure_values(table: Mapping[str, np.ndarray], measure: str) -> np.ndarray:
    column, component = MEASURE_COLUMNS[measure]
    values = np.asarray(table[column], dtype=np.float64)
    return values if component is None else values[:, component]


def condition_terms(c: Condition) -> dict[str, float]:
    """The numbers a condition compiles to (shared by the NumPy and the SPARQL evaluation)."""
    if c.kind == "measure":
        return {"lower": c.lower, "upper": c.upper, "width": c.margin}
    tol, half = math.radians(c.tolerance_deg), math.radians(c.margin_deg) / 2
    if c.relation == "parallel_to":
        return {"threshold": math.cos(tol), "width": math.cos(tol - half) - math.cos(tol + half)}
    return {"threshold": math.sin(tol), "width": math.sin(tol + half) - math.sin(tol - half)}


def _ramp(x: np.ndarray) -> np.ndarray:
    return np.clip(0.5 + x, 0.0, 1.0)


def evaluate_condition(c: Condition, table: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(crisp test, degree, measured value) of a condition over the rows of ``table``."""
    terms = condition_terms(c)
    with np.errstate(invalid="ignore"):
        if c.kind == "measure":
            x = measure_values(table, c.subject)
            passes = np.isfinite(x)
            degree = np.ones_like(x)
            if c.lower is not None:
                passes &= x >= c.lower
                degree = np.minimum(degree, _ramp((x - c.lower) / terms["width"]))
            if c.upper is not None:
                passes &= x <= c.upper
                degree = np.minimum(degree, _ramp((c.upper - x) / terms["width"]))
            return passes, degree, x
        z = np.asarray(table[c.subject], dtype=np.float64)[:, 2]
        if c.relation == "parallel_to":
            passes = z >= terms["threshold"]
            degree = _ramp((z - terms["threshold"]) / terms["width"])
        else:
            passes = np.abs(z) <= terms["threshold"]
            degree = _ramp((terms["threshold"] - np.abs(z)) / terms["width"])
        return passes & np.isfinite(z), np.nan_to_num(degree), z


@dataclass(frozen=True)
class RuleResult:
    """One rule's hypotheses: rows of the table, and per condition the measured value and degree."""

    rule: Rule
    rows: np.ndarray  # (H,) indices into the table
    measured: np.ndarray  # (H, C)
    degrees: np.ndarray  # (H, C)
    quality: np.ndarray  # (H,)
    confidence: np.ndarray  # (H,)


@dataclass(frozen=True)
class Derivation:
    """The hypotheses a ruleset derives from a table of primitives."""

    ruleset: Ruleset
    table: dict[str, np.ndarray]
    results: tuple[RuleResult, ...]

    def __len__(self) -> int:
        return sum(len(r.rows) for r in self.results)

    @functools.cached_property
    def _records(self) -> tuple[dict[str, Any], ...]:
        return tuple(self._build_records())

    def records(self) -> list[dict[str, Any]]:
        """One JSON-ready record per hypothesis, sorted by primitive and rule (built once; do not mutate)."""
        return list(self._records)

    def _build_records(self) -> list[dict[str, Any]]:
        out = []
        expected = expected_rms(self.table)
        for result in self.results:
            rule = result.rule
            for k, row in enumerate(result.rows):
                out.append({
                    "primitive": str(self.table["iri"][row]), "primitive_id": str(self.table["id"][row]),
                    "affordance": rule.affordance, "rule": rule.name, "shape": rule.shape,
                    "confidence": float(result.confidence[k]), "prior": rule.prior,
                    "validation": {"strategy": rule.strategy, "force_threshold_N": rule.force_threshold_n},
                    "explanation": {
                        "conditions": [explain_condition(c, float(result.measured[k, j]), float(result.degrees[k, j]))
                                       for j, c in enumerate(rule.conditions)],
                        "fit_quality": {"rms_m": float(self.table["rms"][row]),
                                        "expected_rms_m": float(expected[row]),
                                        "rms_limit_m": self.ruleset.rms_limit_m, "quality": float(result.quality[k])},
                        "formula": "confidence = prior * min(condition degrees) * fit quality, fit quality = "
                                   "clip(1 - max(rms, expected rms) / rms limit, 0, 1)"}})
        out.sort(key=lambda r: (r["primitive"], r["rule"]))
        return out


def explain_condition(c: Condition, measured: float, degree: float) -> dict[str, Any]:
    if c.kind == "direction":
        angle = math.degrees(math.acos(max(-1.0, min(1.0, measured))))
        deviation = angle if c.relation == "parallel_to" else abs(90.0 - angle)
        return {"condition": c.label, "measured": {"angle_to_up_deg": angle, "deviation_deg": deviation,
                                                   "dot_up": measured},
                "threshold": {"max_deviation_deg": c.tolerance_deg, "margin_deg": c.margin_deg}, "degree": degree}
    unit = str(MEASURES[c.subject][0])
    threshold = {k: v for k, v in (("min", c.lower), ("max", c.upper)) if v is not None}
    return {"condition": c.label, "measured": measured, "unit": unit, "threshold": {**threshold, "margin": c.margin},
            "degree": degree}


def derive(ruleset: Ruleset, table: Mapping[str, np.ndarray] | PrimitivesDocument) -> Derivation:
    """Evaluate every rule of ``ruleset`` on every primitive of ``table`` (see the module doc)."""
    if isinstance(table, PrimitivesDocument):
        table = table_from_document(table)
    table = _sorted(table)
    types = np.asarray(table["type"], dtype=object)
    groups: dict[str, tuple[_ShapeRows, np.ndarray, np.ndarray]] = {}
    for shape in dict.fromkeys(rule.shape for rule in ruleset.rules):  # rows grouped by shape once, not per rule
        rows = _ShapeRows(table, np.flatnonzero(types == shape))
        quality = np.clip(1.0 - fit_error(rows) / ruleset.rms_limit_m, 0.0, 1.0)
        groups[shape] = rows, np.isfinite(np.asarray(rows["rms"], dtype=np.float64)), quality
    results = []
    for rule in ruleset.rules:
        rows, finite, quality = groups[rule.shape]
        passes = finite.copy()
        measured, degrees = [], []
        for c in rule.conditions:
            ok, degree, value = evaluate_condition(c, rows)
            passes &= ok
            measured.append(value)
            degrees.append(degree)
        keep = np.flatnonzero(passes)
        measured_m = np.column_stack([m[keep] for m in measured]) if measured else np.zeros((len(keep), 0))
        degrees_m = np.column_stack([d[keep] for d in degrees]) if degrees else np.zeros((len(keep), 0))
        q = quality[keep]
        confidence = rule.prior * degrees_m.min(axis=1, initial=1.0) * q  # no condition: degree 1
        results.append(RuleResult(rule, rows.rows[keep], measured_m, degrees_m, q, confidence))
    return Derivation(ruleset, table, tuple(results))
