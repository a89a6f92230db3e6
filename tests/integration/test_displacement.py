"""Strategy 3's displacement, perceived from clouds before and after a push (issue 11, point 2)."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.errors import ObservationError
from wba_rules.validation.displacement import perceived_displacement


def _box(rng, x, y, n=3000):
    """A 40 cm box on the floor, its three faces seen: front (facing -y), side and top."""
    u = rng.uniform(-0.2, 0.2, (n, 2))
    front = np.column_stack([x + u[:, 0], np.full(n, y - 0.2), 0.2 + u[:, 1]])
    side = np.column_stack([np.full(n, x + 0.2), y + u[:, 0], 0.2 + u[:, 1]])
    top = np.column_stack([x + u[:, 0], y + u[:, 1], np.full(n, 0.4)])
    return front, np.vstack([front, side, top])


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _floor(rng, n=20000):
    return np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 2, n), np.zeros(n)])


@pytest.mark.parametrize("push_m", [0.0, 0.02, 0.05])
def test_a_push_along_the_faces_normal_is_measured_in_noise(rng, push_m):
    front, _ = _box(rng, 0.0, 1.0)
    _, moved = _box(rng, 0.0, 1.0 + push_m)
    after = np.vstack([_floor(rng), moved])
    after += rng.normal(0, 0.002, after.shape)  # 2 mm sensor noise
    d = perceived_displacement(front, after)
    assert d.distance_m == pytest.approx(push_m, abs=0.005) and not d.moved_beyond
    if push_m:
        assert d.translation[1] == pytest.approx(push_m, abs=0.005)


def test_an_object_pushed_out_of_reach_is_reported_as_moved_at_least_the_search_distance(rng):
    front, _ = _box(rng, 0.0, 1.0)
    _, far = _box(rng, 0.0, 1.6)
    d = perceived_displacement(front, np.vstack([_floor(rng), far]), max_distance_m=0.1)
    assert d.moved_beyond and d.distance_m == 0.1


def test_bad_clouds_are_refused(rng):
    with pytest.raises(ObservationError, match="before: expected at least 3 finite points"):
        perceived_displacement(np.full((5, 3), np.nan), _floor(rng))
    with pytest.raises(ObservationError, match="after: expected at least 3 finite points"):
        perceived_displacement(_floor(rng), np.zeros((2, 3)))
    with pytest.raises(ObservationError, match="max_distance_m"):
        perceived_displacement(_floor(rng), _floor(rng), max_distance_m=0.0)
