"""Minimal-sample hypotheses: exact samples give the true model, degenerate ones are flagged."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.perception import ExtractionParams
from wba_rules.perception.ransac import SHAPE_REGISTRY, Model, inlier_mask, residuals_of

PARAMS = ExtractionParams()


def _batch(sample):
    return np.array(sample, dtype=float)


def test_plane_from_three_points():
    p = _batch([[0, 0, 1], [1, 0, 1], [0, 1, 1]])[None]
    model = SHAPE_REGISTRY["plane"].hypothesize(p, np.zeros_like(p), PARAMS)
    assert model.valid[0]
    assert abs(model.arrays["normal"][0] @ [0, 0, 1]) == pytest.approx(1.0)
    assert model.arrays["offset"][0] * model.arrays["normal"][0][2] == pytest.approx(-1.0)


def test_collinear_plane_sample_is_invalid():
    p = _batch([[0, 0, 0], [1, 1, 1], [2, 2, 2]])[None]
    assert not SHAPE_REGISTRY["plane"].hypothesize(p, np.zeros_like(p), PARAMS).valid[0]


def _cylinder_sample(radius=0.05, angles=(0.3, 1.4), heights=(0.1, 0.5)):
    p = np.array([[radius * np.cos(a), radius * np.sin(a), h] for a, h in zip(angles, heights)])
    n = np.array([[np.cos(a), np.sin(a), 0.0] for a in angles])
    return p[None] + [1.0, 2.0, 0.0], n[None]


def test_cylinder_from_two_points_and_normals():
    p, n = _cylinder_sample()
    model = SHAPE_REGISTRY["cylinder"].hypothesize(p, n, PARAMS)
    assert model.valid[0]
    assert model.arrays["radius"][0] == pytest.approx(0.05)
    assert abs(model.arrays["axis"][0][2]) == pytest.approx(1.0)
    point = model.arrays["point"][0]
    assert np.hypot(point[0] - 1.0, point[1] - 2.0) == pytest.approx(0.0, abs=1e-12)


def test_cylinder_sample_with_parallel_normals_is_invalid():
    p, n = _cylinder_sample(angles=(0.3, 0.3))
    assert not SHAPE_REGISTRY["cylinder"].hypothesize(p, n, PARAMS).valid[0]


def test_cylinder_radius_out_of_range_is_invalid():
    p, n = _cylinder_sample(radius=2.0)
    assert not SHAPE_REGISTRY["cylinder"].hypothesize(p, n, PARAMS).valid[0]


def _sphere_points(count, radius=0.1, center=(0.5, 1.0, 0.2), rng=None):
    rng = rng or np.random.default_rng(0)
    d = rng.normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.asarray(center) + radius * d, d


def test_sphere_from_two_points_and_normals():
    p, n = _sphere_points(2)
    model = SHAPE_REGISTRY["sphere"].hypothesize(p[None], n[None], PARAMS)
    assert model.valid[0]
    assert model.arrays["radius"][0] == pytest.approx(0.1)
    np.testing.assert_allclose(model.arrays["center"][0], [0.5, 1.0, 0.2], atol=1e-12)


def test_sphere_from_four_points():
    p, n = _sphere_points(4)
    model = SHAPE_REGISTRY["sphere/four_points"].hypothesize(p[None], n[None], PARAMS)
    assert model.valid[0]
    assert model.arrays["radius"][0] == pytest.approx(0.1)


def test_coplanar_four_point_sphere_sample_is_invalid():
    p = _batch([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])[None]
    assert not SHAPE_REGISTRY["sphere/four_points"].hypothesize(p, np.zeros_like(p), PARAMS).valid[0]


def test_inliers_need_both_distance_and_normal_agreement():
    p = _batch([[0, 0, 1], [1, 0, 1], [0, 1, 1]])[None]
    model = SHAPE_REGISTRY["plane"].hypothesize(p, np.zeros_like(p), PARAMS)
    points = np.array([[0.2, 0.2, 1.005], [0.2, 0.2, 1.005], [0.2, 0.2, 1.05]])
    normals = np.array([[0, 0, 1.0], [1.0, 0, 0], [0, 0, 1.0]])  # good, wrong normal, too far
    np.testing.assert_array_equal(inlier_mask(model, points, normals, PARAMS)[0], [True, False, False])


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _one_by_one(shape, arrays, point, normal):
    """Distance and |cos| of one point against one model, from the surface's foot point: an independent
    computation of what residuals_of gives for all at once."""
    if shape == "plane":
        return abs(arrays["normal"] @ point + arrays["offset"]), abs(arrays["normal"] @ normal)
    if shape == "sphere":
        radial = point - arrays["center"]
    else:
        offset = point - arrays["point"]
        radial = offset - (offset @ arrays["axis"]) * arrays["axis"]
    rho = np.linalg.norm(radial)
    return abs(rho - arrays["radius"]), abs(normal @ radial) / rho


@pytest.mark.parametrize("shape", ["plane", "sphere", "cylinder"])
def test_residuals_of_a_batch_are_each_point_s_against_each_model(shape):
    """Several models and points at once, as RANSAC scores them, against the distance and angle of each pair
    computed alone (catches one model's row or one point's column mixed with another's, or an intermediate
    reused after it was overwritten in place)."""
    rng = np.random.default_rng(7)
    points, normals = rng.normal(size=(40, 3)), _unit(rng.normal(size=(40, 3)))
    k = 5
    arrays = {"plane": {"normal": _unit(rng.normal(size=(k, 3))), "offset": rng.normal(size=k)},
              "sphere": {"center": rng.normal(size=(k, 3)), "radius": rng.uniform(0.1, 1.0, k)},
              "cylinder": {"point": rng.normal(size=(k, 3)), "axis": _unit(rng.normal(size=(k, 3))),
                           "radius": rng.uniform(0.1, 1.0, k)}}[shape]
    distance, cosine = residuals_of(Model(shape, arrays, np.ones(k, dtype=bool)), points, normals)
    assert distance.shape == cosine.shape == (k, len(points))
    for i in range(k):
        one = {name: values[i] for name, values in arrays.items()}
        for j in range(len(points)):
            expected = _one_by_one(shape, one, points[j], normals[j])
            np.testing.assert_allclose([distance[i, j], cosine[i, j]], expected, rtol=1e-9, atol=1e-12)
