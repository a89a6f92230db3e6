"""The orthogonal fit's bias under range noise, taken out (``wba_rules.perception.fit_bias``).

The points are the surfaces of ``test_range_fitting``: each the hit of a ray from the sensor,
moved along that ray by Gaussian range noise of a known sigma. Expected values are those
surfaces.
"""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.perception.fit_bias import debiased_cylinder, debiased_sphere
from wba_rules.perception.fitting import axis_distances, fit_cylinder, fit_sphere, orthonormal_basis
from tests.unit.test_range_fitting import SENSOR, seen_cylinder, seen_sphere

POLE = (np.array([0.0, 2.5, 0.0]), np.array([0.0, 0.0, 1.0]))


def imaged_pole(rng, radius: float, distance: float, noise: float, n: int = 3000):
    """A vertical pole ``distance`` in front of the sensor on +y as a depth camera sees it: rays spread
    evenly over the image (uniform in angle across the pole's silhouette and along it), each point the
    first hit moved along its ray by ``noise``. Unlike ``seen_cylinder``'s points, spread evenly over the
    surface, these crowd toward the silhouette, where the bias comes from."""
    half = np.arcsin(radius / distance)
    across, up = rng.uniform(-half, half, n), rng.uniform(-0.1, 0.1, n)
    rays = np.column_stack([np.sin(across), np.cos(across), np.tan(up)])
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    flat = rays[:, :2]
    b = -2.0 * distance * flat[:, 1]
    a, c = np.einsum("ij,ij->i", flat, flat), distance**2 - radius**2
    t = (-b - np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))) / (2 * a)
    return SENSOR + (t + rng.normal(0.0, noise, n))[:, None] * rays


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_thin_pole_in_heavy_range_noise_gets_its_radius_back(seed):
    # 3.5 cm at 2.5 m in 10 mm of range noise: the orthogonal fit comes about 4% small
    points, point, axis = seen_cylinder(np.random.default_rng(seed), 0.035, 2.5, 0.010)
    fit = fit_cylinder(points, init=(*POLE, 0.035))
    assert fit.radius_m < 0.035 * 0.97
    debiased = debiased_cylinder(fit, points, SENSOR, 0.010)
    assert debiased.radius_m == pytest.approx(0.035, rel=0.02)
    # the axis moves back with the radius: the near surface stays where the points are
    offset = debiased.point - point
    assert np.linalg.norm(offset - (offset @ axis) * axis) < 0.002
    assert np.array_equal(debiased.axis, fit.axis / np.linalg.norm(fit.axis))


def test_a_pole_as_a_depth_camera_sees_it_gets_its_radius_back():
    # 15-17% small orthogonally. Each correction scatters by a percent or two (the simulation is one draw);
    # over six poles they average out, where one round of the bootstrap (the bias of the biased fit) would
    # overshoot by 2-3%.
    errors = []
    for seed in range(6):
        points = imaged_pole(np.random.default_rng(seed), 0.035, 2.5, 0.010)
        fit = fit_cylinder(points, init=(*POLE, 0.035))
        assert fit.radius_m < 0.035 * 0.9
        errors.append(debiased_cylinder(fit, points, SENSOR, 0.010).radius_m / 0.035 - 1.0)
    assert max(np.abs(errors)) < 0.03
    assert abs(np.mean(errors)) < 0.01


@pytest.mark.parametrize("seed", [0, 1])
def test_a_ball_in_heavy_range_noise_gets_its_radius_back(seed):
    points, center = seen_sphere(np.random.default_rng(seed), 0.05, 2.0, 0.010)
    fit = fit_sphere(points, init=(center, 0.05))
    debiased = debiased_sphere(fit, points, SENSOR, 0.010)
    assert abs(debiased.radius_m - 0.05) < abs(fit.radius_m - 0.05) / 2
    assert debiased.radius_m == pytest.approx(0.05, rel=0.02)
    assert np.linalg.norm(debiased.center - center) < 0.002


def test_without_noise_the_fit_is_kept():
    points, _, _ = seen_cylinder(np.random.default_rng(3), 0.04, 2.0, 0.0)
    fit = fit_cylinder(points, init=(*POLE, 0.04))
    debiased = debiased_cylinder(fit, points, SENSOR, 0.0)
    assert debiased.radius_m == pytest.approx(fit.radius_m, abs=1e-9)
    assert np.allclose(debiased.point, fit.point, atol=1e-9)


def test_the_correction_follows_the_noise_it_is_given():
    # half the noise, about a quarter of the bias: the correction is simulated, not a fixed factor
    points, _, _ = seen_cylinder(np.random.default_rng(4), 0.035, 2.5, 0.010)
    fit = fit_cylinder(points, init=(*POLE, 0.035))
    full = debiased_cylinder(fit, points, SENSOR, 0.010).radius_m - fit.radius_m
    half = debiased_cylinder(fit, points, SENSOR, 0.005).radius_m - fit.radius_m
    assert full > 0 and half == pytest.approx(full / 4, rel=0.35)


def test_the_points_the_inlier_test_dropped_are_dropped_from_the_simulation_too():
    # the data cut at 1.5 sigma from the surface: told so, the simulation cuts its points the same way
    points, point, axis = seen_cylinder(np.random.default_rng(5), 0.035, 2.5, 0.010)
    kept = points[np.abs(axis_distances(points, point, axis) - 0.035) <= 0.015]
    fit = fit_cylinder(kept, init=(*POLE, 0.035))
    told = debiased_cylinder(fit, kept, SENSOR, 0.010, 0.015).radius_m
    untold = debiased_cylinder(fit, kept, SENSOR, 0.010).radius_m
    assert told == pytest.approx(0.035, rel=0.015)
    assert untold > told  # uncut, the simulated tails make a larger bias


def test_moving_points_and_sensor_together_moves_the_corrected_fit():
    points, _, _ = seen_cylinder(np.random.default_rng(5), 0.04, 2.0, 0.008)
    fit = fit_cylinder(points, init=(np.array([0.0, 2.0, 0.0]), POLE[1], 0.04))
    e1, e2 = orthonormal_basis(np.array([1.0, 2.0, 2.0]) / 3.0)
    rotation = np.column_stack([e1, e2, np.cross(e1, e2)])
    shift = np.array([0.3, -1.2, 0.7])
    moved_points = points @ rotation.T + shift
    moved_fit = fit_cylinder(moved_points, init=(fit.point @ rotation.T + shift, rotation @ fit.axis, fit.radius_m))
    here = debiased_cylinder(fit, points, SENSOR, 0.008)
    there = debiased_cylinder(moved_fit, moved_points, SENSOR @ rotation.T + shift, 0.008)
    assert there.radius_m == pytest.approx(here.radius_m, abs=2e-5)
    offset = there.point - (here.point @ rotation.T + shift)
    assert np.linalg.norm(offset - (offset @ there.axis) * there.axis) < 2e-5


def test_a_correction_too_large_for_the_noise_is_refused():
    # a strip of 20 degrees of a 4 cm cylinder in 15 mm of noise does not fix its radius: the simulated
    # fits wander far beyond a noise bias, and the fit comes back as it was
    rng = np.random.default_rng(6)
    points, _, _ = seen_cylinder(rng, 0.04, 2.0, 0.0, n=3000)
    strip = points[np.abs(points[:, 0]) < 0.04 * np.sin(np.deg2rad(10))]
    rays = strip / np.linalg.norm(strip, axis=1, keepdims=True)
    noisy = strip + rng.normal(0.0, 0.015, len(strip))[:, None] * rays
    fit = fit_cylinder(noisy, init=(np.array([0.0, 2.0, 0.0]), POLE[1], 0.04))
    assert debiased_cylinder(fit, noisy, SENSOR, 0.015) is fit


def test_points_the_noise_cannot_be_drawn_for_keep_the_fit():
    points, _, _ = seen_cylinder(np.random.default_rng(7), 0.04, 2.0, 0.005, n=500)
    fit = fit_cylinder(points, init=(*POLE, 0.04))
    assert debiased_cylinder(fit, points, points[0], 0.005) is fit  # a point at the sensor has no ray
    assert debiased_cylinder(fit, points, SENSOR, np.full(len(points), np.nan)) is fit


def test_the_rays_are_turned_to_the_silhouette_only_on_a_side_that_reaches_it():
    # A pole fitted 10% thin: the rays on its free side pass the fit's silhouette and are turned so that the
    # outermost grazes it; on a side cut short at half the width (something nearer hides the rest) they stay.
    from wba_rules.perception.fit_bias import _cylinder_rays, _cylinder_silhouette, _Surface

    points = imaged_pole(np.random.default_rng(7), 0.035, 2.5, 0.0, n=4000)
    points = points[points[:, 0] / points[:, 1] < 0.5 * 0.035 / 2.5]
    rays = points / np.linalg.norm(points, axis=1, keepdims=True)
    fitted = _Surface(np.array([0.0, 2.5, 0.0]), 0.0315, np.array([0.0, 0.0, 1.0]))
    silhouette = _cylinder_silhouette(fitted, SENSOR)
    turned = _cylinder_rays(rays, SENSOR, fitted, silhouette)
    free, hidden = rays[:, 0] < 0, rays[:, 0] > 0
    assert np.allclose(turned[hidden], rays[hidden])
    bearing = np.arctan2(turned[free, 0], turned[free, 1])
    assert -bearing.min() == pytest.approx(silhouette, rel=1e-9)
    assert np.allclose(np.linalg.norm(turned, axis=1), 1.0) and np.allclose(turned[:, 2], rays[:, 2])


@pytest.mark.parametrize("seed", [0, 1])
def test_a_noise_given_twice_too_large_is_scaled_down_to_the_points_spread(seed):
    # The simulated points then spread about their fit twice as far as the data about theirs, and the next
    # round's noise is scaled down to match: the correction comes out near the true noise's, not four times it
    # (without the scaling, 2.4-4.2% larger here).
    points, _, _ = seen_cylinder(np.random.default_rng(seed), 0.035, 2.5, 0.010)
    fit = fit_cylinder(points, init=(*POLE, 0.035))
    true_noise = debiased_cylinder(fit, points, SENSOR, 0.010).radius_m
    overstated = debiased_cylinder(fit, points, SENSOR, 0.020).radius_m
    assert true_noise <= overstated < true_noise + 0.025 * 0.035


def _pole_with(rng, along: float, across: float, falling: float = 0.0):
    """The pole of ``seen_cylinder`` (3.5 cm at 2.5 m) with noise ``along`` its rays, ``across`` its surface (along
    its normal), and ``falling`` across it, scaled by 1.2 - cos phi (largest toward the silhouette, as a stereo
    scan's): its points, and each point's cos phi."""
    points, point, axis = seen_cylinder(rng, 0.035, 2.5, along)
    normal = points - point
    normal[:, 2] = 0.0
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    cosine = np.abs(np.einsum("ij,ij->i", normal, points / np.linalg.norm(points, axis=1, keepdims=True)))
    moved = rng.normal(0.0, 1.0, len(points)) * (across + falling * (1.2 - cosine))
    return points + moved[:, None] * normal


@pytest.mark.parametrize("seed", [0, 1])
def test_range_noise_explains_the_squared_distances_only_when_it_is_there(seed):
    # Along a ray meeting the surface at phi from its normal, range noise e moves a point e cos phi off it, so the
    # squared distances are b cos^2 phi with b = sigma^2: near all of them. Noise across the surface leaves them
    # a constant a; noise growing toward the silhouette makes b negative. Neither is range noise.
    from wba_rules.perception.fit_bias import range_noise_share
    from wba_rules.perception.fitting import CylinderFit

    truth = CylinderFit(np.array([0.0, 2.5, 0.0]), np.array([0.0, 0.0, 1.0]), 0.035, 0.0)
    assert range_noise_share(truth, _pole_with(np.random.default_rng(seed), 0.010, 0.0), SENSOR) >= 0.9
    assert range_noise_share(truth, _pole_with(np.random.default_rng(seed), 0.0, 0.010), SENSOR) == 0.0
    assert range_noise_share(truth, _pole_with(np.random.default_rng(seed), 0.0, 0.002, 0.010), SENSOR) == 0.0


@pytest.mark.parametrize("seed", [0, 1])
def test_points_that_show_no_range_noise_keep_their_fit(seed):
    # 3 mm of noise across the surface leaves the orthogonal fit within a percent (its bias is about
    # sigma^2 / 2R, 0.1 mm). Told of 8 mm of range noise, which the points do not show, the fit comes back as
    # it was: their distances do not grow toward the centre line, and the noise across blurs the silhouette
    # (either test alone refuses it: shown=False skips the first).
    points = _pole_with(np.random.default_rng(seed), 0.0, 0.003)
    fit = fit_cylinder(points, init=(*POLE, 0.035))
    assert fit.radius_m == pytest.approx(0.035, rel=0.01)
    assert debiased_cylinder(fit, points, SENSOR, 0.008) is fit
    assert debiased_cylinder(fit, points, SENSOR, 0.008, shown=False) is fit
    ball, center = seen_sphere(np.random.default_rng(seed), 0.05, 2.0, 0.0)
    normal = (ball - center) / np.linalg.norm(ball - center, axis=1, keepdims=True)
    ball = ball + np.random.default_rng(seed + 5).normal(0.0, 0.003, len(ball))[:, None] * normal
    sphere = fit_sphere(ball, init=(center, 0.05))
    assert debiased_sphere(sphere, ball, SENSOR, 0.008) is sphere


def _pole_worst_at_its_silhouette(rng, scale: float):
    """The pole of ``seen_cylinder`` with range noise of ``scale`` (1.2 - cos phi) along each ray: largest
    toward the silhouette, as a stereo scan's (its points stay on their rays, so the silhouette stays sharp)."""
    points, point, _ = seen_cylinder(rng, 0.035, 2.5, 0.0)
    normal = points - point
    normal[:, 2] = 0.0
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    rays = (points - SENSOR) / np.linalg.norm(points - SENSOR, axis=1, keepdims=True)
    cosine = np.abs(np.einsum("ij,ij->i", normal, rays))
    return points + (rng.normal(0.0, 1.0, len(points)) * scale * (1.2 - cosine))[:, None] * rays


@pytest.mark.parametrize("seed", [0, 1])
def test_range_noise_worst_at_the_silhouette_keeps_its_fit(seed):
    # Such points' distances shrink toward the centre line: they do not show the noise the correction
    # simulates, which would make the pole 1.0-1.4% larger than its orthogonal fit (shown=False).
    points = _pole_worst_at_its_silhouette(np.random.default_rng(seed), 0.008)
    fit = fit_cylinder(points, init=(*POLE, 0.035))
    assert fit.radius_m == pytest.approx(0.035, rel=0.01)
    assert debiased_cylinder(fit, points, SENSOR, 0.008) is fit
    assert debiased_cylinder(fit, points, SENSOR, 0.008, shown=False).radius_m > fit.radius_m + 0.007 * 0.035


@pytest.mark.parametrize("seed", [0, 1])
def test_a_mix_of_noise_along_the_rays_and_across_the_surface_keeps_its_fit(seed, monkeypatch):
    # 10 mm along the rays and 3 mm across (along the normal): the distances grow toward the centre line
    # (share 0.6), but the noise across blurs the silhouette, and the bias, which the rays near it make, hangs
    # on where the simulation puts it: the outermost ray there gives 24-29%, the 98th percentile 12%. The
    # orthogonal fit (5% small) is kept; without the check the pole would come 15% or more too large, and a
    # 5 cm ball (2% small orthogonally) 10% or more.
    import wba_rules.perception.fit_bias as fit_bias

    points = _pole_with(np.random.default_rng(seed), 0.010, 0.003)
    fit = fit_cylinder(points, init=(*POLE, 0.035))
    assert fit_bias.range_noise_share(fit, points, SENSOR) > fit_bias._MIN_RANGE_SHARE
    ball, center = seen_sphere(np.random.default_rng(seed), 0.05, 2.0, 0.010)
    normal = (ball - center) / np.linalg.norm(ball - center, axis=1, keepdims=True)
    ball = ball + np.random.default_rng(seed + 5).normal(0.0, 0.003, len(ball))[:, None] * normal
    sphere = fit_sphere(ball, init=(center, 0.05))
    assert debiased_cylinder(fit, points, SENSOR, 0.010, 0.030) is fit
    assert debiased_sphere(sphere, ball, SENSOR, 0.010, 0.030) is sphere
    monkeypatch.setattr(fit_bias, "_EDGE_AGREEMENT", np.inf)
    assert debiased_cylinder(fit, points, SENSOR, 0.010, 0.030).radius_m > 0.035 * 1.15
    assert debiased_sphere(sphere, ball, SENSOR, 0.010, 0.030).radius_m > 0.05 * 1.1
