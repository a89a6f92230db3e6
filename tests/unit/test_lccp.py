"""LCCP segmentation: expected segments from geometry one can check by eye, not from a previous run.

The clouds are built here in closed form (planes, boxes, a sphere) or come from make_room and the
bundled real table-top scan. Each is single-view: only surfaces that face the sensor are sampled,
because LCCP's convexity test needs normals that point out of the surface, toward the viewer.
"""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.errors import CloudError, ParameterError
from wba_rules.input import load_cloud
from wba_rules.params import describe_params
from wba_rules.perception.fitting import fit_plane
from wba_rules.perception.lccp import (LCCPParams, adjusted_rand_index, edge_convexity, k_convex, lccp,
                                       lccp_segments, median_spacing, merge_small_segments)
from wba_rules.perception.synthetic import make_room

# 4 mm between points with 0.5 mm of noise along the normal: about a Kinect at 2 m, seen with the
# default 7.5 mm voxels.
SPACING_M = 0.004
NOISE_M = 0.0005
# A segment "is" a surface when it holds this share of the surface's points. The rest are slivers
# along concave seams: voxel normals there are fitted across the seam, so a row of supervoxels along
# it leans more than the concavity tolerance from both sides. PCL leaves them too (on the two-box
# scene below its low box keeps 92% of its points, ours 94%).
MOST = 0.9


def rectangle(rng: np.random.Generator, origin, u, v) -> np.ndarray:
    """Points on ``origin + s u + t v``, s, t in [0, 1], on a grid of SPACING_M, with noise along the normal."""
    origin, u, v = (np.asarray(a, dtype=np.float64) for a in (origin, u, v))
    nu, nv = max(2, int(np.linalg.norm(u) / SPACING_M)), max(2, int(np.linalg.norm(v) / SPACING_M))
    s, t = np.meshgrid((np.arange(nu) + 0.5) / nu, (np.arange(nv) + 0.5) / nv, indexing="ij")
    normal = np.cross(u, v) / np.linalg.norm(np.cross(u, v))
    points = origin + s.reshape(-1, 1) * u + t.reshape(-1, 1) * v
    return points + rng.normal(0.0, NOISE_M, (len(points), 1)) * normal


def box(rng: np.random.Generator, low, high, sensor, hidden=()) -> np.ndarray:
    """The faces of the box [low, high] that face ``sensor`` (never the bottom, which stands on something),
    without the points within 1 mm of a box in ``hidden`` (faces pressed against a neighbour)."""
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    faces = []
    for axis in range(3):
        for corner, outward in ((low, -1.0), (high, 1.0)):
            centre = (low + high) / 2
            centre[axis] = corner[axis]
            if (axis == 2 and outward < 0) or outward * (sensor[axis] - centre[axis]) <= 0:
                continue
            a, b = (k for k in range(3) if k != axis)
            origin = low.copy()
            origin[axis] = corner[axis]
            u, v = np.zeros(3), np.zeros(3)
            u[a], v[b] = high[a] - low[a], high[b] - low[b]
            faces.append(rectangle(rng, origin, u, v))
    points = np.vstack(faces)
    for other_low, other_high in hidden:
        inside = np.all((points > np.asarray(other_low) - 1e-3) & (points < np.asarray(other_high) + 1e-3), axis=1)
        points = points[~inside]
    return points


def floor(rng: np.random.Generator, half_m: float, footprints=()) -> np.ndarray:
    """The square z = 0, |x|, |y| <= half_m, without what stands on it (the (low, high) footprints)."""
    points = rectangle(rng, [-half_m, -half_m, 0.0], [2 * half_m, 0, 0], [0, 2 * half_m, 0])
    for low, high in footprints:
        under = np.all((points[:, :2] > np.asarray(low)[:2]) & (points[:, :2] < np.asarray(high)[:2]), axis=1)
        points = points[~under]
    return points


def majority(labels: np.ndarray) -> tuple[int, float]:
    """The most common label and its share."""
    values, counts = np.unique(labels, return_counts=True)
    best = int(np.argmax(counts))
    return int(values[best]), counts[best] / len(labels)


def segment_parts(parts: list[np.ndarray], sensor, params: LCCPParams | None = None) -> list[tuple[int, float]]:
    """The majority label and its share for each part, segmented together."""
    labels = lccp_segments(np.vstack(parts), params=params, sensor=np.asarray(sensor, dtype=np.float64))
    bounds = np.cumsum([0] + [len(p) for p in parts])
    return [majority(labels[bounds[k]:bounds[k + 1]]) for k in range(len(parts))]


SENSOR = np.array([0.9, -1.1, 1.2])  # above and in front of the objects at the origin, looking down at them


# --------------------------------------------------------------------------- geometry


def test_a_box_on_a_floor_is_one_segment_apart_from_the_floor():
    """Catches a flipped convexity sign (the box would split at its convex edges and join the floor)."""
    rng = np.random.default_rng(0)
    low, high = [-0.15, -0.15, 0.0], [0.15, 0.15, 0.3]
    (floor_label, floor_share), (box_label, box_share) = segment_parts(
        [floor(rng, 0.5, [(low, high)]), box(rng, low, high, SENSOR)], SENSOR)
    assert floor_label != box_label
    assert floor_share >= MOST and box_share >= MOST


def test_each_visible_face_of_a_box_is_in_the_box_segment():
    """The three faces seen meet at convex edges: one segment, not three (a cut at convex edges would split them)."""
    rng = np.random.default_rng(1)
    low, high = np.array([-0.15, -0.15, 0.0]), np.array([0.15, 0.15, 0.3])
    top = rectangle(rng, [low[0], low[1], high[2]], [0.3, 0, 0], [0, 0.3, 0])
    front = rectangle(rng, low, [0.3, 0, 0], [0, 0, 0.3])                        # y = -0.15, faces -y
    side = rectangle(rng, [high[0], low[1], 0.0], [0, 0.3, 0], [0, 0, 0.3])       # x = +0.15, faces +x
    results = segment_parts([top, front, side], SENSOR)
    assert len({label for label, _ in results}) == 1
    assert all(share >= MOST for _, share in results)


def test_two_boxes_side_by_side_are_two_segments():
    """A tall and a low box pressed together meet along concave seams only: two segments, and the floor a third."""
    rng = np.random.default_rng(2)
    tall = ([-0.3, 0.0, 0.0], [0.0, 0.3, 0.3])
    low = ([0.0, 0.05, 0.0], [0.25, 0.3, 0.2])  # set back 5 cm: its front is not flush with the tall box's
    parts = [floor(rng, 0.6, [tall, low]), box(rng, *tall, SENSOR, hidden=[low]), box(rng, *low, SENSOR, hidden=[tall])]
    results = segment_parts(parts, SENSOR)
    assert len({label for label, _ in results}) == 3
    assert all(share >= MOST for _, share in results)


def test_a_ball_lying_on_a_plane_is_apart_from_it():
    """A sphere is convex everywhere and meets its support along a concave ring."""
    rng = np.random.default_rng(3)
    radius = 0.1
    direction = rng.normal(size=(int(4 * np.pi * radius**2 / SPACING_M**2), 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    ball = np.array([0.0, 0.0, radius]) + (radius + rng.normal(0, NOISE_M, len(direction)))[:, None] * direction
    ball = ball[np.einsum("ij,ij->i", direction, SENSOR - ball) > 0]  # the cap the sensor sees
    (plane_label, plane_share), (ball_label, ball_share) = segment_parts([floor(rng, 0.4), ball], SENSOR)
    assert plane_label != ball_label
    assert plane_share >= MOST and ball_share >= MOST


def test_a_single_plane_is_one_segment():
    labels = lccp_segments(rectangle(np.random.default_rng(4), [-0.4, -0.4, 0], [0.8, 0, 0], [0, 0.8, 0]),
                           sensor=SENSOR)
    assert set(labels.tolist()) == {0}


def _l_shape(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A floor (z = 0, x >= 0) and a wall (x = 0, z >= 0) meeting along the y axis."""
    return (rectangle(rng, [0, -0.3, 0], [0.6, 0, 0], [0, 0.6, 0]),
            rectangle(rng, [0, -0.3, 0], [0, 0.6, 0], [0, 0, 0.6]))


def test_a_wall_on_a_floor_seen_from_the_room_is_two_segments():
    """Seen from inside (x, z > 0) the corner is concave: floor and wall apart."""
    (floor_label, floor_share), (wall_label, wall_share) = segment_parts(
        list(_l_shape(np.random.default_rng(5))), [1.0, 0.0, 1.0])
    assert floor_label != wall_label
    assert floor_share >= MOST and wall_share >= MOST


def test_the_same_corner_seen_from_outside_is_one_segment():
    """The same points seen from x, z < 0 are a convex edge (a table's top and front): one segment.

    Only the sensor changed, so this pins both the convexity sign and the normals' orientation.
    """
    labels = lccp_segments(np.vstack(_l_shape(np.random.default_rng(5))), sensor=np.array([-1.0, 0.0, -1.0]))
    assert set(labels.tolist()) == {0}


def test_given_normals_are_used_as_given():
    """Normals passed in decide convexity: the room-side normals of the corner split it, the outside ones do not."""
    floor_points, wall_points = _l_shape(np.random.default_rng(6))
    points = np.vstack([floor_points, wall_points])
    inward = np.vstack([np.tile([0.0, 0.0, 1.0], (len(floor_points), 1)),   # the floor's, up into the room
                        np.tile([1.0, 0.0, 0.0], (len(wall_points), 1))])   # the wall's, out into the room
    # The sensor is on the outside: estimated normals would face it, so only the given ones can split the corner.
    outside = np.array([-1.0, 0.0, -1.0])
    split = lccp_segments(points, inward, sensor=outside)
    assert majority(split[:len(floor_points)])[0] != majority(split[len(floor_points):])[0]
    assert set(lccp_segments(points, -inward, sensor=outside).tolist()) == {0}


def test_make_room_objects_are_apart_from_what_they_touch():
    """The ray-cast room: the box's faces are one segment; the floor, the box, the mug on it, the pipe lying
    against it, the pole and the ball each their own."""
    scene = make_room(0, noise_m=0.002)
    labels = lccp_segments(scene.points, sensor=scene.sensor)
    of = {truth.name: majority(labels[scene.labels == k]) for k, truth in enumerate(scene.truths)}
    box_faces = [name for name in of if name.startswith("box ")]
    assert len(box_faces) >= 2 and len({of[name][0] for name in box_faces}) == 1
    objects = ["floor", box_faces[0], "mug", "pipe", "pole", "ball"]
    assert len({of[name][0] for name in objects}) == len(objects), of
    assert all(of[name][1] >= 0.8 for name in objects), of  # the mug is small: 300 points, a fifth on its rim


# --------------------------------------------------------------------------- edge tests


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _edge(x_i, n_i, x_j, n_j, **params) -> bool:
    convex, _ = edge_convexity(np.array([x_i, x_j], dtype=np.float64), np.array([_unit(n_i), _unit(n_j)]),
                               np.array([[0, 1]]), LCCPParams(**params))
    return bool(convex[0])


def test_a_ridge_is_convex_and_a_valley_is_not():
    """Two patches tilted 45 degrees: normals leaning apart (a roof seen from above) are convex, leaning
    together (a valley) concave; both ways round, since an edge has no direction."""
    ridge = ([-0.015, 0, 0], [-1, 0, 1], [0.015, 0, 0], [1, 0, 1])
    valley = ([-0.015, 0, 0], [1, 0, 1], [0.015, 0, 0], [-1, 0, 1])
    assert _edge(*ridge) and _edge(*ridge[2:], *ridge[:2])
    assert not _edge(*valley) and not _edge(*valley[2:], *valley[:2])


def test_a_slight_valley_joins_within_the_concavity_tolerance():
    """Normals 6 degrees apart leaning together: concave, but within the 10 degree default."""
    tilt = np.tan(np.radians(3.0))
    args = ([-0.03, 0, 0], [tilt, 0, 1], [0.03, 0, 0], [-tilt, 0, 1])
    assert _edge(*args, smoothness_check=False)
    assert not _edge(*args, smoothness_check=False, concavity_tolerance_deg=5.0)


def test_the_sanity_criterion_follows_the_sigmoid_of_stein_et_al():
    """Normals 30 degrees apart about the x axis: their intersection line runs along x. The sigmoid gives
    60 / (1 + exp(-0.25 * (30 - 25))) = 46.6 degrees: patches side by side along a direction 40 degrees
    off that line are cut, 55 degrees off are kept, and with the criterion off both are convex."""
    s, c = np.sin(np.radians(15)), np.cos(np.radians(15))
    n_i, n_j = [0, s, c], [0, -s, c]  # (n_i - n_j) . d = 2 s d_y > 0 for d_y > 0: convex by the sign

    def d(angle_deg: float) -> list[float]:
        return [0.03 * np.cos(np.radians(angle_deg)), 0.03 * np.sin(np.radians(angle_deg)), 0.0]

    assert not _edge(d(40), n_i, [0, 0, 0], n_j, smoothness_check=False)
    assert _edge(d(55), n_i, [0, 0, 0], n_j, smoothness_check=False)
    assert _edge(d(40), n_i, [0, 0, 0], n_j, smoothness_check=False, sanity_criterion=False)


def test_the_smoothness_check_cuts_a_step_between_parallel_patches():
    """Parallel patches 3 cm apart: a 1 cm step is cut; 0.5 mm (under 0.1 voxel = 0.75 mm) is one surface."""
    assert not _edge([0, 0, 0], [0, 0, 1], [0.03, 0, 0.01], [0, 0, 1])
    assert _edge([0, 0, 0], [0, 0, 1], [0.03, 0, 0.0005], [0, 0, 1])
    assert _edge([0, 0, 0], [0, 0, 1], [0.03, 0, 0.01], [0, 0, 1], smoothness_check=False)


def test_k_convexity_keeps_edges_with_enough_convex_common_neighbours():
    """Triangle 0-1-2 plus a tail 2-3, all convex: with k = 1 each triangle edge has a common neighbour
    and the tail has none; k = 0 keeps everything."""
    edges = np.array([[0, 1], [0, 2], [1, 2], [2, 3]])
    convex = np.ones(4, dtype=bool)
    assert k_convex(edges, convex, 4, 1).tolist() == [True, True, True, False]
    assert k_convex(edges, convex, 4, 0).tolist() == [True] * 4
    # The common neighbour must be joined by convex edges to both ends.
    assert k_convex(edges, np.array([True, False, True, True]), 4, 1).tolist() == [False, False, False, False]


def test_small_segments_join_their_largest_neighbour_repeatedly():
    """Path 0-1-2-3-4-5-6 in segments A A A A B C C: B (1) joins A (4), its larger neighbour; then C (2)
    borders A (5) and joins it. With min size 1 only B moves."""
    segment = np.array([0, 0, 0, 0, 1, 2, 2])
    edges = np.array([[k, k + 1] for k in range(6)])
    assert len(set(merge_small_segments(segment, edges, 3).tolist())) == 1
    once = merge_small_segments(segment, edges, 1)
    assert once[4] == once[0] and once[5] == once[6] != once[0]
    assert merge_small_segments(segment, edges, 0).tolist() == segment.tolist()


# --------------------------------------------------------------------------- contract


def test_labels_are_deterministic_complete_and_ranked_by_size():
    rng = np.random.default_rng(7)
    low, high = [-0.15, -0.15, 0.0], [0.15, 0.15, 0.3]
    points = np.vstack([floor(rng, 0.5, [(low, high)]), box(rng, low, high, SENSOR)])
    points = points[rng.permutation(len(points))]
    first = lccp(points, sensor=SENSOR)
    again = lccp(points.copy(), sensor=SENSOR)
    assert np.array_equal(first.labels, again.labels)
    assert first.labels.dtype == np.int64 and first.labels.shape == (len(points),)
    assert first.labels.min() >= -1
    sizes = np.bincount(first.labels[first.labels >= 0])
    assert (sizes > 0).all() and (np.diff(sizes) <= 0).all()
    # The supervoxel view agrees with the point labels.
    svx = first.supervoxels
    has = svx.point_labels >= 0
    assert np.array_equal(first.segment_of_supervoxel[svx.point_labels[has]], first.labels[has])
    assert (svx.edges[:, 0] < svx.edges[:, 1]).all() and first.convex.shape == first.joined.shape == (len(svx.edges),)


def test_an_isolated_point_is_dropped_with_minus_one():
    points = np.vstack([rectangle(np.random.default_rng(8), [-0.2, -0.2, 0], [0.4, 0, 0], [0, 0.4, 0]),
                        [[2.0, 2.0, 2.0]]])
    labels = lccp_segments(points, sensor=SENSOR)
    assert labels[-1] == -1 and (labels[:-1] == 0).all()


def test_no_points_give_no_labels():
    assert lccp_segments(np.zeros((0, 3))).shape == (0,)


_INVALID = [(spec["name"], bad) for spec in describe_params(LCCPParams) for bad in spec["constraint"].invalid_values()]


@pytest.mark.parametrize("name, bad", _INVALID, ids=[f"{n}={b!r}" for n, b in _INVALID])
def test_out_of_range_parameters_are_refused_in_one_line_naming_them(name, bad):
    with pytest.raises(ParameterError, match=f"The '{name}' parameter must be") as caught:
        LCCPParams(**{name: bad})
    assert "\n" not in str(caught.value)


def test_seeds_closer_than_two_voxels_are_refused():
    with pytest.raises(ParameterError, match="'seed_m'.*at least 2 times 'voxel_m'"):
        LCCPParams(voxel_m=0.01, seed_m=0.015)


def test_scaling_to_a_point_spacing_keeps_the_seed_to_voxel_ratio():
    scaled = LCCPParams().scaled_to_spacing(0.005)
    assert scaled.voxel_m == pytest.approx(0.02) and scaled.seed_m == pytest.approx(0.08)
    with pytest.raises(ParameterError):
        LCCPParams().scaled_to_spacing(0.0)


def test_median_spacing_of_a_grid_is_its_step():
    xy = np.stack(np.meshgrid(np.arange(50) * 0.01, np.arange(40) * 0.01), axis=-1).reshape(-1, 2)
    assert median_spacing(np.column_stack([xy, np.zeros(len(xy))])) == pytest.approx(0.01)


def test_nan_points_are_refused_with_a_cloud_error():
    points = np.zeros((10, 3))
    points[3, 1] = np.nan
    with pytest.raises(CloudError, match="1 of 10 points have NaN or infinite coordinates"):
        lccp(points)


def test_mismatched_normals_are_refused():
    with pytest.raises(CloudError, match="normals of shape"):
        lccp(np.zeros((10, 3)), np.zeros((9, 3)))


def test_adjusted_rand_index_by_hand():
    """Identical partitions under other names score 1; the 2x2 table [[2, 1], [0, 2]] gives the textbook value."""
    assert adjusted_rand_index([0, 0, 1, 1, 2], [5, 5, 7, 7, 9]) == pytest.approx(1.0)
    # n = 5; pairs within cells 1 + 0 + 0 + 1 = 2; rows C(3,2) + C(2,2) = 4; columns C(2,2) + C(3,2) = 4;
    # expected 4 * 4 / 10 = 1.6; ARI = (2 - 1.6) / (4 - 1.6) = 1/6.
    assert adjusted_rand_index([0, 0, 0, 1, 1], [0, 0, 1, 1, 1]) == pytest.approx(1 / 6)


# --------------------------------------------------------------------------- real scan


@pytest.mark.realdata
def test_the_mug_on_the_real_table_top_is_apart_from_the_table(data_dir):
    """PCL's Kinect view of a mug on a desk: the table top and the mug standing on it are different segments.

    The table plane is fitted to the bottom rows of the image, which show only the desk. Within the
    mug's body in the image (found by eye: columns 320-440, rows 230-390) the points 3-12 cm above
    that plane are the mug, those within 5 mm of it the desk around it.
    """
    cloud = load_cloud(data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd")
    rows, cols = np.divmod(cloud.source_indices, cloud.width)
    desk = cloud.points[rows >= 420]
    plane = fit_plane(desk)
    side = 1.0 if plane.normal @ (cloud.sensor_origin_m - desk.mean(axis=0)) > 0 else -1.0
    height = side * (cloud.points @ plane.normal + plane.offset)
    window = (cols >= 320) & (cols <= 440) & (rows >= 230) & (rows <= 390)
    mug = window & (height > 0.03) & (height < 0.12)
    table = window & (np.abs(height) < 0.005)
    assert mug.sum() > 5000 and table.sum() > 1000  # the regions are what the docstring says
    labels = lccp_segments(cloud.points, sensor=cloud.sensor_origin_m)
    table_label, table_share = majority(labels[table])
    assert table_label == 0 and table_share >= 0.9  # the desk is the largest segment
    mug_label, _ = majority(labels[mug])
    assert mug_label != table_label
    assert np.mean(labels[mug] == table_label) < 0.05
