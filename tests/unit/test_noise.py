"""The depth-noise model: estimated from clouds of known noise, and the thresholds it sets (closed forms)."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import ParameterError
from wba_rules.perception import ExtractionParams
from wba_rules.perception.segmentation import estimate_normals
from wba_rules.perception.noise import (KINECT_QUADRATIC_PER_M, REFERENCE_SIGMA_M, NoiseModel, depth_step, dequantise,
                                        estimate_noise, noise_model, tolerances)
from wba_rules.perception.voxels import voxelize

SENSOR = np.zeros(3)


def facing_patches(depths, sigma_of_depth, rng, size_m=0.6, spacing_m=0.004) -> np.ndarray:
    """Square patches facing a sensor at the origin, one per depth, with Gaussian depth noise, voxel-averaged."""
    g = np.arange(-size_m / 2, size_m / 2, spacing_m)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    clouds = []
    for k, depth in enumerate(depths):
        offset = (k - len(depths) / 2) * size_m  # side by side, so no patch hides another
        z = depth + rng.normal(0.0, sigma_of_depth(depth), x.size)
        clouds.append(np.column_stack([x + offset, y, z]))
    return voxelize(np.concatenate(clouds), 0.005).centers


@pytest.mark.parametrize("sigma", [0.002, 0.005, 0.01])
def test_a_constant_noise_is_estimated_as_constant(sigma):
    rng = np.random.default_rng(1)
    points = facing_patches([1.0, 2.0, 3.0, 4.0], lambda d: sigma, rng)
    model = estimate_noise(points, SENSOR)
    assert model.source == "auto"
    for depth in (1.0, 2.0, 3.0, 4.0):
        # the voxels average the noise a little across the patch, never along the depth when sigma >= a voxel
        assert 0.75 * sigma <= model.sigma(np.array([depth]))[0] <= 1.15 * sigma, (depth, model)


def test_a_noise_growing_with_the_square_of_the_range_is_estimated_so():
    rng = np.random.default_rng(2)
    k = 1.5e-3  # Kinect-like: 6 mm at 2 m, 24 mm at 4 m
    points = facing_patches([1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0], lambda d: k * d**2, rng)
    model = estimate_noise(points, SENSOR)
    for depth in (1.5, 2.5, 4.0):
        assert model.sigma(np.array([depth]))[0] == pytest.approx(k * depth**2, rel=0.3), (depth, model)
    assert model.sigma(np.array([4.0]))[0] > 4 * model.sigma(np.array([1.5]))[0]  # 7.1x in truth


def patches_along_rays(ranges, sigma_of_range, rng, size_m=0.6, spacing_m=0.004) -> np.ndarray:
    """Square patches facing a sensor at the origin, one per range, fanned over 80 degrees so that each
    patch's points are at about its range; Gaussian noise along the patch's ray, voxel-averaged."""
    g = np.arange(-size_m / 2, size_m / 2, spacing_m)
    u, w = (a.ravel() for a in np.meshgrid(g, g))
    clouds = []
    for k, range_m in enumerate(ranges):
        angle = np.deg2rad(-40.0 + 80.0 * k / max(len(ranges) - 1, 1))
        ray, side = np.array([np.sin(angle), 0.0, np.cos(angle)]), np.array([np.cos(angle), 0.0, -np.sin(angle)])
        along = range_m + rng.normal(0.0, sigma_of_range(range_m), u.size)
        clouds.append(along[:, None] * ray + u[:, None] * side + w[:, None] * [0.0, 1.0, 0.0])
    return voxelize(np.concatenate(clouds), 0.005).centers


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_noise_with_both_terms_over_a_room_s_depth_is_estimated_near_and_far(seed):
    """sigma0 = 3 mm and k = 0.8e-3 / m from 1.5 to 7 m: 3.5 mm near, 39 mm far. Fitted without weights, the far
    bands' variance (a hundred times the near ones') decided sigma0 alone: under 1 mm with seeds 0-7, half the
    noise at 1.5 m (and 9-12 mm on slambook2's registered room, where 3.5 mm was measured at 1.5 m)."""
    truth = lambda r: np.sqrt(0.003**2 + (0.8e-3 * r**2) ** 2)  # noqa: E731
    points = patches_along_rays([1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0], truth, np.random.default_rng(seed))
    model = estimate_noise(points, SENSOR)
    for range_m in (1.5, 3.0, 7.0):
        # as for a constant noise: the voxels average a little of it across the patch
        assert 0.75 <= model.sigma(np.array([range_m]))[0] / truth(range_m) <= 1.15, (range_m, model)


def turned_wall(sigma: float, rng, n: int = 60_000) -> np.ndarray:
    """A wall crossing the sensor's view 2.5 m ahead, turned 50 degrees about the vertical, in a narrow view:
    every ray meets it 44-56 degrees from head-on. Each point is the hit of a ray from the sensor moved along
    the ray by ``sigma``, as a depth sensor measures, about one a voxel."""
    rays = np.column_stack([rng.uniform(-0.1, 0.1, n), np.ones(n), rng.uniform(-0.3, 0.3, n)])
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    normal = np.array([np.sin(np.deg2rad(50.0)), -np.cos(np.deg2rad(50.0)), 0.0])
    t = (np.array([0.0, 2.5, 0.0]) @ normal) / (rays @ normal)
    return voxelize((t + rng.normal(0.0, sigma, n))[:, None] * rays, 0.005).centers


@pytest.mark.parametrize("sigma", [0.005, 0.010])
def test_the_noise_along_the_rays_is_told_from_the_spread_across_a_turned_surface(sigma):
    # Seen 50 degrees from head-on, the wall spreads its ray noise by cos 50 = 0.64 across itself, which is
    # what sigma measures; divided by each patch's cosine, the spreads measure the noise along the rays.
    model = estimate_noise(turned_wall(sigma, np.random.default_rng(3)), SENSOR)
    across = model.sigma(np.array([2.6]))[0]
    assert across < 0.8 * sigma
    assert model.along_rays(np.array([2.6]))[0] == pytest.approx(sigma, rel=0.15)
    assert model.along_rays(np.array([2.6]))[0] == pytest.approx(model.ray_factor * across)
    assert model.as_parameters()["noise_ray_factor"] == model.ray_factor


def test_a_noise_given_is_the_noise_along_the_rays():
    assert NoiseModel(0.004, 0.0, "fixed").ray_factor == 1.0
    assert noise_model("kinect", np.zeros((10, 3)), SENSOR).ray_factor == 1.0


def test_a_noiseless_cloud_has_no_noise():
    points = facing_patches([1.0, 2.0, 3.0], lambda d: 0.0, np.random.default_rng(0))
    assert estimate_noise(points, SENSOR).sigma(np.array([3.0]))[0] < 1e-4


def test_the_named_models():
    points = np.zeros((10, 3))
    assert noise_model("none", points, SENSOR) == NoiseModel(0.0, 0.0, "none")
    assert noise_model("0.004", points, SENSOR) == NoiseModel(0.004, 0.0, "fixed")
    assert noise_model(0.004, points, SENSOR) == NoiseModel(0.004, 0.0, "fixed")
    kinect = noise_model("kinect", points, SENSOR)
    assert kinect.sigma(np.array([5.0]))[0] == pytest.approx(0.04)  # Khoshelham and Elberink's 4 cm at 5 m
    assert KINECT_QUADRATIC_PER_M == pytest.approx(0.0016)
    # sqrt(sigma0^2 + (k r^2)^2)
    assert NoiseModel(0.003, 0.001, "fixed").sigma(np.array([2.0]))[0] == pytest.approx(0.005)


def test_the_thresholds_follow_sigma_and_never_fall_below_the_fixed_ones():
    params = ExtractionParams()
    points = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [0.0, 0.0, 4.0]])
    none = tolerances(NoiseModel(0.0, 0.0, "none"), points, SENSOR, params)
    assert (none.distance_m == params.distance_threshold_m).all()
    assert (none.normal_radius_m == params.normal_radius_m).all()
    assert (none.normal_max_nn == params.normal_max_nn).all()
    model = NoiseModel(0.0, 0.0025, "fixed")  # sigma 2.5, 10 and 40 mm
    tol = tolerances(model, points, SENSOR, params)
    np.testing.assert_allclose(tol.sigma_m, [0.0025, 0.01, 0.04])
    np.testing.assert_allclose(tol.distance_m, [params.distance_threshold_m, 0.03, 0.12])  # 3 sigma, at least 1 cm
    growth = np.sqrt(np.array([0.0025, 0.01, 0.04]) / REFERENCE_SIGMA_M)  # 1, 2, 4
    np.testing.assert_allclose(tol.normal_radius_m, params.normal_radius_m * growth)
    layers = np.maximum(1.0, 4 * np.array([0.0025, 0.01, 0.04]) / params.voxel_size_m)  # 2, 8, 32
    np.testing.assert_array_equal(tol.normal_max_nn,
                                  np.minimum(np.round(params.normal_max_nn * growth**2 * layers), 1000))


def test_normals_of_a_noisy_wall_are_right_once_the_noise_is_known():
    """At 5 mm noise the fixed 2 cm / 30-neighbour normals tilt by a median of more than 10 degrees; the radius and
    the neighbour count the noise asks for bring that under 5 (the wall's normal is z)."""
    rng = np.random.default_rng(3)
    points = facing_patches([1.5], lambda d: 0.005, rng, size_m=0.8, spacing_m=0.003)
    sensor = np.array([0.0, 0.0, 0.0])
    params = ExtractionParams()

    def median_tilt(model):
        normals = estimate_normals(points, tolerances(model, points, sensor, params), params, sensor)
        return np.median(np.degrees(np.arccos(np.clip(np.abs(normals[:, 2]), 0.0, 1.0))))

    assert median_tilt(NoiseModel(0.0, 0.0, "none")) > 10.0
    assert median_tilt(NoiseModel(0.005, 0.0, "fixed")) < 5.0


def test_quantised_depths_are_found_through_float_rounding():
    q, rng = 2.8e-3, np.random.default_rng(0)
    levels = rng.integers(80, 400, 50_000)
    depths = 1.0 / (levels * q)
    assert depth_step(depths) == pytest.approx(q, rel=0.01)
    # a rotation to the world and back leaves depths a few ulps apart: still the same levels
    rotated = depths * (1.0 + rng.uniform(-4e-16, 4e-16, len(depths)))
    assert len(np.unique(rotated)) > len(np.unique(depths))
    assert depth_step(rotated) == pytest.approx(q, rel=0.01)
    assert depth_step(depths + rng.normal(0, 0.001, len(depths))) == 0.0  # noise, not steps


@pytest.mark.parametrize("value", ["loud", "nan", "-0.001", -0.001, 0.6, "1e9", True])
def test_a_noise_that_is_no_model_nor_metres_in_range_is_refused(value):
    with pytest.raises(ParameterError, match="The 'noise' parameter must be one of 'none', 'auto', 'kinect' or a "
                                             r"float in \[0, 0.5\]"):
        ExtractionParams(noise=value)


def test_dequantised_points_stay_on_their_rays_within_half_a_step():
    q, rng = 2.85e-3, np.random.default_rng(1)
    sensor = np.array([0.5, -1.0, 2.0])
    directions = rng.normal(size=(20_000, 3)) * [0.3, 0.3, 0.0] + [0.0, 0.0, 1.0]
    depth = np.full(len(directions), 3.0)  # one level, z = 3 m ahead of the sensor
    points = sensor + directions / directions[:, 2:] * depth[:, None]
    moved = dequantise(points, sensor, depth, q, np.random.default_rng(0))
    rays, new_rays = points - sensor, moved - sensor
    assert np.allclose(np.cross(rays, new_rays), 0.0, atol=1e-12) and (np.einsum("ij,ij->i", rays, new_rays) > 0).all()
    new_depth = new_rays[:, 2]
    step = q * 3.0**2
    assert np.abs(new_depth - 3.0).max() <= step / 2
    # uniform over the step: the quantisation's own error, step / sqrt(12)
    assert np.std(new_depth) == pytest.approx(step / np.sqrt(12), rel=0.02)
    assert abs(np.mean(new_depth) - 3.0) < step / 50
    again = dequantise(points, sensor, depth, q, np.random.default_rng(0))
    assert np.array_equal(moved, again)  # seeded


def test_clutter_over_half_the_scene_does_not_raise_the_noise_found():
    """The flat patches' spread is the noise: the lower quartile of a band is theirs as long as a
    quarter of the scene is flat, where the median of a scene half clutter is the clutter's."""
    rng = np.random.default_rng(4)
    sigma, g = 0.004, np.arange(-0.3, 0.3, 0.004)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    parts = []
    for depth in (1.5, 2.5, 3.5):
        # a flat patch left of the axis and, mirrored right of it (the same ranges), clutter: as many
        # points spread 4 cm about the same plane (bins, cables, a heap of things): 53% of the voxels,
        # so of the patches, are the clutter's
        parts.append(np.column_stack([x - 0.7, y, depth + rng.normal(0.0, sigma, x.size)]))
        xc, yc = rng.uniform(-0.3, 0.3, (2, x.size))
        parts.append(np.column_stack([0.7 - xc, yc, depth + rng.normal(0.0, 0.04, xc.size)]))
    points = voxelize(np.concatenate(parts), 0.005).centers
    model = estimate_noise(points, SENSOR)
    for depth in (1.5, 2.5, 3.5):
        assert 0.75 * sigma <= model.sigma(np.array([depth]))[0] <= 1.3 * sigma, (depth, model)


def test_dithered_steps_count_twice_the_variance_of_steps():
    steps = NoiseModel(0.0, 0.0, "auto", 2.85e-3)
    r = np.array([1.0, 3.0, 5.0])
    step = 2.85e-3 * r**2
    assert np.allclose(steps.quantisation_variance(r), step**2 / 12)
    assert np.allclose(NoiseModel(0.0, 0.0, "auto", 2.85e-3, dithered=True).quantisation_variance(r), step**2 / 6)
    params = ExtractionParams(noise="auto")
    points = np.column_stack([np.zeros(3), np.zeros(3), r])
    plain = tolerances(steps, points, SENSOR, params)
    dithered = tolerances(NoiseModel(0.0, 0.0, "auto", 2.85e-3, dithered=True), points, SENSOR, params)
    assert np.allclose(plain.sigma_m, step / np.sqrt(12)) and np.allclose(dithered.sigma_m, step / np.sqrt(6))
