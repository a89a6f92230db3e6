"""Free points given to the surface they lie on and touch (wba_rules.perception.claiming)."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import ExtractionParams
from wba_rules.perception.claiming import claim_free_points
from wba_rules.perception.merging import Piece
from wba_rules.perception.ransac import Model

PARAMS = ExtractionParams()  # 1 cm inlier distance, 25 degree normal test, 2 cm links
RADIUS = 0.03
STEP = 0.005  # along the rod, closer than the 2 cm link


def _rod() -> Model:
    return Model("cylinder", {"point": np.zeros((1, 3)), "axis": np.array([[0.0, 0.0, 1.0]]),
                              "radius": np.array([RADIUS])}, np.array([True]))


def _floor(z: float) -> Model:
    return Model("plane", {"normal": np.array([[0.0, 0.0, 1.0]]), "offset": np.array([-z])}, np.array([True]))


def _on_rod(z: np.ndarray, angle_deg: float = 0.0, off_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Points on the rod's +x side at heights ``z``, ``off_m`` outside it, their normals tilted by ``angle_deg``
    from the rod's (toward +z)."""
    points = np.column_stack([np.full(len(z), RADIUS + off_m), np.zeros(len(z)), z])
    a = np.radians(angle_deg)
    normals = np.tile([np.cos(a), 0.0, np.sin(a)], (len(z), 1))
    return points, normals


def _claim(parts, pieces_of):
    points = np.vstack([p for p, _ in parts])
    normals = np.vstack([n for _, n in parts])
    starts = np.cumsum([0] + [len(p) for p, _ in parts])
    index = [np.arange(a, b) for a, b in zip(starts[:-1], starts[1:])]
    pieces = [Piece(model, np.concatenate([index[k] for k in parts_of])) for model, parts_of in pieces_of]
    return claim_free_points(pieces, points, normals, PARAMS), index


def test_a_point_on_the_surface_with_a_blended_normal_joins_and_one_of_another_face_does_not():
    inliers = _on_rod(np.arange(0.0, 0.2, STEP))
    blended = _on_rod(np.array([0.2 + STEP]), angle_deg=40.0)  # within twice the 25 degree test
    other_face = _on_rod(np.array([0.2 + 2 * STEP]), angle_deg=60.0)
    off_surface = _on_rod(np.array([0.2 + 3 * STEP]), off_m=0.015)  # 1.5 cm out, the inlier distance is 1 cm
    no_normal = (np.array([[RADIUS, 0.0, 0.2 + 4 * STEP]]), np.full((1, 3), np.nan))
    (rod,), index = _claim([inliers, blended, other_face, off_surface, no_normal], [(_rod(), [0])])
    assert set(rod.members) == set(index[0]) | set(index[1])
    np.testing.assert_array_equal(rod.members, np.sort(rod.members))


def test_the_claim_grows_along_the_surface_hop_by_hop_but_not_across_a_gap():
    inliers = _on_rod(np.arange(0.0, 0.2, STEP))
    chain = _on_rod(0.2 + STEP * np.arange(1, 21), angle_deg=40.0)  # 10 cm of blended normals, touching
    beyond_gap = _on_rod(np.arange(0.5, 0.6, STEP), angle_deg=40.0)  # 20 cm past the chain, no link
    (rod,), index = _claim([inliers, chain, beyond_gap], [(_rod(), [0])])
    assert set(rod.members) == set(index[0]) | set(index[1])


def test_the_claim_stops_twenty_links_from_the_inliers():
    inliers = _on_rod(np.arange(0.0, 0.1, 0.019))
    # points 1.9 cm apart, each linked to the next only: hop k reaches the k-th
    chain = _on_rod(0.1 + 0.019 * np.arange(0, 30), angle_deg=40.0)
    (rod,), index = _claim([inliers, chain], [(_rod(), [0])])
    assert len(rod.members) == len(index[0]) + 20


@pytest.mark.parametrize("rod_first", [True, False])
@pytest.mark.parametrize("nearer", ["rod", "floor"])
def test_a_point_touching_two_surfaces_goes_to_the_nearer(nearer, rod_first):
    rod_points = _on_rod(np.arange(0.01, 0.2, STEP))
    floor_points = (np.column_stack([np.full(8, RADIUS + 0.004), np.linspace(-0.02, 0.02, 8), np.zeros(8)]),
                    np.tile([0.0, 0.0, 1.0], (8, 1)))
    # at the foot of the rod, 2 mm from one surface and 4 mm from the other, its normal halfway
    # between theirs (45 degrees from each: within twice the normal test of both)
    at = [RADIUS + 0.004, 0.0, 0.002] if nearer == "floor" else [RADIUS + 0.002, 0.0, 0.004]
    corner = (np.array([at]), np.array([[np.sqrt(0.5), 0.0, np.sqrt(0.5)]]))
    pieces = [(_rod(), [0]), (_floor(0.0), [1])]
    found, index = _claim([rod_points, floor_points, corner], pieces if rod_first else pieces[::-1])
    rod, floor = found if rod_first else found[::-1]
    assert (index[2][0] in floor.members) == (nearer == "floor")
    assert (index[2][0] in rod.members) == (nearer == "rod")


def test_a_claimed_point_stays_with_the_surface_that_reached_it_first():
    # two parallel planes 6 mm apart, both within the 1 cm inlier distance of a row of free points on the
    # upper one; the lower plane's inliers touch the row's left end, the upper one's its right end. The claim
    # grows from both ends, one link a hop, and meets in the middle: the left half stays with the lower
    # plane, though the upper one is nearer once it touches them
    up = np.tile([0.0, 0.0, 1.0], (2, 1))
    lower = (np.array([[0.0, 0.0, 0.0], [0.015, 0.0, 0.0]]), up)
    upper = (np.array([[0.21, 0.0, 0.006], [0.225, 0.0, 0.006]]), up)
    row = (np.column_stack([0.03 + 0.015 * np.arange(12), np.zeros(12), np.full(12, 0.006)]), np.tile(up[0], (12, 1)))
    (low, high), index = _claim([lower, upper, row], [(_floor(0.0), [0]), (_floor(0.006), [1])])
    np.testing.assert_array_equal(low.members, np.concatenate([index[0], index[2][:6]]))
    np.testing.assert_array_equal(high.members, np.concatenate([index[1], index[2][6:]]))


def test_without_free_points_the_pieces_are_as_they_were():
    inliers = _on_rod(np.arange(0.0, 0.2, STEP))
    (rod,), index = _claim([inliers], [(_rod(), [0])])
    np.testing.assert_array_equal(rod.members, index[0])


def _claim_by_brute_force(pieces, points, normals, params):
    """The claim as the module states it, point by point and hop by hop, without the k-d tree or the
    frontier: a reference for the vectorised one."""
    owner = np.full(len(points), -1)
    for k, piece in enumerate(pieces):
        owner[piece.members] = k
    free = np.flatnonzero(owner < 0)
    gaps = np.linalg.norm(points[free, None] - points[None], axis=2)
    limit = np.cos(np.radians(2 * params.normal_threshold_deg))
    for _ in range(20):
        taken = {}
        for row, point in enumerate(free):
            if owner[point] >= 0:
                continue
            linked = np.argsort(gaps[row], kind="stable")[:9]  # itself and its 8 nearest
            best = (np.inf, -1)
            for k in {int(owner[j]) for j in linked if gaps[row, j] <= params.cluster_eps_m and owner[j] >= 0}:
                model = pieces[k].model
                if model.shape == "plane":
                    n = model.arrays["normal"][0]
                    d, c = abs(points[point] @ n + model.arrays["offset"][0]), abs(normals[point] @ n)
                else:
                    radial = points[point] * [1, 1, 0]
                    d = abs(np.linalg.norm(radial) - model.arrays["radius"][0])
                    c = abs(normals[point] @ radial) / np.linalg.norm(radial)
                if d <= params.distance_threshold_m and c >= limit and (d, k) < best:
                    best = (d, k)
            if best[1] >= 0:
                taken[point] = best[1]
        if not taken:
            break
        for point, k in taken.items():
            owner[point] = k
    return [np.flatnonzero(owner == k) for k in range(len(pieces))]


@pytest.mark.parametrize("seed", range(8))
def test_the_claim_is_the_one_the_rules_give_point_by_point(seed):
    # a rod standing on a floor, points jittered off both, normals tilted at random; a random third of
    # each surface's points are its inliers, the rest free
    rng = np.random.default_rng(seed)
    angle, z = rng.uniform(0, np.pi, 150), rng.uniform(0.0, 0.3, 150)
    rod = np.column_stack([RADIUS * np.cos(angle), RADIUS * np.sin(angle), z])
    rod += rng.normal(0, 0.004, rod.shape) * np.column_stack([np.cos(angle), np.sin(angle), np.zeros(150)])
    floor = np.column_stack([rng.uniform(-0.15, 0.15, 150), rng.uniform(-0.15, 0.15, 150), rng.normal(0, 0.004, 150)])
    floor = floor[np.hypot(floor[:, 0], floor[:, 1]) > RADIUS]
    points = np.vstack([rod, floor])
    true_normals = np.vstack([np.column_stack([np.cos(angle), np.sin(angle), np.zeros(150)]),
                              np.tile([0.0, 0.0, 1.0], (len(floor), 1))])
    normals = true_normals + rng.normal(0, 0.6, true_normals.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    rod_inliers = np.flatnonzero(rng.random(150) < 1 / 3)
    floor_inliers = 150 + np.flatnonzero(rng.random(len(floor)) < 1 / 3)
    pieces = [Piece(_rod(), rod_inliers), Piece(_floor(0.0), floor_inliers)]
    found = claim_free_points(pieces, points, normals, PARAMS)
    expected = _claim_by_brute_force(pieces, points, normals, PARAMS)
    assert sum(len(p.members) for p in found) > len(rod_inliers) + len(floor_inliers)  # some are claimed
    for piece, members in zip(found, expected):
        np.testing.assert_array_equal(piece.members, members)
