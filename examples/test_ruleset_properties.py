"""Property tests a ruleset author writes: what must hold for every primitive, not just a few.

Run them with ``.venv/bin/python -m pytest examples/`` (``make test`` runs them too). Each
test states a physical expectation about the ARMAR-III-sized ruleset and lets Hypothesis
search for a primitive that breaks it; copy the file and change the expectations for your
robot's ruleset.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wba_rules.rules import load_ruleset
from wba_rules.rules.testing import affordances_of, confidence_of, cylinders, planes, primitives

RULESETS = Path(__file__).resolve().parents[1] / "rulesets"
ARMAR3 = load_ruleset(RULESETS / "armar3.yaml")
SMALL = load_ruleset(RULESETS / "small-humanoid.yaml")
PLATFORM = ARMAR3.constants["lambda_1"].value  # the platform's footprint, m^2

examples = settings(max_examples=150, derandomize=True, deadline=None)


@examples
@given(planes(normal_z=(0.985, 1.0), area=(PLATFORM, 20.0), rms=(0.0, 0.01)))
def test_a_level_floor_larger_than_the_platform_supports_it(table):
    assert "Support" in affordances_of(ARMAR3, table)


@examples
@given(planes(normal_z=(-1.0, 0.5)))
def test_nothing_tilted_more_than_60_degrees_is_a_support(table):
    assert "Support" not in affordances_of(ARMAR3, table)


@examples
@given(cylinders(radius=(0.06, 1.0)))
def test_no_cylinder_thicker_than_the_hand_is_grasped_or_held(table):
    assert not {"Grasp", "Hold"} & affordances_of(ARMAR3, table)


@examples
@given(primitives())
def test_confidences_lie_in_zero_one(table):
    for ruleset in (ARMAR3, SMALL):
        for affordance in ("Support", "Lean", "Grasp", "Hold", "Push", "Lift"):
            assert 0.0 <= confidence_of(ruleset, table, affordance) <= 1.0


@examples
@given(planes(normal_z=(0.97, 1.0), rms=(0.0, 0.01)), st.floats(1.0, 10.0))
def test_a_larger_support_plane_is_never_less_confident(table, factor):
    larger = {**table, "area": table["area"] * factor}
    assert confidence_of(ARMAR3, larger, "Support") >= confidence_of(ARMAR3, table, "Support")


@examples
@given(planes(area=(0.0, 0.005), extent=(0.005, 0.04)))
def test_what_the_small_robot_grasps_the_big_one_can_lift(table):
    # Table I bounds a grasped plane's area from below too (lambda_3): a plane small enough for the
    # small hand can be too small for the big hand's fingers, but the big robot can always carry it
    if "Grasp" in affordances_of(SMALL, table):
        assert "Lift" in affordances_of(ARMAR3, table)


@examples
@given(planes(normal_z=(0.97, 1.0), area=(1.0, 5.0)), st.floats(0.0, 0.02))
def test_a_worse_fit_never_raises_confidence(table, extra_rms):
    worse = {**table, "rms": np.asarray(table["rms"]) + extra_rms}
    assert confidence_of(ARMAR3, worse, "Support") <= confidence_of(ARMAR3, table, "Support")


SUPPORT = next(r for r in ARMAR3.rules if r.name == "support_plane")
AREA_MARGIN = next(c.margin for c in SUPPORT.conditions if c.kind == "measure")


@examples
@given(planes(normal_z=(0.97, 1.0), area=(1.0, 5.0), rms=(0.0, 0.01)), st.floats(0.001, 0.005))
def test_a_worse_fit_lowers_confidence(table, extra_rms):
    # strictly: a ruleset whose confidence ignored the fit (or was constant) fails here
    worse = {**table, "rms": np.asarray(table["rms"]) + extra_rms}
    assert confidence_of(ARMAR3, worse, "Support") < confidence_of(ARMAR3, table, "Support")


@examples
@given(planes(normal_z=(1.0, 1.0), area=(PLATFORM, PLATFORM), rms=(0.0, 0.0)))
def test_a_floor_just_the_platforms_size_is_half_as_confident_as_a_large_one(table):
    # the ramp is centred on the threshold: 0.5 there, 1 from half a margin above it
    large = {**table, "area": np.asarray(table["area"]) + AREA_MARGIN / 2}
    assert confidence_of(ARMAR3, table, "Support") == pytest.approx(
        0.5 * confidence_of(ARMAR3, large, "Support"), rel=1e-9)
    assert confidence_of(ARMAR3, large, "Support") == pytest.approx(SUPPORT.prior, rel=1e-9)
