"""A primitive's footprint: the occupied cells of its unrolled surface."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.perception import measures
from wba_rules.perception.measures import occupied_area


def test_a_square_of_points_a_cell_apart_occupies_its_area():
    """Points at the centres of a 30 x 20 grid of 1 cm cells, shifted off the origin: 600 cells, 0.06 m^2."""
    u, v = np.meshgrid(np.arange(30) + 0.5, np.arange(20) + 0.5, indexing="ij")
    uv = np.column_stack([u.ravel(), v.ravel()]) * 0.01 + [3.217, -1.04]
    assert occupied_area(uv, 0.01) == pytest.approx(0.06)
    # two points in one cell count once
    assert occupied_area(np.vstack([uv, uv[:50] + 0.001]), 0.01) == pytest.approx(0.06)


@pytest.mark.parametrize("grid_cells", [measures._GRID_CELLS, 1])
def test_the_occupied_cells_are_the_distinct_cells_of_the_points(monkeypatch, grid_cells):
    """Random points over a span of 4 m x 9 cm, against the distinct (column, row) pairs counted as a set; with
    ``_GRID_CELLS`` at 1 the sorted path is taken (a span too large for the grid of flags)."""
    monkeypatch.setattr(measures, "_GRID_CELLS", grid_cells)
    rng = np.random.default_rng(3)
    uv = rng.random((5000, 2)) * [4.0, 0.09] - [2.0, 7.0]
    expected = len({(int(a), int(b)) for a, b in np.floor(uv / 0.02)})
    assert occupied_area(uv, 0.02) == pytest.approx(expected * 0.02**2)
