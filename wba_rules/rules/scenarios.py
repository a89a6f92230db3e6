"""Scenario files: primitives with the affordances a ruleset's author expects on them, or must not see.

::

    format: wba-rules/scenarios
    format_version: 1
    scenarios:
      - name: a 0.8 m2 level floor
        primitive: {shape: plane, area: 0.8, normal_z: 1.0, height: 0.0}
        expect: [Support]
      - name: a 3 cm rail 1 m long
        primitive: {shape: cylinder, radius: 0.015, length: 1.0, axis_z: 0.0, height: 0.9}
        expect: [Hold]
        forbid: [Grasp]

A primitive gives its ``shape`` and any of the quantities the rules read: the measures (``area``,
``radius``, ``length``, ``height``, ``extent_major``, ``extent_middle``, ``extent_minor``,
``coverage``; metres and square metres), ``normal_z`` (a plane) or ``axis_z`` (a cylinder), the z
component of the unit normal or axis, and ``rms``, ``expected_rms``; what it leaves out takes
an ordinary value (:data:`~wba_rules.rules.regions.ORDINARY`). ``expect`` lists affordances
that must be hypothesised (a ruleset's own subtype of one counts), ``forbid`` those that must
not. Errors are reported as ``wba rules lint`` reports a ruleset's: ``file:line:col: key.path:
message``, every one of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wba_rules.errors import RulesetError
from wba_rules.rules.engine import derive
from wba_rules.rules.regions import primitive_table
from wba_rules.rules.ruleset import AFFORDANCES, MEASURES, Ruleset, format_problem
from wba_rules.rules.source import Located, RulesetSyntaxError, load_located

__all__ = ["Scenario", "ScenarioResult", "load_scenarios", "run_scenarios", "FORMAT_NAME", "FORMAT_VERSION"]

FORMAT_NAME = "wba-rules/scenarios"
FORMAT_VERSION = 1
_SCENARIO_KEYS = ("name", "primitive", "expect", "forbid")
_DIRECTIONS = {"plane": "normal_z", "cylinder": "axis_z"}


@dataclass(frozen=True)
class Scenario:
    name: str
    shape: str
    values: dict[str, float]  # as written: measures, normal_z or axis_z, rms, expected_rms
    expect: tuple[str, ...]
    forbid: tuple[str, ...]
    where: str  # file:line:col of the scenario, for reports


@dataclass(frozen=True)
class ScenarioResult:
    scenario: Scenario
    found: tuple[str, ...]  # the affordances hypothesised, with their rules' confidences
    missing: tuple[str, ...]
    forbidden: tuple[str, ...]

    @property
    def holds(self) -> bool:
        return not self.missing and not self.forbidden


def _affordance_names(ruleset: Ruleset) -> tuple[str, ...]:
    return (*AFFORDANCES, *ruleset.affordances)


def load_scenarios(path: str | Path, ruleset: Ruleset) -> list[Scenario]:
    """The scenarios of ``path``, checked against ``ruleset``'s affordances; RulesetError lists every problem."""
    problems: list[str] = []
    try:
        tree = load_located(path)
    except RulesetSyntaxError as exc:
        raise RulesetError([format_problem(exc.where, exc.message)]) from None
    if not isinstance(tree.value, dict):
        raise RulesetError([format_problem(tree.where, "a scenario file must be a mapping (format:, scenarios:)")])
    doc = tree.value
    fmt, version = doc.get("format"), doc.get("format_version")
    if fmt is None or fmt.value != FORMAT_NAME:
        problems.append(format_problem((fmt or tree).where, f"expected format: {FORMAT_NAME}"))
    if version is None or version.value != FORMAT_VERSION:
        problems.append(format_problem((version or tree).where, f"expected format_version: {FORMAT_VERSION}"))
    for key, item in doc.items():
        if key not in ("format", "format_version", "scenarios"):
            problems.append(format_problem(item.key_where or item.where, f"unknown key {key!r}; expected format, "
                                           "format_version, scenarios"))
    node = doc.get("scenarios")
    out: list[Scenario] = []
    if node is None or not isinstance(node.value, list) or not node.value:
        problems.append(format_problem((node or tree).where, "expected scenarios: a non-empty list"))
    else:
        known = _affordance_names(ruleset)
        for item in node.value:
            scenario = _scenario(item, known, problems)
            if scenario is not None:
                out.append(scenario)
    if problems:
        raise RulesetError(problems)
    return out


def _scenario(item: Located, known: tuple[str, ...], problems: list[str]) -> Scenario | None:
    def add(where, message):
        problems.append(format_problem(where, message))

    if not isinstance(item.value, dict):
        add(item.where, "a scenario must be a mapping (name:, primitive:, expect:, forbid:)")
        return None
    fields = item.value
    for key, value in fields.items():
        if key not in _SCENARIO_KEYS:
            add(value.key_where or value.where, f"unknown key {key!r}; expected {', '.join(_SCENARIO_KEYS)}")
    ok = True
    name = fields.get("name")
    if name is None or not isinstance(name.value, str) or not name.value.strip():
        add((name or item).where, "name: expected a text saying what the primitive is")
        ok = False
    primitive = fields.get("primitive")
    shape, values = None, {}
    if primitive is None or not isinstance(primitive.value, dict):
        add((primitive or item).where, "primitive: expected a mapping with shape: and the quantities")
        ok = False
    else:
        shape_item = primitive.value.get("shape")
        if shape_item is None or shape_item.value not in ("plane", "cylinder", "sphere"):
            add((shape_item or primitive).where, "shape: expected plane, cylinder or sphere")
            ok = False
        else:
            shape = shape_item.value
        for key, value in primitive.value.items():
            if key == "shape":
                continue
            allowed = [m for m, (_, shapes, _) in MEASURES.items() if shape in shapes] + ["rms", "expected_rms"] \
                + ([_DIRECTIONS[shape]] if shape in _DIRECTIONS else [])
            if shape is not None and key not in allowed:
                add(value.key_where or value.where, f"{key!r} is not a quantity of a {shape}; expected one of "
                    f"{', '.join(allowed)}")
                ok = False
                continue
            number = value.value
            if isinstance(number, bool) or not isinstance(number, (int, float)) or not math.isfinite(number):
                add(value.where, f"{key}: expected a finite number, got {number!r}")
                ok = False
                continue
            low, high = (-1.0, 1.0) if key.endswith("_z") else (-math.inf, math.inf) if key == "height" \
                else (0.0, 1.0) if key == "coverage" else (0.0, math.inf)
            if not low <= number <= high:
                add(value.where, f"{key}: {number:g} lies outside [{low:g}, {high:g}]")
                ok = False
                continue
            values[key] = float(number)
    lists = {}
    for key in ("expect", "forbid"):
        node = fields.get(key)
        names: list[str] = []
        if node is not None:
            if not isinstance(node.value, list):
                add(node.where, f"{key}: expected a list of affordances")
                ok = False
            else:
                for entry in node.value:
                    if entry.value not in known:
                        add(entry.where, f"{key}: unknown affordance {entry.value!r}; expected one of "
                            f"{', '.join(known)}")
                        ok = False
                    else:
                        names.append(entry.value)
        lists[key] = tuple(names)
    if ok and not lists["expect"] and not lists["forbid"]:
        add(item.where, "a scenario needs expect: or forbid: (or both)")
        ok = False
    if not ok:
        return None
    return Scenario(name.value, shape, values, lists["expect"], lists["forbid"], str(item.where))


def _with_parents(affordance: str, ruleset: Ruleset) -> set[str]:
    """The affordance and every type it specialises (a ruleset's Climb under Support, say)."""
    out, current = {affordance}, affordance
    while current in ruleset.affordances:
        current = ruleset.affordances[current]
        out.add(current)
    return out


def scenario_table(scenario: Scenario) -> dict:
    values = {k.removesuffix("_z"): v for k, v in scenario.values.items()}
    return primitive_table(scenario.shape, values)


def run_scenarios(ruleset: Ruleset, scenarios: list[Scenario]) -> list[ScenarioResult]:
    """Each scenario's primitive derived with ``ruleset``, against what it expects and forbids."""
    out = []
    for scenario in scenarios:
        records = derive(ruleset, scenario_table(scenario)).records()
        seen: set[str] = set()
        for r in records:
            seen |= _with_parents(r["affordance"], ruleset)
        found = tuple(f"{r['affordance']} ({r['rule']}, {r['confidence']:.2f})" for r in records)
        out.append(ScenarioResult(scenario, found, tuple(a for a in scenario.expect if a not in seen),
                                  tuple(a for a in scenario.forbid if a in seen)))
    return out


def scenario_values(scenario: Scenario) -> dict[str, Any]:
    return {"shape": scenario.shape, **scenario.values}
