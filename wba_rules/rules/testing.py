"""Hypothesis strategies for testing rulesets: primitives as the engine sees them.

For ruleset authors' property tests (see ``examples/test_ruleset_properties.py``)::

    from hypothesis import given
    from wba_rules.rules import derive, load_ruleset
    from wba_rules.rules.testing import planes, affordances_of

    armar3 = load_ruleset("rulesets/armar3.yaml")

    @given(planes(normal_z=(0.99, 1.0), area=(0.3, 5.0)))
    def test_large_floors_support_the_robot(table):
        assert "Support" in affordances_of(armar3, table)

Every strategy draws a one-primitive table (the columns of :meth:`~wba_rules.kb.base.FactStore.primitives`);
each keyword narrows one quantity to a ``(low, high)`` range. Needs the ``test`` extra
(Hypothesis).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from hypothesis import strategies as st

from wba_rules.rules.engine import derive
from wba_rules.rules.ruleset import Ruleset

__all__ = ["planes", "cylinders", "spheres", "primitives", "affordances_of", "confidence_of"]

Range = tuple[float, float]
_IRI = "https://w3id.org/wba-rules/data/scene/test/P000"


def _in(bounds: Range) -> st.SearchStrategy[float]:
    low, high = bounds
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


@st.composite
def _unit_with_z(draw, z_range: Range) -> tuple[float, float, float]:
    z = draw(_in(z_range))
    phi = draw(st.floats(0.0, 2 * math.pi))
    r = math.sqrt(max(0.0, 1.0 - z * z))
    return (r * math.cos(phi), r * math.sin(phi), z)


def _table(kind: str, fields: Mapping[str, object]) -> dict[str, np.ndarray]:
    nan3 = (math.nan,) * 3
    table = {"iri": np.array([_IRI], dtype=object), "scene": np.array([_IRI.rsplit("/", 1)[0]], dtype=object),
             "id": np.array(["P000"], dtype=object), "type": np.array([kind], dtype=object)}
    for key in ("normal", "point", "axis", "center", "centroid", "extent"):
        table[key] = np.array([fields.get(key, nan3)], dtype=np.float64)
    for key in ("offset", "radius", "length", "area", "rms", "coverage"):
        table[key] = np.array([fields.get(key, math.nan)], dtype=np.float64)
    table["expected_rms"] = np.array([fields.get("expected_rms", 0.0)], dtype=np.float64)  # 0: no noise model
    return table


@st.composite
def _common(draw, area: Range, rms: Range, height: Range, extent: Range) -> dict[str, object]:
    sides = sorted((draw(_in(extent)) for _ in range(3)), reverse=True)
    return {"area": draw(_in(area)), "rms": draw(_in(rms)), "coverage": draw(_in((0.0, 1.0))),
            "centroid": (0.0, 0.0, draw(_in(height))), "extent": tuple(sides)}


@st.composite
def planes(draw, *, normal_z: Range = (-1.0, 1.0), area: Range = (1e-4, 10.0), rms: Range = (0.0, 0.03),
           height: Range = (-2.0, 2.0), extent: Range = (0.005, 3.0)) -> dict[str, np.ndarray]:
    """A plane; ``normal_z`` is the z component of its unit normal (1: facing up)."""
    fields = draw(_common(area, rms, height, extent))
    fields.update(normal=draw(_unit_with_z(normal_z)), offset=0.0)
    return _table("plane", fields)


@st.composite
def cylinders(draw, *, axis_z: Range = (0.0, 1.0), radius: Range = (0.002, 1.0), length: Range = (0.005, 3.0),
              area: Range = (1e-4, 10.0), rms: Range = (0.0, 0.03), height: Range = (-2.0, 2.0),
              extent: Range = (0.005, 3.0)) -> dict[str, np.ndarray]:
    """A cylinder; ``axis_z`` is the z component of its unit axis (1: upright)."""
    fields = draw(_common(area, rms, height, extent))
    fields.update(axis=draw(_unit_with_z(axis_z)), radius=draw(_in(radius)), length=draw(_in(length)),
                  point=(0.0, 0.0, 0.0))
    return _table("cylinder", fields)


@st.composite
def spheres(draw, *, radius: Range = (0.002, 1.0), area: Range = (1e-4, 10.0), rms: Range = (0.0, 0.03),
            height: Range = (-2.0, 2.0), extent: Range = (0.005, 3.0)) -> dict[str, np.ndarray]:
    """A sphere."""
    fields = draw(_common(area, rms, height, extent))
    fields.update(radius=draw(_in(radius)), center=(0.0, 0.0, 0.0))
    return _table("sphere", fields)


def primitives() -> st.SearchStrategy[dict[str, np.ndarray]]:
    """Any one primitive, of any shape."""
    return st.one_of(planes(), cylinders(), spheres())


def affordances_of(ruleset: Ruleset, table: Mapping[str, np.ndarray]) -> set[str]:
    """The affordance types ``ruleset`` hypothesises for the primitive(s) of ``table``."""
    return {r["affordance"] for r in derive(ruleset, table).records()}


def confidence_of(ruleset: Ruleset, table: Mapping[str, np.ndarray], affordance: str) -> float:
    """The highest confidence of an ``affordance`` hypothesis on ``table``'s primitive (0 if none)."""
    return max((r["confidence"] for r in derive(ruleset, table).records() if r["affordance"] == affordance),
               default=0.0)
