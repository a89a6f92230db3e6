"""Algorithm 1 per segment with each segmentation: LCCP cuts what touches at concave edges, euclidean does not."""

from __future__ import annotations

import numpy as np
import pytest

import wba_rules
from wba_rules import ParameterError
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception import ExtractionParams
from wba_rules.perception.synthetic import make_room


@pytest.fixture(scope="module")
def room():
    return make_room(0, noise_m=0.002)


def segments_of(extraction, scene) -> dict[str, set[int]]:
    """The segments of the primitives that are mostly the points of each named truth."""
    found: dict[str, set[int]] = {}
    for p in extraction.primitives:
        labels = scene.labels[p.inlier_indices]
        labels = labels[labels >= 0]
        if len(labels) and np.mean(labels == np.bincount(labels).argmax()) > 0.8:
            found.setdefault(scene.truths[np.bincount(labels).argmax()].name, set()).add(p.segment)
    return found


def extract(scene, segmentation):
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    return wba_rules.extract_primitives(cloud, ExtractionParams(segmentation=segmentation),
                                        frame=world_frame(cloud, up=[0, 0, 1]), rng=0)


def test_lccp_gives_what_stands_on_the_floor_segments_of_its_own(room):
    """The box stands on the floor, the pipe lies against the box and the floor, the pole stands on it: one
    euclidean cluster, and LCCP's convex parts, each apart from the floor."""
    euclidean = segments_of(extract(room, "euclidean"), room)
    assert euclidean["floor"] & euclidean["box top"] & euclidean["pipe"]  # all touching: one segment
    lccp = segments_of(extract(room, "lccp"), room)
    for name in ("box top", "box front", "pipe", "pole", "ball"):
        assert name in lccp, sorted(lccp)
        assert not lccp[name] & lccp["floor"], (name, lccp)
    assert lccp["box top"] & lccp["box front"]  # the box's faces meet at convex edges: one part
    assert not lccp["pipe"] & lccp["box front"]


def test_one_segment_for_the_whole_cloud(room):
    extraction = extract(room, "none")
    assert {p.segment for p in extraction.primitives} == {0}
    assert {"floor", "box top", "pipe"} <= set(segments_of(extraction, room))


def test_the_segmentation_is_recorded_and_an_lccp_seed_below_two_voxels_is_refused():
    params = ExtractionParams(segmentation="lccp")
    assert wba_rules.perception.records.params_to_dict(params)["segmentation"] == "lccp"
    with pytest.raises(ParameterError, match=r"The 'lccp_seed_m' parameter \(0.01\) must be at least twice "
                                             r"'lccp_voxel_m' \(0.0075\)"):
        ExtractionParams(lccp_seed_m=0.01)


def test_lccp_parts_too_small_to_decompose_are_pooled_where_they_touch():
    from wba_rules.perception.segmentation import _pool_small_parts

    rng = np.random.default_rng(0)
    big = rng.uniform(0, 1, (300, 3)) * [1.0, 1.0, 0.0]  # a floor patch, one segment
    halves = rng.uniform(0, 0.05, (60, 3)) + [3.0, 0.0, 0.0]  # one small object LCCP cut in two
    far = rng.uniform(0, 0.05, (40, 3)) + [6.0, 0.0, 0.0]  # a small part on its own
    points = np.concatenate([big, halves, far])
    labels = np.concatenate([np.zeros(300), np.repeat([1, 2], 30), np.full(40, 3)]).astype(np.int64)
    pooled = _pool_small_parts(points, labels, ExtractionParams(tau_min=100, segment_eps_m=0.02))
    assert (pooled[:300] == 0).all()
    assert len(set(pooled[300:360])) == 1 and pooled[300] == 1  # the two halves, one segment, second largest
    assert (pooled[360:] == 2).all()
    nothing = np.full(len(points), -1)  # LCCP gave no segment (a cloud of one voxel, no normals)
    assert (_pool_small_parts(points, nothing, ExtractionParams()) == -1).all()


def test_a_sparse_scene_keeps_most_of_its_small_objects_with_lccp():
    """30k points over the synthetic scene (about 1.2 cm apart): LCCP's supervoxels are few on a ball or a mug,
    and their parts fall below tau_min. Unpooled, 6 of the 8 true primitives are found; pooled, 7 (euclidean
    segments find all 8 at this density: LCCP still loses one, see docs/benchmarks.md)."""
    from wba_rules.perception.evaluation import match_primitives
    from wba_rules.perception.synthetic import scaled_scene

    scene = scaled_scene(0, 30_000, noise_m=0.003)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    result = wba_rules.extract_primitives(cloud, ExtractionParams(segmentation="lccp"),
                                          frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    score = match_primitives(result.primitives, scene.truths, scene.labels)
    assert score.truths_found >= len(scene.truths) - 1 and score.type_accuracy == 1.0, score
