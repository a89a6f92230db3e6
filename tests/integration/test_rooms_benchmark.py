"""benchmarks/rooms.py's summary: the radius errors pooled per noise level."""

from __future__ import annotations

from types import SimpleNamespace

from tests.helpers import load_benchmark


def _truth(name, radius=None):
    return SimpleNamespace(name=name, model={} if radius is None else {"radius": radius})


def _match(truth, found, error=None):
    return SimpleNamespace(truth=truth, found=found, radius_error_m=error)


def test_the_radius_errors_are_relative_by_truth_and_only_of_curved_truths_found():
    rooms = load_benchmark("rooms")
    scene = SimpleNamespace(truths=[_truth("floor"), _truth("pole", 0.04), _truth("ball", 0.10)])
    first = SimpleNamespace(recall=1.0, precision=1.0,
                            matches=[_match(0, True), _match(1, True, 0.002), _match(2, True, 0.001)])
    second = SimpleNamespace(recall=0.5, precision=0.5,
                             matches=[_match(0, True), _match(1, True, 0.0004), _match(2, False, 0.05)])
    errors = rooms.radius_errors([(scene, first), (scene, second)])
    assert errors.keys() == {"pole", "ball"}  # the floor has no radius; the missed ball's error is no error
    assert [round(e, 6) for e in errors["pole"]] == [0.05, 0.01]
    assert [round(e, 6) for e in errors["ball"]] == [0.01]
    line = rooms.noise_summary([(scene, first), (scene, second)])
    # pooled: 5%, 1%, 1% -> median 1%; the pole's median is the mean of its two, 3%
    assert "mean recall 0.75, mean precision 0.75" in line
    assert "over the 3 cylinders and spheres found 1.0%" in line
    assert "pole 3.0% (max 5.0%)" in line and "ball 1.0% (max 1.0%)" in line
