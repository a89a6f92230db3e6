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


def test_without_free_points_the_pieces_are_as_they_were():
    inliers = _on_rod(np.arange(0.0, 0.2, STEP))
    (rod,), index = _claim([inliers], [(_rod(), [0])])
    np.testing.assert_array_equal(rod.members, index[0])
