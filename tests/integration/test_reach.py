"""Reachability (wba_rules.reach, wba reach): URDF chains, capability maps and their cache, robot placement, Fig. 7."""

from __future__ import annotations

import dataclasses
import io
import json

import numpy as np
import pytest
from PIL import Image

from tests.conftest import REPO
from wba_rules.cli.main import main
from wba_rules.errors import PlacementError, ReachMapError, RobotModelError
from wba_rules.perception.primitive import GraspPoint, Primitive
from wba_rules.reach import (SHIPPED_URDF, Footprint, MapParams, build_map, footprint_collides, load_map, load_robot,
                             obstacle_footprints, place, reach_scores)
from wba_rules.reach.image import placement_image
from wba_rules.reach.placement import base_pose_matrix

L1, L2 = 0.4, 0.3
PLANAR = f"""<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1" velocity="1"/>
  </joint>
  <link name="upper"/>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="lower"/>
  <joint name="tip_joint" type="fixed"><parent link="lower"/><child link="tip"/><origin xyz="{L2} 0 0"/></joint>
  <link name="tip"/>
</robot>
"""
SMALL = MapParams(samples=60_000, voxel_m=0.08, directions=60)


@pytest.fixture(scope="module")
def arm():
    return load_robot()


@pytest.fixture(scope="module")
def small_map(arm, tmp_path_factory):
    path = tmp_path_factory.mktemp("reach") / "map.npz"
    return build_map(arm, SMALL, cache_dir=False, output=path)


def _plane(pid, centroid, normal, axes, extent):
    centroid, normal = np.asarray(centroid, dtype=float), np.asarray(normal, dtype=float)
    return Primitive(id=pid, type="plane", area=float(extent[0] * extent[1]), centroid=tuple(centroid),
                     extent=tuple(extent), extent_axes=tuple(tuple(a) for a in axes), inlier_count=3,
                     inlier_indices=np.arange(3), rms=0.001, coverage=1.0, segment=0, normal=tuple(normal),
                     offset=-float(normal @ centroid))


def _cylinder(pid, point, radius, length, grasp_points=()):
    return Primitive(id=pid, type="cylinder", area=2 * np.pi * radius * length, centroid=tuple(point),
                     extent=(length, 2 * radius, 2 * radius), extent_axes=((0, 0, 1), (1, 0, 0), (0, 1, 0)),
                     inlier_count=3, inlier_indices=np.arange(3), rms=0.001, coverage=0.5, segment=0,
                     point=tuple(point), axis=(0.0, 0.0, 1.0), radius=radius, length=length,
                     grasp_points=tuple(grasp_points))


FLOOR = _plane("P000", (0, 0, 0.0), (0, 0, 1), [(1, 0, 0), (0, 1, 0), (0, 0, 1)], (6.0, 6.0, 0.01))
# A box's top, 0.75 m high, over x 0.7..1.3 and y -0.4..0.4; a mug on it; a pillar to its left.
BOX = _plane("P001", (1.0, 0.0, 0.75), (0, 0, 1), [(1, 0, 0), (0, 1, 0), (0, 0, 1)], (0.6, 0.8, 0.01))
MUG = _cylinder("P002", (0.85, 0.0, 0.80), 0.04, 0.10, [GraspPoint((0.85, 0.0, 0.85), (0.0, 0.0, -1.0)),
                                                         GraspPoint((0.81, 0.0, 0.80), (1.0, 0.0, 0.0))])
PILLAR = _cylinder("P003", (0.3, 0.75, 0.75), 0.10, 1.5)
GRASP, APPROACH = np.array([0.85, 0.0, 0.85]), np.array([0.0, 0.0, -1.0])


# --- URDF chains ----------------------------------------------------------------------------------------------

def test_forward_kinematics_of_a_planar_arm_is_the_closed_form():
    planar = load_robot(PLANAR)
    assert (planar.base, planar.ee, planar.joint_names) == ("base", "tip", ("shoulder", "elbow"))
    q = np.random.default_rng(0).uniform(planar.lower, planar.upper, size=(50, 2))
    expected = np.column_stack([L1 * np.cos(q[:, 0]) + L2 * np.cos(q.sum(axis=1)),
                                L1 * np.sin(q[:, 0]) + L2 * np.sin(q.sum(axis=1)), np.zeros(len(q))])
    one_by_one = np.array([planar.forward(row)[:3, 3] for row in q])  # Pinocchio
    batch = planar.forward_batch(q)  # numpy, from Pinocchio's joint placements
    np.testing.assert_allclose(one_by_one, expected, atol=1e-12)
    np.testing.assert_allclose(batch[:, :3, 3], expected, atol=1e-12)
    np.testing.assert_allclose(batch[:, :3, 0], np.column_stack([np.cos(q.sum(1)), np.sin(q.sum(1)), 0 * q[:, 0]]),
                               atol=1e-12)
    np.testing.assert_allclose(planar.lower, [-3.1, -2.5])


def test_the_shipped_robot_defaults_to_the_right_hand_from_the_platform(arm):
    assert (arm.base, arm.ee, arm.dof) == ("platform", "right_hand", 10)
    assert arm.joint_names[:3] == ("hip_pitch", "hip_roll", "hip_yaw") and arm.joint_names[-1] == "right_wrist_pitch"
    assert arm.footprint == Footprint("circle", radius_m=0.35)
    assert 1.6 < arm.height_m < 1.8  # ARMAR-III stands about 1.75 m tall
    # The arm hangs at the zero pose: shoulder 1.375 m high, 0.31 + 0.24 + 0.13 m of arm below it.
    np.testing.assert_allclose(arm.forward(np.zeros(10))[:3, 3], [0.0, -0.232, 1.375 - 0.68], atol=1e-9)
    torso = load_robot(base="torso")
    assert (torso.ee, torso.dof) == ("right_hand", 7)
    np.testing.assert_allclose(torso.floor_from_base[:3, 3], [0, 0, 0.89])


def test_the_default_end_effector_is_the_tip_of_the_longest_chain_ties_to_the_first():
    text = PLANAR.replace("</robot>", """
  <joint name="spur" type="revolute"><parent link="base"/><child link="stub"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="stub"/>
  <joint name="twin" type="fixed"><parent link="lower"/><child link="tip2"/></joint>
  <link name="tip2"/>
</robot>""")
    assert load_robot(text).ee == "tip"  # two joints beat one; tip and tip2 tie, tip comes first
    assert load_robot(text, base="upper").joint_names == ("elbow",)


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace("</robot>", ""), "the XML does not parse"),
    (lambda t: t.replace('<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>', ""), "does not specify limits"),
    (lambda t: t.replace('<child link="lower"/>', '<child link="lowr"/>'), "'lowr', which is not in the URDF"),
])
def test_a_urdf_that_does_not_parse_is_one_line_naming_the_file(tmp_path, change, message):
    path = tmp_path / "broken.urdf"
    path.write_text(change(PLANAR))
    with pytest.raises(RobotModelError) as caught:
        load_robot(path)
    assert message in str(caught.value) and str(path) in str(caught.value) and "\n" not in str(caught.value)


def test_links_not_in_the_urdf_and_bases_above_nothing_are_refused():
    with pytest.raises(RobotModelError, match=r"no link 'right_hnd' \(the end effector\).*near: right_hand"):
        load_robot(ee="right_hnd")
    with pytest.raises(RobotModelError, match="the base 'left_hand' is not an ancestor of the end effector"):
        load_robot(base="left_hand", ee="right_hand")


# --- capability maps ------------------------------------------------------------------------------------------

def test_a_map_scores_voxels_by_the_directions_their_samples_hit(small_map, arm):
    assert small_map.header["format"] == "wba-rules/reach-map" and small_map.header["urdf_sha256"] == arm.urdf_sha256
    assert small_map.coverage.shape == (len(small_map.voxels), 60)
    np.testing.assert_allclose(small_map.scores, small_map.coverage.mean(axis=1))
    assert 0 < small_map.scores.min() and small_map.scores.max() <= 1
    # Every sample lands in a reachable voxel, with its approach among the voxel's directions.
    q = np.random.default_rng(SMALL.seed).uniform(arm.lower, arm.upper, size=(200, arm.dof))
    poses = arm.forward_batch(q)
    rows = small_map.rows(poses[:, :3, 3])
    bins = np.argmax(poses[:, :3, 2] @ small_map.directions.T, axis=1)  # the nearest bin of each approach
    assert np.all(rows >= 0) and np.all(small_map.coverage[rows, bins])
    assert np.all(small_map.score_at(poses[:, :3, 3], poses[:, :3, 2]) > 0)
    assert small_map.score_at([[0.0, 0.0, 5.0]])[0] == 0.0  # above the robot


def test_the_cache_loads_the_same_bytes_and_refuses_another_urdf(tmp_path, arm):
    params = MapParams(samples=20_000, voxel_m=0.1, directions=40)
    first = build_map(arm, params, cache_dir=tmp_path)
    assert not first.from_cache and first.path.parent == tmp_path
    written = first.path.read_bytes()
    again = build_map(arm, params, cache_dir=tmp_path)
    assert again.from_cache and again.path == first.path and again.path.read_bytes() == written
    assert again.to_bytes() == written  # what was loaded is what was built
    assert build_map(arm, params, cache_dir=False).to_bytes() == written  # a build's bytes depend on its inputs only
    assert build_map(arm, dataclasses.replace(params, seed=1), cache_dir=tmp_path).path != first.path
    planar = build_map(load_robot(PLANAR), MapParams(samples=2000, voxel_m=0.05), cache_dir=tmp_path)
    assert planar.path != first.path
    with pytest.raises(ReachMapError, match="built for another URDF"):
        load_map(planar.path, urdf=SHIPPED_URDF)
    with pytest.raises(ReachMapError, match="built for another URDF"):
        place(planar, arm, GRASP, APPROACH)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ReachMapError, match="not a reachability map"):
        load_map(tmp_path / "junk.npz")


# --- placement ------------------------------------------------------------------------------------------------

def test_placements_reach_the_grasp_point_by_forward_kinematics(small_map, arm):
    rng = np.random.default_rng(3)
    q = rng.uniform(arm.lower, arm.upper, size=(8, arm.dof))
    poses = arm.forward_batch(q)
    world = base_pose_matrix(1.5, -0.5, 0.7) @ arm.floor_from_base  # any pose: the robot may stand anywhere
    for pose in poses:
        grasp = world[:3, :3] @ pose[:3, 3] + world[:3, 3]
        approach = world[:3, :3] @ pose[:3, 2]
        placement = place(small_map, arm, grasp, approach)
        reached = (base_pose_matrix(*placement.base) @ arm.floor_from_base @ arm.forward(placement.joints))
        assert np.linalg.norm(reached[:3, 3] - grasp) < 0.005
        np.testing.assert_allclose(placement.ee_position, reached[:3, 3], atol=1e-9)
        assert np.all((placement.joints >= arm.lower) & (placement.joints <= arm.upper))
        assert reach_scores(small_map, placement.base, [grasp], [approach])[0] > 0  # in the map's reachable set
        assert reach_scores(small_map, placement.base, [grasp + [3.0, 0.0, 0.0]])[0] == 0  # 3 m off: discarded
        assert placement.score == placement.candidates.score.max() or placement.ik_attempts > 1


def _overlaps_box(x, y, radius):
    """A circle against the box top's rectangle, in closed form."""
    dx = np.maximum(np.abs(x - 1.0) - 0.3, 0.0)
    dy = np.maximum(np.abs(y) - 0.4, 0.0)
    return np.hypot(dx, dy) < radius


def test_excluded_poses_collide_and_the_chosen_one_does_not(small_map, arm):
    placement = place(small_map, arm, GRASP, APPROACH, primitives=[FLOOR, BOX, MUG, PILLAR])
    assert sorted(o.id for o in placement.obstacles) == ["P001", "P002", "P003"]  # the floor is no obstacle
    candidates = placement.candidates
    assert candidates.collides.any() and not candidates.collides.all()
    radius = arm.footprint.radius_m
    box = _overlaps_box(candidates.x, candidates.y, radius)
    pillar = np.hypot(candidates.x - 0.3, candidates.y - 0.75) < radius + 0.1
    mug = np.hypot(candidates.x - 0.85, candidates.y) < radius + 0.04
    # The obstacles' outlines are polygons around their circles: allow them a few millimetres.
    margin = np.minimum(np.abs(np.hypot(candidates.x - 0.3, candidates.y - 0.75) - radius - 0.1),
                        np.abs(np.hypot(candidates.x - 0.85, candidates.y) - radius - 0.04)) > 0.003
    np.testing.assert_array_equal(candidates.collides[margin], (box | pillar | mug)[margin])
    x, y, _ = placement.base
    assert not _overlaps_box(x, y, radius) and np.hypot(x - 0.3, y - 0.75) > radius + 0.1
    free = place(small_map, arm, GRASP, APPROACH)
    assert not free.candidates.collides.any() and len(free.candidates) == len(candidates)


def test_a_rectangle_footprint_collides_where_its_area_overlaps():
    wall = [_plane("W", (0.0, 1.0, 1.0), (0, -1, 0), [(1, 0, 0), (0, 0, 1), (0, 1, 0)], (2.0, 2.0, 0.01))]
    obstacles = obstacle_footprints(wall, z_max=1.7)
    assert len(obstacles) == 1 and len(obstacles[0].polygon) == 2  # a vertical wall seen edge-on: a segment
    footprint = Footprint("rectangle", length_m=0.6, width_m=0.4)
    # The wall is the segment y = 1, -1 <= x <= 1. Half the rectangle's extent across it: 0.2 m at yaw 0, 0.3 m
    # turned by 90 degrees, 0.3 sin(yaw) + 0.2 cos(yaw) between.
    poses = [(0.0, 0.75, 0.0), (0.0, 0.75, np.pi / 2), (0.0, 0.85, 0.0), (1.25, 0.9, np.pi / 2), (0.0, 0.65, np.pi / 2),
             (0.0, 0.71, 1.0), (0.0, 0.71, 0.0)]
    np.testing.assert_array_equal(footprint_collides(footprint, poses, obstacles),
                                  [False, True, True, False, False, True, False])


def test_grasp_points_out_of_reach_say_how_far(small_map, arm):
    with pytest.raises(PlacementError, match=r"out of reach from every base pose.* m below it"):
        place(small_map, arm, (0.0, 0.0, 3.5), APPROACH)
    with pytest.raises(PlacementError, match="collide with the scene"):
        surrounded = _plane("P009", (0.0, 0.0, 1.0), (0, 0, 1), [(1, 0, 0), (0, 1, 0), (0, 0, 1)], (6.0, 6.0, 0.01))
        place(small_map, arm, (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), primitives=[surrounded])


def test_the_fig_7_image_is_a_png_of_many_colours(small_map, arm):
    placement = place(small_map, arm, GRASP, APPROACH, primitives=[FLOOR, BOX, MUG, PILLAR])
    data = placement_image(placement, footprint=arm.footprint)
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    image = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 20
    red = (image[..., 0] > 200) & (image[..., 1] < 60) & (image[..., 2] < 60)
    assert red.sum() > 20  # the grasp point


# --- the command line -----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def kb_file(tmp_path_factory):
    from tests.helpers import synthetic_document
    from wba_rules.kb import KnowledgeBase

    path = tmp_path_factory.mktemp("reachkb") / "kb.sqlite"
    document = dataclasses.replace(synthetic_document(0, spacing_m=0.02), primitives=(FLOOR, BOX, MUG, PILLAR))
    with KnowledgeBase.open(path) as kb:
        kb.assert_primitives(document)
    return path


def _fails(capsys, argv, *expected):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wba: error: ")
    for text in expected:
        assert text in err, err
    return err


def test_reach_build_then_place_from_the_command_line(tmp_path, small_map, kb_file, capsys):
    out = tmp_path / "map.npz"
    argv = ["reach", "build", "shipped", "--samples", "20000", "--voxel", "0.1", "--cache-dir", str(tmp_path / "c"),
            "-o", str(out)]
    assert main(argv) == 0
    assert "built in" in capsys.readouterr().err and out.is_file()
    assert main(argv) == 0
    assert "read from the cache" in capsys.readouterr().err
    image = tmp_path / "fan.png"
    assert main(["reach", "place", "--kb", str(kb_file), "--grasp", "P002/grasp/0", "--map", str(small_map.path),
                 "--image", str(image), "--format", "json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"base", "score", "joints", "ee_position", "query_ms"} <= set(result)
    assert len(result["base"]) == 3 and len(result["joints"]) == 10 and result["excluded"] > 0
    np.testing.assert_allclose(result["ee_position"], GRASP, atol=0.005)
    assert image.read_bytes().startswith(b"\x89PNG")
    assert main(["grasp", "--kb", str(kb_file), "--primitive", "P002", "--format", "json"]) == 0
    listed = json.loads(capsys.readouterr().out)  # the ids wba grasp gives are the ids wba reach place takes
    assert main(["reach", "place", "--kb", str(kb_file), "--grasp", listed[1]["id"], "--map", str(small_map.path),
                 "--format", "json"]) == 0
    np.testing.assert_allclose(json.loads(capsys.readouterr().out)["ee_position"], listed[1]["position"], atol=0.005)
    assert main(["reach", "place", "--position", "0.85,0,0.85", "--approach", "0,0,-1", "--map",
                 str(small_map.path)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split()[:4] == ["x", "y", "yaw_deg", "score"] and table[-1].startswith("joints: hip_pitch")


def test_reach_errors_are_one_line_and_write_nothing(tmp_path, small_map, kb_file, capsys):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    out, image = tmp_path / "never.npz", tmp_path / "never.png"
    _fails(capsys, ["reach", "build", str(bad), "-o", str(out)], str(bad), "does not parse")
    _fails(capsys, ["reach", "build", "shipped", "--ee", "right_hnd", "-o", str(out)], "no link 'right_hnd'",
           "near: right_hand")
    planar = tmp_path / "planar.urdf"
    planar.write_text(PLANAR)
    planar_map = tmp_path / "planar.npz"
    assert main(["reach", "build", str(planar), "--samples", "2000", "--no-cache", "-o", str(planar_map)]) == 0
    capsys.readouterr()
    place_argv = ["reach", "place", "--map", str(small_map.path), "--image", str(image)]
    _fails(capsys, ["reach", "place", "--map", str(planar_map), "--position", "0,0,1", "--approach", "1,0,0",
                    "--image", str(image)], "built for another URDF")
    _fails(capsys, [*place_argv, "--urdf", str(planar), "--position", "0,0,1", "--approach", "1,0,0"],
           "built for another URDF")
    _fails(capsys, [*place_argv, "--urdf", str(bad), "--position", "0,0,1", "--approach", "1,0,0"], "does not parse")
    _fails(capsys, [*place_argv, "--position", "0.85,0,3.5", "--approach", "0,0,-1"], "out of reach", "m below it")
    _fails(capsys, [*place_argv, "--kb", str(kb_file), "--grasp", "P002/grasp/7"], "no grasp point 'P002/grasp/7'",
           "P00")
    _fails(capsys, [*place_argv, "--position", "0,0,1"], "--position and --approach go together")
    for tolerance in ("-5", "nan", "200"):
        _fails(capsys, [*place_argv, "--position", "0.85,0,0.85", "--approach", "0,0,-1", "--approach-tolerance-deg",
                        tolerance], "approach_tolerance_deg", "must be in (0, 180] degrees")
    assert not out.exists() and not image.exists()


def test_a_recorded_placement_goes_onto_the_oacs_of_its_primitive(tmp_path, small_map, kb_file, capsys):
    import shutil

    from wba_rules.kb import KnowledgeBase
    from wba_rules.rules import derive_into, load_ruleset
    from wba_rules.validation import Observation, observe
    from wba_rules.validation.oacs import list_oacs, read_oacs

    kb_path = tmp_path / "kb.sqlite"
    shutil.copy(kb_file, kb_path)
    with KnowledgeBase.open(kb_path) as kb:
        derive_into(kb, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
        grasp = kb.query("SELECT ?h WHERE { ?h wba:onPrimitive ?p . ?p wba:primitiveId 'P002' . "
                         "?h a wba:Grasp }").column("h")
        assert grasp, "armar3 gives the mug a Grasp hypothesis"
        observe(kb, str(grasp[0]), Observation("3", displacement_m=0.03))  # no contact point: the grasp points
        before = [o for o in list_oacs(kb) if o["primitive_id"] == "P002"]
    assert before and "base_pose" not in before[0]["parameters"]
    np.testing.assert_allclose(before[0]["parameters"]["grasp_points"], [g.position for g in MUG.grasp_points])
    assert main(["reach", "place", "--kb", str(kb_path), "--grasp", "P002/grasp/0", "--map", str(small_map.path),
                 "--record", "--format", "json"]) == 0
    placed = json.loads(capsys.readouterr().out)
    with KnowledgeBase.open(kb_path) as kb:
        after = [o for o in list_oacs(kb) if o["primitive_id"] == "P002"]
        rows = kb.query("SELECT ?pl WHERE { ?pl a wba:BasePlacement }").rows
    pose = after[0]["parameters"]["base_pose"]
    np.testing.assert_allclose([pose["x"], pose["y"], pose["yaw"]], placed["base"])
    assert pose["score"] == pytest.approx(placed["score"]) and pose["grasp_point"].endswith("/P002/grasp/0")
    assert len(rows) == 1
    # placing again replaces the placement, it does not add one
    assert main(["reach", "place", "--kb", str(kb_path), "--grasp", "P002/grasp/0", "--map", str(small_map.path),
                 "--record"]) == 0
    capsys.readouterr()
    with KnowledgeBase.open(kb_path) as kb:
        assert len(kb.query("SELECT ?pl WHERE { ?pl a wba:BasePlacement }").rows) == 1
    assert main(["oac", "export", "--kb", str(kb_path), "-o", str(tmp_path / "oacs.json")]) == 0
    assert read_oacs(tmp_path / "oacs.json")["format_version"] == 3  # the schema knows base_pose
    capsys.readouterr()
    _fails(capsys, ["reach", "place", "--position", "0.85,0,0.85", "--approach", "0,0,-1", "--map",
                    str(small_map.path), "--record"], "--record keeps the placement of a grasp point")


def _mug_grasps(kb_file):
    from wba_rules.kb import KnowledgeBase

    with KnowledgeBase.open(kb_file) as kb:
        return kb.grasp_points("P002")


def test_grasp_points_out_of_reach_from_a_base_pose_are_discarded(small_map, kb_file, capsys):
    args = ["grasp", "--kb", str(kb_file), "--primitive", "P002", "--map", str(small_map.path), "--format", "json"]
    # standing beside the mug, facing it: its rim points are in reach
    assert main([*args, "--reachable-from", "0.35,-0.35,45"]) == 0
    near = json.loads(capsys.readouterr().out)
    assert near and {g["id"] for g in near} <= {g.iri for g in _mug_grasps(kb_file)}
    # four metres away nothing is
    assert main([*args, "--reachable-from", "4,4,0"]) == 0
    assert json.loads(capsys.readouterr().out) == []
    _fails(capsys, ["grasp", "--kb", str(kb_file), "--reachable-from", "1,2"], "--reachable-from and --map go together")
    _fails(capsys, ["grasp", "--kb", str(kb_file), "--map", str(small_map.path), "--reachable-from", "a,b,c"],
           "expected X,Y,YAW")


def test_a_ruleset_names_its_robot_model_and_reach_build_takes_it(tmp_path, capsys):
    from wba_rules.errors import RulesetError
    from wba_rules.reach import SHIPPED_URDF
    from wba_rules.rules import load_ruleset

    assert load_ruleset(REPO / "rulesets" / "armar3.yaml").robot_model == str(SHIPPED_URDF)
    assert load_ruleset(REPO / "rulesets" / "small-humanoid.yaml").robot_model is None
    # a URDF beside the ruleset, by its relative path
    (tmp_path / "arm.urdf").write_text(PLANAR)
    head = f"format: wba-rules/ruleset\nformat_version: 1\nextends: {REPO / 'rulesets' / 'armar3.yaml'}\n"
    (tmp_path / "r.yaml").write_text(head + "name: mine\nversion: 1.0.0\nbody:\n  model: arm.urdf\n")
    assert load_ruleset(tmp_path / "r.yaml").robot_model == str(tmp_path / "arm.urdf")
    assert main(["reach", "build", "--ruleset", str(tmp_path / "r.yaml"), "--samples", "2000", "--no-cache", "-o",
                 str(tmp_path / "m.npz")]) == 0
    assert (tmp_path / "m.npz").is_file()
    capsys.readouterr()
    (tmp_path / "bad.yaml").write_text(head + "name: bad\nversion: 1.0.0\nbody:\n  model: armar7\n")
    with pytest.raises(RulesetError, match=r"bad.yaml:7:10: .*no shipped robot model 'armar7' \(shipped: "
                                           r"armar3_upper_body\)"):
        load_ruleset(tmp_path / "bad.yaml")
    _fails(capsys, ["reach", "build", "--ruleset", str(REPO / "rulesets" / "small-humanoid.yaml")],
           "names no robot model")
    _fails(capsys, ["reach", "build"], "give the robot one way")


def test_a_wide_approach_tolerance_reaches_where_the_exact_approach_cannot(small_map, arm):
    """Low in front of the robot the hand cannot point horizontally, but it gets within 45 degrees of it; with that
    tolerance (a push), inverse kinematics aims at the nearest direction the voxel's samples took, not at the
    exact one it cannot reach, and the solution is checked by forward kinematics against the wanted approach."""
    grasp, wanted = np.array([2.0, -0.3, 0.35]), np.array([1.0, 0.0, 0.0])
    with pytest.raises(PlacementError):
        place(small_map, arm, grasp, wanted)  # the map's own tolerance: no horizontal approach at this height
    placement = place(small_map, arm, grasp, wanted, approach_tolerance_deg=45.0)
    hand = base_pose_matrix(*placement.base) @ arm.floor_from_base @ arm.forward(placement.joints)
    assert np.linalg.norm(hand[:3, 3] - grasp) < 0.005
    axis = hand[:3, :3] @ small_map.approach_axis
    off = np.degrees(np.arccos(np.clip(axis @ wanted, -1, 1)))
    assert off == pytest.approx(placement.approach_error_deg, abs=1e-6) and off <= 45.0


def test_far_primitives_change_nothing_and_every_candidate_is_tested_when_asked(small_map, arm):
    """Primitives too far for the base to touch at any candidate pose are left out before their outlines are drawn,
    and the candidates' collisions, tested best first only as far as the query needs, are those the public
    footprint test gives for all of them."""
    scene = [FLOOR, BOX, MUG, PILLAR]
    far = [_plane(f"F{k}", (10.0 + k, -8.0, 1.0), (0, -1, 0), [(1, 0, 0), (0, 0, 1), (0, 1, 0)], (2.0, 1.0, 0.01))
           for k in range(20)]
    near = place(small_map, arm, GRASP, APPROACH, primitives=scene)
    both = place(small_map, arm, GRASP, APPROACH, primitives=scene + far)
    assert both.base == near.base and np.array_equal(both.joints, near.joints)
    assert sorted(o.id for o in both.obstacles) == sorted(o.id for o in near.obstacles)
    c = both.candidates
    poses = np.column_stack([c.x, c.y, c.yaw])
    everything = footprint_collides(arm.footprint, poses, obstacle_footprints(scene + far, z_max=arm.height_m))
    np.testing.assert_array_equal(c.collides, everything)  # the pillar and the mug exclude some, not all
    assert everything.any() and not everything.all()
