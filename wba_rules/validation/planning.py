"""Which hypothesis to validate next, and how: expected information gain per unit of cost.

This goes beyond the seed paper, whose future work names it ("automatic selection of
validation strategies based on a measure of reliability assigned to each affordance").

**Gain.** Before a test, the robot believes the affordance with probability b (the
hypothesis' belief; the middle of belief and plausibility for Dempster-Shafer). A test of
reliability r comes out *pass* with probability (1 + r) / 2 if the affordance holds and
(1 - r) / 2 if it does not (the sensor model of :mod:`~wba_rules.validation.beliefs` with a
clear reading either way). The expected gain is the mutual information between the
affordance and the outcome, in bits:

    gain = H(b) - P(pass) H(b | pass) - P(fail) H(b | fail),   H(p) = -p log2 p - (1-p) log2 (1-p)

largest for b = 1/2, zero for b in {0, 1}.

**Cost**, in units of one touch at arm's length (:class:`CostModel`): touching (1a, 1b) 1,
grasping (2a, 2b) 2, pushing and perceiving the effect (3) 3 (two perceptions besides the push),
plus 0.5 a metre of travel from the robot to the primitive's centroid, on the floor. The
robot is where the scene's sensor was, unless a position is given.

Validated and rejected hypotheses are not candidates; each remaining one is paired with every
strategy that may test it (:func:`~wba_rules.validation.strategies.applicable_strategies`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from wba_rules.errors import ParameterError
from wba_rules.validation.beliefs import SensorModel
from wba_rules.validation.ledger import belief_rows, class_parents
from wba_rules.validation.strategies import STRATEGIES, applicable_strategies, base_affordance

__all__ = ["CostModel", "Candidate", "expected_gain", "next_validations"]

@dataclass(frozen=True)
class CostModel:
    """The effort of a test: per action, plus travel per metre (units: one touch at arm's length)."""

    action: dict[str, float] = field(default_factory=lambda: {"touch": 1.0, "grasp": 2.0, "push-and-watch": 3.0})
    per_metre: float = 0.5

    def __post_init__(self) -> None:
        for name, value in [*self.action.items(), ("per_metre", self.per_metre)]:
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"a cost must be a finite number >= 0, got {value!r}", source=name)
        missing = {s.action for s in STRATEGIES.values()} - set(self.action)
        if missing:
            raise ParameterError(f"no cost for {', '.join(sorted(missing))}", source="action")

    def cost(self, strategy: str, distance_m: float) -> float:
        return self.action[STRATEGIES[strategy].action] + self.per_metre * distance_m


@dataclass(frozen=True)
class Candidate:
    """One (hypothesis, strategy) pair, ranked by ``gain_bits / cost``."""

    hypothesis: str
    primitive: str
    affordance: str
    ruleset: str
    strategy: str
    belief: float
    gain_bits: float
    cost: float
    distance_m: float

    @property
    def score(self) -> float:
        return self.gain_bits / self.cost if self.cost > 0 else math.inf

    def to_json(self) -> dict[str, Any]:
        return {"hypothesis": self.hypothesis, "primitive": self.primitive, "affordance": self.affordance,
                "ruleset": self.ruleset, "strategy": self.strategy, "belief": self.belief,
                "gain_bits": self.gain_bits, "cost": self.cost, "distance_m": self.distance_m,
                "gain_per_cost": self.score}


def _entropy(p: float) -> float:
    return -sum(x * math.log2(x) for x in (p, 1.0 - p) if x > 0)


def expected_gain(belief: float, reliability: float) -> float:
    """Mutual information in bits between the affordance and a test's pass/fail outcome (the module doc)."""
    if not (0 <= belief <= 1 and 0 <= reliability <= 1):
        raise ParameterError(f"belief and reliability must lie in [0, 1], got {belief!r}, {reliability!r}",
                             source="expected_gain")
    if_holds, if_not = (1 + reliability) / 2, (1 - reliability) / 2
    passes = belief * if_holds + (1 - belief) * if_not
    after = 0.0
    for p_outcome, likelihood in ((passes, if_holds), (1 - passes, 1 - if_holds)):
        if p_outcome > 0:
            after += p_outcome * _entropy(belief * likelihood / p_outcome)
    return max(_entropy(belief) - after, 0.0)


def next_validations(store, robot_xyz: tuple[float, float, float] | None = None, *,
                     costs: CostModel | None = None, sensor: SensorModel | None = None,
                     limit: int | None = None) -> list[Candidate]:
    """The (hypothesis, strategy) pairs still open, best expected gain per cost first."""
    costs, sensor = costs or CostModel(), sensor or SensorModel()
    if robot_xyz is not None and (len(robot_xyz) != 3 or not all(math.isfinite(v) for v in robot_xyz)):
        raise ParameterError(f"expected three finite numbers, got {robot_xyz!r}", source="robot")
    rows = [r for r in belief_rows(store) if r["status"] == "hypothesized"]
    if not rows:
        return []
    places = _places(store)
    out = []
    for row in rows:
        record = places.get(row["hypothesis"])
        if record is None:
            continue
        centroid, sensor_xyz, declared, plausibility, base, ruleset = record
        robot = robot_xyz if robot_xyz is not None else sensor_xyz
        distance = math.dist(centroid[:2], robot[:2]) if robot is not None else 0.0
        belief = row["belief"] if plausibility is None else 0.5 * (row["belief"] + plausibility)
        gain = expected_gain(min(max(belief, 0.0), 1.0), sensor.reliability)
        for strategy in applicable_strategies(base, declared):
            out.append(Candidate(row["hypothesis"], row["primitive"], row["affordance"], ruleset, strategy,
                                 row["belief"], gain, costs.cost(strategy, distance), distance))
    out.sort(key=lambda c: (-c.score, c.cost, c.hypothesis, c.strategy))
    return out[:limit] if limit is not None else out


def _places(store) -> dict[str, tuple]:
    """Per hypothesis: its primitive's centroid, its scene's sensor position, its rule's strategy, its
    plausibility (None without one), the built-in affordance it is or specialises, its ruleset's name."""
    result = store.query(
        "SELECT ?h ?x ?y ?z ?sx ?sy ?sz ?strategy ?pl ?type ?rs WHERE { "
        "?h a wba:AffordanceHypothesis ; a ?type ; "
        "wba:onPrimitive ?p ; wba:validatedBy ?strategy ; wba:derivedWithRuleset ?r . ?r rdfs:label ?rs . "
        "?p wba:centroidX ?x ; wba:centroidY ?y ; "
        "wba:centroidZ ?z . FILTER(?type != wba:AffordanceHypothesis) "
        "OPTIONAL { ?p wba:inScene ?s . ?s wba:sensorX ?sx ; wba:sensorY ?sy ; wba:sensorZ ?sz } "
        "OPTIONAL { ?h wba:plausibility ?pl } }", source="validate next")
    parents = class_parents(store)
    out = {}
    for h, x, y, z, sx, sy, sz, strategy, pl, typ, rs in zip(*(result.column(v) for v in result.variables)):
        sensor = (float(sx), float(sy), float(sz)) if sx is not None else None
        out[h] = ((float(x), float(y), float(z)), sensor, str(strategy).rsplit("strategy", 1)[-1],
                  None if pl is None else float(pl), base_affordance(str(typ), parents), str(rs))
    return out
