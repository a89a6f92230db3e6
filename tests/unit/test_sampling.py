"""Local samples from a cell index, and the stopping rule of the RANSAC search (issue 10, point 1)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from wba_rules import ExtractionParams, SearchCapWarning, extract_primitives
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.ransac import SHAPE_REGISTRY
from wba_rules.perception.sampling import CellIndex, Draws, detection_probability
from wba_rules.perception.search import ShapeSearch


def _floor(rng, size_m: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    points = np.column_stack([rng.uniform(0, size_m, (count, 2)), np.zeros(count)])
    return points, np.tile([0.0, 0.0, 1.0], (count, 1))


def test_companions_share_the_first_points_cell_at_some_level_are_distinct_and_live():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 0.5, (20_000, 3))  # 20 points in a 5 cm cell
    alive = rng.random(len(points)) < 0.7
    index = CellIndex.build(points, 0.2, 3)
    assert index.edges_m == (0.2, 0.1, 0.05)
    samples, complete = index.samples(alive, 2000, 2, rng)
    samples = samples[complete]
    assert len(samples) > 1000 and alive[samples].all()
    assert all(len(set(row)) == 3 for row in samples.tolist())
    # the cells of edge 0.2, 0.1 and 0.05 m, computed here from the points' own coordinates
    origin = points.min(axis=0)
    same_cell = np.zeros(len(samples), dtype=bool)
    for edge in (0.2, 0.1, 0.05):
        cells = np.floor((points[samples] - origin) / edge).astype(int)
        same_cell |= (cells == cells[:, :1]).all(axis=(1, 2))
    assert same_cell.all()


def test_in_a_segment_ten_metres_wide_nearly_every_sample_is_local_and_complete():
    """The cause issue 10 measured: companions drawn from the whole segment were almost never near the first point,
    so 2 of 200 plane samples formed. From the cell index, all are within a cell's diagonal."""
    rng = np.random.default_rng(1)
    points, _ = _floor(rng, 10.0, 200_000)
    index = CellIndex.build(points, 0.15, 4)
    samples, complete = index.samples(np.ones(len(points), dtype=bool), 2000, 2, rng)
    assert index.edges_m == (0.15, 0.075)  # 2000 points per m2: 11 in a 7.5 cm cell, 2.8 in a 3.75 cm one
    assert complete.mean() > 0.95
    spread = np.linalg.norm(points[samples[:, 1:]] - points[samples[:, :1]], axis=2)
    assert spread.max() <= 0.15 * math.sqrt(3)


def test_a_cell_without_enough_live_points_gives_no_complete_sample():
    points = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [2.01, 0, 0]])  # cells of 0.1 m: at most two points
    index = CellIndex.build(points, 0.1, 1)
    _, complete = index.samples(np.ones(4, dtype=bool), 500, 2, np.random.default_rng(0))
    assert not complete.any()


def test_the_miss_probability_is_the_product_over_batches_in_closed_form():
    draws = Draws(levels=4, sample_size=3)
    assert draws.miss_probability(50) == 1.0  # nothing drawn yet
    draws.add(200, 10_000)
    one = (1 - 50 / (10_000 * 4 * 4)) ** 200
    assert draws.miss_probability(50) == pytest.approx(one, rel=1e-12)
    draws.add(300, 2_000)
    assert draws.miss_probability(50) == pytest.approx(one * (1 - 50 / (2_000 * 16)) ** 300, rel=1e-12)
    assert draws.total == 500
    assert detection_probability(20_000, 1_000, 4, 3) == 1.0 and draws.miss_probability(200_000) == 0.0


def test_a_large_plane_is_found_in_the_first_batch():
    rng = np.random.default_rng(2)
    points, normals = _floor(rng, 3.0, 30_000)
    params = ExtractionParams()
    search = ShapeSearch(SHAPE_REGISTRY["plane"], points, normals, CellIndex.build(points, 0.15, 4), params)
    model, estimate = search.best(np.ones(len(points), dtype=bool), rng)
    assert abs(model.scalar("normal")[2]) == pytest.approx(1.0, abs=1e-6)
    assert estimate == pytest.approx(30_000, rel=0.05)
    assert search.draws.total == params.hypotheses and search.capped_rounds == 0


def test_a_round_on_points_without_a_shape_ends_empty_only_once_the_stated_confidence_is_reached():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 1, (3_000, 3))
    normals = rng.normal(size=(3_000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    params = ExtractionParams(max_hypotheses=100_000)
    search = ShapeSearch(SHAPE_REGISTRY["plane"], points, normals, CellIndex.build(points, 0.15, 4), params)
    assert search.best(np.ones(len(points), dtype=bool), rng) is None
    assert search.capped_rounds == 0
    assert search.draws.miss_probability(params.min_inliers) <= 1 - params.search_confidence
    # and not much later: the last batch was drawn while a shape of min_inliers could still have been missed
    assert search.draws.total - params.hypotheses < math.log(0.01) / math.log1p(-50 / (3_000 * 4 * 4))


def test_a_search_stopped_by_the_cap_says_so():
    rng = np.random.default_rng(4)
    points = rng.uniform(0, 0.2, (3_000, 3))  # about 1.4 cm apart: one segment, and no shape in it
    cloud = cloud_from_array(points)
    params = ExtractionParams(max_hypotheses=10, hypotheses=10, cells="voxels")  # no cells coarser than the noise
    with pytest.warns(SearchCapWarning, match=r"stopped at max_hypotheses = 10 before a shape of min_inliers = 50"):
        extraction = extract_primitives(cloud, params, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    assert extraction.capped_rounds >= 1
    assert set(extraction.hypotheses) == {"plane", "cylinder", "sphere"}


def test_an_extraction_records_the_hypotheses_it_drew_and_warns_of_nothing_when_not_capped():
    rng = np.random.default_rng(5)
    points, _ = _floor(rng, 2.0, 20_000)
    points[:, 2] += rng.normal(0, 0.001, len(points))
    cloud = cloud_from_array(points, sensor_origin=[1.0, 1.0, 1.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error", SearchCapWarning)
        extraction = extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    assert [p.type for p in extraction.primitives] == ["plane"]
    assert extraction.capped_rounds == 0 and all(n >= 200 for n in extraction.hypotheses.values())
