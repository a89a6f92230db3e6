"""Rulesets: YAML files that say which primitives afford what to one robot body.

A ruleset is read in three steps, each reporting problems as ``file:line:col: key.path:
message`` (with a did-you-mean for misspelled names):

1. :func:`~wba_rules.rules.source.load_located` reads the YAML safely, keeping locations;
2. ``extends:`` chains are followed (cycles refused) and merged, base first: ``body`` and
   ``constants`` by key, ``rules`` by name (a rule's keys over the base rule's);
3. the merged document is checked against the vocabulary below and evaluated: body
   parameters (each with its unit and a plausible range), constants (expressions with a
   declared unit, checked for dimension and plausible magnitude), rules and conditions.

A value outside its plausible range is a :class:`~wba_rules.errors.PlausibilityWarning`
(``plausible: false`` on it says it is right), not a problem. Each cause is reported once:
a body parameter or constant whose value is refused stays a known name, and what is computed
from it is skipped quietly instead of reported as an unknown name.

The result is a :class:`Ruleset` of plain numbers the engine evaluates.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wba_rules.errors import PlausibilityWarning, RulesetError
from wba_rules.rules.expressions import (METRE, NEWTON, UNITLESS, ExpressionError, Quantity, Unit, evaluate,
                                         names_in, parse_unit)
from wba_rules.rules.source import Located, RulesetSyntaxError, Where, load_located

__all__ = ["Ruleset", "Rule", "Condition", "Constant", "load_ruleset", "lint_ruleset", "BODY_PARAMETERS",
           "MEASURES", "DIRECTIONS", "AFFORDANCES", "SHAPES", "STRATEGIES", "FORMAT_NAME", "FORMAT_VERSION"]

FORMAT_NAME = "wba-rules/ruleset"
FORMAT_VERSION = 1

# Body parameter -> (unit, plausible range, meaning). A value outside its range is warned
# about (PlausibilityWarning): it is usually a unit slip (millimetres given as metres, grams as
# kilograms), but a real body may lie outside, so ``{value: ..., plausible: false}`` says so.
BODY_PARAMETERS: dict[str, tuple[Unit, tuple[float, float], str]] = {
    "hand_span": (METRE, (0.02, 0.5), "widest opening of one hand (thumb to finger tips)"),
    "hand_length": (METRE, (0.02, 0.5), "wrist to finger tips"),
    "arm_reach": (METRE, (0.05, 2.5), "shoulder to palm with the arm stretched"),
    "shoulder_height": (METRE, (0.05, 2.5), "shoulder above the floor when standing"),
    "foot_length": (METRE, (0.02, 0.6), "heel to toe of one foot"),
    "foot_width": (METRE, (0.01, 0.4), "width of one foot"),
    "max_step_height": (METRE, (0.005, 1.0), "highest step the robot can climb"),
    "body_mass": (Unit((0, 1, 0, 0)), (0.1, 1000.0), "mass of the whole robot"),
    "max_push_force": (NEWTON, (0.1, 10000.0), "largest force one arm can push with"),
    "max_lift_mass": (Unit((0, 1, 0, 0)), (0.01, 500.0), "heaviest object the robot lifts"),
}
BUILTIN_CONSTANTS = {"gravity": Quantity(9.80665, Unit((1, 0, -2, 0)))}

# Measure -> (unit, shapes it applies to, meaning).
MEASURES: dict[str, tuple[Unit, tuple[str, ...], str]] = {
    "area": (Unit((2, 0, 0, 0)), ("plane", "cylinder", "sphere"), "observed surface area"),
    "radius": (METRE, ("cylinder", "sphere"), "radius"),
    "length": (METRE, ("cylinder",), "span ‖d‖ of the inliers along the axis"),
    "height": (METRE, ("plane", "cylinder", "sphere"), "centroid height: z of the centroid in the world frame"),
    "extent_major": (METRE, ("plane", "cylinder", "sphere"), "longest side of the oriented bounding box"),
    "extent_middle": (METRE, ("plane", "cylinder", "sphere"), "middle side of the oriented bounding box"),
    "extent_minor": (METRE, ("plane", "cylinder", "sphere"), "shortest side of the oriented bounding box"),
    "coverage": (UNITLESS, ("plane", "cylinder", "sphere"), "observed over fitted-surface area"),
}
# Direction -> shape it belongs to.
DIRECTIONS = {"normal": "plane", "axis": "cylinder"}
RELATIONS = ("parallel_to", "perpendicular_to")
REFERENCES = ("up",)
SHAPES = ("plane", "cylinder", "sphere")
AFFORDANCES = ("Support", "Lean", "Grasp", "Hold", "Push", "Lift")
STRATEGIES = ("1a", "1b", "2a", "2b", "3")
# Unit -> plausible magnitude of a constant, and what the unit measures.
PLAUSIBLE = {METRE: ((1e-3, 20.0), "a length"), Unit((2, 0, 0, 0)): ((1e-6, 100.0), "an area"),
             Unit((0, 1, 0, 0)): ((1e-3, 1000.0), "a mass"), NEWTON: ((1e-2, 1e5), "a force")}

TOP_KEYS = ("format", "format_version", "name", "version", "robot", "description", "extends", "body",
            "constants", "fit_quality", "affordances", "rules")
CONSTANT_KEYS = ("value", "unit", "reason", "plausible")
BODY_VALUE_KEYS = ("value", "plausible")
# Names that become parts of IRIs (rules, affordance types, the ruleset's name and version) and
# of SWRL class names: no character there may need escaping.
RULE_NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"
AFFORDANCE_NAME_PATTERN = r"^[A-Z][A-Za-z0-9_]*$"
RULESET_NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"
_RULE_NAME, _AFFORDANCE_NAME, _RULESET_NAME = map(re.compile, (RULE_NAME_PATTERN, AFFORDANCE_NAME_PATTERN,
                                                              RULESET_NAME_PATTERN))
RULE_KEYS = ("affordance", "shape", "confidence", "conditions", "validation", "enabled", "description")
VALIDATION_KEYS = ("strategy", "force_threshold")
DIRECTION_KEYS = ("direction", "parallel_to", "perpendicular_to", "tolerance_deg", "margin_deg")
MEASURE_KEYS = ("measure", "min", "max", "margin")
FIT_QUALITY_KEYS = ("rms_limit",)
AFFORDANCE_KEYS = ("parent", "description")
DEFAULT_DIRECTION_MARGIN_DEG = 10.0
DEFAULT_MARGIN_FRACTION = 0.2
DEFAULT_RMS_LIMIT_M = 0.02


@dataclass(frozen=True)
class Constant:
    name: str
    expression: str
    value: float
    unit: Unit
    reason: str


@dataclass(frozen=True)
class Condition:
    """One condition of a rule, as numbers (thresholds evaluated, angles in degrees).

    ``kind`` is ``"direction"`` (``subject`` normal or axis, ``relation`` parallel_to or
    perpendicular_to ``up``, ``tolerance_deg``, ``margin_deg``) or ``"measure"`` (``subject`` a
    measure, ``lower``/``upper`` bounds, either may be None, ``margin`` in the measure's unit).
    """

    kind: str
    subject: str
    relation: str = ""
    tolerance_deg: float = 0.0
    margin_deg: float = 0.0
    lower: float | None = None
    upper: float | None = None
    margin: float = 0.0

    @property
    def label(self) -> str:
        if self.kind == "direction":
            return f"{self.subject} {self.relation.replace('_to', '')} to up"
        bounds = [f">= {self.lower:g}" if self.lower is not None else "", f"<= {self.upper:g}" if self.upper is not None else ""]
        return f"{self.subject} {' and '.join(b for b in bounds if b)}"


@dataclass(frozen=True)
class Rule:
    name: str
    affordance: str
    shape: str
    prior: float
    conditions: tuple[Condition, ...]
    strategy: str
    force_threshold_n: float
    description: str = ""


@dataclass(frozen=True)
class Ruleset:
    """A resolved ruleset: everything evaluated to numbers, ``extends`` already applied."""

    name: str
    version: str
    robot: str
    description: str
    body: dict[str, float]
    constants: dict[str, Constant]
    rules: tuple[Rule, ...]
    rms_limit_m: float
    affordances: dict[str, str]  # new affordance type -> its parent type
    files: tuple[str, ...]  # this file, then the ones it extends
    robot_model: str | None = None  # body.model: the robot's URDF, resolved (a file path), for wba reach

    @property
    def key(self) -> str:
        """``NAME/VERSION``, each made IRI-safe (other characters become ``_``)."""
        def safe(text: str) -> str:
            return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)

        return f"{safe(self.name)}/{safe(self.version)}"

    @property
    def digest(self) -> str:
        """A hash of the resolved content: two rulesets with equal digests derive the same hypotheses."""
        content = {k: v for k, v in self.to_json().items() if k != "files"}  # where it was read is not content
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]

    def rule(self, name: str) -> Rule:
        return next(r for r in self.rules if r.name == name)

    def to_json(self) -> dict[str, Any]:
        """The resolved ruleset (what ``wba rules show`` prints)."""
        return {
            "name": self.name, "version": self.version, "robot": self.robot, "description": self.description,
            "files": list(self.files), "body": self.body,
            **({"robot_model": self.robot_model} if self.robot_model else {}),
            "constants": {c.name: {"expression": c.expression, "value": c.value, "unit": str(c.unit),
                                   "reason": c.reason} for c in self.constants.values()},
            "fit_quality": {"rms_limit": self.rms_limit_m}, "affordances": self.affordances,
            "rules": {r.name: {"affordance": r.affordance, "shape": r.shape, "confidence": r.prior,
                               "validation": {"strategy": r.strategy, "force_threshold_N": r.force_threshold_n},
                               "conditions": [_condition_json(c) for c in r.conditions]} for r in self.rules}}


def _condition_json(c: Condition) -> dict[str, Any]:
    if c.kind == "direction":
        return {"direction": c.subject, c.relation: "up", "tolerance_deg": c.tolerance_deg, "margin_deg": c.margin_deg}
    out: dict[str, Any] = {"measure": c.subject}
    if c.lower is not None:
        out["min"] = c.lower
    if c.upper is not None:
        out["max"] = c.upper
    out["margin"] = c.margin
    return out


# ------------------------------------------------------------------------------ problems
# Every character str.splitlines() breaks at, and the other controls, escaped.
_CONTROLS = {c: f"\\x{c:02x}" for c in (*range(0x20), 0x7f, 0x85)} | {0x2028: "\\u2028", 0x2029: "\\u2029"} | {
    ord("\n"): "\\n", ord("\r"): "\\r", ord("\t"): "\\t"}


def format_problem(where: Where, message: str) -> str:
    """``file:line:col: key.path: message``, on one line whatever the keys and values hold."""
    path = f" {where.path}:" if where.path else ""
    return f"{where}:{path} {message}".translate(_CONTROLS)


class _Problems:
    """The problems found so far, and the names whose values they refused.

    A name in ``invalid`` (a body parameter or constant with a bad value) is known: an
    expression that uses it is skipped quietly, since its cause is already reported once.
    """

    def __init__(self) -> None:
        self.items: list[str] = []
        self.invalid: set[str] = set()
        self.invalid_affordances: set[str] = set()
        self.implausible: set[str] = set()  # warned about: what is computed from them is not warned again

    def add(self, where: Where, message: str) -> None:
        self.items.append(format_problem(where, message))

    def warn(self, where: Where, message: str) -> None:
        warnings.warn(PlausibilityWarning(format_problem(where, message)), stacklevel=4)

    def uses_invalid(self, value: Any) -> bool:
        return _uses(value, self.invalid)


def _uses(value: Any, names: set[str]) -> bool:
    """Whether the expression ``value`` refers to any of ``names``."""
    if not names or not isinstance(value, str):
        return False
    try:
        return any(name in names for name, _ in names_in(value))
    except ExpressionError:
        return False  # a syntax error is its own problem, reported by the evaluation


def _did_you_mean(word: str, choices) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _expected(word: Any, choices, what: str) -> str:
    if isinstance(word, (dict, list)):  # a mapping or list where a name belongs: shown as written, not as Located
        word = Located(word, Where("", 1, 1)).plain()
    return f"unknown {what} {word!r}; expected one of {', '.join(choices)}{_did_you_mean(word, choices)}"


def _check_keys(node: Located, allowed, problems: _Problems, what: str) -> bool:
    if not isinstance(node.value, dict):
        problems.add(node.where, f"expected a mapping of {what}")
        return False
    for key, item in node.value.items():
        if key not in allowed:
            problems.add(item.key_where or item.where, _expected(key, allowed, "key"))
    return True


# ------------------------------------------------------------------------------ extends
def _chain(path: Path, problems: _Problems, seen: tuple[Path, ...] = ()) -> list[Located]:
    """This file's tree, preceded by the trees of the files it extends (base first)."""
    tree = load_located(path)
    if not isinstance(tree.value, dict):
        raise RulesetSyntaxError(tree.where, "a ruleset must be a mapping (name:, rules:, ...)")
    parent = tree.value.get("extends")
    if parent is None:
        return [tree]
    if not isinstance(parent.value, str):
        problems.add(parent.where, "extends: expected a file path (relative to this file)")
        return [tree]
    target = path.parent / parent.value  # as the user would write it, for messages
    if target.resolve() in seen or target.resolve() == path.resolve():
        cycle = " -> ".join(p.name for p in (*seen, path.resolve(), target.resolve()))
        problems.add(parent.where, f"circular extends: {cycle}")
        return [tree]
    if not target.is_file():
        problems.add(parent.where, f"extends: no such file {parent.value!r}")
        return [tree]
    return [*_chain(target, problems, (*seen, path.resolve())), tree]


def _merge(trees: list[Located]) -> dict[str, Located]:
    """Base first: sections merged by key, a rule's keys over the base rule's."""
    merged: dict[str, Located] = {}
    for tree in trees:
        for key, item in tree.value.items():
            if key in ("body", "constants", "affordances") and key in merged and isinstance(item.value, dict) \
                    and isinstance(merged[key].value, dict):
                merged[key] = Located({**merged[key].value, **item.value}, item.where, item.key_where)
            elif key == "rules" and key in merged and isinstance(item.value, dict) \
                    and isinstance(merged[key].value, dict):
                rules = dict(merged[key].value)
                for name, rule in item.value.items():
                    base = rules.get(name)
                    if base is not None and isinstance(base.value, dict) and isinstance(rule.value, dict):
                        rules[name] = Located({**base.value, **rule.value}, rule.where, rule.key_where)
                    else:
                        rules[name] = rule
                merged[key] = Located(rules, item.where, item.key_where)
            else:
                merged[key] = item
    return merged


# ------------------------------------------------------------------------------ sections
def _text(doc: dict[str, Located], key: str, problems: _Problems, where: Where, required: bool = True) -> str:
    item = doc.get(key)
    if item is None:
        if required:
            problems.add(where, f"missing {key}: (a string)")
        return ""
    if not isinstance(item.value, (str, int, float)) or isinstance(item.value, bool):
        problems.add(item.where, f"{key}: expected a string")
        return ""
    return str(item.value)


def _quantity(item: Located, scope: dict[str, Quantity], problems: _Problems, unit: Unit | None = None,
              what: str = "") -> Quantity | None:
    """Evaluate an expression value; None (and a problem) if it fails or has the wrong unit."""
    if isinstance(item.value, (dict, list)) or item.value is None:
        problems.add(item.where, "expected a number or an expression")
        return None
    if problems.uses_invalid(item.value):
        return None
    try:
        q = evaluate(item.value, scope)
        if unit is not None and q.unit == UNITLESS and not names_in(str(item.value)):
            q = Quantity(q.value, unit)  # a bare number is in the unit its slot expects
    except ExpressionError as exc:
        where = Where(item.where.file, item.where.line, item.where.column + exc.column, item.where.path)
        message = str(exc)
        if message.startswith("unknown name"):
            name = message.split("'")[1]
            message += f"; known: body parameters, constants and gravity{_did_you_mean(name, scope)}"
        problems.add(where, message)
        return None
    if not math.isfinite(q.value):
        problems.add(item.where, "the value is not finite")
        return None
    if unit is not None and q.unit != unit:
        problems.add(item.where, f"expected {what or 'a value'} in {unit}, got {q.unit}")
        return None
    return q


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _plausibility_flag(fields: dict[str, Located], problems: _Problems) -> bool | None:
    """Whether the value's plausible range is checked (``plausible: false`` turns it off); None on a problem."""
    flag = fields.get("plausible")
    if flag is None:
        return True
    if not isinstance(flag.value, bool):
        problems.add(flag.where, f"plausible: expected true or false, got {_shown(flag.value)}")
        return None
    return flag.value


def _body_value(name: str, item: Located, problems: _Problems) -> float | None:
    """One body parameter's value (a number, or ``{value: ..., plausible: false}``), or None after a problem."""
    unit, (low, high), meaning = BODY_PARAMETERS[name]
    where, value, checked = item.where, item.value, True
    if isinstance(value, dict):
        if not _check_keys(item, BODY_VALUE_KEYS, problems, f"keys of {name} (value, plausible)"):
            return None
        checked = _plausibility_flag(value, problems)
        if "value" not in value:
            problems.add(item.where, f"{name} needs value: (a number in {unit})")
            return None
        if checked is None:
            return None
        where, value = value["value"].where, value["value"].value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        problems.add(where, f"expected a number in {unit} ({meaning}), got {_shown(Located(value, where).plain())}")
        return None
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        problems.add(where, f"expected a finite number in {unit} ({meaning}), got {_shown(value)}")
        return None
    if number <= 0:
        problems.add(where, f"{name} must be positive ({meaning}), got {number:g} {unit}")
        return None
    if checked and not low <= number <= high:
        problems.implausible.add(name)
        problems.warn(where, f"{number:g} {unit} is implausible for {name} ({meaning}; expected {low:g} to "
                      f"{high:g} {unit}): a unit slip? If it is right, write {name}: {{value: {number:g}, "
                      f"plausible: false}}")
    return number


def _body(doc: dict[str, Located], problems: _Problems) -> dict[str, float]:
    node = doc.get("body")
    out: dict[str, float] = {}
    if node is None:
        return out
    if not _check_keys(node, {**BODY_PARAMETERS, BODY_MODEL_KEY: None}, problems, "body parameters"):
        problems.invalid.update(BODY_PARAMETERS)
        return out
    for name, item in node.value.items():
        if name == BODY_MODEL_KEY:
            continue  # a URDF, not a number: _robot_model reads it
        if name not in BODY_PARAMETERS:
            # The misspelled parameter is the one reported; its intended name must not be reported again.
            intended = difflib.get_close_matches(name, list(BODY_PARAMETERS), n=1, cutoff=0.6)
            if intended and intended[0] not in node.value:
                problems.invalid.add(intended[0])
            continue
        value = _body_value(name, item, problems)
        if value is None:
            problems.invalid.add(name)
        else:
            out[name] = value
    return out


BODY_MODEL_KEY = "model"


def _robot_model(doc: dict[str, Located], problems: _Problems) -> str | None:
    """``body.model``: a robot shipped with wba-rules (``armar3_upper_body``) or a URDF file, relative to
    the ruleset that names it; the URDF's path, or None (and a problem) when there is none."""
    node = doc.get("body")
    if node is None or not isinstance(node.value, dict) or BODY_MODEL_KEY not in node.value:
        return None
    item = node.value[BODY_MODEL_KEY]
    if not isinstance(item.value, str) or not item.value.strip():
        problems.add(item.where, "expected the name of a shipped robot model or the path of a URDF file")
        return None
    from wba_rules.reach.robot import SHIPPED_ROBOTS_DIR

    text = item.value.strip()
    shipped = SHIPPED_ROBOTS_DIR / f"{text}.urdf"
    if "/" not in text and not text.endswith(".urdf"):
        if shipped.is_file():
            return str(shipped)
        known = sorted(p.stem for p in SHIPPED_ROBOTS_DIR.glob("*.urdf"))
        problems.add(item.where, f"no shipped robot model {text!r} (shipped: {', '.join(known)}); or give a URDF "
                     "file's path")
        return None
    path = (Path(item.where.file).parent / text).resolve()
    if not path.is_file():
        problems.add(item.where, f"no such URDF file: {path}")
        return None
    return str(path)


def _constants(doc: dict[str, Located], body: dict[str, float], problems: _Problems) -> dict[str, Constant]:
    scope: dict[str, Quantity] = {**BUILTIN_CONSTANTS,
                                  **{k: Quantity(v, BODY_PARAMETERS[k][0]) for k, v in body.items()}}
    out: dict[str, Constant] = {}
    node = doc.get("constants")
    if node is None:
        return out
    if not isinstance(node.value, dict):
        problems.add(node.where, "expected a mapping of constants (name: {value, unit, reason})")
        return out
    for name, item in node.value.items():  # in file order: a constant may use those above it
        if name in scope or name in BODY_PARAMETERS:
            problems.add(item.key_where or item.where, f"constant {name!r} shadows a body parameter or built-in")
            continue
        q, unit, fields = _constant_value(name, item, scope, problems)
        if q is None:
            problems.invalid.add(name)
            continue
        reason = str(fields["reason"].value) if "reason" in fields else ""
        out[name] = Constant(name, str(fields["value"].value), q.value, unit, reason)
        scope[name] = q
    return out


def _constant_value(name: str, item: Located, scope: dict[str, Quantity],
                    problems: _Problems) -> tuple[Quantity | None, Unit | None, dict[str, Located]]:
    """A constant's value and unit (warning when implausible), or None after a problem."""
    if not _check_keys(item, CONSTANT_KEYS, problems, "constant keys (value, unit, reason, plausible)"):
        return None, None, {}
    fields = item.value
    if "value" not in fields or "unit" not in fields:
        problems.add(item.where, "a constant needs value: and unit:")
        return None, None, fields
    try:
        unit = parse_unit(fields["unit"].value)
    except ExpressionError as exc:
        problems.add(fields["unit"].where, str(exc))
        return None, None, fields
    checked = _plausibility_flag(fields, problems)
    q = _quantity(fields["value"], scope, problems, unit, f"{name}")
    if q is None or checked is None:
        return None, unit, fields
    if _uses(fields["value"].value, problems.implausible):
        problems.implausible.add(name)
    elif checked and unit in PLAUSIBLE:
        (low, high), what = PLAUSIBLE[unit]
        if not low <= abs(q.value) <= high:
            problems.implausible.add(name)
            problems.warn(fields["value"].where, f"{name} = {q.value:g} {unit} is implausible for {what} (expected "
                          f"{low:g} to {high:g} {unit}): a unit slip? If it is right, add plausible: false")
    return q, unit, fields


def _scope(body: dict[str, float], constants: dict[str, Constant]) -> dict[str, Quantity]:
    return {**BUILTIN_CONSTANTS, **{k: Quantity(v, BODY_PARAMETERS[k][0]) for k, v in body.items()},
            **{c.name: Quantity(c.value, c.unit) for c in constants.values()}}


def _subject(item: Located, key: str, keys, shapes_of: dict[str, tuple[str, ...]], shape: str,
             problems: _Problems) -> Located | None:
    """The measure or direction a condition reads, if it is known and applies to ``shape``."""
    _check_keys(item, keys, problems, f"{key} condition keys")
    subject = item.value[key]
    if not isinstance(subject.value, str) or subject.value not in shapes_of:
        problems.add(subject.where, _expected(subject.value, shapes_of, key))
        return None
    if shape not in shapes_of[subject.value]:
        problems.add(subject.where, f"a {shape} has no {subject.value} (it applies to "
                     f"{', '.join(shapes_of[subject.value])})")
        return None
    return subject


def _condition(item: Located, shape: str, scope: dict[str, Quantity], problems: _Problems) -> Condition | None:
    if not isinstance(item.value, dict):
        problems.add(item.where, "expected a condition: {direction: ..., parallel_to: up, ...} or {measure: ..., "
                     "min: ..., max: ...}")
        return None
    fields = item.value
    if "direction" in fields:
        subject = _subject(item, "direction", DIRECTION_KEYS, {k: (v,) for k, v in DIRECTIONS.items()}, shape, problems)
        if subject is None:
            return None
        relations = [r for r in RELATIONS if r in fields]
        if len(relations) != 1:
            problems.add(item.where, "a direction condition needs exactly one of parallel_to: up or "
                         "perpendicular_to: up")
            return None
        reference = fields[relations[0]]
        if reference.value not in REFERENCES:
            problems.add(reference.where, _expected(reference.value, REFERENCES, "reference direction"))
            return None
        if "tolerance_deg" not in fields:
            problems.add(item.where, "a direction condition needs tolerance_deg:")
            return None
        tolerance = _quantity(fields["tolerance_deg"], scope, problems, UNITLESS, "an angle in degrees")
        margin = _quantity(fields["margin_deg"], scope, problems, UNITLESS, "an angle in degrees") \
            if "margin_deg" in fields else Quantity(DEFAULT_DIRECTION_MARGIN_DEG)
        if tolerance is None or margin is None:
            return None
        if not 0 < tolerance.value < 90:
            problems.add(fields["tolerance_deg"].where, f"tolerance_deg must lie in (0, 90), got {tolerance.value:g}")
            return None
        if not 0 < margin.value <= 2 * min(tolerance.value, 90 - tolerance.value):
            problems.add(fields.get("margin_deg", item).where, f"margin_deg must lie in (0, "
                         f"{2 * min(tolerance.value, 90 - tolerance.value):g}] for a tolerance of "
                         f"{tolerance.value:g} deg, got {margin.value:g}")
            return None
        return Condition("direction", subject.value, relations[0], tolerance.value, margin.value)
    if "measure" in fields:
        subject = _subject(item, "measure", MEASURE_KEYS, {k: v[1] for k, v in MEASURES.items()}, shape, problems)
        if subject is None:
            return None
        unit = MEASURES[subject.value][0]
        bounds = {}
        for key in ("min", "max"):
            if key in fields:
                bounds[key] = _quantity(fields[key], scope, problems, unit, f"{subject.value}")
                if bounds[key] is None:
                    return None
        if not bounds:
            problems.add(item.where, "a measure condition needs min:, max: or both")
            return None
        low, high = (bounds[k].value if k in bounds else None for k in ("min", "max"))
        if low is not None and high is not None and low > high:
            problems.add(fields["min"].where, f"empty range: min {low:g} > max {high:g} {unit}")
            return None
        if "margin" in fields:
            margin = _quantity(fields["margin"], scope, problems, unit, "a margin")
            if margin is None:
                return None
            margin_value = margin.value
            if margin_value <= 0:
                problems.add(fields["margin"].where, f"margin must be positive, got {margin_value:g}")
                return None
        else:
            margin_value = DEFAULT_MARGIN_FRACTION * max(abs(v) for v in (low, high) if v is not None)
            if margin_value <= 0:
                problems.add(item.where, "a zero threshold needs an explicit margin:")
                return None
        return Condition("measure", subject.value, lower=low, upper=high, margin=margin_value)
    problems.add(item.where, "a condition starts with direction: or measure:" + _did_you_mean(
        next(iter(fields), ""), ("direction", "measure")))
    return None


def _rules(doc: dict[str, Located], scope: dict[str, Quantity], affordances: dict[str, str],
           problems: _Problems, top: Where) -> tuple[Rule, ...]:
    node = doc.get("rules")
    if node is None or not isinstance(node.value, dict) or not node.value:
        problems.add(node.where if node else Where(top.file, 1, 1, "rules"), "expected rules: a mapping of "
                     "named rules")
        return ()
    known = (*AFFORDANCES, *affordances)
    out = []
    for name, item in node.value.items():
        named = bool(_RULE_NAME.fullmatch(name))
        if not named:
            problems.add(item.key_where or item.where, f"rule name {name!r} must be letters, digits and _, not "
                         f"starting with a digit ({RULE_NAME_PATTERN}): it becomes part of IRIs and SWRL names")
        if not _check_keys(item, RULE_KEYS, problems, "rule keys"):
            continue
        fields = item.value
        enabled = fields.get("enabled")
        if enabled is not None and not isinstance(enabled.value, bool):
            problems.add(enabled.where, "enabled: expected true or false")
        if enabled is not None and enabled.value is False:
            continue
        missing = [k for k in ("affordance", "shape", "confidence", "conditions", "validation") if k not in fields]
        if missing:
            problems.add(item.where, f"rule {name!r} needs {', '.join(k + ':' for k in missing)}")
            continue
        affordance, shape = fields["affordance"], fields["shape"]
        ok = named
        if not isinstance(affordance.value, str) or affordance.value not in known:
            if not (isinstance(affordance.value, str) and affordance.value in problems.invalid_affordances):
                problems.add(affordance.where, _expected(affordance.value, known, "affordance"))
            ok = False
        if shape.value not in SHAPES:
            problems.add(shape.where, _expected(shape.value, SHAPES, "shape"))
            ok = False
        prior = _quantity(fields["confidence"], scope, problems, UNITLESS, "a confidence")
        if prior is not None and not 0 < prior.value <= 1:
            problems.add(fields["confidence"].where, f"confidence must lie in (0, 1], got {prior.value:g}")
            prior = None
        validation = fields["validation"]
        strategy, force = None, None
        if _check_keys(validation, VALIDATION_KEYS, problems, "validation keys (strategy, force_threshold)"):
            if "strategy" not in validation.value or "force_threshold" not in validation.value:
                problems.add(validation.where, "validation needs strategy: and force_threshold:")
            else:
                strategy = validation.value["strategy"]
                if str(strategy.value) not in STRATEGIES:
                    problems.add(strategy.where, _expected(str(strategy.value), STRATEGIES, "validation strategy"))
                    strategy = None
                force = _quantity(validation.value["force_threshold"], scope, problems, NEWTON, "a force")
                if force is not None and force.value <= 0:
                    problems.add(validation.value["force_threshold"].where, "force_threshold must be positive")
                    force = None
        conditions_node = fields["conditions"]
        if not isinstance(conditions_node.value, list) or not conditions_node.value:
            problems.add(conditions_node.where, "conditions: expected a non-empty list")
            continue
        if not ok or prior is None or strategy is None or force is None:
            continue
        conditions = [_condition(c, shape.value, scope, problems) for c in conditions_node.value]
        if any(c is None for c in conditions):
            continue
        description = str(fields["description"].value) if "description" in fields else ""
        out.append(Rule(name, affordance.value, shape.value, prior.value, tuple(conditions), str(strategy.value),
                        force.value, description))
    return tuple(out)


def _affordances(doc: dict[str, Located], problems: _Problems) -> dict[str, str]:
    node = doc.get("affordances")
    out: dict[str, str] = {}
    if node is None or not _check_keys(node, [k for k in node.value] if isinstance(node.value, dict) else [],
                                       problems, "new affordance types"):
        return out
    for name, item in node.value.items():
        if not _AFFORDANCE_NAME.fullmatch(name):
            problems.add(item.key_where or item.where, f"affordance type {name!r} must be a CamelCase name of "
                         f"letters, digits and _ ({AFFORDANCE_NAME_PATTERN}): it becomes part of an IRI")
            problems.invalid_affordances.add(name)
            continue
        if name in AFFORDANCES:
            problems.add(item.key_where or item.where, f"{name} is already an affordance type")
            continue
        if not _check_keys(item, AFFORDANCE_KEYS, problems, "affordance keys (parent, description)"):
            problems.invalid_affordances.add(name)
            continue
        parent = item.value.get("parent")
        if parent is not None and _hashable(parent.value) and parent.value in problems.invalid_affordances:
            problems.invalid_affordances.add(name)
            continue
        if parent is None or not isinstance(parent.value, str) or parent.value not in (*AFFORDANCES, *out):
            problems.add((parent or item).where, _expected(parent.value if parent else "", (*AFFORDANCES, *out),
                                                           "parent affordance"))
            problems.invalid_affordances.add(name)
            continue
        out[name] = parent.value
    return out


def _hashable(value: Any) -> bool:
    return not isinstance(value, (dict, list))


def lint_ruleset(path: str | Path) -> tuple[Ruleset | None, list[str]]:
    """Read and check a ruleset: (the resolved ruleset or None, every problem found)."""
    problems = _Problems()
    path = Path(path)
    try:
        trees = _chain(path, problems)
    except RulesetSyntaxError as exc:
        return None, [format_problem(exc.where, exc.message)]
    return _resolve(trees, path, problems)


def _resolve(trees: list[Located], path: Path, problems: _Problems) -> tuple[Ruleset | None, list[str]]:
    """The files' trees (base first) as one resolved ruleset, or None, and every problem found."""
    for tree in trees:
        _check_keys(tree, TOP_KEYS, problems, "ruleset sections")
        fmt, version = tree.value.get("format"), tree.value.get("format_version")
        if fmt is None or fmt.value != FORMAT_NAME:
            problems.add((fmt or tree).where, f"expected format: {FORMAT_NAME}")
        if version is None or version.value != FORMAT_VERSION:
            problems.add((version or tree).where, f"expected format_version: {FORMAT_VERSION} (this wba-rules "
                         f"reads version {FORMAT_VERSION})")
    doc = _merge(trees)
    top = Where(str(path), 1, 1)
    name, version = _text(doc, "name", problems, top), _text(doc, "version", problems, top)
    for key, text in (("name", name), ("version", version)):
        if text and not _RULESET_NAME.fullmatch(text):
            problems.add(doc[key].where, f"{text!r} must be letters, digits and _ . - only "
                         f"({RULESET_NAME_PATTERN}): it becomes part of the ruleset's IRI")
    robot, description = _text(doc, "robot", problems, top), _text(doc, "description", problems, top, False)
    body = _body(doc, problems)
    robot_model = _robot_model(doc, problems)
    constants = _constants(doc, body, problems)
    scope = _scope(body, constants)
    rms_limit = DEFAULT_RMS_LIMIT_M
    if "fit_quality" in doc and _check_keys(doc["fit_quality"], FIT_QUALITY_KEYS, problems, "fit_quality keys"):
        item = doc["fit_quality"].value.get("rms_limit")
        q = _quantity(item, scope, problems, METRE, "a length") if item is not None else None
        if q is not None and q.value > 0:
            rms_limit = q.value
        elif item is not None and q is not None:
            problems.add(item.where, "rms_limit must be positive")
    affordances = _affordances(doc, problems)
    rules = _rules(doc, scope, affordances, problems, top)
    if problems.items:
        return None, problems.items
    files = tuple(str(t.where.file) for t in reversed(trees))
    return Ruleset(name, version, robot, description, body, constants, rules, rms_limit, affordances, files,
                   robot_model), []


@dataclass(frozen=True)
class Override:
    """A value a file sets over the files it extends, and whether the resolved rules depend on it."""

    file: str
    where: Where
    key: str  # constants.NAME or rules.NAME.KEY
    changes: bool
    restates: bool = False  # the extended file's own value again: no effect, and none meant


def _effect(ruleset: Ruleset | None) -> Any:
    """What a ruleset derives with: its rules, fit quality, affordance types and robot model (not how it got them)."""
    if ruleset is None:
        return None
    data = ruleset.to_json()
    return {k: data.get(k) for k in ("rules", "fit_quality", "affordances", "robot_model")}


def _without(trees: list[Located], index: int, keys: tuple[str, ...]) -> list[Located]:
    """The trees with one value of file ``index`` taken out (a section's key, or a rule's key)."""
    def drop(node: Located, path: tuple[str, ...]) -> Located:
        head, *rest = path
        if not rest:
            return Located({k: v for k, v in node.value.items() if k != head}, node.where, node.key_where)
        return Located({**node.value, head: drop(node.value[head], tuple(rest))}, node.where, node.key_where)

    return [drop(tree, keys) if k == index else tree for k, tree in enumerate(trees)]


def override_effects(path: str | Path) -> list[Override]:
    """Each value a file of the ruleset sets over the files it extends (constants, new ones too, and an
    existing rule's keys), and whether taking it out changes the resolved rules. Body parameters are
    left out: they describe the robot (``wba rules show``), whether or not a rule uses them.

    Raises RulesetError when the ruleset does not load."""
    path = Path(path)
    problems = _Problems()
    trees = _chain(path, problems)
    full, found = _resolve(trees, path, problems)
    if full is None:
        raise RulesetError(found)
    reference = _effect(full)
    out = []
    for index, tree in enumerate(trees[1:], start=1):
        parents = _merge(trees[:index])
        candidates = []
        node = tree.value.get("constants")
        if node is not None and isinstance(node.value, dict):
            candidates += [(("constants", key), item) for key, item in node.value.items()]
        rules = tree.value.get("rules")
        known = parents.get("rules")
        if rules is not None and isinstance(rules.value, dict) and known is not None and isinstance(known.value, dict):
            for name, rule in rules.value.items():
                if name in known.value and isinstance(rule.value, dict):
                    candidates += [(("rules", name, key), item) for key, item in rule.value.items()]
        for keys, item in candidates:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PlausibilityWarning)
                changed, _ = _resolve(_without(trees, index, keys), path, _Problems())
            # a value others are computed from cannot be taken out: it is used
            changes = changed is None or _effect(changed) != reference
            if keys[0] == "constants":
                restates = changed is not None and keys[1] in changed.constants \
                    and changed.constants[keys[1]].value == full.constants[keys[1]].value
            else:
                restates = item.plain() == known.value[keys[1]].value.get(keys[2], Located(None, item.where)).plain()
            out.append(Override(str(tree.where.file), item.key_where or item.where, ".".join(keys), changes,
                                restates and not changes))
    return out


def load_ruleset(path: str | Path) -> Ruleset:
    """The resolved ruleset, or RulesetError listing every problem (file:line:col: key: message)."""
    ruleset, problems = lint_ruleset(path)
    if ruleset is None:
        raise RulesetError(problems)
    return ruleset
