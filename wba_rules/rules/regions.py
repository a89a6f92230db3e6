"""Where a rule fires, as intervals: the crisp region of each of its subjects, and a primitive inside it.

A rule's conditions each bound one subject: a measure (``area``, ``radius``, ``height``, ...) or
the z component of a direction (a plane's ``normal``, a cylinder's ``axis``: ``parallel_to up``
within ``tol`` is ``z >= cos(tol)``, ``perpendicular_to up`` is ``|z| <= sin(tol)``). Conditions on
the same subject intersect. The region is the product of these intervals, within each subject's
natural domain (lengths and areas are not negative, coverage lies in [0, 1], a unit vector's z in
[-1, 1], a canonical axis' z in [0, 1]): a rule whose region is empty can never fire.

:func:`witness` builds the one-primitive table of a primitive inside a region, each subject at
the value where the rule is surest (the middle of its interval, or a margin inside a one-sided
bound), the other quantities at ordinary values; :mod:`wba_rules.rules.checks` uses both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wba_rules.rules.engine import condition_terms
from wba_rules.rules.ruleset import Condition, Rule
from wba_rules.rules.testing import _table

__all__ = ["Interval", "region", "surest_values", "witness", "DOMAINS", "ORDINARY"]

# Subject -> its natural domain.
DOMAINS = {"area": (0.0, math.inf), "radius": (0.0, math.inf), "length": (0.0, math.inf),
           "height": (-math.inf, math.inf), "extent_major": (0.0, math.inf), "extent_middle": (0.0, math.inf),
           "extent_minor": (0.0, math.inf), "coverage": (0.0, 1.0), "normal": (-1.0, 1.0), "axis": (0.0, 1.0)}
# The values a witness takes for what its rule does not constrain: a palm-sized, well-fitted part.
ORDINARY = {"area": 0.05, "radius": 0.03, "length": 0.3, "height": 0.8, "extent_major": 0.4, "extent_middle": 0.2,
            "extent_minor": 0.02, "coverage": 0.8, "normal": 0.0, "axis": 0.0, "rms": 0.001}


@dataclass(frozen=True)
class Interval:
    """Closed bounds on one subject, with the widest margin of the conditions that set them."""

    low: float
    high: float
    margin: float = 0.0
    low_bound: bool = False  # set by a condition (else the domain's end)
    high_bound: bool = False

    @property
    def empty(self) -> bool:
        return self.low > self.high

    def contains(self, other: "Interval") -> bool:
        return other.empty or (self.low <= other.low and other.high <= self.high)

    def surest(self) -> float:
        """The value the rule is surest of: the middle between two conditions' bounds, or a margin inside a
        one-sided one (within the domain)."""
        step = self.margin if self.margin > 0 else 1.0
        if self.low_bound and self.high_bound:
            return (self.low + self.high) / 2
        if self.low_bound:
            return min(self.low + step, self.high) if math.isfinite(self.high) else self.low + step
        if self.high_bound:
            return max(self.high - step, self.low) if math.isfinite(self.low) else self.high - step
        return 0.0 if math.isinf(self.low) or math.isinf(self.high) else (self.low + self.high) / 2


def _bounds(c: Condition) -> tuple[float, float, float]:
    if c.kind == "measure":
        low = -math.inf if c.lower is None else c.lower
        high = math.inf if c.upper is None else c.upper
        return low, high, c.margin
    terms = condition_terms(c)
    if c.relation == "parallel_to":
        return terms["threshold"], 1.0, terms["width"]
    return -terms["threshold"], terms["threshold"], terms["width"]


def region(rule: Rule) -> dict[str, Interval]:
    """Each subject the rule constrains and its interval (the intersection of its conditions and domain)."""
    out: dict[str, Interval] = {}
    for c in rule.conditions:
        low, high, margin = _bounds(c)
        base = out.get(c.subject, Interval(*DOMAINS[c.subject]))
        domain = DOMAINS[c.subject]
        if c.kind == "direction" and c.relation == "parallel_to":
            high = domain[1]  # the domain's end, not a bound: z <= 1 always
        new_low, new_high = max(base.low, low), min(base.high, high)
        out[c.subject] = Interval(new_low, new_high, max(base.margin, margin),
                                  base.low_bound or (low > domain[0] and new_low == low),
                                  base.high_bound or (high < domain[1] and new_high == high))
    return out


def surest_values(rule: Rule) -> dict[str, float]:
    """Every quantity of a witness: the rule's subjects where it is surest, the rest ordinary."""
    return {**ORDINARY, **{subject: interval.surest() for subject, interval in region(rule).items()}}


def witness(rule: Rule, values: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """A one-primitive table of the rule's shape inside its region (see the module doc); ``values`` override."""
    return primitive_table(rule.shape, {**surest_values(rule), **(values or {})})


def primitive_table(shape: str, values: dict[str, float]) -> dict[str, np.ndarray]:
    """The one-row table of a ``shape`` with these quantities (missing ones ordinary; directions by their z)."""
    v = {**ORDINARY, **values}
    extents = (v["extent_major"], v["extent_middle"], v["extent_minor"])
    fields: dict[str, object] = {"area": v["area"], "rms": v["rms"], "coverage": v["coverage"],
                                 "centroid": (0.0, 0.0, v["height"]), "extent": extents,
                                 "expected_rms": v.get("expected_rms", 0.0)}
    if shape == "plane":
        fields.update(normal=_unit_with_z(v["normal"]), offset=0.0)
    elif shape == "cylinder":
        fields.update(axis=_unit_with_z(v["axis"]), radius=v["radius"], length=v["length"], point=(0.0, 0.0, 0.0))
    else:
        fields.update(radius=v["radius"], center=(0.0, 0.0, v["height"]))
    return _table(shape, fields)


def _unit_with_z(z: float) -> tuple[float, float, float]:
    z = max(-1.0, min(1.0, float(z)))
    return (math.sqrt(max(0.0, 1.0 - z * z)), 0.0, z)
