"""Working cells that grow with the noise (wba_rules.perception.cells), and clustering across their sizes."""

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import cdist

from wba_rules.perception.cells import MAX_LEVEL, noise_cells
from wba_rules.perception.clustering import euclidean_clusters
from wba_rules.perception.voxels import voxelize

VOXEL = 0.005
SENSOR = np.zeros(3)


def _frontal_wall(rng, range_m, side_m, spacing_m, sigma_m=0.0):
    """A square wall facing the sensor at ``range_m`` along +y, points on a grid, noise along the rays."""
    u = np.arange(-side_m / 2, side_m / 2, spacing_m)
    x, z = np.meshgrid(u, u)
    points = np.column_stack([x.ravel(), np.full(x.size, range_m), z.ravel()])
    if sigma_m:
        rays = points / np.linalg.norm(points, axis=1, keepdims=True)
        points = points + rays * rng.normal(0.0, sigma_m, (len(points), 1))
    return points


def test_where_twice_the_noise_is_below_the_voxel_edge_the_cells_are_the_voxels():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 0.5, (5000, 3)) + [0, 1, 0]
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), 0.0024), SENSOR, VOXEL)
    assert (cells.level == 0).all()
    np.testing.assert_array_equal(cells.grid.point_voxel, voxels.point_voxel)
    np.testing.assert_array_equal(cells.grid.centers, voxels.centers)


def test_a_noisy_far_wall_is_averaged_on_cells_about_sigma_wide_and_each_cell_is_the_mean_of_its_points():
    rng = np.random.default_rng(1)
    sigma = 0.0125  # 2.5 voxels: level 2 (2 sigma = 2.5 cm), cells 2 cm wide, a gap of 4 cm along a ray ends one
    points = _frontal_wall(rng, 5.0, 1.0, 0.004, sigma)
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), sigma), SENSOR, VOXEL)
    assert set(cells.level.tolist()) == {2}
    # about one cell per 2 x 2 cm of wall (the slab is one cell deep), far fewer than the voxels,
    # which the noise spreads over a slab 20 voxels deep
    assert 2500 <= len(cells.grid.centers) <= 1.1 * 2500 < len(voxels.centers) / 20
    # every input point in one cell, and the cell's point is their mean
    counts = np.bincount(cells.grid.point_voxel, minlength=len(cells.grid.centers))
    assert counts.sum() == len(points) and (counts > 0).all()
    means = np.stack([np.bincount(cells.grid.point_voxel, weights=points[:, k]) for k in range(3)], axis=1)
    np.testing.assert_allclose(cells.grid.centers, means / counts[:, None], atol=1e-12)
    # a cell is made of whole voxels
    np.testing.assert_array_equal(cells.voxel_cell[voxels.point_voxel], cells.grid.point_voxel)
    # averaging takes the noise out along the rays: the cells lie closer to the wall than the points
    assert np.std(cells.grid.centers[:, 1] - 5.0) < 0.5 * np.std(points[:, 1] - 5.0)


def test_a_surface_behind_another_in_the_same_directions_is_cells_of_its_own():
    rng = np.random.default_rng(2)
    # 3 cm behind, in the same directions: more than the 2 cm gap of level 1 along a line of sight
    near = _frontal_wall(rng, 3.045, 0.3, 0.005)
    far = _frontal_wall(rng, 3.075, 0.6, 0.005)
    points = np.concatenate([near, far])
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), 0.006), SENSOR, VOXEL)  # level 1: 1 cm wide
    label = cells.grid.point_voxel
    near_cells, far_cells = set(label[:len(near)].tolist()), set(label[len(near):].tolist())
    assert not near_cells & far_cells
    assert set(cells.level.tolist()) == {1}


def test_levels_stop_at_the_largest():
    points = _frontal_wall(None, 5.0, 0.5, 0.01)
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), 10.0), SENSOR, VOXEL)
    assert set(cells.level.tolist()) == {MAX_LEVEL}


def test_cells_know_their_voxels():
    rng = np.random.default_rng(3)
    points = _frontal_wall(rng, 4.0, 0.6, 0.004, 0.02)
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), 0.02), SENSOR, VOXEL)
    chosen = np.array([0, 5, 17])
    np.testing.assert_array_equal(cells.voxels_of(chosen), np.flatnonzero(np.isin(cells.voxel_cell, chosen)))


@pytest.mark.parametrize("seed", range(4))
def test_clusters_across_levels_join_every_pair_closer_than_the_coarser_distance(seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 2.0, (300, 3))
    level = rng.integers(0, 3, len(points))
    eps = 0.03
    labels = euclidean_clusters(points, eps, level)
    # closed form of the guarantee: points closer than eps * 2 ** (the larger of their levels) share a cluster
    reach = eps * 2.0 ** np.maximum(level[:, None], level[None, :])
    close = cdist(points, points) < reach
    i, j = np.nonzero(close)
    assert (labels[i] == labels[j]).all()
    # and nothing is joined across more than the grid's reach, 2 sqrt(3) of the coarser distance: each
    # cluster lies within one cluster of single linkage at that reach
    linked = cdist(points, points) <= 2 * np.sqrt(3) * eps * 2.0 ** np.maximum(level[:, None], level[None, :])
    _, single = connected_components(csr_matrix(linked), directed=False)
    for cluster in range(labels.max() + 1):
        assert len(set(single[labels == cluster].tolist())) == 1
    assert labels.max() > 0  # the reach is short enough to leave several clusters


def test_clusters_at_level_zero_are_as_at_one_distance():
    # two blobs of 3 points per cm^3: each is one cluster at 2 cm (300 points in a 10 cm cube left some a point
    # alone farther than that from all the others, which single linkage leaves alone too)
    rng = np.random.default_rng(5)
    points = np.concatenate([rng.uniform(0, 0.1, (3000, 3)), rng.uniform(0.5, 0.6, (2000, 3))])
    np.testing.assert_array_equal(euclidean_clusters(points, 0.02, np.zeros(len(points), dtype=np.int64)),
                                  euclidean_clusters(points, 0.02))
    assert euclidean_clusters(points, 0.02).max() == 1


@pytest.mark.parametrize("seed", range(6))
def test_points_along_an_axis_are_clustered_as_single_linkage_wherever_the_grid_falls(seed):
    """Gaps of 0.9 and 1.1 times the distance along x, shifted off the grid at random: the clusters are single
    linkage's, pairs 0.9 apart (the closed form). Touching cubes hold points up to twice their edge apart along an
    axis; linked as cubes, each gap of 1.1 that two touching cubes straddle was closed."""
    rng = np.random.default_rng(seed)
    eps = 0.02
    x = np.concatenate([[0.0], np.cumsum(np.tile([0.9, 1.1], 20))[:-1]]) * eps
    points = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)]) + rng.uniform(-1.0, 1.0, 3)
    labels = euclidean_clusters(points, eps)
    assert labels.max() + 1 == 20
    assert (labels[0::2] == labels[1::2]).all()


@pytest.mark.parametrize("seed", range(6))
def test_two_sheets_in_one_plane_a_gap_apart_stay_two_wherever_the_grid_falls(seed):
    """Two 30 x 30 cm sheets of points 5 mm apart in one plane, their corners 3 cm apart across a diagonal (one
    and a half times the distance), turned and shifted at random: each sheet is one cluster and the two stay two.
    A box's side and a pillar's face behind it, flush in one plane 8 cm apart at NYU's 8 cm distance, were one
    cluster with some seeds: cubes that touch at a corner hold points 2 sqrt(3) edges apart."""
    rng = np.random.default_rng(seed)
    eps = 0.02
    u, v = np.meshgrid(np.arange(0.0, 0.3, 0.005), np.arange(0.0, 0.3, 0.005))
    sheet = np.column_stack([u.ravel(), v.ravel()])
    corner = 0.3 - 0.005 + 1.5 * eps / np.sqrt(2.0)
    flat = np.concatenate([sheet, sheet + corner])
    turn = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    points = np.column_stack([flat, np.zeros(len(flat))]) @ turn.T + rng.uniform(-1.0, 1.0, 3)
    labels = euclidean_clusters(points, eps)
    assert len(set(labels[:len(sheet)].tolist())) == 1 and len(set(labels[len(sheet):].tolist())) == 1
    assert labels[0] != labels[-1]


def test_points_a_coarse_cell_apart_are_one_cluster_only_at_that_cells_level():
    # a row of points 5 cm apart: separate at 2 cm, one cluster when their cells are 4 x 2 cm
    points = np.column_stack([np.arange(10) * 0.05, np.zeros(10), np.zeros(10)])
    assert euclidean_clusters(points, 0.02).max() == 9
    assert euclidean_clusters(points, 0.02, np.full(10, 2)).max() == 0
    # a fine point next to a coarse one joins it; the fine points' own gaps stay open
    level = np.array([2] + [0] * 9)
    labels = euclidean_clusters(points, 0.02, level)
    assert labels[0] == labels[1]
    # beyond the coarse cell's reach (2 sqrt(3) x 8 cm) the fine points stay apart, and apart from it
    assert len(set(labels[6:].tolist())) == 4 and labels[0] not in labels[6:]


def test_a_cell_takes_the_most_common_part_of_its_voxels_and_parts_are_numbered_largest_first():
    from wba_rules.perception.segmentation import _by_size, _most_common

    parts = np.array([3, 3, 1, -1, -1, 0, 1, 1, 2])
    cell = np.array([0, 0, 0, 1, 1, 1, 2, 2, 3])  # cell 3 is one voxel of part 2; cell 4 has no voxel
    np.testing.assert_array_equal(_most_common(parts, cell, 5), [3, -1, 1, 2, -1])
    np.testing.assert_array_equal(_most_common(np.array([2, 1]), np.array([0, 0]), 1), [1])  # a tie: the smaller
    np.testing.assert_array_equal(_by_size(np.array([5, 5, -1, 2, 5, 2, 9])), [0, 0, -1, 1, 0, 1, 2])


def test_a_cloud_sparser_than_its_noise_keeps_its_voxels():
    # points 3 cm apart: a cell 1-2 cm wide would hold one of them, and average nothing
    rng = np.random.default_rng(6)
    points = _frontal_wall(rng, 5.0, 1.0, 0.03, 0.0125)
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), 0.0125), SENSOR, VOXEL)
    assert (cells.level == 0).all() and len(cells.grid.centers) == len(voxels.centers)
    # the same noise on a wall ten times as dense is averaged on cells
    dense = _frontal_wall(rng, 5.0, 1.0, 0.003, 0.0125)
    voxels = voxelize(dense, VOXEL)
    assert (noise_cells(dense, voxels, np.full(len(voxels.centers), 0.0125), SENSOR, VOXEL).level == 2).all()


def test_cells_are_as_wide_near_and_far_when_the_noise_is():
    # constant noise (a time-of-flight sensor, a synthetic scene): one level spans every range, and a cell is
    # one to two widths wide in each octave of range, not four times wider at 4 m than at 1 m
    rng = np.random.default_rng(7)
    near = _frontal_wall(rng, 1.0, 0.5, 0.003, 0.0125) + [-1.0, 0, 0]
    far = _frontal_wall(rng, 4.0, 0.5, 0.003, 0.0125) + [1.0, 0, 0]
    points = np.concatenate([near, far])
    voxels = voxelize(points, VOXEL)
    cells = noise_cells(points, voxels, np.full(len(voxels.centers), 0.0125), SENSOR, VOXEL)
    label = cells.grid.point_voxel
    per_wall = [len(set(label[:len(near)].tolist())), len(set(label[len(near):].tolist()))]
    # 0.25 m^2 each, cells 2 to 4 cm wide: 156 to 625 of them, on both walls
    assert all(156 <= n <= 625 for n in per_wall), per_wall


def test_a_noisy_far_wall_is_one_plane_of_its_true_area_from_far_fewer_working_points():
    from wba_rules.input import cloud_from_array, world_frame
    from wba_rules.perception.extraction import extract_primitives

    rng = np.random.default_rng(8)
    # 1.5 x 1.5 m, 5 m away, 1.5 cm of noise along the rays (a Kinect-class sensor's at that range)
    points = _frontal_wall(rng, 5.0, 1.5, 0.005, 0.015)
    cloud = cloud_from_array(points, sensor_origin=SENSOR)
    found = extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    walls = [p for p in found.primitives if p.type == "plane" and p.inlier_count > len(points) / 2]
    assert len(walls) == 1, [(p.type, p.inlier_count) for p in found.primitives]
    wall = walls[0]
    assert abs(wall.normal[1]) > np.cos(np.radians(2))
    # its area is counted on the voxels: on the 2-4 cm cells, a 1 cm area grid would see a quarter of it
    assert wall.area == pytest.approx(1.5 * 1.5, rel=0.1)
    assert found.voxels < len(points) / 10


@pytest.mark.parametrize("largest_line", [50, 2**62])
def test_voxels_are_ordered_by_line_of_sight_then_range_as_lexsort_orders_them(largest_line):
    """The one-sort order of the runs along each line of sight, against NumPy's lexsort, with lines and ranges
    that repeat (exactly equal ranges on one line may come in either order: the runs are the same). A line
    number too large for the combined key takes lexsort itself."""
    from wba_rules.perception.cells import _by_line_then_range

    rng = np.random.default_rng(5)
    lateral = rng.integers(0, 50, 4000)
    lateral[-1] = largest_line
    ranges = np.round(rng.uniform(1.0, 2.0, 4000), 2)  # a hundred distinct values: many ties
    order = _by_line_then_range(lateral, ranges)
    expected = np.lexsort((ranges, lateral))
    assert sorted(order.tolist()) == list(range(4000))
    np.testing.assert_array_equal(lateral[order], lateral[expected])
    np.testing.assert_array_equal(ranges[order], ranges[expected])
    assert len(_by_line_then_range(lateral[:0], ranges[:0])) == 0


@pytest.mark.parametrize("seed", range(2))
def test_strips_across_a_change_of_cell_size_are_one_cluster_each(seed, monkeypatch):
    """Sixty strips 3 cm wide and 25 cm apart, each 40 cm long across x = 1 m, where the cells double (level 0
    before, 1 after: as along a floor whose cells coarsen with the range), points 5 mm apart: each strip is one
    cluster, which only a link across the change of level joins, and no two strips are one (their gap is beyond
    the grid's reach, 2 sqrt(3) of the coarser distance). Looking each coarser cube's neighbours up once for all
    the finer cubes in it (as here: 1,500 cubes of level 0) gives the clusters that looking them up cube by cube
    gives."""
    import wba_rules.perception.clustering as clustering

    rng = np.random.default_rng(seed)
    eps = 0.02
    x, y = np.meshgrid(np.arange(0.8, 1.2, 0.005), np.arange(0.0, 0.03, 0.005))
    strip = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    points = np.concatenate([strip + [0.0, 0.25 * k, 0.0] for k in range(60)])
    points = points + rng.uniform(-0.001, 0.001, points.shape) + rng.uniform(-1.0, 1.0, 3) * [0.0, 1.0, 1.0]
    level = (points[:, 0] >= 1.0).astype(np.int64)
    labels = euclidean_clusters(points, eps, level)
    strips = np.repeat(np.arange(60), len(strip))
    assert labels.max() + 1 == 60
    assert all(len(set(labels[strips == k].tolist())) == 1 for k in range(60))
    monkeypatch.setattr(clustering, "_DISTINCT_FROM", 10**9)
    np.testing.assert_array_equal(euclidean_clusters(points, eps, level), labels)
