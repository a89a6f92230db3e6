"""Extraction on synthetic scenes with ground truth: single views, 1-5 mm noise, clutter, outliers."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wba_rules import CloudError, DegenerateGeometryError, ExtractionParams, extract_primitives
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.evaluation import match_primitives
from wba_rules.perception.fitting import fit_cylinder
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.perception.synthetic import KINECT, PinholeCamera, make_room, make_scene

SPACING_M = 0.006  # about 150k points a scene: dense enough, quick enough


def _extract(scene, params=None, seed=0):
    # make_scene's noise is along each surface's normal, not along the sensor's rays as a depth
    # sensor's is (make_room's): its measurement model is the orthogonal fit's, whatever the default.
    params = replace(params or ExtractionParams(), curved_fit="orthogonal")
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    return extract_primitives(cloud, params, frame=world_frame(cloud, up=[0, 0, 1]), rng=seed)


# Accuracy over seeds 0-3, as means (one seed's luck neither passes nor fails a change). Measured
# on 2026-12-15 with the defaults (--noise auto, euclidean segments, --curved-fit orthogonal; along
# the rays 5 mm gives a worst angle of 0.67 deg and radius error of 3.6 mm), local optimisation until the
# inliers stop growing, and fragments merged (noise: type accuracy, max normal/axis error deg, max
# radius error m, mean inlier IoU, primitives beyond the 8 true ones):
#   1 mm: 1.00, 0.053, 0.0001, 0.992, 0.0    3 mm: 1.00, 0.151, 0.0004, 0.976, 0.0
#   5 mm: 1.00, 0.286, 0.0007, 0.962, 0.5
# (With --noise none and LCCP segments, the defaults before: 5 mm 1.00, 0.365, 0.0013, 0.879, 0.5.)
# On 2026-12-16, with the free points claimed (wba_rules/perception/claiming.py), the mean IoU is
# 0.9935, 0.987 and 0.980 (the rest unchanged: the models are not refitted to what they claim).
# Each bound allows about 1.5 times today's error (1 - IoU for the IoU; a whole primitive more
# where 1.5 times is less than one), so a change that doubles an error fails; without the claim,
# the 3 and 5 mm IoU bounds fail.
SEEDS = range(4)
BOUNDS = [(0.001, 0.95, 0.08, 0.00015, 0.990, 0.5), (0.003, 0.95, 0.23, 0.0006, 0.981, 0.5),
          (0.005, 0.95, 0.43, 0.0011, 0.970, 1.5)]


@pytest.mark.parametrize("noise, accuracy, angle, radius, iou, extra", BOUNDS)
def test_ground_truth_is_recovered(noise, accuracy, angle, radius, iou, extra):
    scores = []
    for seed in SEEDS:
        scene = make_scene(seed, noise_m=noise, spacing_m=SPACING_M)
        scores.append(match_primitives(_extract(scene).primitives, scene.truths, scene.labels))
    mean = {key: float(np.mean([getattr(s, key) for s in scores])) for key in
            ("type_accuracy", "max_angle_error_deg", "max_radius_error_m", "mean_iou", "extra_primitives")}
    assert mean["type_accuracy"] >= accuracy, mean
    assert mean["max_angle_error_deg"] <= angle, mean
    assert mean["max_radius_error_m"] <= radius, mean
    assert mean["mean_iou"] >= iou, mean
    assert mean["extra_primitives"] <= extra, mean


@pytest.mark.parametrize("seed", [2, 3])
def test_a_thin_rail_in_noise_as_large_as_its_radius_is_a_cylinder(seed):
    # Flat within the 15 mm inlier distance of 5 mm noise, and its normals, estimated over more
    # than its radius, look flat too; but a plane leaves it more than the noise.
    scene = make_scene(seed, noise_m=0.005, spacing_m=SPACING_M)
    rail = next(k for k, t in enumerate(scene.truths) if t.type == "cylinder" and t.model["radius"] < 0.025)
    match = match_primitives(_extract(scene).primitives, scene.truths, scene.labels).matches[rail]
    assert match.found and match.type_correct, match


def test_along_the_rays_the_pole_in_10_mm_of_noise_keeps_its_radius():
    # The room's noise is along each ray, as a depth sensor's; the orthogonal fit takes it for
    # noise across the surface, and on the voxels the 3.9 cm pole comes out about 12% too thin.
    # Cells one to two sigma wide (the default) average most of that noise out of their points,
    # and the orthogonal fit's bias, which grows as sigma^2 / R, with it; the fit along the rays
    # removes the rest, and "auto" (as the default, "debiased") takes it there, the pole being on cells.
    scene = make_room(0, noise_m=0.010)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    pole = next(k for k, t in enumerate(scene.truths) if t.name == "pole")
    truth = scene.truths[pole].model["radius"]
    errors = {}
    for cells, fit in (("voxels", "orthogonal"), ("noise", "rays"), ("noise", "orthogonal"), ("noise", "auto")):
        found = extract_primitives(cloud, ExtractionParams(curved_fit=fit, cells=cells),
                                   frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
        match = match_primitives(found.primitives, scene.truths, scene.labels).matches[pole]
        assert match.found, (cells, fit, match)
        errors[cells, fit] = match.radius_error_m / truth
    assert errors["noise", "rays"] <= 0.03 < 0.06 <= errors["voxels", "orthogonal"], errors
    assert errors["noise", "orthogonal"] <= min(0.04, errors["voxels", "orthogonal"] / 2)
    assert errors["noise", "auto"] == errors["noise", "rays"]


def test_the_mug_in_10_mm_of_noise_is_an_upright_cylinder_not_the_sphere_of_its_side_and_top(monkeypatch):
    """A sphere of about the mug's radius holds its side and the disc of its top, and wins the round by count;
    by distance the side and the top are a cylinder and a plane, and the sphere gives way to the cylinder
    (wba_rules.perception.capped). Room 0's mug is 81 working cells in 10 mm of noise, at the limit of what the
    search finds: a 1.4% change of the inlier distance (the noise fit weighted by the variance) moved it from
    8 of the extraction seeds 0-7 to 5, and without the capped cylinder from 0 to 2. Asked: found, upright,
    with most of the seeds; without, with fewer than half of what it is found with."""
    import wba_rules.perception.extraction as extraction

    scene = make_room(0, noise_m=0.010)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    frame = world_frame(cloud, up=[0, 0, 1])
    mug = next(k for k, t in enumerate(scene.truths) if t.name == "mug")

    def found(rng: int) -> bool:
        match = match_primitives(extract_primitives(cloud, frame=frame, rng=rng).primitives, scene.truths,
                                 scene.labels).matches[mug]
        return match.found and match.type_correct and match.angle_error_deg < 10.0

    seeds = range(8)
    with_capped = sum(found(rng) for rng in seeds)
    monkeypatch.setattr(extraction, "_capped_or", lambda model, mask, *args: (model, mask))
    without = sum(found(rng) for rng in seeds)
    assert with_capped > len(seeds) / 2 and 2 * without < with_capped, (with_capped, without)


@pytest.mark.parametrize("seed", [0, 2])
def test_on_a_sparse_room_the_debiased_fit_gives_the_pole_its_radius_back(seed):
    # 10^5 points (a 366x274 camera): too sparse for cells, so "auto" fits the pole orthogonally on its
    # voxels, and the 10 mm of noise along the rays makes it 10-14% thin. The default, "debiased", takes out
    # the bias that noise gives the orthogonal fit, simulated from the noise model (wba_rules.perception.fit_bias).
    camera = PinholeCamera(366, 274, KINECT.fx * 366 / 640, KINECT.fy * 366 / 640, 182.5, 136.5)
    scene = make_room(seed, noise_m=0.010, camera=camera, min_truth_points=33)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    frame = world_frame(cloud, up=[0, 0, 1])
    found = {fit: extract_primitives(cloud, ExtractionParams(curved_fit=fit), frame=frame, rng=0)
             for fit in ("orthogonal", "auto")}
    found["debiased"] = extract_primitives(cloud, ExtractionParams(), frame=frame, rng=0)
    errors = {}
    for fit, extraction in found.items():
        matches = match_primitives(extraction.primitives, scene.truths, scene.labels).matches
        for name in ("pole", "ball"):
            k = next(k for k, t in enumerate(scene.truths) if t.name == name)
            assert matches[k].found, (fit, name, matches[k])
            errors[fit, name] = matches[k].radius_error_m / scene.truths[k].model["radius"]
    assert errors["debiased", "pole"] <= 0.03 < 0.08 <= errors["orthogonal", "pole"], errors
    assert errors["debiased", "ball"] <= errors["orthogonal", "ball"], errors
    # auto leaves the voxels' fits orthogonal
    assert PrimitivesDocument.from_extraction(found["auto"]).to_json()["primitives"] == \
        PrimitivesDocument.from_extraction(found["orthogonal"]).to_json()["primitives"]


@pytest.mark.parametrize("seed", [1, 3])
def test_a_pipe_against_a_box_is_debiased_without_the_box_front_points_it_took(seed):
    # The pipe lies on the floor against the box front; along the contact lines the surfaces are tangent, so
    # points of the box front and the floor lie on the pipe within the noise and its round takes some. They
    # sit at the edge of its visible arc and make its orthogonal fit 3-7% larger than that of its own points;
    # the debiased fit, which models range noise alone, is fitted without them, and comes within 2.5% (the issue's
    # 2% is a median; this pipe was 1.84%, 2.10% once the noise fit was weighted by the variance, and is 2.29% since
    # the clustering distance follows the rays' spacing; over rooms 0-5 the median is 1.0%, 0.6-0.7% before).
    camera = PinholeCamera(366, 274, KINECT.fx * 366 / 640, KINECT.fy * 366 / 640, 182.5, 136.5)
    scene = make_room(seed, noise_m=0.010, camera=camera, min_truth_points=33)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    found = extract_primitives(cloud, ExtractionParams(curved_fit="debiased"),
                               frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    pipe = next(k for k, t in enumerate(scene.truths) if t.name == "pipe")
    match = match_primitives(found.primitives, scene.truths, scene.labels).matches[pipe]
    primitive = next(p for p in found.primitives if p.id == match.primitive)
    inliers = np.asarray(primitive.inlier_indices)
    truth = scene.truths[pipe].model
    start = (truth["point"], truth["axis"], truth["radius"])
    own = fit_cylinder(scene.points[inliers[scene.labels[inliers] == pipe]], init=start)
    everything = fit_cylinder(scene.points[inliers], init=start)
    assert (scene.labels[inliers] != pipe).sum() >= 20  # the contact lines' points are among its inliers,
    assert everything.radius_m > own.radius_m * 1.03  # and they move an orthogonal fit
    assert primitive.radius == pytest.approx(truth["radius"], rel=0.025)


def test_a_fit_along_the_rays_that_leaves_its_points_is_refused(monkeypatch):
    """A refinement along the rays can converge away from the points (on office1, a 7.9 cm cylinder became
    11.3 cm with an rms of 5 cm against 1.2 cm). Such a fit is refused and the orthogonal one kept: with every
    ray fit moved 5 cm off its points, the 10 mm room's primitives are those of ``curved_fit="orthogonal"``."""
    import wba_rules.perception.extraction as extraction

    scene = make_room(0, noise_m=0.010)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    frame = world_frame(cloud, up=[0, 0, 1])
    orthogonal = extract_primitives(cloud, ExtractionParams(curved_fit="orthogonal"), frame=frame, rng=0)
    fitted = extraction._along_rays
    calls = []

    def astray(model, points, sensor, rng):
        calls.append(model.shape)
        along = fitted(model, points, sensor, rng)
        key = "center" if along.shape == "sphere" else "point"
        return extraction.Model(along.shape, {**along.arrays, key: along.arrays[key] + [0.05, 0.0, 0.0]},
                                along.valid)

    monkeypatch.setattr(extraction, "_along_rays", astray)
    refused = extract_primitives(cloud, ExtractionParams(curved_fit="auto"), frame=frame, rng=0)
    assert calls  # the room's curved primitives stand on cells: auto fits them along the rays
    assert PrimitivesDocument.from_extraction(refused).to_json()["primitives"] == \
        PrimitivesDocument.from_extraction(orthogonal).to_json()["primitives"]


def test_four_point_sphere_sampler_also_finds_the_balls():
    scene = make_scene(3, noise_m=0.002, spacing_m=SPACING_M)
    result = _extract(scene, ExtractionParams(sphere_sampler="four_points"))
    score = match_primitives(result.primitives, scene.truths, scene.labels)
    balls = [m for m, t in zip(score.matches, scene.truths) if t.type == "sphere"]
    assert all(m.type_correct and m.radius_error_m < 0.005 for m in balls), balls


def test_same_seed_same_output_and_another_seed_finds_the_same_scene():
    scene = make_scene(4, noise_m=0.003, spacing_m=SPACING_M)
    first = PrimitivesDocument.from_extraction(_extract(scene, seed=7)).to_json()
    again = PrimitivesDocument.from_extraction(_extract(scene, seed=7)).to_json()
    assert first == again
    other = _extract(scene, seed=8)
    assert PrimitivesDocument.from_extraction(other).to_json()["seed"] == 8
    # another seed samples other hypotheses, but the scene it finds is the ground truth all the same
    for seed_result in (_extract(scene, seed=7), other):
        score = match_primitives(seed_result.primitives, scene.truths, scene.labels)
        assert all(m.type_correct for m in score.matches), score.matches


def test_records_are_complete_and_in_the_world_frame():
    scene = make_scene(5, noise_m=0.002, spacing_m=SPACING_M)
    result = _extract(scene)
    floor = max(result.primitives, key=lambda p: p.area)
    assert floor.type == "plane" and floor.normal[2] > 0.999  # up, toward the sensor
    assert 2.0 < floor.area < 1.8 * 1.6 * 1.05  # the visible floor, minus what objects hide
    assert floor.offset == pytest.approx(0.0, abs=0.003)
    for p in result.primitives:
        assert p.inlier_count == len(p.inlier_indices) > 0
        assert np.all(np.diff(p.inlier_indices) > 0)
        assert 0.0 <= p.coverage <= 1.0 and p.rms < 0.01
        assert p.extent[0] >= p.extent[1] >= p.extent[2]
        if p.type == "cylinder":
            assert p.axis[2] >= 0 and p.length > 0
    upright = [p for p in result.primitives if p.type == "cylinder" and p.axis[2] > 0.99]
    bin_truth = scene.truths[3].model
    bin_found = min(upright, key=lambda p: abs(p.radius - bin_truth["radius"]))
    assert bin_found.length == pytest.approx(np.ptp([0, bin_truth["length"]]), abs=0.02)
    assert 0.35 < bin_found.coverage < 0.6  # one view sees about half a cylinder


def test_only_requested_shapes_are_fitted():
    scene = make_scene(6, noise_m=0.002, spacing_m=SPACING_M)
    result = _extract(scene, ExtractionParams(shapes="plane"))
    assert {p.type for p in result.primitives} == {"plane"}


def test_fewer_points_than_tau_min(rng):
    cloud = cloud_from_array(rng.uniform(size=(50, 3)))
    with pytest.raises(CloudError, match="only 50 valid points, fewer than tau_min = 100"):
        extract_primitives(cloud, rng=0)


def test_points_on_one_line_are_refused():
    line = np.outer(np.linspace(0.1, 2, 500), [1.0, 0.5, 0.2])
    cloud = cloud_from_array(line, source="line.xyz")
    with pytest.raises(DegenerateGeometryError, match="line.xyz: all points lie on one line"):
        extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)


def test_tau_max_skips_and_reports_a_huge_segment():
    scene = make_scene(0, noise_m=0.002, spacing_m=0.02, clutter_blobs=0, outlier_fraction=0)
    result = _extract(scene, ExtractionParams(voxel_size_m=0.02, tau_max=500, segment_eps_m=0.05))
    assert result.skipped_segments and "tau_max = 500" in result.skipped_segments[0].reason
