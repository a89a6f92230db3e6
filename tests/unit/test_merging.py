"""Fragments of one surface merged, edge strips given back (issue 10, point 4)."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import ExtractionParams, extract_primitives
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.merging import Piece, absorb_edges, merge_pieces
from wba_rules.perception.ransac import Model
from wba_rules.perception.synthetic import make_room

PARAMS = ExtractionParams()
SENSOR = np.array([0.0, -2.0, 1.5])


def _plane(normal, offset) -> Model:
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    return Model("plane", {"normal": n[None], "offset": np.array([float(offset)])}, np.array([True]))


def _grid(x0, x1, y0, y1, z=0.0, step=0.005):
    x, y = np.meshgrid(np.arange(x0, x1, step), np.arange(y0, y1, step))
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])


def _cloud(*parts):
    points = np.vstack(parts)
    starts = np.cumsum([0] + [len(p) for p in parts])
    return points, [np.arange(a, b) for a, b in zip(starts[:-1], starts[1:])]


def _groups(pieces, points, sensor=SENSOR):
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    return merge_pieces(pieces, points, normals, PARAMS, np.random.default_rng(0), sensor)


def test_coplanar_pieces_that_touch_are_one_surface_and_a_parallel_one_is_not():
    points, (left, right, above) = _cloud(_grid(0, 0.5, 0, 0.5), _grid(0.51, 1.0, 0, 0.5), _grid(0, 1.0, 0, 0.5, 0.05))
    floor, shelf = _plane([0, 0, 1], 0.0), _plane([0, 0, 1], -0.05)
    groups = _groups([Piece(floor, left), Piece(floor, right), Piece(shelf, above)], points)
    assert groups == [[0, 1], [2]]


def test_pairs_that_chain_into_no_one_surface_are_not_all_merged():
    # A 2 x 2 checkerboard of squares at heights 0 and 15 mm, touching at their edges: each square
    # lies within twice the 1 cm threshold of its neighbours' planes, so every pair passes the
    # pairwise test, but no plane fits all four (the best, z = 7.5 mm, leaves 7.5 mm rms, more than
    # the 5 mm one surface seen through noise of a third of the threshold leaves).
    heights = {(0, 0): 0.0, (1, 0): 0.015, (0, 1): 0.015, (1, 1): 0.0}
    parts = [_grid(0.505 * i, 0.505 * i + 0.5, 0.505 * j, 0.505 * j + 0.5, z) for (i, j), z in heights.items()]
    points, members = _cloud(*parts)
    pieces = [Piece(_plane([0, 0, 1], -z), m) for z, m in zip(heights.values(), members)]
    groups = _groups(pieces, points)
    assert len(groups) > 1, groups
    for group in groups:  # each group is one plane, by least squares independent of the code under test
        p = points[np.concatenate([members[k] for k in group])]
        design = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
        residual = p[:, 2] - design @ np.linalg.lstsq(design, p[:, 2], rcond=None)[0]
        assert np.sqrt(np.mean(residual**2)) <= 0.005, (group, np.sqrt(np.mean(residual**2)))


def test_a_gap_behind_a_nearer_object_is_bridged_and_a_gap_the_sensor_sees_through_is_not():
    # two table tops 30 cm apart along y, at one height; the sensor looks along +y from y = -2 m
    near, far = _grid(-0.5, 0.5, 0, 0.5), _grid(-0.5, 0.5, 0.8, 1.3)
    # a box face between the sensor and the gap, standing on the floor in front of it: its shadow is the gap
    box = np.column_stack([_grid(-0.6, 0.6, 0.0, 0.3)[:, 0], np.full(len(_grid(-0.6, 0.6, 0.0, 0.3)), 0.45),
                           _grid(-0.6, 0.6, 0.0, 0.3)[:, 1]])
    floor, wall = _plane([0, 0, 1], 0.0), _plane([0, -1, 0], 0.45)
    points, (a, b, c) = _cloud(near, far, box)
    assert _groups([Piece(floor, a), Piece(floor, b), Piece(wall, c)], points) == [[0, 1], [2]]
    # no box: through the passage the sensor sees the floor 70 cm below (or the wall behind), so the gap is
    # empty space
    below = _grid(-1.5, 1.5, 0.0, 3.0, -0.7, step=0.01)
    wall_behind = _grid(-1.5, 1.5, -0.7, 1.0, step=0.01)[:, [0, 2, 1]] + [0.0, 3.0, 0.0]
    points, (a, b, _, _) = _cloud(near, far, below, wall_behind)
    assert _groups([Piece(floor, a), Piece(floor, b)], points) == [[0], [1]]
    assert _groups([Piece(floor, a), Piece(floor, b)], points, sensor=None) == [[0], [1]]
    # seen from 10 cm above the tops, the lines of sight graze the near piece, which hides nothing
    assert _groups([Piece(floor, a), Piece(floor, b)], points, sensor=np.array([0.0, -2.0, 0.1])) == [[0], [1]]
    # nothing behind the gap either: a hole in the data (no return), not evidence that the surface stops
    points, (a, b) = _cloud(near, far)
    assert _groups([Piece(floor, a), Piece(floor, b)], points) == [[0, 1]]
    assert _groups([Piece(floor, a), Piece(floor, b)], points, sensor=None) == [[0], [1]]  # no sensor, no sight


def test_an_edge_strip_goes_back_to_the_faces_that_meet_there_and_a_book_on_the_table_stays():
    rng = np.random.default_rng(0)
    floor_pts = _grid(0, 1, 0, 1)
    wall_pts = _grid(0, 1, 0, 0.5)[:, [0, 2, 1]] + [0, 1.0, 0]  # the plane y = 1, z from 0 to 0.5
    # points within a centimetre of the edge y = 1, z = 0, on either face, fitted as a 45-degree strip
    t = rng.uniform(0, 0.008, 300)
    along = rng.uniform(0, 1, 300)
    on_floor = rng.random(300) < 0.5
    strip = np.column_stack([along, np.where(on_floor, 1 - t, 1.0), np.where(on_floor, 0.0, t)])
    book = _grid(0.2, 0.5, 0.2, 0.4, 0.02)
    points, (f, w, s, b) = _cloud(floor_pts, wall_pts, strip, book)
    pieces = [Piece(_plane([0, 0, 1], 0), f), Piece(_plane([0, 1, 0], -1), w),
              Piece(_plane([0, 1, 1], -1 / np.sqrt(2)), s), Piece(_plane([0, 0, 1], -0.02), b)]
    kept = absorb_edges(pieces, points, PARAMS)
    assert [len(p.members) for p in kept] == [len(f) + on_floor.sum(), len(w) + (~on_floor).sum(), len(b)]
    assert set(kept[0].members) >= set(s[on_floor]) and set(kept[1].members) >= set(s[~on_floor])


def test_in_a_room_each_wall_and_the_floor_is_one_primitive_though_the_pole_shadows_the_back_wall():
    """What a person sees: one floor, one back wall, one side wall, however the objects cut their view."""
    scene = make_room(1, noise_m=0.005)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    extraction = extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    for name in ("floor", "back wall", "side wall"):
        truth = next(k for k, t in enumerate(scene.truths) if t.name == name)
        points = np.flatnonzero(scene.labels == truth)
        holders = [p for p in extraction.primitives if np.isin(p.inlier_indices, points).mean() > 0.5]
        assert len(holders) == 1, (name, [(p.id, p.inlier_count) for p in holders])
        assert np.isin(points, holders[0].inlier_indices).mean() > 0.95, name


@pytest.mark.parametrize("bitset_cells", [2**28, 0], ids=["bitset", "coarse grid"])
def test_the_occupancy_finds_a_point_in_each_occupied_cell_and_none_elsewhere(rng, monkeypatch, bitset_cells):
    # against a set of the occupied cells, with the grid held as a bitset and, too large for one, as coarse cells
    from wba_rules.perception import merging
    from wba_rules.perception.merging import _Occupancy

    monkeypatch.setattr(merging, "_MAX_BITSET_CELLS", bitset_cells)
    points = rng.uniform(-1.0, 2.0, (3000, 3)) * [1.0, 1.0, 0.1]
    occupancy = _Occupancy(points, 0.01)
    assert (occupancy.bits is None) == (bitset_cells == 0)
    cell = lambda q: tuple(np.floor((q - occupancy.origin) / occupancy.cell).astype(np.int64))  # noqa: E731
    occupied = {cell(p) for p in points}
    queries = np.vstack([points + rng.uniform(-0.004, 0.004, points.shape), rng.uniform(-1.5, 2.5, (3000, 3))])
    found = occupancy.lookup(queries)
    expected = np.array([cell(q) in occupied for q in queries])
    assert expected.any() and not expected.all()
    assert np.array_equal(found >= 0, expected)
    assert np.array_equal(occupancy.occupied(queries), expected)
    for q, k in zip(queries, found):
        if k >= 0:
            assert cell(points[k]) == cell(q)


def test_the_points_asked_for_neighbours_are_all_that_have_another_pieces_point_within_reach(rng):
    # against a brute-force ball search: a point left out of the search has no other piece's point within
    # reach, and every other piece's point within reach of a point asked is among those the search gets
    from scipy.spatial import cKDTree

    from wba_rules.perception.merging import _near_others

    points = rng.uniform(0.0, 0.3, (4000, 3)) * [1.0, 1.0, 0.2]
    owner = np.where(points[:, 0] < 0.1, 0, np.where(points[:, 1] < 0.15, 1, 2))
    owner[rng.random(len(points)) < 0.05] = -1  # points no piece holds
    owner[:40] = 3  # a few scattered points of a piece of their own
    queried = np.flatnonzero(owner >= 0)
    piece = owner[queried].copy()
    piece[::7] = (piece[::7] + 1) % 4  # queries for a piece that does not own the point (pieces overlap)
    reach = 0.012
    asked, searched = _near_others(points, owner, queried, piece, reach)
    balls = cKDTree(points).query_ball_point(points[queried], reach)
    for row, ball in enumerate(balls):
        others = [j for j in ball if owner[j] >= 0 and owner[j] != piece[row]]
        if others:
            assert asked[row], row
            assert np.isin(others, searched).all(), row
        if asked[row]:
            assert np.isin([j for j in ball if owner[j] >= 0], searched).all(), row
    assert 0 < asked.mean() < 0.9  # the inside of a large piece is not asked
    assert np.all(owner[searched] >= 0)


def test_a_gap_is_hidden_when_at_least_nine_tenths_of_its_lines_of_sight_are(rng):
    # the early exit (a few lines of sight first) decides as all twelve would
    from wba_rules.perception.merging import _GAP_SAMPLES, _HIDDEN, _gaps_hidden, _lines_hidden, _Occupancy

    floor = _plane([0, 0, 1], 0.0)
    decided = set()
    for _ in range(40):
        width = rng.uniform(0.0, 1.2)  # how much of the gap the box in front shadows
        box = _grid(-0.6, -0.6 + width, 0.0, 0.3)
        box = np.column_stack([box[:, 0], np.full(len(box), 0.45), box[:, 1]])
        below = _grid(-1.5, 1.5, 0.0, 3.0, -0.7, step=0.01)  # what the lines of sight through the passage meet
        points = np.vstack([_grid(-0.5, 0.5, 0, 0.5), _grid(-0.5, 0.5, 0.8, 1.3), box, below])
        occupancy = _Occupancy(points, 2 * PARAMS.voxel_size_m)
        start, stop = np.array([-0.5, 0.5, 0.0]), np.array([0.5, 0.8, 0.0])  # across the passage, left to right
        t = (np.arange(_GAP_SAMPLES) + 0.5) / _GAP_SAMPLES
        every = _lines_hidden(start + t[:, None] * (stop - start), SENSOR, [floor], points, occupancy, PARAMS)
        expected = every.mean() >= _HIDDEN
        assert _gaps_hidden(start[None], stop[None], [floor], SENSOR, points, occupancy, PARAMS)[0] == expected
        decided.add((int(every.sum()), bool(expected)))
    counts = {hidden for hidden, _ in decided}
    assert {10, 11} <= counts  # both sides of the threshold were tested


def _cells_of_level(points, level):
    """Cells of one level over ``points``, each point its own cell: what merging reads of them is the level."""
    from wba_rules.perception.cells import Cells
    from wba_rules.perception.voxels import group_points

    grid = group_points(points, np.arange(len(points)))
    return Cells(grid, np.full(len(points), level), grid, np.arange(len(points)))


def test_coplanar_pieces_a_coarse_cell_apart_touch_only_at_that_cells_level():
    # 2 cm cells (level 2): the working points are 2 cm apart, and a 5 cm gap between two pieces
    # of a floor is two cells missing, within the 8 cm that 2 cm of cluster distance becomes at
    # that level; on 5 mm voxels the same gap is space (seen through: nothing hides it, no sensor)
    points, (left, right) = _cloud(_grid(0, 0.5, 0, 0.5, step=0.02), _grid(0.55, 1.0, 0, 0.5, step=0.02))
    floor = _plane([0, 0, 1], 0.0)
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    pieces = [Piece(floor, left), Piece(floor, right)]
    for level, expected in ((0, [[0], [1]]), (2, [[0, 1]])):
        groups = merge_pieces(pieces, points, normals, PARAMS, np.random.default_rng(0), None, None,
                              _cells_of_level(points, level))
        assert groups == expected, (level, groups)


def test_an_edge_strip_a_coarse_cell_from_its_surfaces_is_absorbed_only_at_that_cells_level():
    # a row of points 1 mm above a floor, 3 cm from the floor's last row: within reach of 2 cm cells
    # (8 cm), beyond that of 5 mm voxels (2 cm)
    points, (floor_points, strip) = _cloud(_grid(0, 0.5, 0, 0.5, step=0.02), _grid(0.51, 0.52, 0, 0.5, 0.001, 0.02))
    floor = _plane([0, 0, 1], 0.0)
    pieces = [Piece(floor, floor_points), Piece(_plane([0, 0, 1], -0.001), strip)]
    assert len(absorb_edges(pieces, points, PARAMS, None, np.zeros(len(points), dtype=np.int64))) == 2
    kept = absorb_edges(pieces, points, PARAMS, None, np.full(len(points), 2))
    assert len(kept) == 1 and len(kept[0].members) == len(points)


def _cylinder(point, axis, radius) -> Model:
    return Model("cylinder", {"point": np.asarray(point, float)[None], "axis": np.asarray(axis, float)[None],
                              "radius": np.array([float(radius)])}, np.array([True]))


def test_a_cylinder_over_the_edge_of_two_faces_goes_to_their_planes_though_it_is_larger():
    # a box's top (z = 0.4) and front (y = 0) meet along the x axis; a 26 cm cylinder along that edge took
    # the half of each face nearer the edge, two planes the halves beyond. Every point of the cylinder
    # lies on one of the faces: it is two faces, whatever its size.
    step = 0.005
    x = np.arange(0.0, 0.5, step)
    top_near = _grid(0, 0.5, 0.0, 0.12, z=0.4, step=step)
    top_far = _grid(0, 0.5, 0.12, 0.2, z=0.4, step=step)
    front = lambda z0, z1: np.column_stack([np.repeat(x, len(np.arange(z0, z1, step))),  # noqa: E731
                                            np.zeros(len(x) * len(np.arange(z0, z1, step))),
                                            np.tile(np.arange(z0, z1, step), len(x))])
    front_near, front_far = front(0.28, 0.4), front(0.2, 0.28)
    points, (a, b, c, d) = _cloud(top_near, front_near, top_far, front_far)
    edge = Piece(_cylinder([0.0, 0.26, 0.14], [1.0, 0.0, 0.0], 0.26), np.concatenate([a, b]))
    top, face = Piece(_plane([0, 0, 1], -0.4), c), Piece(_plane([0, -1, 0], 0.0), d)
    kept = absorb_edges([edge, top, face], points, PARAMS)
    assert [p.model.shape for p in kept] == ["plane", "plane"]
    np.testing.assert_array_equal(kept[0].members, np.sort(np.concatenate([a, c])))
    np.testing.assert_array_equal(kept[1].members, np.sort(np.concatenate([b, d])))


def test_a_cylinder_larger_than_the_plane_it_touches_stays_when_it_does_not_lie_on_it():
    # a pipe of 6 cm lying on the floor, seen from the side (-y): its lowest fifth lies within the floor's
    # inlier distance and touches the floor patch in front of it, which is smaller than the pipe
    angle, along = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 40), np.arange(0.0, 1.0, 0.01))
    pipe = np.column_stack([along.ravel(), -0.06 * np.cos(angle.ravel()), 0.06 + 0.06 * np.sin(angle.ravel())])
    floor = _grid(0.0, 0.3, -0.3, -0.005)
    points, (p, f) = _cloud(pipe, floor)
    assert len(p) > len(f)
    kept = absorb_edges([Piece(_cylinder([0, 0, 0.06], [1, 0, 0], 0.06), p), Piece(_plane([0, 0, 1], 0.0), f)],
                        points, PARAMS)
    assert [k.model.shape for k in kept] == ["cylinder", "plane"]
    np.testing.assert_array_equal(kept[0].members, p)


def _on_sphere(rng, center, radius, n, cap_deg=60.0):
    """n points on the cap of a sphere facing +x (within cap_deg of it)."""
    polar = np.radians(rng.uniform(0.0, cap_deg, n))
    azimuth = rng.uniform(0.0, 2.0 * np.pi, n)
    direction = np.column_stack([np.cos(polar), np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth)])
    return np.asarray(center) + radius * direction


def _sphere_piece(center, radius, members):
    model = Model("sphere", {"center": np.array([center], dtype=float), "radius": np.array([radius])},
                  np.array([True]))
    return Piece(model, members)


def test_a_small_curved_piece_whose_own_model_is_off_is_compared_when_its_points_lie_on_the_larger_surface(rng):
    # 55 points of a 13 cm ball, 1 cm inside its surface (noise its inlier test turned away), whose own fit
    # is 2 cm off-centre: its parameters are not close to the ball's, its points are
    from wba_rules.perception.merging import _candidate_pairs

    params = ExtractionParams()
    ball = _on_sphere(rng, [0.0, 0.0, 0.0], 0.13, 3000)
    fragment = _on_sphere(rng, [0.0, 0.0, 0.0], 0.12, 55, cap_deg=45.0)
    elsewhere = _on_sphere(rng, [0.0, 0.25, 0.0], 0.12, 55, cap_deg=45.0)  # a ball of its own, touching it
    points = np.vstack([ball, fragment, elsewhere])
    pieces = [_sphere_piece([0.0, 0.0, 0.0], 0.13, np.arange(3000)),
              _sphere_piece([0.005, 0.02, 0.007], 0.14, np.arange(3000, 3055)),
              _sphere_piece([0.005, 0.27, 0.007], 0.14, np.arange(3055, 3110))]
    # the fragment's centre is farther from the ball's than twice the inlier distance: the parameters alone
    # would not pair them
    assert np.linalg.norm([0.005, 0.02, 0.007]) > 2 * params.distance_threshold_m
    assert _candidate_pairs(pieces, points, params) == [(0, 1)]


def test_a_small_cylinder_piece_with_a_tilted_axis_is_compared_with_the_cylinder_it_lies_on(rng):
    from wba_rules.perception.merging import _candidate_pairs

    params = ExtractionParams()

    def on_cylinder(x0, n, height):
        angle = rng.uniform(-1.2, 1.2, n)
        return np.column_stack([x0 + 0.05 * np.cos(angle), 0.05 * np.sin(angle), rng.uniform(0.0, height, n)])

    pipe, strip, other = on_cylinder(0.0, 3000, 1.0), on_cylinder(0.0, 60, 0.1), on_cylinder(0.1, 60, 0.1)
    points = np.vstack([pipe, strip, other])

    def piece(point, axis, radius, members):
        axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        return Piece(Model("cylinder", {"point": np.array([point], dtype=float), "axis": axis[None],
                                        "radius": np.array([radius])}, np.array([True])), members)

    tilted = [np.sin(np.radians(35)), 0.0, np.cos(np.radians(35))]  # a short strip's axis, 35 degrees off
    pieces = [piece([0.0, 0.0, 0.5], [0, 0, 1], 0.05, np.arange(3000)),
              piece([0.0, 0.0, 0.05], tilted, 0.06, np.arange(3000, 3060)),
              piece([0.1, 0.0, 0.05], tilted, 0.06, np.arange(3060, 3120))]  # on a parallel pipe touching it
    assert _candidate_pairs(pieces, points, params) == [(0, 1)]


def test_a_round_s_plane_leaning_between_a_tread_and_the_floor_is_refitted_to_each_of_its_clusters():
    """A plane 5.7 degrees off level through the floor (z = 0) at x = 0.2 m and a step's tread (z = 0.1 m) at
    x = 1.2 m holds a strip of each within its 1 cm: two clusters. Each piece's plane is its own strip's: level,
    at the strip's height (stair-perception 0001 with seed 3: a round's plane leaning so between the first tread
    and the floor kept both strips, and the merge made them one plane 5.6 degrees off level at z = 0.07 m)."""
    from wba_rules.perception.extraction import _round_pieces

    rng = np.random.default_rng(0)
    floor, tread = _grid(0.0, 1.0, 0.0, 0.8), _grid(1.2, 1.5, 0.0, 0.8, 0.1)
    points = np.vstack([floor, tread]) + rng.normal(0.0, 0.002, (len(floor) + len(tread), 3)) * [0, 0, 1]
    normal = np.array([-0.1, 0.0, 1.0]) / np.linalg.norm([-0.1, 0.0, 1.0])  # rises 0.1 m over 1 m of x
    leaning = _plane(normal, -normal @ [0.2, 0.0, 0.0])
    inliers = np.flatnonzero(np.abs(points @ normal + leaning.arrays["offset"][0]) <= 0.01)
    n = len(points)
    pieces = _round_pieces(leaning, inliers, points, np.tile([0.0, 0.0, 1.0], (n, 1)), np.full(n, 0.01),
                           np.full(n, 0.002), np.zeros(n, dtype=np.int64), PARAMS, rng)
    assert len(pieces) == 2
    heights = []
    for piece in pieces:
        fitted, offset = piece.model.arrays["normal"][0], piece.model.arrays["offset"][0]
        # level, not the round's 5.7 degrees: within 2 (the inlier slab cuts the noise of a strip 10-20 cm wide)
        assert abs(fitted[2]) > np.cos(np.deg2rad(2.0)), fitted
        x, y = points[piece.members, :2].mean(axis=0)
        heights.append(-(fitted[0] * x + fitted[1] * y + offset) / fitted[2])  # the plane's z over the strip
    assert sorted(heights) == pytest.approx([0.0, 0.1], abs=0.003)


def test_a_round_s_plane_whose_inliers_are_one_cluster_is_kept():
    from wba_rules.perception.extraction import _round_pieces

    points = _grid(0.0, 0.5, 0.0, 0.5)
    n = len(points)
    level = _plane([0.0, 0.0, 1.0], 0.0)
    pieces = _round_pieces(level, np.arange(n), points, np.tile([0.0, 0.0, 1.0], (n, 1)), np.full(n, 0.01),
                           np.full(n, 0.002), np.zeros(n, dtype=np.int64), PARAMS, np.random.default_rng(0))
    assert len(pieces) == 1 and pieces[0].model is level and len(pieces[0].members) == n


def test_a_small_piece_whose_own_plane_leans_is_compared_when_its_centroid_lies_on_the_larger_plane():
    """A 10 x 10 cm piece beside a 1 m floor, its points on the floor's plane, its own plane (fitted to few points)
    leaning 3 degrees: 55 cm away, at the floor's centroid, that plane is 29 mm off, beyond the 2 cm a pair's
    planes may be apart. The smaller piece's centroid is asked of the larger plane, and the two are one floor (the
    table top's far wall kept a 167-point piece so, once a round's clusters each had their own plane)."""
    points, (floor, piece) = _cloud(_grid(0.0, 1.0, 0.0, 0.5), _grid(1.005, 1.1, 0.2, 0.3))
    tilt = np.deg2rad(3.0)
    leaning = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    own = _plane(leaning, -leaning @ points[piece].mean(axis=0))
    pieces = [Piece(_plane([0, 0, 1], 0.0), floor), Piece(own, piece)]
    assert abs(leaning @ points[floor].mean(axis=0) + pieces[1].model.arrays["offset"][0]) > 0.02  # as said above
    assert _groups(pieces, points) == [[0, 1]]


def _line_hidden_by_hand(point, sensor, surface, points, occupancy, params):
    """One line of sight as :func:`_hidden` describes it, sample by sample: nothing beyond the gap within 3 m,
    or a point off ``surface`` in front of it."""
    from wba_rules.perception.ransac import residuals_of

    step, eps = params.voxel_size_m, params.cluster_eps_m
    distance = float(np.linalg.norm(point - sensor))
    direction = (point - sensor) / distance
    behind = point + np.arange(eps, 3.0, step)[:, None] * direction
    if not occupancy.occupied(behind).any():
        return True
    along = np.arange(step, distance, step)
    met = occupancy.lookup(sensor + along[along < distance - eps][:, None] * direction)
    met = met[met >= 0]
    return bool((residuals_of(surface, points[met], np.zeros((len(met), 3)))[0][0] > params.distance_threshold_m).any())

def test_gaps_answered_together_are_hidden_as_each_line_of_sight_says(rng):
    # all the gaps' lines of sight are marched at once, two at a time (a few first): each gap's answer is what its
    # twelve lines say one by one
    from wba_rules.perception.merging import _GAP_SAMPLES, _HIDDEN, _gaps_hidden, _Occupancy

    floor, tilted = _plane([0, 0, 1], 0.0), _plane([0, 0.3, 1], -0.1)
    box = _grid(-0.6, 0.1, 0.0, 0.3)
    box = np.column_stack([box[:, 0], np.full(len(box), 0.45), box[:, 1]])
    below = _grid(-1.5, 0.5, 0.0, 3.0, -0.7, step=0.01)  # only part of the passage has something behind it
    points = np.vstack([_grid(-0.5, 0.5, 0, 0.5), _grid(-0.5, 0.5, 0.8, 1.3), box, below])
    occupancy = _Occupancy(points, 2 * PARAMS.voxel_size_m)
    starts = np.column_stack([rng.uniform(-1.0, 1.0, 60), rng.uniform(0.4, 0.6, 60), np.zeros(60)])
    stops = starts + np.column_stack([rng.uniform(-0.6, 0.6, 60), rng.uniform(0.1, 0.4, 60), np.zeros(60)])
    starts[:3], stops[:3] = SENSOR + [0.0, 0.01, 0.0], SENSOR + [0.01, 0.01, 0.0]  # at the sensor: nothing in front
    surfaces = [floor if k % 3 else tilted for k in range(60)]
    together = _gaps_hidden(starts, stops, surfaces, SENSOR, points, occupancy, PARAMS)
    t = (np.arange(_GAP_SAMPLES) + 0.5) / _GAP_SAMPLES
    one_by_one = []
    for start, stop, surface in zip(starts, stops, surfaces):
        lines = start + t[:, None] * (stop - start)
        near_sensor = np.linalg.norm(lines - SENSOR, axis=1).max() - PARAMS.cluster_eps_m <= PARAMS.voxel_size_m
        hidden = [_line_hidden_by_hand(q, SENSOR, surface, points, occupancy, PARAMS) for q in lines]
        one_by_one.append(not near_sensor and np.mean(hidden) >= _HIDDEN)
    assert together.tolist() == one_by_one
    assert 5 <= together.sum() <= 55 and not together[:3].any()  # both answers, and the gaps at the sensor
