"""Testing a new robot's ruleset in a few lines: the plugin's marker adds wba rules check's properties and the
scenarios as test items, and the ``ruleset`` fixture gives the ruleset to the author's own properties.

    .venv/bin/python -m pytest examples/quadruped -v

(``make test`` runs it.) Each of the author's tests states a physical expectation about the quadruped and lets
Hypothesis look for a primitive that breaks it.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings

from wba_rules.rules.testing import affordances_of, cylinders, planes

pytestmark = pytest.mark.wba_ruleset("quadruped-arm.yaml", scenarios="scenarios.yaml")

STANCE = 0.90 * 0.45  # m^2: front to hind feet by left to right
examples = settings(max_examples=100, deadline=None)


@examples
@given(planes(normal_z=(0.99, 1.0), area=(STANCE * 1.2, 20.0), height=(-0.02, 0.02), rms=(0.0, 0.005)))
def test_a_level_floor_larger_than_the_stance_supports_it(ruleset, table):
    assert "Support" in affordances_of(ruleset, table)


@examples
@given(planes(normal_z=(0.99, 1.0), area=(0.02, 0.3), height=(0.05, 0.25), rms=(0.0, 0.005)))
def test_a_stair_tread_within_a_step_is_a_step_but_no_support_for_the_whole_robot(ruleset, table):
    found = affordances_of(ruleset, table)
    assert "Step" in found and "Support" not in found


@examples
@given(cylinders(radius=(0.03, 1.0)))
def test_nothing_wider_than_the_gripper_is_grasped_or_held(ruleset, table):
    assert not {"Grasp", "Hold"} & affordances_of(ruleset, table)


@examples
@given(planes(normal_z=(-1.0, math.cos(math.radians(30)))))
def test_a_plane_tilted_more_than_30_degrees_is_no_step(ruleset, table):
    assert "Step" not in affordances_of(ruleset, table)
