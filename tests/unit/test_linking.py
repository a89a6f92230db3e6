"""The clustering distances from how the points were sampled (wba_rules.perception.linking)."""

from __future__ import annotations

import numpy as np
import pytest

import wba_rules.perception.linking as linking_module
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception import ExtractionParams, extract_primitives
from wba_rules.perception.cells import MAX_LEVEL
from wba_rules.perception.linking import linking, ray_spacing, sampling_levels
from wba_rules.perception.segmentation import working_cloud

FOCAL = 500.0


def _floor_image(height_m: float = 1.2, width: int = 320, rows: int = 240, pitch_deg: float = 20.0):
    """A camera ``height_m`` above an endless floor, pitched down by ``pitch_deg``, focal length FOCAL pixels, in
    the camera's optical frame (z forward, y down): each pixel's ray meets the floor once or never (NaN)."""
    u, v = np.meshgrid(np.arange(width) - (width - 1) / 2, np.arange(rows) - (rows - 1) / 2)
    rays = np.column_stack([u.ravel() / FOCAL, v.ravel() / FOCAL, np.ones(u.size)])
    pitch = np.deg2rad(pitch_deg)
    # the floor's up in the camera frame: -y turned by the pitch about x
    up = np.array([0.0, -np.cos(pitch), -np.sin(pitch)])
    along = rays @ -up
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(along > 1e-3, height_m / along, np.nan)
    points = rays * t[:, None]
    points[~(t < 12.0)] = np.nan  # the floor out to 12 m
    return points, up


def test_the_angle_between_neighbouring_pixels_is_the_focal_length_s():
    """Rays one pixel apart at the image's middle are atan(1 / f) apart, and toward a corner (u, v) pixels off it
    closer, by 1 / (1 + (u^2 + v^2) / f^2) at most (the closed form): the median lies between. An organized cloud
    measures it between adjacent pixels, an unorganized one between nearest rays."""
    points, _ = _floor_image()
    organized = cloud_from_array(points, image_shape=(240, 320))
    loose = cloud_from_array(points)
    middle = np.arctan(1.0 / FOCAL)
    corner = middle / (1.0 + (160.0**2 + 120.0**2) / FOCAL**2)
    rng = np.random.default_rng(0)
    for measured in (ray_spacing(organized.points, np.zeros(3), organized.source_indices, organized.width, rng),
                     ray_spacing(loose.points, np.zeros(3), loose.source_indices, None, rng)):
        assert corner <= measured <= middle * 1.001


@pytest.mark.parametrize("range_m, incidence_deg, expected", [(1.0, 0.0, 0), (4.0, 0.0, 0), (4.0, 73.0, 2),
                                                               (6.0, 80.0, 3), (6.0, 89.0, 3)])
def test_a_point_s_level_reaches_twice_its_rows_spacing(range_m, incidence_deg, expected):
    """Rows of rays 2 mrad apart meet a surface at incidence phi and range r ``r 0.002 / cos(phi)`` apart; the level
    is the smallest L with 2 cm x 2**L at least twice that, by hand: 4 and 16 mm need 0; at 4 m and 73 degrees
    27.4 mm apart, 54.7 mm needs 80 mm, L = 2; at 6 m and 80 degrees 69 mm apart, 138 mm needs 160 mm, L = 3;
    beyond 80 degrees as at 80."""
    phi = np.deg2rad(incidence_deg)
    normal = np.array([[0.0, np.sin(phi), -np.cos(phi)]])  # the ray runs along +z
    assert sampling_levels(np.array([[0.0, 0.0, range_m]]), normal, np.zeros(3), 0.002, 0.02)[0] == expected


def test_a_sparse_random_cloud_links_at_its_sixth_neighbour():
    """2000 random points on a square metre, flat: 3 cm from their sixth nearest at the median (a Poisson
    process: the count within r is Poisson with mean 2000 pi r^2, at least 6 half the time for r = 3.0 cm), one
    plane at that distance; at 2 cm they are many clusters."""
    rng = np.random.default_rng(4)
    points = np.column_stack([rng.uniform(-0.5, 0.5, (2000, 2)), np.full(2000, 1.0)])
    cloud = cloud_from_array(points, sensor_origin=np.zeros(3))
    result = extract_primitives(cloud, ExtractionParams(), frame=world_frame(cloud, up=[0, 0, -1]), rng=0)
    assert result.params.cluster_eps_m == pytest.approx(0.030, abs=0.003)
    planes = [p for p in result.primitives if p.type == "plane"]
    assert planes and max(p.inlier_count for p in planes) > 1800


def test_a_floor_seen_obliquely_without_noise_is_one_plane(monkeypatch):
    """A floor 1.2 m below a camera pitched 20 degrees down, out to 12 m, no noise: its rows of pixels lie 2.5 cm
    apart at 4 m and 8 cm at 8 m. One plane to the horizon, the farthest rows included; with the distance left at
    2 cm (no linking by the sampling) its far rows fall apart from it."""
    points, _ = _floor_image()
    cloud = cloud_from_array(points, image_shape=(240, 320))
    frame = world_frame(cloud, up="auto", rng=0)

    def far_share(result):
        floor = max(result.primitives, key=lambda p: p.inlier_count)
        far = cloud.source_indices[np.linalg.norm(cloud.points, axis=1) > 6.0]
        return np.isin(far, floor.inlier_indices).mean()

    fixed = ExtractionParams(noise="none")  # no noise model, so no cells coarser than the voxels either
    assert far_share(extract_primitives(cloud, fixed, frame=frame, rng=0)) > 0.9
    monkeypatch.setattr(linking_module, "sampling_levels", lambda points, *args: np.zeros(len(points), dtype=int))
    assert far_share(extract_primitives(cloud, fixed, frame=frame, rng=0)) < 0.5


def test_each_distance_gets_the_levels_it_needs():
    """A level scales the distance it is for: with the segments' distance four times the clusters', a point's
    segment level is two below its cluster level (2**2 = 4) down to its cell's, 0 without noise, where the cluster
    level is under the cap. The floor's far rows need levels 1 to 4 at 2 cm. Both used to be the clusters'."""
    points, _ = _floor_image()
    cloud = cloud_from_array(points, image_shape=(240, 320))
    frame = world_frame(cloud, up="auto", rng=0)
    params = ExtractionParams(noise="none", cluster_eps_m=0.02, segment_eps_m=0.08)
    work = working_cloud(frame.apply(cloud.points), frame.apply(cloud.sensor_origin_m[None])[0], params)
    used, links = linking(params, work, cloud)
    assert (used.cluster_eps_m, used.segment_eps_m) == (0.02, 0.08)  # no sparser than the voxels: as given
    below_cap = links.cluster < MAX_LEVEL
    assert set(np.unique(links.cluster[below_cap])) >= {0, 1, 2, 3}
    assert np.array_equal(links.segment[below_cap], np.maximum(links.cluster[below_cap] - 2, 0))
    same = ExtractionParams(noise="none")
    _, equal = linking(same, working_cloud(frame.apply(cloud.points), frame.apply(cloud.sensor_origin_m[None])[0],
                                           same), cloud)
    assert np.array_equal(equal.segment, equal.cluster)
