"""Grasp points (the seed paper's Eq. 5): on each shape's boundary, in closed form, whatever the inliers' order."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wba_rules.errors import ParameterError
from wba_rules.perception.fitting import orthonormal_basis
from wba_rules.perception.floor import translated
from wba_rules.perception.grasp import GRASP_SPACING_M, MAX_GRASP_POINTS, grasp_points
from wba_rules.perception.primitive import GraspPoint, Primitive

EXACT = 1e-9  # the boundary is the model's: only rounding separates a grasp point from it


def _primitive(**model) -> Primitive:
    return Primitive(id="P000", area=1.0, centroid=(0.0, 0.0, 0.0), extent=(1.0, 1.0, 1.0),
                     extent_axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), inlier_count=1,
                     inlier_indices=np.arange(1), rms=0.0, coverage=1.0, segment=0, **model)


def _arrays(grasps) -> tuple[np.ndarray, np.ndarray]:
    return np.array([g.position for g in grasps]), np.array([g.approach for g in grasps])


# ----------------------------------------------------------------- a tilted rectangle
NORMAL = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
U, V = orthonormal_basis(NORMAL)
ORIGIN = np.array([0.4, 1.2, 0.7])  # the rectangle's middle
HALF = (0.3, 0.2)
PLANE = _primitive(type="plane", normal=tuple(NORMAL), offset=float(-NORMAL @ ORIGIN))


def _rectangle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Points at plane coordinates (a, b) about the rectangle's middle."""
    return ORIGIN + a[:, None] * U + b[:, None] * V


def _grid(n: int = 31, m: int = 21) -> np.ndarray:
    a, b = np.meshgrid(np.linspace(-HALF[0], HALF[0], n), np.linspace(-HALF[1], HALF[1], m))
    return _rectangle(a.ravel(), b.ravel())


def test_a_rectangles_grasp_points_are_its_four_corners_approached_along_the_inward_diagonals():
    grasps = grasp_points(PLANE, _grid(), viewer=ORIGIN + NORMAL)
    positions, approaches = _arrays(grasps)
    corners = _rectangle(np.array([-1, 1, 1, -1]) * HALF[0], np.array([-1, -1, 1, 1]) * HALF[1])
    assert len(grasps) == 4
    found = [int(np.argmin(np.linalg.norm(positions - c, axis=1))) for c in corners]
    assert sorted(found) == [0, 1, 2, 3] and np.allclose(positions[found], corners, atol=1e-12)
    for at, corner in zip(found, corners):
        # minus the mean outward normal of the two edges: the diagonal of a square corner, in the plane
        outward = np.sign((corner - ORIGIN) @ U) * U + np.sign((corner - ORIGIN) @ V) * V
        assert np.allclose(approaches[at], -outward / np.sqrt(2), atol=1e-12)
    # counter-clockwise about the normal: each step turns left
    steps = np.roll(positions, -1, axis=0) - positions
    assert (np.cross(steps, np.roll(steps, -1, axis=0)) @ NORMAL > 0).all()


def test_a_noisy_planes_grasp_points_lie_on_the_plane_inside_its_region_sparse_and_approach_inward(rng):
    n = 4000
    a, b = rng.uniform(-HALF[0], HALF[0], n), rng.uniform(-HALF[1], HALF[1], n)
    points = _rectangle(a, b) + rng.normal(0, 0.002, (n, 1)) * NORMAL  # off the plane by the sensor's noise
    grasps = grasp_points(PLANE, points, viewer=ORIGIN + NORMAL)
    positions, approaches = _arrays(grasps)
    assert 4 <= len(grasps) <= MAX_GRASP_POINTS
    assert np.abs(positions @ NORMAL + PLANE.offset).max() < EXACT  # projected onto the plane
    assert (np.abs((positions - ORIGIN) @ U) <= HALF[0] + EXACT).all()  # inside the rectangle
    assert (np.abs((positions - ORIGIN) @ V) <= HALF[1] + EXACT).all()
    assert np.allclose(np.linalg.norm(approaches, axis=1), 1.0) and np.abs(approaches @ NORMAL).max() < EXACT
    assert ((ORIGIN - positions) * approaches).sum(axis=1).min() > 0  # toward the inside
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=2) + np.eye(len(positions))
    assert gaps.min() >= GRASP_SPACING_M
    # the corners are the most salient: four points are a point near each
    four = _arrays(grasp_points(PLANE, points, ORIGIN + NORMAL, max_points=4))[0]
    corners = _rectangle(np.array([-1, 1, 1, -1]) * HALF[0], np.array([-1, -1, 1, 1]) * HALF[1])
    assert np.linalg.norm(four[:, None] - corners[None], axis=2).min(axis=0).max() < 0.02


# ----------------------------------------------------------------- an upright cylinder, seen from the side
AXIS = np.array([0.05, -0.03, 1.0]) / np.linalg.norm([0.05, -0.03, 1.0])
CENTRE, RADIUS, LENGTH = np.array([0.5, 0.2, 0.8]), 0.04, 0.1
CYLINDER = _primitive(type="cylinder", point=tuple(CENTRE), axis=tuple(AXIS), radius=RADIUS, length=LENGTH)
VIEWER = np.array([1.6, 0.4, 1.3])


def _cylinder_points(rng, n: int = 5000, noise: float = 0.0) -> np.ndarray:
    """The half of the cylinder's surface facing VIEWER, from end to end."""
    e1, e2 = orthonormal_basis(AXIS)
    w = VIEWER - CENTRE
    facing = np.arctan2(w @ e2, w @ e1)
    theta = facing + rng.uniform(-np.pi / 2, np.pi / 2, n)
    height = np.concatenate([[-LENGTH / 2, LENGTH / 2], rng.uniform(-LENGTH / 2, LENGTH / 2, n - 2)])
    radial = (RADIUS + rng.normal(0, noise, n))[:, None] * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)
    return CENTRE + height[:, None] * AXIS + radial


def _cylinder_parts(positions: np.ndarray):
    relative = positions - CENTRE
    height = relative @ AXIS
    radial = relative - np.outer(height, AXIS)
    return height, radial


@pytest.mark.parametrize("noise", [0.0, 0.002])
def test_a_cylinders_grasp_points_are_on_its_rims_and_silhouette_lines(rng, noise):
    grasps = grasp_points(CYLINDER, _cylinder_points(rng, noise=noise), VIEWER)
    positions, approaches = _arrays(grasps)
    height, radial = _cylinder_parts(positions)
    assert np.allclose(np.linalg.norm(radial, axis=1), RADIUS, atol=EXACT)  # on the surface's circle
    assert (np.abs(height) <= LENGTH / 2 + EXACT).all()
    top, bottom = np.abs(height - LENGTH / 2) < EXACT, np.abs(height + LENGTH / 2) < EXACT
    assert top.sum() >= 3 and bottom.sum() >= 3  # a rim is an arc of half a circle: several points each
    assert np.allclose(approaches[top], -AXIS) and np.allclose(approaches[bottom], AXIS)  # into the cylinder
    side = ~(top | bottom)
    assert side.sum() == 4  # the two ends of each silhouette line
    # the line of sight from the viewer grazes the surface there: perpendicular to its normal, across the axis
    sight = positions[side] - VIEWER
    sight -= np.outer(sight @ AXIS, AXIS)
    normals = radial[side] / RADIUS
    assert np.abs((sight / np.linalg.norm(sight, axis=1, keepdims=True) * normals).sum(axis=1)).max() < 1e-6
    # approached across the axis from the viewer's side, into the cylinder
    w = VIEWER - CENTRE - ((VIEWER - CENTRE) @ AXIS) * AXIS
    assert np.allclose(approaches[side], -w / np.linalg.norm(w)) and np.abs(approaches[side] @ AXIS).max() < EXACT
    inside = np.where(side[:, None], CENTRE + np.outer(height, AXIS), CENTRE)  # the axis, the middle
    assert ((inside - positions) * approaches).sum(axis=1).min() > 0
    assert len(grasps) <= MAX_GRASP_POINTS


def test_rim_points_are_a_spacing_apart_along_the_rim_and_include_its_ends(rng):
    grasps = grasp_points(CYLINDER, _cylinder_points(rng), VIEWER)
    positions, _ = _arrays(grasps)
    height, radial = _cylinder_parts(positions)
    e1, e2 = orthonormal_basis(AXIS)
    for rim in (LENGTH / 2, -LENGTH / 2):
        on = np.abs(height - rim) < EXACT
        angles = np.sort(np.unwrap(np.arctan2(radial[on] @ e2, radial[on] @ e1)))
        assert (np.diff(angles) * RADIUS >= GRASP_SPACING_M - EXACT).all()
        assert np.ptp(angles) > np.pi * 0.9  # the arc's two ends, half a turn apart, are kept


def test_a_viewer_on_the_axis_sees_no_silhouette_only_the_rims(rng):
    grasps = grasp_points(CYLINDER, _cylinder_points(rng), CENTRE + 2 * AXIS)
    height, _ = _cylinder_parts(_arrays(grasps)[0])
    assert grasps and np.allclose(np.abs(height), LENGTH / 2)


# ----------------------------------------------------------------- a sphere
SPHERE_CENTRE, SPHERE_RADIUS = np.array([0.2, 1.5, 0.4]), 0.1
SPHERE = _primitive(type="sphere", center=tuple(SPHERE_CENTRE), radius=SPHERE_RADIUS)


def _sphere_points(rng, n: int = 3000, viewer=VIEWER) -> np.ndarray:
    """The half of the sphere facing ``viewer``."""
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    facing = (viewer - SPHERE_CENTRE) @ directions.T > 0
    return SPHERE_CENTRE + SPHERE_RADIUS * directions[facing]


def test_a_spheres_grasp_points_are_on_the_great_circle_facing_the_viewer_approached_toward_the_centre(rng):
    grasps = grasp_points(SPHERE, _sphere_points(rng), VIEWER)
    positions, approaches = _arrays(grasps)
    sight = (SPHERE_CENTRE - VIEWER) / np.linalg.norm(SPHERE_CENTRE - VIEWER)
    assert np.allclose(np.linalg.norm(positions - SPHERE_CENTRE, axis=1), SPHERE_RADIUS, atol=EXACT)
    assert np.abs((positions - SPHERE_CENTRE) @ sight).max() < EXACT  # in the circle's plane
    assert np.allclose(approaches, (SPHERE_CENTRE - positions) / SPHERE_RADIUS)
    # the seen half projects onto the whole circle: points all the way round, a spacing apart (at most 16)
    assert len(grasps) == MAX_GRASP_POINTS
    gaps = np.linalg.norm(positions - np.roll(positions, 1, axis=0), axis=1)
    assert gaps.min() > GRASP_SPACING_M and gaps.max() < 2.5 * (2 * np.pi * SPHERE_RADIUS / MAX_GRASP_POINTS)


# ----------------------------------------------------------------- every shape
CASES = [(PLANE, lambda rng: _grid() + rng.normal(0, 0.003, (651, 3)) * [1, 1, 0.1]),
         (CYLINDER, lambda rng: _cylinder_points(rng, noise=0.002)),
         (SPHERE, lambda rng: _sphere_points(rng))]


@pytest.mark.parametrize("primitive, make", CASES, ids=["plane", "cylinder", "sphere"])
def test_the_hull_does_not_depend_on_the_order_of_the_inliers(rng, primitive, make):
    points = make(rng)
    first = grasp_points(primitive, points, VIEWER)
    for seed in range(5):
        shuffled = points[np.random.default_rng(seed).permutation(len(points))]
        assert grasp_points(primitive, shuffled, VIEWER) == first  # to the last bit
    assert first and all(isinstance(g, GraspPoint) for g in first)


@pytest.mark.parametrize("primitive, make", CASES, ids=["plane", "cylinder", "sphere"])
def test_approaches_are_unit_vectors_and_the_cap_and_spacing_hold(rng, primitive, make):
    points = make(rng)
    for spacing, cap in ((0.0, 1), (0.01, 6), (0.05, 100)):
        grasps = grasp_points(primitive, points, VIEWER, spacing_m=spacing, max_points=cap)
        _, approaches = _arrays(grasps)
        assert 1 <= len(grasps) <= cap
        assert np.allclose(np.linalg.norm(approaches, axis=1), 1.0, atol=1e-12)


def test_no_inliers_no_grasp_points_and_collinear_inliers_give_the_two_ends_approached_toward_each_other():
    assert grasp_points(PLANE, np.zeros((0, 3)), VIEWER) == ()
    line = _rectangle(np.linspace(-0.2, 0.2, 50), np.zeros(50))
    positions, approaches = _arrays(grasp_points(PLANE, line, VIEWER))
    assert np.allclose(sorted((positions - ORIGIN) @ U), [-0.2, 0.2])
    assert np.allclose(approaches, (positions[::-1] - positions) / 0.4)


@pytest.mark.parametrize("kwargs, message", [
    ({"spacing_m": -0.01}, "spacing_m: must be a finite length >= 0, got -0.01"),
    ({"spacing_m": float("nan")}, "spacing_m: must be a finite length >= 0, got nan"),
    ({"max_points": 0}, "max_points: must be an integer >= 1, got 0"),
    ({"max_points": 2.5}, "max_points: must be an integer >= 1, got 2.5"),
    ({"points": np.zeros((4, 2))}, "points: expected finite points of shape (N, 3), got shape (4, 2)"),
    ({"points": np.full((4, 3), np.nan)}, "points: expected finite points of shape (N, 3), got shape (4, 3)"),
    ({"viewer": [0, 0]}, "viewer: expected three finite numbers, got [0.0, 0.0]"),
])
def test_bad_arguments_are_refused_naming_them(kwargs, message):
    arguments = {"points": _grid(), "viewer": VIEWER, **kwargs}
    with pytest.raises(ParameterError) as error:
        grasp_points(PLANE, **arguments)
    assert str(error.value) == message


def test_moving_a_primitive_moves_its_grasp_points_not_their_approach(rng):
    grasps = grasp_points(CYLINDER, _cylinder_points(rng), VIEWER)
    moved = translated(dataclasses.replace(CYLINDER, grasp_points=grasps), np.array([0.0, 0.0, -0.7]))
    positions, approaches = _arrays(moved.grasp_points)
    assert np.allclose(positions, _arrays(grasps)[0] + [0, 0, -0.7])
    assert np.array_equal(approaches, _arrays(grasps)[1])


@pytest.mark.parametrize("kind", ["normal", "uniform", "rounded", "ring", "few", "line"])
def test_the_points_screened_for_a_hull_hold_all_its_vertices(rng, kind):
    # qhull over all the points against the screen: every vertex of the hull is among the points kept
    from scipy.spatial import ConvexHull

    from wba_rules.perception.grasp import _hull_candidates

    for _ in range(20):
        n = 40 if kind == "few" else int(rng.integers(500, 3000))
        if kind == "normal":
            uv = rng.normal(size=(n, 2))
        elif kind == "uniform":
            uv = rng.uniform(-1.0, 1.0, (n, 2))
        elif kind == "rounded":  # ties in every direction, points on the hull's edges
            uv = np.round(rng.uniform(-1.0, 1.0, (n, 2)), 1)
        elif kind == "ring":  # almost every point a vertex
            angle = rng.uniform(0.0, 2.0 * np.pi, n)
            uv = np.column_stack([np.cos(angle), np.sin(angle)]) * rng.uniform(0.9999, 1.0, (n, 1))
        elif kind == "few":
            uv = rng.normal(size=(n, 2))
        else:  # collinear: no polygon to screen with, all kept
            uv = np.outer(rng.uniform(-1.0, 1.0, n), [0.6, 0.8])
            assert len(_hull_candidates(uv)) == n
            continue
        kept = _hull_candidates(uv)
        vertices = ConvexHull(uv).vertices
        assert np.isin(vertices, kept).all()
        assert {tuple(p) for p in uv[kept][ConvexHull(uv[kept]).vertices]} == {tuple(p) for p in uv[vertices]}
        if kind in ("normal", "uniform"):
            assert len(kept) < n / 5  # the inside is screened out
        if kind == "few":
            assert len(kept) == n
