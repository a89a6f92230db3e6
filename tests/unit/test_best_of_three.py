"""Best of three: the most inliers wins (Algorithm 1); a tie, which Algorithm 1 leaves open, goes to the
simpler model, as `wba_rules/perception/extraction.py` documents."""

from __future__ import annotations

import itertools

import pytest

from wba_rules.perception.extraction import best_shape

# Free parameters of each model: a plane 3 (unit normal, offset), a sphere 4 (centre, radius),
# a cylinder 5 (axis direction 2, a point on it 2, radius).
PARAMETERS = {"plane": 3, "sphere": 4, "cylinder": 5}


@pytest.mark.parametrize("shapes", [s for k in (2, 3) for s in itertools.permutations(PARAMETERS, k)])
def test_a_tie_goes_to_the_model_with_fewer_parameters(shapes):
    assert best_shape({name: 500 for name in shapes}) == min(shapes, key=PARAMETERS.get)


def test_more_inliers_win_whatever_the_shape():
    assert best_shape({"plane": 499, "sphere": 500, "cylinder": 501}) == "cylinder"
    assert best_shape({"plane": 499, "cylinder": 500}) == "cylinder"
    assert best_shape({"plane": 900, "sphere": 10}) == "plane"
