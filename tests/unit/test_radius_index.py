"""The points within each query's own radius (wba_rules._open3d.RadiusIndex), against a brute-force count."""

import numpy as np
import pytest

import wba_rules._open3d as open3d_module
from wba_rules._open3d import RadiusIndex


def _brute_force(points, queries, radius):
    """Each ball's indices in increasing order, from every point's distance to every query."""
    distance = np.linalg.norm(queries[:, None, :] - points[None, :, :], axis=2)
    return [np.flatnonzero(row < r) for row, r in zip(distance, radius)]


@pytest.mark.parametrize("int32_keys", [True, False])
def test_each_ball_holds_the_points_within_its_own_radius_in_index_order(int32_keys, monkeypatch):
    # the balls are put in index order by one sort of (ball, index) keys, in 32 bits when they fit, else in 64
    if not int32_keys:
        monkeypatch.setattr(open3d_module, "_INT32_KEYS", 0)
    rng = np.random.default_rng(0)
    points = rng.uniform(-1.0, 1.0, (3000, 3))
    queries = np.vstack([rng.uniform(-1.0, 1.0, (40, 3)), [[5.0, 5.0, 5.0]]])  # the last one far from all
    radius = np.append(rng.uniform(0.05, 0.6, 40), 0.3)
    found, lengths = RadiusIndex(points).balls(queries, radius)
    expected = _brute_force(points, queries, radius)
    assert lengths.tolist() == [len(ball) for ball in expected]
    assert lengths[-1] == 0 and lengths.min() == 0 and lengths.max() > 100
    assert found.tolist() == np.concatenate(expected).tolist()


def test_no_queries_give_no_balls():
    found, lengths = RadiusIndex(np.random.default_rng(1).random((10, 3))).balls(np.zeros((0, 3)), np.zeros(0))
    assert len(found) == 0 and len(lengths) == 0
