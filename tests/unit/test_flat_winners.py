"""A curved RANSAC winner that is a plane's points: a flat cluster of it (``_flat_or``), or a winner lying
mostly on one plane (``_plane_under``: a plane search's candidate or one through the winner's own points); and
the staircase that needs both."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.extraction import _flat_or, _plane_under, extract_primitives
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import Model

PARAMS = ExtractionParams()


def _cylinder(point, axis, radius) -> Model:
    return Model("cylinder", {"point": np.array([point], float), "axis": np.array([axis], float),
                              "radius": np.array([radius])}, np.array([True]))


def _planes(normals, offsets) -> Model:
    normals = np.asarray(normals, float)
    return Model("plane", {"normal": normals, "offset": np.asarray(offsets, float)}, np.ones(len(normals), bool))


def _disc(rng, n=2000, radius=0.07, noise=0.002):
    """A pipe's end: a disc in the plane x = 0, facing -x."""
    r, a = radius * np.sqrt(rng.random(n)), rng.uniform(0, 2 * np.pi, n)
    points = np.column_stack([rng.normal(0.0, noise, n), r * np.cos(a), r * np.sin(a)])
    return points, np.tile([-1.0, 0.0, 0.0], (n, 1))


def test_a_flat_cluster_of_a_cylinder_tangent_to_it_is_the_plane():
    rng = np.random.default_rng(0)
    points, normals = _disc(rng)
    # a 17 cm cylinder touching the disc along the line x = 0, z = 0: within 1 cm of it over most of the disc
    tangent = _cylinder([-0.17, 0.0, 0.0], [0.0, 1.0, 0.0], 0.17)
    model = _flat_or(tangent, points, normals, np.full(len(points), 0.01), PARAMS, rng)
    assert model.shape == "plane"
    assert abs(model.arrays["normal"][0] @ [1.0, 0.0, 0.0]) > 0.999


def test_a_cylinder_s_own_points_keep_the_cylinder():
    rng = np.random.default_rng(1)
    angle, along = rng.uniform(-np.pi / 2, np.pi / 2, 3000), rng.uniform(-0.3, 0.3, 3000)
    normals = np.column_stack([np.zeros(3000), np.sin(angle), -np.cos(angle)])  # the half facing -z
    points = np.column_stack([along, 0.05 * np.sin(angle), -0.05 * np.cos(angle)])
    points += rng.normal(0.0, 0.002, points.shape)
    pipe = _cylinder([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05)
    assert _flat_or(pipe, points, normals, np.full(3000, 0.006), PARAMS, rng) is pipe


def test_a_curved_model_needs_planes_to_be_sought_to_become_one():
    rng = np.random.default_rng(2)
    points, normals = _disc(rng)
    tangent = _cylinder([-0.17, 0.0, 0.0], [0.0, 1.0, 0.0], 0.17)
    no_planes = ExtractionParams(shapes="cylinder,sphere")
    assert _flat_or(tangent, points, normals, np.full(len(points), 0.01), no_planes, rng) is tangent


def _riser_and_tread(rng, riser=3000, tread=700, nosing=0):
    """The winner's inliers: a riser (y = 0, facing -y), a strip of the tread above it (z = 0.17, facing +z) and
    ``nosing`` points on a rounded edge of 5 cm between them (its normals turning from -y to +z)."""
    a = np.column_stack([rng.uniform(0, 1, riser), np.zeros(riser), rng.uniform(0, 0.17, riser)])
    b = np.column_stack([rng.uniform(0, 1, tread), rng.uniform(0, 0.05, tread), np.full(tread, 0.17)])
    turn = rng.uniform(0, np.pi / 2, nosing)  # about the edge's axis at y = 0.05, z = 0.12
    arc_normals = np.column_stack([np.zeros(nosing), -np.cos(turn), np.sin(turn)])
    arc = np.column_stack([rng.uniform(0, 1, nosing), 0.05 + 0.05 * arc_normals[:, 1], 0.12 + 0.05 * arc_normals[:, 2]])
    normals = np.vstack([np.tile([0.0, -1.0, 0.0], (riser, 1)), np.tile([0.0, 0.0, 1.0], (tread, 1)), arc_normals])
    return np.vstack([a, b, arc]), normals


@pytest.mark.parametrize("riser, tread, found", [(3000, 700, True), (1000, 700, True), (450, 450, False)])
def test_a_winner_lying_mostly_on_a_plane_candidate_is_that_plane(riser, tread, found):
    """3000 of 3700 inliers (81%) on the riser's plane: the riser; 1000 of 1700 (59%): the riser (more than half
    of them); 450 of 1200 on the riser, 450 on the tread and 300 on the rounded nosing between them: no plane
    holds half, the winner stays."""
    rng = np.random.default_rng(3)
    points, normals = _riser_and_tread(rng, riser=riser, tread=tread, nosing=0 if found else 300)
    # the plane search's pool: the floor, the riser (-y . p = 0), another riser 28 cm behind
    pool = _planes([[0, 0, 1], [0, -1, 0], [0, -1, 0]], [0.0, 0.0, 0.28])
    searches = {"plane": SimpleNamespace(pool=pool)}
    winner = _cylinder([0.5, 0.1, 0.07], [1.0, 0.0, 0.0], 0.1)
    mask = np.ones(len(points), bool)
    plane = _plane_under(winner, mask, searches, points, normals, np.full(len(points), 0.01), PARAMS)
    if found:
        assert plane is not None and abs(plane.arrays["normal"][0] @ [0, -1, 0]) > 0.999
        assert abs(plane.arrays["offset"][0]) < 1e-3
    else:
        assert plane is None


def test_without_plane_candidates_the_riser_is_found_among_the_winner_s_own_points():
    """The plane search need not have drawn the riser's plane by the round a cylinder bent round its nosing wins
    (stair-perception 0001, seed 3: its best candidate held 7% of the winner's inliers); the planes through the
    winner's own points are asked too. Without planes among the shapes sought, none is."""
    rng = np.random.default_rng(4)
    points, normals = _riser_and_tread(rng)
    winner = _cylinder([0.5, 0.1, 0.07], [1.0, 0.0, 0.0], 0.1)
    mask = np.ones(len(points), bool)
    tolerance = np.full(len(points), 0.01)
    for pool in (None, _planes([[0, 0, 1]], [0.0])):
        plane = _plane_under(winner, mask, {"plane": SimpleNamespace(pool=pool)}, points, normals, tolerance, PARAMS)
        assert plane is not None and abs(plane.arrays["normal"][0] @ [0, -1, 0]) > 0.999
    assert _plane_under(winner, mask, {}, points, normals, tolerance, PARAMS) is None


@pytest.mark.parametrize("shape", ["cylinder", "sphere"])
def test_no_plane_holds_half_of_a_pipe_or_a_ball_seen_from_one_side(shape):
    """A plane tangent to a cylinder or sphere holds the points whose normals are within the 25-degree threshold
    of its own and that lie within the distance: on a 10 cm pipe seen over a half-turn, a strip of 50 degrees,
    under half of them (sin 25 / sin 90 = 0.42 of a view's points, denser where it faces the sensor); on a ball,
    a cap of 1 - cos 25 = 9% of a hemisphere. Noise of 2 mm, normals as a sensor's are, 10 degrees off."""
    rng = np.random.default_rng(8)
    n = 4000
    if shape == "cylinder":
        angle, along = rng.uniform(-np.pi / 2, np.pi / 2, n), rng.uniform(-0.3, 0.3, n)
        normals = np.column_stack([np.zeros(n), np.sin(angle), -np.cos(angle)])
        points = np.column_stack([along, 0.1 * normals[:, 1], 0.1 * normals[:, 2]])
        winner = _cylinder([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.1)
    else:
        normals = rng.normal(size=(n, 3))
        normals[:, 2] = -np.abs(normals[:, 2])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        points = 0.1 * normals
        winner = Model("sphere", {"center": np.zeros((1, 3)), "radius": np.array([0.1])}, np.array([True]))
    points = points + rng.normal(0.0, 0.002, points.shape)
    noisy = normals + rng.normal(0.0, np.tan(np.deg2rad(10)) / np.sqrt(3), normals.shape)
    noisy /= np.linalg.norm(noisy, axis=1, keepdims=True)
    mask = np.ones(n, bool)
    tolerance = np.full(n, 0.01)  # the radius is ten inlier distances
    assert _plane_under(winner, mask, {"plane": SimpleNamespace(pool=None)}, points, noisy, tolerance, PARAMS) is None


def _stairs(rng, steps=4, rise=0.17, run=0.28, width=0.9, nosing=0.05, noise=0.006, per_m2=40_000):
    """Carpeted stairs with nosings rounded over 5 cm and a floor in front, seen from above and in front with
    6 mm of noise along the rays."""
    faces = []
    for k in range(steps):
        y, z = k * run, k * rise
        n = int(per_m2 * width * (rise - nosing))
        faces.append(np.column_stack([rng.uniform(0, width, n), np.full(n, y), z + rng.uniform(0, rise - nosing, n)]))
        n = int(per_m2 * width * np.pi / 2 * nosing)
        a = rng.uniform(0, np.pi / 2, n)
        faces.append(np.column_stack([rng.uniform(0, width, n), y + nosing * (1 - np.cos(a)),
                                      z + rise - nosing + nosing * np.sin(a)]))
        n = int(per_m2 * width * (run - nosing))
        faces.append(np.column_stack([rng.uniform(0, width, n), y + nosing + rng.uniform(0, run - nosing, n),
                                      np.full(n, z + rise)]))
    n = int(per_m2 * width * 0.6)
    faces.append(np.column_stack([rng.uniform(0, width, n), rng.uniform(-0.6, 0, n), np.zeros(n)]))
    points = np.vstack(faces)
    sensor = np.array([0.45, -1.2, 1.4])
    rays = (points - sensor) / np.linalg.norm(points - sensor, axis=1, keepdims=True)
    return points + rays * rng.normal(0.0, noise, (len(points), 1)), sensor


@pytest.mark.parametrize("seed", [1, 2])
def test_each_riser_of_rounded_stairs_is_a_vertical_plane_and_no_cylinder_spans_them(seed):
    """Seeds 1 and 2 gave cylinders of 10 and 45 cm across a riser or a tread before both rules."""
    points, sensor = _stairs(np.random.default_rng(seed))
    cloud = cloud_from_array(points, sensor_origin=sensor)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        found = extract_primitives(cloud, ExtractionParams(noise="auto"), frame=world_frame(cloud, up=[0, 0, 1]),
                                   rng=0)
    risers = [p for p in found.primitives if p.type == "plane" and abs(p.normal[2]) < 0.1 and p.extent[0] > 0.5]
    assert sorted(round(float(p.centroid[1]) / 0.28) for p in risers) == [0, 1, 2, 3]
    assert not [p for p in found.primitives if p.type != "plane" and p.extent[0] > 0.5 and p.radius > 0.06]


def _gentle_arc(rng, radius=0.3, height=0.1, noise=0.001, n=3000):
    """A riser bent over its height like a 30 cm cylinder (a sagitta of 4 mm), facing -y, 1 mm of noise; its
    normals as a sensor's are estimated, each 20 degrees or so off the surface's. With the round's model of
    it: a 5 cm cylinder touching it along its middle (as RANSAC draws one from three of its points)."""
    z = rng.uniform(-height / 2, height / 2, n)
    y = radius - np.sqrt(radius**2 - z**2) + rng.normal(0.0, noise, n)
    points = np.column_stack([rng.uniform(0.0, 0.8, n), y, z])
    normals = np.column_stack([np.zeros(n), y - radius, z]) / radius + rng.normal(0.0, 0.25, (n, 3))
    tangent = _cylinder([0.0, 0.05, 0.0], [1.0, 0.0, 0.0], 0.05)
    return points, normals / np.linalg.norm(normals, axis=1, keepdims=True), tangent


def _rms_about(points, normal):
    return float(np.sqrt(np.mean((points @ normal) ** 2)))


def test_a_curved_winner_a_plane_fits_within_the_noise_is_that_plane():
    """As the carpeted riser of stair-perception 0000 (1.5 mm rms about its plane at 2.2 mm of noise, normals
    bent by 19 degrees, the round's 4.6 cm cylinder at 3.6 mm, refitted a 10.5 cm one at 1.0 mm), which was
    that cylinder until the plane could be judged against the noise."""
    rng = np.random.default_rng(5)
    points, normals, tangent = _gentle_arc(rng)
    resultant = np.linalg.norm(normals.mean(axis=0))
    assert np.degrees(np.arccos(resultant)) > PARAMS.normal_threshold_deg / 2  # the normals alone bend
    distance = np.full(len(points), 0.01)
    assert _flat_or(tangent, points, normals, distance, PARAMS, rng) is tangent  # and, refitted, it fits closer
    model = _flat_or(tangent, points, normals, distance, PARAMS, rng, np.full(len(points), 0.0022))
    assert model.shape == "plane" and abs(model.arrays["normal"][0] @ [0.0, 1.0, 0.0]) > 0.999


def test_a_bend_the_sensor_shows_keeps_the_curved_model():
    """The same arc from a sensor with 0.5 mm of noise: the plane leaves the arc's 1.3 mm, more than the noise."""
    rng = np.random.default_rng(6)
    points, normals, tangent = _gentle_arc(rng, noise=0.0005)
    assert _flat_or(tangent, points, normals, np.full(len(points), 0.01), PARAMS, rng,
                    np.full(len(points), 0.0005)) is tangent


def test_a_strip_of_a_pole_within_the_noise_of_a_plane_stays_the_pole_s():
    """A cluster of a pole's round: a strip 50 degrees wide of a 4 cm pole in 2 mm of noise lies within the
    noise model's 2.5 mm of its plane, but closer to the pole's cylinder; as a plane it would stand apart
    from the pole (an extra primitive of 89 points on the 10^6-point room's pole, seed 0, 5 mm)."""
    rng = np.random.default_rng(7)
    n = 400
    angle, along = rng.uniform(-np.radians(25), np.radians(25), n), rng.uniform(0.0, 0.3, n)
    normals = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(n)])
    points = np.column_stack([0.04 * normals[:, 0], 0.04 * normals[:, 1], along]) + rng.normal(0.0, 0.002, (n, 3))
    pole = _cylinder([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.04)
    sigma = np.full(n, 0.0025)
    centred = points - points.mean(axis=0)
    assert _rms_about(centred, np.linalg.svd(centred, full_matrices=False)[2][2]) < 0.0025  # within the noise
    assert _flat_or(pole, points, normals, np.full(n, 0.0075), PARAMS, rng, sigma) is pole
