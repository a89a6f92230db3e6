"""The column-wise operations give the plain NumPy expressions' numbers to the bit."""

import numpy as np
import pytest

from wba_rules._columns import column_max, column_min, divided, minus, outer, row_norms, scaled, take_rows


@pytest.mark.parametrize("seed", range(4))
def test_each_operation_equals_the_expression_it_replaces(seed):
    rng = np.random.default_rng(seed)
    # magnitudes over many decades, so that the order of a sum shows in its last bit
    points = rng.standard_normal((5000, 3)) * 10.0 ** rng.uniform(-6, 6, (5000, 1))
    vector = rng.standard_normal(3) * 100.0
    assert np.array_equal(column_min(points), points.min(axis=0))
    assert np.array_equal(column_max(points), points.max(axis=0))
    assert np.array_equal(row_norms(points), np.linalg.norm(points, axis=1))
    assert np.array_equal(minus(points, vector), points - vector)
    assert minus(points, vector).flags.c_contiguous
    values = rng.standard_normal(5000) * 10.0 ** rng.uniform(-3, 3, 5000)
    assert np.array_equal(outer(values, vector), np.outer(values, vector))
    assert np.array_equal(scaled(points, values), points * values[:, None])
    assert np.array_equal(divided(points, values), points / values[:, None])


def test_integers_keep_their_type_and_nan_propagates():
    cells = np.array([[3, -2, 7], [1, 5, -9]], dtype=np.int64)
    assert column_min(cells).dtype == np.int64 and column_min(cells).tolist() == [1, -2, -9]
    assert column_max(cells).tolist() == [3, 5, 7]
    with_nan = np.array([[0.0, np.nan, 1.0], [2.0, 1.0, np.nan]])
    assert np.array_equal(column_min(with_nan), with_nan.min(axis=0), equal_nan=True)
    assert np.array_equal(row_norms(with_nan), np.linalg.norm(with_nan, axis=1), equal_nan=True)


def test_no_rows_raise_as_numpy_does():
    with pytest.raises(ValueError):
        column_min(np.zeros((0, 3)))
    with pytest.raises(ValueError):
        column_max(np.zeros((0, 3)))
    assert row_norms(np.zeros((0, 3))).shape == (0,)


@pytest.mark.parametrize("shape", [(5000, 3), (5000,), (5000, 3, 3), (0, 3)])
def test_rows_taken_are_those_indexing_gives(shape):
    rng = np.random.default_rng(len(shape))
    a = rng.standard_normal(shape)
    n = shape[0]
    mask = rng.random(n) < 0.3
    indices = rng.integers(-n, n, 2000) if n else np.zeros(0, dtype=np.int64)
    nested = rng.integers(0, n, (40, 16)) if n else np.zeros((0, 16), dtype=np.int64)
    for which in (mask, indices, indices.astype(np.int32), nested, np.zeros(0, dtype=np.int64)):
        taken = take_rows(a, which)
        assert taken.shape == a[which].shape and np.array_equal(taken, a[which])
        assert taken.flags.c_contiguous and not np.shares_memory(taken, a)


def test_rows_refuse_what_indexing_refuses():
    a = np.zeros((4, 3))
    with pytest.raises(IndexError):
        take_rows(a, np.array([4]))  # out of range
    with pytest.raises(IndexError):
        take_rows(a, np.array([True, False]))  # a mask of another length
    with pytest.raises(IndexError):
        take_rows(a, np.array([0.0, 1.0]))  # not indices
