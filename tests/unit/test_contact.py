"""The points a curved primitive shares with a plane it touches (``wba_rules.perception.contact``).

The scene is built here: a pipe lying on a floor, both sampled on a grid, and pieces whose
members are chosen by hand, so which points are shared follows from the geometry alone.
"""

from __future__ import annotations

import numpy as np

from wba_rules.perception.contact import fitted_members
from wba_rules.perception.merging import Piece
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import Model

RADIUS = 0.05
TOLERANCE = 0.01  # the inlier distance of every point


def pipe_on_floor() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The floor z = 0 (a 5 mm grid, 1 x 1 m) and the upper three quarters of a pipe of 5 cm lying on it
    along x (1 cm steps along, 3 degrees around); the index arrays of each."""
    g = np.arange(-0.5, 0.5, 0.005)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    floor = np.column_stack([x, y, np.zeros_like(x)])
    along, angle = (a.ravel() for a in np.meshgrid(np.arange(-0.3, 0.3, 0.01), np.deg2rad(np.arange(-135, 136, 3))))
    pipe = np.column_stack([along, RADIUS * np.sin(angle), RADIUS + RADIUS * np.cos(angle)])
    points = np.concatenate([floor, pipe])
    return points, np.arange(len(floor)), len(floor) + np.arange(len(pipe))


def _models():
    plane = Model("plane", {"normal": np.array([[0.0, 0.0, 1.0]]), "offset": np.array([0.0])}, np.array([True]))
    cylinder = Model("cylinder", {"point": np.array([[0.0, 0.0, RADIUS]]), "axis": np.array([[1.0, 0.0, 0.0]]),
                                  "radius": np.array([RADIUS])}, np.array([True]))
    return plane, cylinder


def test_the_floor_points_a_pipe_took_along_its_contact_line_are_left_out_of_its_fit():
    points, floor, pipe = pipe_on_floor()
    plane, cylinder = _models()
    # the pipe's round took the floor points within the inlier distance of its surface beside it
    rho = np.hypot(points[floor, 1], points[floor, 2] - RADIUS)
    taken = floor[(np.abs(rho - RADIUS) <= TOLERANCE) & (np.abs(points[floor, 0]) < 0.3)]
    assert len(taken) > 50
    pieces = [Piece(plane, np.setdiff1d(floor, taken)), Piece(cylinder, np.sort(np.concatenate([pipe, taken])))]
    tolerance = np.full(len(points), TOLERANCE)
    fitted = fitted_members(pieces, points, ExtractionParams(), tolerance)
    assert np.array_equal(fitted[0], pieces[0].members)  # a plane is fitted to all its members
    left_out = np.setdiff1d(pieces[1].members, fitted[1])
    assert set(taken) <= set(left_out)
    # and the pipe's own points left out are those within the inlier distance of the floor, by its edge
    own_left_out = np.intersect1d(left_out, pipe)
    assert (points[own_left_out, 2] <= TOLERANCE + 1e-12).all()
    assert len(own_left_out) < 0.1 * len(pipe)
    # a curved piece not wanted (the extraction's fitted along the rays) is not looked at: all its members
    unwanted = fitted_members(pieces, points, ExtractionParams(), tolerance, wanted=[True, False])
    assert np.array_equal(unwanted[1], pieces[1].members) and np.array_equal(unwanted[0], pieces[0].members)


def test_a_pipe_touching_no_plane_is_fitted_to_all_its_points():
    points, floor, pipe = pipe_on_floor()
    plane, cylinder = _models()
    raised = points.copy()
    raised[pipe, 2] += 0.2  # 20 cm above the floor: nothing of it is near the floor's points
    pieces = [Piece(plane, floor), Piece(cylinder, pipe)]
    fitted = fitted_members(pieces, raised, ExtractionParams(), np.full(len(points), TOLERANCE))
    assert np.array_equal(fitted[1], pipe)


def test_a_curved_piece_mostly_on_a_plane_is_fitted_to_all_its_points():
    # a strip of the floor given to a cylinder: more than half of it shared, so nothing is left out
    points, floor, pipe = pipe_on_floor()
    plane, cylinder = _models()
    strip = floor[np.abs(points[floor, 1]) < 0.05]
    pieces = [Piece(plane, np.setdiff1d(floor, strip)), Piece(cylinder, strip)]
    fitted = fitted_members(pieces, points, ExtractionParams(), np.full(len(points), TOLERANCE))
    assert np.array_equal(fitted[1], strip)


def test_a_plane_far_away_shares_nothing_even_where_its_surface_passes():
    # the floor's plane runs through the pipe's lowest points, but no floor point is near them
    points, floor, pipe = pipe_on_floor()
    plane, cylinder = _models()
    far = floor[points[floor, 1] > 0.4]
    pieces = [Piece(plane, far), Piece(cylinder, pipe)]
    fitted = fitted_members(pieces, points, ExtractionParams(), np.full(len(points), TOLERANCE))
    assert np.array_equal(fitted[1], pipe)
