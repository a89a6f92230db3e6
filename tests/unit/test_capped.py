"""A sphere winner that is a capped cylinder (``wba_rules.perception.capped``, ``_capped_or``): a mug's side and
the disc of its top, against a ball; the expected models are the ones the points were drawn from."""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules.perception.capped import capped_cylinder, truncated_cost
from wba_rules.perception.extraction import _capped_or
from wba_rules.perception.fitting import SphereFit, fit_sphere
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import curved_model

RADIUS, HEIGHT, NOISE, TOLERANCE = 0.045, 0.10, 0.005, 0.015


def _mug(rng, n_side=240, n_disc=80, height=HEIGHT):
    """The half of an upright cylinder's side a sensor at -y sees, and the disc of its top, with noise."""
    angle = rng.uniform(-0.45 * np.pi, 0.45 * np.pi, n_side) - np.pi / 2
    side = np.column_stack([RADIUS * np.cos(angle), RADIUS * np.sin(angle), rng.uniform(0.0, height, n_side)])
    r, b = RADIUS * np.sqrt(rng.random(n_disc)), rng.uniform(0, 2 * np.pi, n_disc)
    disc = np.column_stack([r * np.cos(b), r * np.sin(b), np.full(n_disc, height)])
    points = np.vstack([side, disc]) + rng.normal(0.0, NOISE, (n_side + n_disc, 3))
    return points, np.r_[np.ones(n_side, bool), np.zeros(n_disc, bool)]


def _ball(rng, n=400, radius=0.13):
    """The half of a ball a sensor at -y sees, with noise."""
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction[:, 1] = -np.abs(direction[:, 1])
    return radius * direction + rng.normal(0.0, NOISE, (n, 3))


def _sphere_cost(points, tolerance):
    fit = fit_sphere(points)
    return truncated_cost(np.abs(np.linalg.norm(points - fit.center, axis=1) - fit.radius_m), tolerance)


@pytest.mark.parametrize("seed", range(4))
def test_a_mug_with_its_top_is_the_cylinder_it_was_drawn_from(seed):
    rng = np.random.default_rng(seed)
    points, on_side = _mug(rng)
    tolerance = np.full(len(points), TOLERANCE)
    found = capped_cylinder(points, tolerance, np.random.default_rng(1))
    assert np.degrees(np.arccos(abs(found.axis[2]))) < 5.0
    assert abs(found.radius_m - RADIUS) < 0.1 * RADIUS
    assert np.linalg.norm(found.point[:2]) < 0.01 and abs(found.point[2] - HEIGHT) < 2 * NOISE  # on the top
    # the side is the side: of the disc only its rim, within the tolerance of both
    assert (found.side & on_side).sum() >= 0.9 * on_side.sum()
    assert (found.cap & ~on_side).sum() >= 0.6 * (~on_side).sum()
    # and the pair is closer to the points than the best sphere
    assert found.cost < 0.9 * _sphere_cost(points, tolerance)


@pytest.mark.parametrize("seed", range(4))
def test_a_ball_costs_more_as_a_capped_cylinder_than_as_its_own_sphere(seed):
    points = _ball(np.random.default_rng(seed))
    tolerance = np.full(len(points), TOLERANCE)
    found = capped_cylinder(points, tolerance, np.random.default_rng(1))
    true_cost = truncated_cost(np.abs(np.linalg.norm(points, axis=1) - 0.13), tolerance)
    assert found.cost > 2 * true_cost


def test_too_few_points_for_a_cap_give_none():
    points, _ = _mug(np.random.default_rng(0), n_side=8, n_disc=4)
    assert capped_cylinder(points, np.full(len(points), TOLERANCE), np.random.default_rng(0)) is None


def _round(points, seed=0):
    """A round's sphere winner over all of ``points``, their normals unknown (NaN: the normal test passes none)."""
    sphere = curved_model(fit_sphere(points))
    return sphere, np.ones(len(points), bool), np.full(points.shape, np.nan), np.full(len(points), TOLERANCE)


def test_a_sphere_winner_on_a_mug_gives_way_to_the_side_and_leaves_the_top():
    points, on_side = _mug(np.random.default_rng(5))
    sphere, mask, normals, tolerance = _round(points)
    model, side = _capped_or(sphere, mask, points, normals, tolerance, ExtractionParams())
    assert model.shape == "cylinder"
    assert np.degrees(np.arccos(abs(model.scalar("axis")[2]))) < 5.0
    assert side[on_side].mean() >= 0.9 and side[~on_side].mean() <= 0.4


def test_a_sphere_winner_on_a_ball_stays_a_sphere():
    # a 6 cm ball: under ten inlier distances, so the pair is searched, and costs more
    points = _ball(np.random.default_rng(5), radius=0.06)
    sphere, mask, normals, tolerance = _round(points)
    model, kept = _capped_or(sphere, mask, points, normals, tolerance, ExtractionParams())
    assert model is sphere and kept is mask


def test_a_sphere_of_ten_inlier_distances_or_more_is_not_searched(monkeypatch):
    # there the normals could tell a sphere from a cylinder, and the sphere won with them
    import wba_rules.perception.extraction as extraction

    def refuse(*args, **kwargs):
        raise AssertionError("searched")

    monkeypatch.setattr(extraction, "capped_cylinder", refuse)
    points, _ = _mug(np.random.default_rng(5))
    sphere, mask, normals, _ = _round(points)
    wide = np.full(len(points), 0.99 * float(sphere.scalar("radius")) / 10.0)
    assert _capped_or(sphere, mask, points, normals, wide, ExtractionParams())[0] is sphere
    with pytest.raises(AssertionError, match="searched"):
        _capped_or(sphere, mask, points, normals, wide * 1.02, ExtractionParams())


def test_a_cap_that_holds_most_of_the_points_leaves_the_sphere_to_the_flatness_tests():
    # a squat stub, 1.5 cm tall under a 4.5 cm disc: the cylinder kept would be the smaller part of what the
    # sphere explained
    points, _ = _mug(np.random.default_rng(5), n_side=60, n_disc=240, height=0.015)
    sphere, mask, normals, tolerance = _round(points)
    model, _ = _capped_or(sphere, mask, points, normals, tolerance, ExtractionParams())
    assert model is sphere


def test_without_cylinders_the_sphere_stays():
    points, _ = _mug(np.random.default_rng(5))
    sphere, mask, normals, tolerance = _round(points)
    model, _ = _capped_or(sphere, mask, points, normals, tolerance, ExtractionParams(shapes="plane,sphere"))
    assert model is sphere


def _median_facing(found, points, sensor):
    """The median cosine between the side's outward normal at its points and their rays to the sensor."""
    side = points[found.side]
    offset = side - found.point
    outward = offset - np.outer(offset @ found.axis, found.axis)
    ray = sensor - side
    return float(np.median(np.einsum("ij,ij->i", outward / np.linalg.norm(outward, axis=1, keepdims=True),
                                     ray / np.linalg.norm(ray, axis=1, keepdims=True))))


@pytest.mark.parametrize("seed", range(3))
def test_a_pair_is_kept_only_when_the_sensor_sees_its_side(seed):
    points, _ = _mug(np.random.default_rng(seed))
    tolerance = np.full(len(points), TOLERANCE)
    # seen from the side and a little above, as the points were drawn: the mug
    beside = np.array([0.0, -2.0, 0.8])
    found = capped_cylinder(points, tolerance, np.random.default_rng(1), sensor=beside)
    assert np.degrees(np.arccos(abs(found.axis[2]))) < 5.0 and _median_facing(found, points, beside) > 0.5
    # from straight above the mug's side is edge-on: that pair cannot have been seen, and no pair kept is one
    # whose side the sensor sees at more than 63 degrees
    above = np.array([0.0, 0.0, 3.0])
    found = capped_cylinder(points, tolerance, np.random.default_rng(1), sensor=above)
    assert found is None or (np.degrees(np.arccos(abs(found.axis[2]))) > 30.0
                             and _median_facing(found, points, above) >= np.cos(np.deg2rad(63.0)))


@pytest.mark.parametrize("seed", range(3))
def test_a_cap_must_be_a_disc_not_a_rim(seed):
    # the same mug with its top a ring from 0.8 to 1 radius (a rim, as the edge of a strip of a pole's side
    # is): the pair with the mug's axis has no cap point within half the radius, and is not kept
    rng = np.random.default_rng(seed)
    points, on_side = _mug(rng)
    top = ~on_side
    r, b = RADIUS * np.sqrt(rng.uniform(0.64, 1.0, top.sum())), rng.uniform(0, 2 * np.pi, top.sum())
    points[top] = np.column_stack([r * np.cos(b), r * np.sin(b), np.full(top.sum(), HEIGHT)]) + \
        rng.normal(0.0, NOISE, (top.sum(), 3))
    found = capped_cylinder(points, np.full(len(points), TOLERANCE), np.random.default_rng(1))
    assert found is None or np.degrees(np.arccos(abs(found.axis[2]))) > 30.0


def test_a_ball_whose_round_sphere_is_off_is_judged_by_the_sphere_its_points_fit():
    # a round's sphere comes from a sample: 30% too large and 3 cm off, the pair would leave the ball's points
    # closer than it does; the sphere fitted to them leaves them closer still
    points = _ball(np.random.default_rng(6), radius=0.06)
    sphere, mask, normals, tolerance = _round(points)
    off = curved_model(SphereFit(sphere.scalar("center") + [0.0, 0.03, 0.0], 1.3 * float(sphere.scalar("radius")),
                                 0.0))
    model, _ = _capped_or(off, mask, points, normals, tolerance, ExtractionParams())
    assert model is off


@pytest.mark.parametrize("points", [np.zeros((40, 3)),
                                    np.column_stack([np.linspace(0, 1, 40), np.zeros(40), np.zeros(40)]),
                                    np.column_stack([np.random.default_rng(1).random((40, 2)), np.zeros(40)])],
                         ids=["coincident", "collinear", "flat"])
def test_points_that_hold_no_capped_cylinder_give_none_without_a_warning(points):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        found = capped_cylinder(points, np.full(40, 0.01), np.random.default_rng(0), sensor=np.array([0, -1, 1.0]))
    assert found is None
