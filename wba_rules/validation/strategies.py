"""The seed paper's validation strategies (Sec. III) and which affordances each one tests.

1. Touch the primitive and push along its normal: **1a** it must resist at least the
   threshold (support, lean); **1b** it must give way below it (push).
2. Grasp the primitive and pull or lift along the direction of use: **2a** it must resist at
   least the threshold (hold); **2b** it must give way below it (lift).
3. Push the primitive and perceive the effect: it must move by at least a displacement. The
   paper's fallback for objects too light for their resistance to be read.

Table I's validation column gives Support and Lean 1a, Hold 2a, Push 1b and Lift 2b. The
Grasp row's entry is lost from the extracted text; ours is 3, because the primitives Table I
calls graspable are small enough (a hand span, a fist) to be light, which is when the paper
turns to strategy 3, and because a stray "(3)" stands near that row in the extraction.
Strategy 3 also applies to Push and Lift: both move the object.
"""

from __future__ import annotations

from dataclasses import dataclass

from wba_rules.errors import ObservationError

__all__ = ["Strategy", "STRATEGIES", "PAPER_STRATEGY", "applicable_strategies", "check_applicable",
           "base_affordance"]

_ONTOLOGY = "https://w3id.org/wba-rules/ontology#"


@dataclass(frozen=True)
class Strategy:
    """One validation strategy: what the robot does, and which reading confirms the affordance."""

    name: str
    action: str  # touch, grasp or push-and-watch
    expects: str  # resist (at least the threshold), yield (below it) or move (at least a displacement)
    description: str


STRATEGIES: dict[str, Strategy] = {s.name: s for s in (
    Strategy("1a", "touch", "resist", "touch and push along the normal; it must resist at least the threshold"),
    Strategy("1b", "touch", "yield", "touch and push along the normal; it must give way below the threshold"),
    Strategy("2a", "grasp", "resist", "grasp and pull along the direction of use; it must resist at least the "
             "threshold"),
    Strategy("2b", "grasp", "yield", "grasp and lift along the direction of use; it must give way below the "
             "threshold"),
    Strategy("3", "push-and-watch", "move", "push and perceive the effect; it must move at least the threshold "
             "displacement"),
)}

# Table I's validation column (the Grasp row's is ours: see the module doc).
PAPER_STRATEGY = {"Support": "1a", "Lean": "1a", "Grasp": "3", "Hold": "2a", "Push": "1b", "Lift": "2b"}
# Strategy 3 moves the object: it tests the affordances whose use moves it.
_MOVES = ("Push", "Lift")


def applicable_strategies(affordance: str | None, declared: str) -> tuple[str, ...]:
    """The strategies that may validate a hypothesis: the one its rule declares, and 3 where the
    affordance (its built-in ancestor, or None for an unknown one) moves the object."""
    names = [declared]
    if affordance in _MOVES and "3" not in names:
        names.append("3")
    return tuple(names)


def check_applicable(strategy: str, affordance: str | None, declared: str, source: str) -> Strategy:
    """The strategy, or ObservationError when it is unknown or does not test this affordance."""
    if strategy not in STRATEGIES:
        raise ObservationError(f"unknown strategy {strategy!r}; expected one of {', '.join(STRATEGIES)}",
                               source=source)
    allowed = applicable_strategies(affordance, declared)
    if strategy not in allowed:
        raise ObservationError(f"strategy {strategy} does not test {affordance or 'this affordance'} (its rule "
                               f"validates by {declared}; applicable: {', '.join(allowed)})", source=source)
    return STRATEGIES[strategy]


def base_affordance(cls: str, parents: dict[str, str]) -> str | None:
    """The built-in affordance (Support ... Lift) the class IRI ``cls`` is or specialises, following
    ``parents`` (class -> its rdfs:subClassOf); None when it reaches none."""
    seen = set()
    while cls and cls not in seen:
        seen.add(cls)
        if cls.startswith(_ONTOLOGY) and cls[len(_ONTOLOGY):] in PAPER_STRATEGY:
            return cls[len(_ONTOLOGY):]
        cls = parents.get(cls)
    return None
