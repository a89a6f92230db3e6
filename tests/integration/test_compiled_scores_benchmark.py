"""benchmarks/compiled_scores.py: its counting loops (run as plain Python here) count what inlier_mask counts."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tests.helpers import load_benchmark
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import Model, inlier_mask
from wba_rules.perception.search import ShapeSearch


def _rows(rng: np.random.Generator, count: int = 300) -> np.ndarray:
    """Points about a unit sphere at the origin, with normals that point out, in, or nowhere (NaN), and an inlier
    distance each: the three shapes' models below cut through them."""
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    points = direction * (1.0 + rng.normal(0.0, 0.02, count))[:, None]
    normals = np.where(rng.random((count, 1)) < 0.8, direction, rng.normal(size=(count, 3)))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[rng.random(count) < 0.05] = np.nan
    tolerance = rng.uniform(0.01, 0.05, count)
    return np.column_stack([points, normals, tolerance])


def _models(rng: np.random.Generator) -> list[Model]:
    normal = rng.normal(size=(6, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    axis = rng.normal(size=(6, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    valid = np.ones(6, dtype=bool)
    return [Model("plane", {"normal": normal, "offset": rng.uniform(-1.0, 1.0, 6)}, valid),
            Model("sphere", {"center": rng.normal(0.0, 0.05, (6, 3)), "radius": rng.uniform(0.95, 1.05, 6)}, valid),
            Model("cylinder", {"point": rng.normal(0.0, 0.05, (6, 3)), "axis": axis,
                               "radius": rng.uniform(0.95, 1.05, 6)}, valid)]


@pytest.mark.parametrize("seed", [0, 1])
def test_the_counting_loops_count_the_inliers_inlier_mask_finds(seed):
    bench = load_benchmark("compiled_scores")
    rng = np.random.default_rng(seed)
    rows, params = _rows(rng), ExtractionParams()
    for model in _models(rng):
        expected = inlier_mask(model, rows[:, :3], rows[:, 3:6], params, rows[:, 6]).sum(axis=1)
        assert expected.min() < expected.max() and expected.max() > 0, model.shape  # the case is not trivial
        assert bench.counts_of(model, np.ascontiguousarray(rows), params.normal_threshold_deg).tolist() == \
            expected.tolist(), model.shape


def test_the_compiled_score_draws_the_same_sample_and_gives_the_same_scores():
    bench = load_benchmark("compiled_scores")
    rng = np.random.default_rng(2)
    rows = _rows(rng, 400)
    search = SimpleNamespace(_side_by_side=rows, tolerance=rows[:, 6], params=ExtractionParams())
    live = np.flatnonzero(rng.random(len(rows)) < 0.7)
    for model in _models(rng):
        numpy_scores = ShapeSearch._score(search, model, live, 100, np.random.default_rng(7))
        assert bench.compiled_score(search, model, live, 100, np.random.default_rng(7)).tolist() == \
            numpy_scores.tolist(), model.shape
