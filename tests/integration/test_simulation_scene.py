"""The clear-path scene in MuJoCo, seen by ray-cast depth and decomposed by the library's own
perception (issue 11, point 7: sensing and perception). What a person sees in the scene: the
floor, the chair's back, the box's front face, the standing pipe; never the simulator's truth."""

from __future__ import annotations


import numpy as np
import pytest

from tests.conftest import REPO
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.rules import derive, derive_into, load_ruleset, table_from_document
from wba_rules.simulation import DepthCamera, clear_path_scene, kinect_noise, look_at, ray_cast_cloud
from wba_rules.simulation.clear_path import ClearPathSettings, perceive

EYE = (0.0, 0.0, 1.5)  # the robot's head at its start, 1.5 m above the floor


def _perceive(scene):
    """Three views from the start, merged, decomposed by the library's extraction (as the experiment does)."""
    return perceive(scene, ClearPathSettings(), 0)[0]


@pytest.fixture(scope="module")
def seen():
    scene = clear_path_scene()
    extraction = _perceive(scene)
    derivation = derive(load_ruleset(REPO / "rulesets" / "armar3.yaml"),
                        table_from_document(PrimitivesDocument.from_extraction(extraction)))
    return scene, extraction, derivation


def _near(primitives, xy, radius=0.35):
    return [p for p in primitives if np.hypot(p.centroid[0] - xy[0], p.centroid[1] - xy[1]) < radius]


def test_the_floor_is_one_level_plane_at_height_zero(seen):
    _, extraction, _ = seen
    floor = max(extraction.primitives, key=lambda p: p.area)
    assert floor.type == "plane" and floor.normal[2] > 0.999 and abs(floor.centroid[2]) < 0.01
    assert floor.area > 4.0


def test_the_obstacles_are_found_where_they_stand_with_push_and_lift_hypotheses(seen):
    scene, extraction, derivation = seen
    by_id = {}
    for record in derivation.records():
        by_id.setdefault(record["primitive_id"], set()).add(record["affordance"])
    # the chair's back: a vertical plane facing the robot, about 45 x 45 cm, that can be pushed
    chair = scene.body_position("chair")
    backs = [p for p in _near(extraction.primitives, chair[:2]) if p.type == "plane" and abs(p.normal[2]) < 0.1
             and p.centroid[2] > 0.5]
    assert backs and "Push" in by_id[max(backs, key=lambda p: p.area).id]
    # the box's front face, vertical, pushable
    box = scene.body_position("box")
    fronts = [p for p in _near(extraction.primitives, box[:2]) if p.type == "plane" and abs(p.normal[2]) < 0.1]
    assert fronts and "Push" in by_id[max(fronts, key=lambda p: p.area).id]
    # the pipe: an upright cylinder of 5 cm radius, liftable
    pipe = scene.body_position("pipe")
    cylinders = [p for p in _near(extraction.primitives, pipe[:2], 0.5) if p.type == "cylinder"]
    assert cylinders
    largest = max(cylinders, key=lambda p: p.inlier_count)
    assert largest.radius == pytest.approx(0.05, rel=0.15) and abs(largest.axis[2]) > 0.98
    assert "Lift" in by_id[largest.id]


def test_a_fixed_box_is_welded_and_the_others_are_free():
    import mujoco

    for fixed in (False, True):
        scene = clear_path_scene(fixed_box=fixed)
        joints = {name: scene.model.body_jntnum[mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, name)]
                  for name in ("chair", "box", "pipe")}
        assert joints == {"chair": 1, "box": 0 if fixed else 1, "pipe": 1}
        assert scene.body_position("box")[2] == pytest.approx(0.2, abs=0.01)  # resting on the floor


def test_ray_casting_hits_the_floor_where_a_pinhole_camera_says():
    scene = clear_path_scene()
    camera = DepthCamera(EYE, look_at(EYE, (2.0, 0.0, 0.0)), 64, 48)
    points, geoms = ray_cast_cloud(scene.model, scene.data, [camera], noise=False)
    import mujoco

    floor = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    on_floor = points[geoms == floor]
    assert len(on_floor) > 1000 and np.abs(on_floor[:, 2]).max() < 1e-9  # exactly on z = 0 without noise
    # the optical axis meets the floor at the look-at point (the middle pixels straddle it)
    middle = DepthCamera(EYE, camera.rotation, 2, 2).ray_directions().mean(axis=0)
    hit = np.asarray(EYE) + middle * (-EYE[2] / middle[2])
    np.testing.assert_allclose(hit[:2], [2.0, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="one sensor position"):
        ray_cast_cloud(scene.model, scene.data, [camera, DepthCamera((1, 0, 1), camera.rotation)])


def test_the_depth_noise_grows_with_the_square_of_the_range():
    rng = np.random.default_rng(0)
    for r in (1.0, 2.0, 4.0):
        sample = kinect_noise(np.full(20000, r), rng)
        assert np.std(sample) == pytest.approx(1.6e-3 * r**2, rel=0.03)


@pytest.mark.parametrize("fixed_box", [False, True], ids=["free box", "fixed box"])
def test_touching_the_box_validates_its_push_or_rejects_it_when_it_is_fixed(tmp_path, fixed_box):
    """The paper's validation of the box (Sec. III-A): pushed along its face's normal, the free box gives
    way below the push threshold and its Push is validated; welded to the floor it resists, and the Push is
    rejected. Perception and the decision use the library only; the simulator's truth picks which face to
    test and checks what was touched."""
    from wba_rules.kb import KnowledgeBase
    from wba_rules.simulation.probe import push_probe
    from wba_rules.validation import belief_rows, hypothesis_record, observe
    from wba_rules.validation.oacs import list_oacs

    scene = clear_path_scene(fixed_box=fixed_box)
    extraction = _perceive(scene)
    box = scene.body_position("box")
    face = max((p for p in _near(extraction.primitives, box[:2]) if p.type == "plane" and abs(p.normal[2]) < 0.1),
               key=lambda p: p.area)
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.assert_primitives(PrimitivesDocument.from_extraction(extraction))
        derive_into(kb, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
        push = next(r["hypothesis"] for r in belief_rows(kb) if r["affordance"] == "Push"
                    and r["primitive"] == face.id)
        record = hypothesis_record(kb, push)
        away = -np.asarray(face.normal) * [1, 1, 0]  # into the face, as the OAC would push
        reading = push_probe(scene, face.centroid, away / np.linalg.norm(away),
                             max_force_n=1.5 * record.threshold_n)
        assert reading.body == "box"
        update = observe(kb, push, reading.observation("1b"))
        if fixed_box:
            assert reading.resistance_n > record.threshold_n and reading.moved_m < 0.005
            assert update.status == "rejected" and list_oacs(kb) == []
        else:
            assert reading.resistance_n < 0.6 * record.threshold_n and reading.moved_m >= 0.01
            assert update.status == "validated" and [o["action"] for o in list_oacs(kb)] == ["push"]


@pytest.mark.parametrize("name", ["pipe", "chair", "box"])
def test_a_grasp_and_lift_reads_the_bodys_weight_and_lets_it_settle_back(name):
    import mujoco

    from wba_rules.simulation import grasp_probe

    scene = clear_path_scene()
    body = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, name)
    weight = float(scene.model.body_subtreemass[body]) * 9.81  # the closed form: m g
    before = np.array(scene.body_position(name))
    reading = grasp_probe(scene, name, before + [0, 0, 0.1], max_force_n=2 * weight)
    assert reading.resistance_n == pytest.approx(weight, rel=0.1) and reading.moved_m >= 0.01
    np.testing.assert_allclose(scene.body_position(name), before, atol=0.01)  # put down where it was


def test_lifting_validates_the_pipes_lift_and_rejects_the_chairs(tmp_path):
    """The paper lifts the pipe and pushes the chair: ARMAR-III lifts 3 kg (theta_4 = 29 N); the pipe weighs
    1 kg, the chair 5 kg. Each is grasped above its primitive's centroid; the simulator says what is held."""
    from wba_rules.kb import KnowledgeBase
    from wba_rules.simulation import grasp_probe
    from wba_rules.validation import belief_rows, hypothesis_record, observe

    scene = clear_path_scene()
    extraction = _perceive(scene)
    pipe, chair = (np.array(scene.body_position(n)) for n in ("pipe", "chair"))
    cylinder = max((p for p in _near(extraction.primitives, pipe[:2], 0.5) if p.type == "cylinder"),
                   key=lambda p: p.inlier_count)
    seat = max((p for p in _near(extraction.primitives, chair[:2]) if p.type == "plane" and p.normal[2] > 0.9),
               key=lambda p: p.area)
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.assert_primitives(PrimitivesDocument.from_extraction(extraction))
        derive_into(kb, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
        lifts = {r["primitive"]: r["hypothesis"] for r in belief_rows(kb) if r["affordance"] == "Lift"}
        outcome = {}
        for body, primitive in (("pipe", cylinder), ("chair", seat)):
            record = hypothesis_record(kb, lifts[primitive.id])
            status, tries = "hypothesized", 0
            while status == "hypothesized" and tries < 3:  # a low prior needs more than one lift to decide
                reading = grasp_probe(scene, body, np.asarray(primitive.centroid),
                                      max_force_n=1.5 * record.threshold_n)
                status, tries = observe(kb, record.iri, reading.observation("2b")).status, tries + 1
            outcome[body] = status
    assert outcome == {"pipe": "validated", "chair": "rejected"}
