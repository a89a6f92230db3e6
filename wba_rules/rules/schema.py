"""The ruleset JSON Schema, generated from the vocabulary the linter checks.

Editors (VS Code's YAML extension, JetBrains IDEs) use it for completion and inline checks;
``wba rules lint`` remains the authority, since it also evaluates expressions, units and
``extends``. The shipped file ``ruleset.schema.json`` is this function's output (a test
keeps them equal); regenerate it with ``wba rules schema -o wba_rules/rules/ruleset.schema.json``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from wba_rules.rules.ruleset import (AFFORDANCE_NAME_PATTERN, AFFORDANCES, BODY_PARAMETERS, DIRECTIONS, FORMAT_NAME,
                                     FORMAT_VERSION, MEASURES, REFERENCES, RULE_NAME_PATTERN, RULESET_NAME_PATTERN,
                                     SHAPES, STRATEGIES)

__all__ = ["ruleset_schema", "SCHEMA_FILE"]

SCHEMA_FILE = Path(__file__).with_name("ruleset.schema.json")
_EXPRESSION = {"description": "a number, or an expression over body parameters, constants and gravity "
                              "(+ - * / **, min, max, sqrt, abs)",
               "anyOf": [{"type": "number"}, {"type": "string", "maxLength": 400}]}


def _closed(properties: dict[str, Any], required: list[str] | None = None, description: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": properties, "additionalProperties": False}
    if required:
        out["required"] = required
    if description:
        out["description"] = description
    return out


def ruleset_schema() -> dict[str, Any]:
    plausible = {"type": "boolean", "description": "false: the value is right although outside the plausible "
                                                   "range (no warning)"}
    body = {name: {"description": f"{meaning} [{unit}]; outside {low:g} to {high:g} {unit} lint warns (a unit slip?) "
                                  f"unless written {{value: ..., plausible: false}}",
                   "anyOf": [{"type": "number", "minimum": low, "maximum": high},
                             _closed({"value": {"type": "number", "exclusiveMinimum": 0}, "plausible": plausible},
                                     ["value"])]}
            for name, (unit, (low, high), meaning) in BODY_PARAMETERS.items()}
    body["model"] = {"type": "string", "minLength": 1,
                     "description": "the robot's kinematic model for wba reach: a robot shipped with wba-rules "
                                    "(armar3_upper_body) or a URDF file, relative to this ruleset"}
    constant = _closed({"value": _EXPRESSION, "unit": {"type": "string", "description": "m, m^2, kg, N, 1, ..."},
                        "reason": {"type": "string"}, "plausible": plausible}, ["value", "unit"])
    direction = _closed({"direction": {"enum": list(DIRECTIONS)}, "parallel_to": {"enum": list(REFERENCES)},
                         "perpendicular_to": {"enum": list(REFERENCES)},
                         "tolerance_deg": _EXPRESSION, "margin_deg": _EXPRESSION}, ["direction", "tolerance_deg"],
                        "the primitive's normal or axis parallel or perpendicular to up, within a tolerance")
    measure = _closed({"measure": {"enum": list(MEASURES)}, "min": _EXPRESSION, "max": _EXPRESSION,
                       "margin": _EXPRESSION}, ["measure"], "bounds on one of the primitive's measures")
    rule = _closed({
        "description": {"type": "string"},
        "affordance": {"type": "string", "description": f"{', '.join(AFFORDANCES)}, or a type under affordances:"},
        "shape": {"enum": list(SHAPES)},
        "confidence": {**_EXPRESSION, "description": "the rule's prior confidence, in (0, 1]"},
        "enabled": {"type": "boolean"},
        "conditions": {"type": "array", "minItems": 1, "items": {"oneOf": [direction, measure]}},
        "validation": _closed({"strategy": {"enum": list(STRATEGIES)}, "force_threshold": _EXPRESSION},
                              ["strategy", "force_threshold"]),
    })
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://w3id.org/wba-rules/schema/ruleset/1",
        "title": "wba-rules ruleset", "type": "object", "additionalProperties": False,
        "required": ["format", "format_version"],
        "properties": {
            "format": {"const": FORMAT_NAME}, "format_version": {"const": FORMAT_VERSION},
            "name": {"type": "string", "pattern": RULESET_NAME_PATTERN},
            "version": {"anyOf": [{"type": "string", "pattern": RULESET_NAME_PATTERN}, {"type": "number"}]},
            "robot": {"type": "string"},
            "description": {"type": "string"},
            "extends": {"type": "string", "description": "a ruleset file this one extends (relative path)"},
            "body": _closed(body, description="the robot's dimensions and capabilities"),
            "constants": {"type": "object", "additionalProperties": constant},
            "fit_quality": _closed({"rms_limit": _EXPRESSION}),
            "affordances": {"type": "object", "propertyNames": {"pattern": AFFORDANCE_NAME_PATTERN},
                            "additionalProperties": _closed({"parent": {"type": "string"},
                                                             "description": {"type": "string"}}, ["parent"])},
            "rules": {"type": "object", "propertyNames": {"pattern": RULE_NAME_PATTERN}, "additionalProperties": rule},
        },
    }
