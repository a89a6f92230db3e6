"""The properties every ruleset must have, checked by ``wba rules check`` (and the pytest plugin).

Each property is run on the resolved ruleset (``extends`` applied) and gives a
:class:`PropertyResult`; a failure carries a :class:`Counterexample`, the smallest Hypothesis
found (it shrinks them), with the primitive's values, the rule, what was expected and what
happened.

Searched with Hypothesis, over primitives drawn near the ruleset's own thresholds (each
quantity at a threshold, within a margin of one, or anywhere in its domain):

* ``determinism``: the same table gives the same hypotheses, twice and from a copy;
* ``invariance``: turning the primitive about z_world and moving it in the floor plane
  changes nothing (its height is a measure, so it is not moved up or down);
* ``confidence-bounds``: every confidence lies in [0, prior];
* ``monotone``: moving one condition's measured value further inside its bounds never lowers
  the rule's confidence, nor stops it firing.

Decided from the rules' regions (:mod:`wba_rules.rules.regions`), each confirmed by the engine:

* ``no-dead-rule``: every rule fires on some primitive of its shape: its region is not empty,
  and a primitive in it (:func:`~wba_rules.rules.regions.witness`) gets the hypothesis;
* ``no-shadowed-rule``: no rule fires only where another of the same affordance and shape
  fires, with no higher prior (its hypotheses would add nothing);
* ``boundaries``: each bound sits where its constants put it: the engine switches the rule on
  exactly there, its degree is 0.5 there and 1 half a margin inside; the full degree is
  reachable (half a margin inside an upper bound is not below the measure's domain, a
  two-sided condition is at least a margin wide); and the bound is of the body's scale (a
  length between a hundredth of the smallest body length and ten times the largest, an area
  between their squares): outside it, a unit slip is the usual cause;
* ``extends``: each value a file sets over the file it extends (a body parameter, a constant, a
  rule's key) changes the resolved rules; one that changes nothing is misspelt or unused.

Against the other forms of the rules, on the sampled primitives:

* ``sparql``: the ruleset compiled to SPARQL Update, run in an embedded KB, stores the
  engine's hypotheses (confidences within 1e-9);
* ``swrl``: the crisp part exported as SWRL and run by Pellet finds the engine's (primitive,
  rule) pairs. It needs Java 25: without it the result says so and is not counted as holding.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from wba_rules.rules.engine import derive, measure_values
from wba_rules.rules.regions import DOMAINS, Interval, primitive_table, region, surest_values, witness
from wba_rules.rules.ruleset import BODY_PARAMETERS, MEASURES, METRE, Rule, Ruleset

__all__ = ["PROPERTIES", "Counterexample", "PropertyResult", "CheckReport", "check_ruleset", "primitive_values"]

PROPERTIES = ("determinism", "invariance", "confidence-bounds", "monotone", "no-dead-rule", "no-shadowed-rule",
              "boundaries", "extends", "sparql", "swrl")
_REL = 1e-9  # floating point: two numbers this close (relative) are equal


@dataclass(frozen=True)
class Counterexample:
    """A primitive that breaks a property: its values (what the rules read), the rule, expected and got."""

    primitive: dict[str, Any]
    rule: str | None
    expected: str
    got: str

    def to_json(self) -> dict[str, Any]:
        return {"primitive": self.primitive, "rule": self.rule, "expected": self.expected, "got": self.got}


@dataclass(frozen=True)
class PropertyResult:
    """One property's outcome. ``holds`` is None when it could not be checked (``detail`` says why)."""

    name: str
    holds: bool | None
    detail: str
    counterexample: Counterexample | None = None

    def to_json(self) -> dict[str, Any]:
        return {"property": self.name, "holds": self.holds, "detail": self.detail,
                "counterexample": None if self.counterexample is None else self.counterexample.to_json()}


@dataclass(frozen=True)
class CheckReport:
    ruleset: Ruleset
    path: str
    examples: int
    seed: int
    results: tuple[PropertyResult, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        """Every property that could be checked holds."""
        return all(r.holds is not False for r in self.results)

    def to_json(self) -> dict[str, Any]:
        return {"ruleset": self.path, "name": self.ruleset.name, "version": self.ruleset.version,
                "examples": self.examples, "seed": self.seed, "ok": self.ok,
                "results": [r.to_json() for r in self.results]}


class Violation(AssertionError):
    """Raised inside a property with its counterexample; Hypothesis shrinks the table that raised it."""

    def __init__(self, table: dict[str, np.ndarray] | None, rule: str | None, expected: str, got: str) -> None:
        super().__init__(f"{rule}: expected {expected}, got {got}")
        self.counterexample = Counterexample(primitive_values(table) if table is not None else {}, rule, expected,
                                             got)


def primitive_values(table: dict[str, np.ndarray], row: int = 0) -> dict[str, Any]:
    """What the rules read of one primitive, as plain numbers (directions by their z component)."""
    shape = str(table["type"][row])
    out: dict[str, Any] = {"shape": shape}
    for measure in MEASURES:
        value = float(measure_values(table, measure)[row])
        if math.isfinite(value):
            out[measure] = value
    for name in ("normal", "axis"):
        z = float(np.asarray(table[name], dtype=np.float64)[row, 2])
        if math.isfinite(z):
            out[f"{name}_z"] = z
    out["rms"] = float(table["rms"][row])
    out["expected_rms"] = float(table["expected_rms"][row]) if "expected_rms" in table else 0.0
    return out


def _hypotheses(ruleset: Ruleset, table) -> dict[tuple[str, str], float]:
    return {(r["primitive"], r["rule"]): r["confidence"] for r in derive(ruleset, table).records()}


def _fires(ruleset: Ruleset, rule: Rule, table) -> float | None:
    """The rule's confidence on the table's one primitive, or None when it does not fire."""
    return next((c for (_, name), c in _hypotheses(ruleset, table).items() if name == rule.name), None)


# ------------------------------------------------------------------------------ primitives near the thresholds
def _strategy(ruleset: Ruleset):
    """Primitives of the ruleset's shapes, each quantity at, near or away from the ruleset's thresholds."""
    from hypothesis import strategies as st

    near: dict[str, list[tuple[float, float]]] = {}
    for rule in ruleset.rules:
        for subject, interval in region(rule).items():
            for bound in (interval.low, interval.high):
                if math.isfinite(bound):
                    near.setdefault(subject, []).append((bound, max(interval.margin, 1e-6)))

    def quantity(subject: str):
        low, high = DOMAINS[subject]
        bounds = [b for b, _ in near.get(subject, [])]
        low = max(low, min([-3.0, *bounds]) - 1.0) if subject == "height" else low
        high = min(high, 1.0 if subject in ("normal", "axis", "coverage") else max([10.0, *bounds]) * 1.5)
        options = [st.floats(low, high)]
        for bound, margin in near.get(subject, []):
            options.append(st.just(min(max(bound, low), high)))
            window = max(low, bound - margin), min(high, bound + margin)
            if window[0] < window[1]:
                options.append(st.floats(*window))
        return st.one_of(options)

    @st.composite
    def primitives(draw):
        shape = draw(st.sampled_from(sorted({r.shape for r in ruleset.rules})))
        values = {s: draw(quantity(s)) for s in DOMAINS}
        values["rms"] = draw(st.one_of(st.floats(0.0, 2 * ruleset.rms_limit_m), st.just(0.0)))
        values["expected_rms"] = draw(st.one_of(st.just(0.0), st.floats(0.0, ruleset.rms_limit_m)))
        return primitive_table(shape, values)

    return primitives()


def _search(ruleset: Ruleset, name: str, body: Callable, examples: int, seed: int, detail: str) -> PropertyResult:
    """Run ``body(table)`` on ``examples`` primitives; a Violation it raises is shrunk into the counterexample."""
    from hypothesis import HealthCheck, Phase, Verbosity, given, settings
    from hypothesis import seed as with_seed

    @with_seed(seed)
    @settings(max_examples=examples, deadline=None, database=None, derandomize=False, verbosity=Verbosity.quiet,
              phases=(Phase.generate, Phase.shrink), report_multiple_bugs=False, print_blob=False,
              suppress_health_check=list(HealthCheck))
    @given(_strategy(ruleset))
    def run(table):
        body(table)

    try:
        run()
    except Violation as exc:
        return PropertyResult(name, False, str(exc), exc.counterexample)
    return PropertyResult(name, True, detail)


# ------------------------------------------------------------------------------ searched properties
def _determinism(ruleset: Ruleset):
    def body(table):
        first, again = _hypotheses(ruleset, table), _hypotheses(ruleset, copy.deepcopy(table))
        if first != again or first != _hypotheses(ruleset, table):
            raise Violation(table, None, f"the same hypotheses each time: {sorted(first)}", f"{sorted(again)}")
    return body


def _moved(table, angle: float, dx: float, dy: float) -> dict[str, np.ndarray]:
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out = {k: np.array(v, copy=True) for k, v in table.items()}
    for key in ("normal", "axis"):
        out[key] = out[key] @ turn.T
    for key in ("centroid", "point", "center"):
        out[key] = out[key] @ turn.T + [dx, dy, 0.0]
    return out


def _invariance(ruleset: Ruleset, seed: int):
    rng = np.random.default_rng(seed)

    def body(table):
        angle, dx, dy = rng.uniform(-math.pi, math.pi), *rng.uniform(-5.0, 5.0, 2)
        before, after = _hypotheses(ruleset, table), _hypotheses(ruleset, _moved(table, angle, dx, dy))
        if set(before) != set(after) or any(not math.isclose(before[k], after[k], rel_tol=_REL, abs_tol=1e-12)
                                            for k in before):
            raise Violation(table, None, f"the same hypotheses after turning by {math.degrees(angle):.1f} deg "
                            f"about z and moving by ({dx:.2f}, {dy:.2f}) m: {_shown(before)}", _shown(after))
    return body


def _bounds(ruleset: Ruleset):
    def body(table):
        for record in derive(ruleset, table).records():
            if not 0.0 <= record["confidence"] <= record["prior"] * (1 + _REL):
                raise Violation(table, record["rule"], f"a confidence in [0, {record['prior']:g}]",
                                f"{record['confidence']!r}")
    return body


def _inward(rule: Rule, table, subject: str, fraction: float) -> tuple[dict[str, np.ndarray], float, float] | None:
    """The table with ``subject`` moved ``fraction`` of the way to the middle of its interval; (table, from, to)."""
    interval = region(rule)[subject]
    values = primitive_values(table)
    key = f"{subject}_z" if subject in ("normal", "axis") else subject
    if key not in values:
        return None
    now, target = values[key], interval.surest()
    moved = now + fraction * (target - now)
    if not interval.low <= now <= interval.high:
        return None
    changed = dict(values)
    changed[key] = moved
    plain = {k.removesuffix("_z"): v for k, v in changed.items() if k != "shape"}
    return primitive_table(values["shape"], plain), now, moved


def _monotone(ruleset: Ruleset, seed: int):
    rng = np.random.default_rng(seed)

    def body(table):
        for rule in ruleset.rules:
            before = _fires(ruleset, rule, table)
            if before is None:
                continue
            for subject in region(rule):
                moved = _inward(rule, table, subject, float(rng.uniform(0.05, 1.0)))
                if moved is None:
                    continue
                after = _fires(ruleset, rule, moved[0])
                if after is None or after < before * (1 - _REL) - 1e-12:
                    raise Violation(table, rule.name, f"a confidence of at least {before:.6g} with {subject} moved "
                                    f"inside its bounds from {moved[1]:.6g} to {moved[2]:.6g}",
                                    "no hypothesis" if after is None else f"{after:.6g}")
    return body


def _shown(hypotheses: dict) -> str:
    return "{" + ", ".join(f"{rule}: {c:.6g}" for (_, rule), c in sorted(hypotheses.items())) + "}"


# ------------------------------------------------------------------------------ decided from the regions
def _dead(ruleset: Ruleset) -> PropertyResult:
    for rule in ruleset.rules:
        for subject, interval in region(rule).items():
            if interval.empty:
                bounds = [c.label for c in rule.conditions if c.subject == subject]
                return PropertyResult("no-dead-rule", False, f"{rule.name} can never fire", Counterexample(
                    {"shape": rule.shape}, rule.name, f"some {rule.shape} it fires on",
                    f"no {subject} satisfies {' and '.join(bounds)} within its domain "
                    f"[{DOMAINS[subject][0]:g}, {DOMAINS[subject][1]:g}]"))
        table = witness(rule)
        if _fires(ruleset, rule, table) is None:
            return PropertyResult("no-dead-rule", False, f"{rule.name} does not fire inside its own region",
                                  Counterexample(primitive_values(table), rule.name, "the rule fires",
                                                 "no hypothesis"))
    return PropertyResult("no-dead-rule", True, f"each of the {len(ruleset.rules)} rules fires on a primitive "
                          "inside its region")


def _shadowed(ruleset: Ruleset) -> PropertyResult:
    regions = {rule.name: region(rule) for rule in ruleset.rules}
    for a in ruleset.rules:
        for b in ruleset.rules:
            if a is b or (a.affordance, a.shape) != (b.affordance, b.shape) or a.prior > b.prior:
                continue
            inside = all(regions[a.name].get(s, Interval(*DOMAINS[s])).empty is False and
                         interval.contains(regions[a.name].get(s, Interval(*DOMAINS[s])))
                         for s, interval in regions[b.name].items())
            if inside and (a.prior < b.prior or a.name > b.name or regions[a.name] != regions[b.name]):
                table = witness(a)
                return PropertyResult("no-shadowed-rule", False, f"{a.name} is shadowed by {b.name}", Counterexample(
                    primitive_values(table), a.name, f"a primitive where {a.name} fires and {b.name} does not "
                    f"(or with a higher prior than {b.name}'s {b.prior:g})",
                    f"{b.name} ({b.affordance} on {b.shape}s, prior {b.prior:g}) fires wherever {a.name} "
                    f"(prior {a.prior:g}) does: {a.name}'s region lies inside {b.name}'s"))
    return PropertyResult("no-shadowed-rule", True, "no rule fires only where another of its affordance and shape "
                          "does with at least its prior")


def _scale(ruleset: Ruleset) -> tuple[float, float]:
    lengths = [v for k, v in ruleset.body.items() if k in BODY_PARAMETERS and BODY_PARAMETERS[k][0] == METRE]
    return (min(lengths) / 100, max(lengths) * 10) if lengths else (1e-3, 20.0)


def _boundaries(ruleset: Ruleset) -> PropertyResult:
    low_scale, high_scale = _scale(ruleset)
    checked = 0
    for rule in ruleset.rules:
        intervals = region(rule)
        if any(i.empty for i in intervals.values()):
            continue  # a dead rule has no boundary to probe (no-dead-rule reports it)
        for c in rule.conditions:
            if c.kind != "measure":
                continue
            unit = MEASURES[c.subject][0]
            power = 1 if unit == METRE else 2 if str(unit) == "m^2" else 0
            interval = intervals[c.subject]
            for side, bound in (("min", c.lower), ("max", c.upper)):
                if bound is None:
                    continue
                checked += 1
                where = f"{rule.name}: {c.subject} {side} {bound:g}"
                if power and bound != 0 and not low_scale ** power <= abs(bound) <= high_scale ** power:  # 0: the floor
                    return _boundary_failure(rule, c.subject, bound, where, f"a bound of the body's scale "
                                             f"({low_scale ** power:g} to {high_scale ** power:g} {unit})",
                                             "a unit slip? (millimetres or centimetres given as metres)")
                inward = 1.0 if side == "min" else -1.0
                full = bound + inward * c.margin / 2
                if not DOMAINS[c.subject][0] <= full <= DOMAINS[c.subject][1]:
                    return _boundary_failure(rule, c.subject, bound, where, f"the full degree half a margin "
                                             f"inside it, at {full:g}, within the domain of {c.subject}",
                                             f"margin {c.margin:g} puts it outside: no primitive gets degree 1 "
                                             "(a unit slip in the bound or the margin?)")
                if math.isfinite(interval.low) and math.isfinite(interval.high) \
                        and interval.high - interval.low < c.margin * (1 - _REL):
                    return _boundary_failure(rule, c.subject, bound, where, f"a margin no wider than the interval "
                                             f"[{interval.low:g}, {interval.high:g}]", f"margin {c.margin:g}")
                failure = _switch(ruleset, rule, c.subject, bound, inward, c.margin, where)
                if failure is not None:
                    return failure
    return PropertyResult("boundaries", True, f"{checked} bounds sit where their constants put them, each with "
                          "its full degree reachable half a margin inside")


def _boundary_failure(rule: Rule, subject: str, bound: float, where: str, expected: str, got: str) -> PropertyResult:
    table = witness(rule, {subject: bound})
    return PropertyResult("boundaries", False, where, Counterexample(primitive_values(table), rule.name, expected,
                                                                      got))


def _switch(ruleset: Ruleset, rule: Rule, subject: str, bound: float, inward: float, margin: float,
            where: str) -> PropertyResult | None:
    """The engine fires at the bound and not just outside it, with degree 0.5 there and 1 half a margin inside."""
    step = max(abs(bound) * 1e-6, 1e-9)
    at, outside = witness(rule, {subject: bound}), witness(rule, {subject: bound - inward * step})
    inside = witness(rule, {subject: bound + inward * margin / 2})
    if _fires(ruleset, rule, outside) is not None:
        return _boundary_failure(rule, subject, bound - inward * step, where, "no hypothesis just outside the bound",
                                 "the rule fires")
    degrees = []
    for table in (at, inside):
        records = [r for r in derive(ruleset, table).records() if r["rule"] == rule.name]
        if not records:
            return _boundary_failure(rule, subject, bound, where, "the rule fires at and inside its bound",
                                     "no hypothesis")
        label = next(c.label for c in rule.conditions if c.subject == subject)
        degrees.append(next(e["degree"] for e in records[0]["explanation"]["conditions"] if e["condition"] == label))
    if not math.isclose(degrees[0], 0.5, abs_tol=1e-9) or degrees[1] < 1 - 1e-9:
        return _boundary_failure(rule, subject, bound, where, "degree 0.5 at the bound, 1 half a margin inside",
                                 f"{degrees[0]:.6g} and {degrees[1]:.6g}")
    return None


def _extends(path: Path, ruleset: Ruleset) -> PropertyResult:
    from wba_rules.rules.ruleset import override_effects

    overrides = override_effects(path)
    idle = [o for o in overrides if not o.changes and not o.restates]
    if idle:
        o = idle[0]
        return PropertyResult("extends", False, f"{o.where}: {o.key} changes nothing", Counterexample(
            {}, None, f"{o.key}, set in {Path(o.file).name}, changes the resolved rules",
            "the rules are the same without it: nothing that decides a hypothesis uses it (a misspelt name, or "
            "a rule that refers to another constant?)"))
    restated = sum(o.restates for o in overrides)
    return PropertyResult("extends", True, f"{len(overrides) - restated} values set over an extended file each "
                          f"change the resolved rules" + (f" ({restated} restate the extended file's value)"
                                                          if restated else ""))


# ------------------------------------------------------------------------------ the other forms
def _sample(ruleset: Ruleset, examples: int, seed: int) -> dict[str, np.ndarray]:
    """``examples`` primitives, half near the thresholds (each rule's witness, moved about), as one table."""
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(examples):
        rule = ruleset.rules[k % len(ruleset.rules)]
        values = surest_values(rule)
        for subject, interval in region(rule).items():
            spread = max(interval.margin, 0.05 * max(abs(values[subject]), 1e-3))
            values[subject] = values[subject] + rng.normal(0.0, 2 * spread) if rng.random() < 0.7 else \
                (interval.low if math.isfinite(interval.low) else interval.high)
            low, high = DOMAINS[subject]
            values[subject] = min(max(values[subject], low), high)
        values["rms"] = float(rng.uniform(0, 1.5 * ruleset.rms_limit_m))
        values["expected_rms"] = float(rng.uniform(0, ruleset.rms_limit_m)) if rng.random() < 0.5 else 0.0
        rows.append(primitive_table(rule.shape, values))
    table = {key: np.concatenate([r[key] for r in rows]) for key in rows[0]}
    ids = [f"P{k:04d}" for k in range(len(rows))]
    table["id"] = np.array(ids, dtype=object)
    table["iri"] = np.array([f"https://w3id.org/wba-rules/data/scene/rules-check/{i}" for i in ids], dtype=object)
    table["scene"] = np.array(["https://w3id.org/wba-rules/data/scene/rules-check"] * len(ids), dtype=object)
    return table


def _document(table: dict[str, np.ndarray]):
    """The table as a primitives document (the KB's input), in a scene keyed ``rules-check``."""
    from wba_rules.perception.primitive import Primitive
    from wba_rules.perception.records import PrimitivesDocument

    def vector(key: str, k: int):
        v = np.asarray(table[key], dtype=np.float64)[k]
        return tuple(float(x) for x in v) if np.isfinite(v).all() else None

    prims = []
    for k in range(len(table["id"])):
        shape = str(table["type"][k])
        model: dict[str, Any] = {}
        if shape == "plane":
            model = {"normal": vector("normal", k), "offset": float(table["offset"][k])}
        elif shape == "cylinder":
            model = {"point": vector("point", k), "axis": vector("axis", k), "radius": float(table["radius"][k]),
                     "length": float(table["length"][k])}
        else:
            model = {"center": vector("center", k), "radius": float(table["radius"][k])}
        prims.append(Primitive(id=str(table["id"][k]), type=shape, area=float(table["area"][k]),
                               centroid=vector("centroid", k), extent=vector("extent", k),
                               extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=3,
                               inlier_indices=np.arange(3, dtype=np.int64), rms=float(table["rms"][k]),
                               expected_rms=float(table["expected_rms"][k]), coverage=float(table["coverage"][k]),
                               segment=0, **model))
    return PrimitivesDocument(primitives=tuple(prims), source={"path": "wba-rules-check"},
                              world_from_input=np.eye(4), frame={"method": "given", "up_in_input": [0.0, 0.0, 1.0],
                                                                 "detail": "primitives drawn by wba rules check"},
                              sensor_position=(0.0, 0.0, 0.0), parameters={}, seed=None, voxels=len(prims))


def _sparql(ruleset: Ruleset, table) -> PropertyResult:
    from wba_rules.kb import KnowledgeBase
    from wba_rules.rules.sparql import derive_in_store

    with KnowledgeBase.open() as kb:
        kb.assert_primitives(_document(table))
        expected = derive(ruleset, kb.primitives()).records()
        stored = derive_in_store(kb, ruleset)
    return _compare("sparql", table, {_key(r): r["confidence"] for r in expected},
                    {_key(r): r["confidence"] for r in stored}, "compiled SPARQL Update")


def _key(record: dict[str, Any]) -> tuple[str, str]:
    """(primitive id, rule): the KB names the primitives after its own scene key."""
    return str(record["primitive"]).rsplit("/", 1)[-1], str(record["rule"])


def _swrl(ruleset: Ruleset, table) -> PropertyResult:
    from wba_rules.errors import KnowledgeBaseError
    from wba_rules.kb import KnowledgeBase
    from wba_rules.kb.reasoning import REASONERS, find_java
    from wba_rules.rules.swrl import pellet_matches

    try:
        find_java(REASONERS["pellet"])
    except KnowledgeBaseError as exc:
        return PropertyResult("swrl", None, f"not checked: Pellet {exc.message}")
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(_document(table))
        expected = {_key(r) for r in derive(ruleset, kb.primitives()).records()}
        matches = {_key({"primitive": p, "rule": rule}) for p, rule in pellet_matches(kb._world, ruleset)}
    return _compare("swrl", table, {k: 1.0 for k in expected}, {k: 1.0 for k in matches}, "SWRL through Pellet")


def _compare(name: str, table, expected: dict, got: dict, what: str) -> PropertyResult:
    missing, extra = sorted(set(expected) - set(got)), sorted(set(got) - set(expected))
    differ = sorted(k for k in set(expected) & set(got)
                    if not math.isclose(expected[k], got[k], rel_tol=1e-9, abs_tol=1e-9))
    for keys, expect, found in ((missing, "the hypothesis", "none"), (extra, "no hypothesis", "one"),
                                (differ, "the engine's confidence", "another")):
        if keys:
            primitive, rule = keys[0]
            row = [str(i) for i in table["id"]].index(primitive)
            detail = f"{what} and the engine differ on {len(missing) + len(extra) + len(differ)} hypotheses"
            got_text = found if keys is not differ else f"{got[keys[0]]!r} against {expected[keys[0]]!r}"
            return PropertyResult(name, False, detail, Counterexample(primitive_values(table, row), rule,
                                                                      f"{what}: {expect}", got_text))
    return PropertyResult(name, True, f"{what} gives the engine's {len(expected)} hypotheses on "
                          f"{len(table['id'])} primitives")


# ------------------------------------------------------------------------------ all of them
# Searched property -> (its body, given the ruleset and the seed; what holding means, for N examples).
_SEARCHED = {
    "determinism": (lambda r, s: _determinism(r), "{n} primitives give the same hypotheses each time"),
    "invariance": (_invariance, "{n} primitives keep their hypotheses when turned about z and moved on the floor"),
    "confidence-bounds": (lambda r, s: _bounds(r), "every confidence on {n} primitives lies in [0, prior]"),
    "monotone": (_monotone, "on {n} primitives, moving a measure inside its bounds never lowers a confidence"),
}


def _scenarios(ruleset: Ruleset, scenarios) -> PropertyResult:
    from wba_rules.rules.scenarios import run_scenarios, scenario_values

    results = run_scenarios(ruleset, scenarios)
    failed = [r for r in results if not r.holds]
    if failed:
        r = failed[0]
        wanted = ", ".join(r.scenario.expect) or "nothing in particular"
        if r.scenario.forbid:
            wanted += f", not {', '.join(r.scenario.forbid)}"
        wrong = ([f"no {', '.join(r.missing)}"] if r.missing else []) + \
            ([f"{', '.join(r.forbidden)} hypothesised"] if r.forbidden else [])
        return PropertyResult("scenarios", False, f"{len(failed)} of {len(results)} scenarios fail; first: "
                              f"{r.scenario.name} ({r.scenario.where})", Counterexample(
                                  scenario_values(r.scenario), None, wanted,
                                  "; ".join(wrong) + f" (found: {', '.join(r.found) or 'nothing'})"))
    return PropertyResult("scenarios", True, f"all {len(results)} scenarios hold")


def check_ruleset(path: str | Path, *, examples: int = 200, seed: int = 0, properties=PROPERTIES,
                  scenarios: str | Path | None = None,
                  progress: Callable[[str], None] | None = None) -> CheckReport:
    """Check the ruleset at ``path`` (see the module doc), and the scenarios of a scenario file
    (:mod:`wba_rules.rules.scenarios`) when given. RulesetError when the ruleset or the scenario file
    does not load (before anything is run), ParameterError for an unknown property or a count out of range."""
    from wba_rules.errors import ParameterError
    from wba_rules.rules.ruleset import load_ruleset
    from wba_rules.rules.scenarios import load_scenarios

    path = Path(path)
    unknown = [p for p in properties if p not in PROPERTIES]
    if unknown:
        raise ParameterError(f"unknown propert{'y' if len(unknown) == 1 else 'ies'} {', '.join(unknown)}; expected "
                             f"some of {', '.join(PROPERTIES)}", source="rules check")
    if isinstance(examples, bool) or not isinstance(examples, int) or not 1 <= examples <= 100_000:
        raise ParameterError(f"examples must be a whole number from 1 to 100000, got {examples!r}",
                             source="rules check")
    ruleset = load_ruleset(path)
    loaded = load_scenarios(scenarios, ruleset) if scenarios is not None else None
    sample = None
    results = []
    for name in properties:
        if progress is not None:
            progress(name)
        if name in _SEARCHED:
            make, detail = _SEARCHED[name]
            result = _search(ruleset, name, make(ruleset, seed), examples, seed, detail.format(n=examples))
        elif name == "no-dead-rule":
            result = _dead(ruleset)
        elif name == "no-shadowed-rule":
            result = _shadowed(ruleset)
        elif name == "boundaries":
            result = _boundaries(ruleset)
        elif name == "extends":
            result = _extends(path, ruleset)
        else:
            sample = sample if sample is not None else _sample(ruleset, examples, seed)
            result = _sparql(ruleset, sample) if name == "sparql" else _swrl(ruleset, sample)
        results.append(result)
    if loaded is not None:
        if progress is not None:
            progress("scenarios")
        results.append(_scenarios(ruleset, loaded))
    return CheckReport(ruleset, str(path), examples, seed, tuple(results))
