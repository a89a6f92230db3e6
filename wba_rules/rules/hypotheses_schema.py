"""The hypotheses JSON Schema (format ``wba-rules/hypotheses``, versions 1 and 2), from the engine's records.

The shipped file ``hypotheses.schema.json`` is this function's output (a test keeps them
equal) and is what :func:`~wba_rules.rules.hypotheses.read_hypotheses` validates against;
``wba rules schema hypotheses`` prints it. ``wba derive --engine sparql -o`` writes the short
form of a record (iri, primitive, rule, affordance, confidence); the NumPy engine adds the
shape, prior, validation and explanation.
"""

from __future__ import annotations

from typing import Any

from wba_rules.rules.hypotheses import FORMAT_NAME, FORMAT_VERSION
from wba_rules.rules.ruleset import AFFORDANCE_NAME_PATTERN, RULE_NAME_PATTERN, SHAPES, STRATEGIES

__all__ = ["hypotheses_schema"]

_TEXT = {"type": "string", "minLength": 1}
_FRACTION = {"type": "number", "minimum": 0, "maximum": 1}
_NUMBERS = {"type": "object", "additionalProperties": {"type": "number"}}


def _closed(properties: dict[str, Any], required: list[str]) -> dict[str, Any]:
    return {"type": "object", "required": required, "properties": properties, "additionalProperties": False}


def hypotheses_schema() -> dict[str, Any]:
    condition = _closed({"condition": {"type": "string"}, "measured": {"anyOf": [{"type": "number"}, _NUMBERS]},
                         "unit": {"type": "string"}, "threshold": _NUMBERS, "degree": _FRACTION},
                        ["condition", "measured", "threshold", "degree"])
    explanation = _closed({
        "conditions": {"type": "array", "items": condition},
        "fit_quality": _closed({"rms_m": {"type": "number", "minimum": 0},
                                "expected_rms_m": {"type": "number", "minimum": 0, "description": (
                                    "the noise model's rms at the primitive's range; the fit is judged by the "
                                    "larger of the two (version 2)")},
                                "rms_limit_m": {"type": "number", "exclusiveMinimum": 0}, "quality": _FRACTION},
                               ["rms_m", "rms_limit_m", "quality"]),
        "formula": {"type": "string"}}, ["conditions", "fit_quality"])
    hypothesis = _closed({
        "iri": _TEXT, "primitive": _TEXT, "primitive_id": _TEXT,
        "affordance": {"type": "string", "pattern": AFFORDANCE_NAME_PATTERN},
        "rule": {"type": "string", "pattern": RULE_NAME_PATTERN}, "shape": {"enum": list(SHAPES)},
        "confidence": _FRACTION, "prior": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
        "validation": _closed({"strategy": {"enum": list(STRATEGIES)},
                               "force_threshold_N": {"type": "number", "exclusiveMinimum": 0}},
                              ["strategy", "force_threshold_N"]),
        "explanation": explanation}, ["iri", "primitive", "rule", "affordance", "confidence"])
    ruleset = _closed({"name": _TEXT, "version": _TEXT, "iri": _TEXT, "digest": _TEXT, "robot": {"type": "string"},
                       "files": {"type": "array", "items": {"type": "string"}}}, ["name", "version", "iri", "digest"])
    top = _closed({"format": {"const": FORMAT_NAME}, "format_version": {"enum": list(range(1, FORMAT_VERSION + 1))},
                   "generated_at": {"type": "string"}, "source": {"type": "string"},
                   "engine": {"enum": ["numpy", "sparql"]}, "ruleset": ruleset,
                   "hypotheses": {"type": "array", "items": hypothesis}},
                  ["format", "format_version", "generated_at", "source", "ruleset", "hypotheses"])
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": f"https://w3id.org/wba-rules/schema/hypotheses/{FORMAT_VERSION}",
            "title": "wba-rules affordance hypotheses", **top}
