"""The seed paper's experiment end to end in MuJoCo (issue 11, point 7), both variants: the robot
perceives with the library, validates by touch, pushes or lifts, and perceives again. The simulator's
names of what was touched (``sim_body``) are read for evaluation only."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.simulation.clear_path import run_clear_path
from wba_rules.validation.oacs import list_oacs

DECISIONS = {"validated", "rejected", "hypothesized", "no contact", "unreachable"}
KEYS = {"primitive", "scene", "affordance", "strategy", "force_n", "threshold_n", "belief_before", "belief_after",
        "decision", "executed", "sim_body", "contact", "approach", "grasp_point", "base_pose", "joints"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The free variant through the library, the fixed one through ``wba demo clear-path`` (its log, KB and
    storyboard): each run takes seconds, so the command line's test reads the same run."""
    out = {}
    folder = tmp_path_factory.mktemp("clear-path")
    with KnowledgeBase.open(folder / "free.sqlite") as kb:
        log = run_clear_path(fixed_box=False, kb=kb)
        out[False] = (log, list_oacs(kb), _observations(kb))
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = main(["demo", "clear-path", "--fixed-box", "--kb", str(folder / "fixed.sqlite"), "--log",
                       str(folder / "run.json"), "--report", str(folder / "report")])
    assert status == 0, printed.getvalue()
    document = json.loads((folder / "run.json").read_text())
    with KnowledgeBase.open(folder / "fixed.sqlite") as kb:
        out[True] = (document, list_oacs(kb), _observations(kb))
    out["cli"] = (printed.getvalue(), folder / "report")
    return out


def _observations(kb) -> int:
    return kb.query("SELECT (COUNT(?o) AS ?n) WHERE { ?o a wba:ValidationObservation }").rows[0][0].toPython()


def test_the_free_variant_pushes_the_chair_and_the_box_lifts_the_pipe_and_clears_the_path(runs):
    log, oacs, observations = runs[False]
    assert log["path_clear"] and not log["blocked_by_fixed"]
    assert all(set(step) == KEYS and step["decision"] in DECISIONS for step in log["steps"])
    executed = {(s["sim_body"], s["affordance"]) for s in log["steps"] if s["executed"]}
    assert executed == {("chair", "Push"), ("box", "Push"), ("pipe", "Lift")}
    for step in log["steps"]:
        if step["executed"]:  # validated: a push gave way, a lift came up, below the threshold
            assert step["decision"] == "validated" and step["force_n"] < step["threshold_n"]
            assert step["belief_after"] >= 0.95 > step["belief_before"]
    assert sorted(o["action"] for o in oacs) == ["lift", "push", "push"]
    assert observations >= len([s for s in log["steps"] if s["decision"] != "no contact"])


def test_with_the_box_fixed_its_push_is_rejected_and_the_path_stays_blocked(runs):
    log, oacs, observations = runs[True]
    assert not log["path_clear"] and "the path stays blocked by a fixed obstacle" in runs["cli"][0]
    box = [s for s in log["steps"] if s["sim_body"] == "box"]
    pushes = [s for s in box if s["affordance"] == "Push"]
    assert pushes and all(s["decision"] == "rejected" and s["force_n"] > s["threshold_n"] for s in pushes)
    assert not any(s["executed"] for s in box)  # nothing pushes or lifts it
    executed = {(s["sim_body"], s["affordance"]) for s in log["steps"] if s["executed"]}
    assert executed == {("chair", "Push"), ("pipe", "Lift")}
    assert sorted(o["action"] for o in oacs) == ["lift", "push"]
    assert observations >= len([s for s in log["steps"] if s["decision"] != "no contact"])  # the CLI's --kb kept them


def test_wba_demo_clear_path_writes_its_log(runs, tmp_path):
    out, report = runs["cli"]
    document = runs[True][0]
    assert "step 1:" in out
    assert set(document) == {"steps", "path_clear"} and document["path_clear"] is False
    assert all(set(step) == KEYS for step in document["steps"])
    from PIL import Image

    with Image.open(report / "storyboard.png") as board:  # one row per step, and the final one
        assert board.format == "PNG" and board.height == (len(document["steps"]) + 1) * 330 + 10
        colours = {c for _, c in board.getcolors(1 << 20)}
        assert (220, 40, 40) in colours and (220, 140, 40) in colours  # a chosen primitive, a force bar
    assert main(["demo", "clear-path", "--log", str(tmp_path / "no" / "such" / "run.json")]) == 2


@pytest.mark.parametrize("fixed", [False, True])
def test_every_probe_is_reached_from_its_base_pose_by_the_arm(runs, fixed):
    """Forward kinematics of the logged joints from the logged base pose puts the hand on the contact (issue 13,
    point 4): what the probe touched, it touched from where the placement put the robot."""
    from wba_rules.reach import SHIPPED_URDF, build_map, load_robot
    from wba_rules.reach.placement import base_pose_matrix

    robot = load_robot(SHIPPED_URDF)
    floor_from_base = build_map(robot).floor_from_base
    probed = [s for s in runs[fixed][0]["steps"] if s["decision"] != "unreachable"]
    assert probed and all(s["base_pose"] and s["joints"] for s in probed)
    for step in probed:
        hand = base_pose_matrix(*step["base_pose"]) @ floor_from_base @ robot.forward(step["joints"])
        assert np.linalg.norm(hand[:3, 3] - step["contact"]) < 0.006, step
        assert np.linalg.norm(np.subtract(step["base_pose"][:2], step["contact"][:2])) > 0.2  # not inside it
    for step in runs[fixed][0]["steps"]:
        if step["decision"] == "unreachable":
            assert step["base_pose"] is None and step["force_n"] is None and not step["executed"]


def test_each_oac_acts_from_where_its_validation_stood_and_the_lift_takes_an_eq5_grasp_point(runs):
    log, oacs, _ = runs[False]
    executed = {s["primitive"] + s["scene"]: s for s in log["steps"] if s["executed"]}
    assert len(oacs) == len(executed) == 3
    for oac in oacs:
        step = next(s for s in executed.values() if oac["primitive"].startswith(s["scene"])
                    and oac["primitive_id"] == s["primitive"])
        pose = oac["parameters"]["base_pose"]
        assert [pose["x"], pose["y"], pose["yaw"]] == pytest.approx(step["base_pose"])
        assert pose["observation"].startswith(oac["preconditions"][0]["hypothesis"] + "/observation/")
    lift = next(s for s in executed.values() if s["affordance"] == "Lift")
    assert lift["grasp_point"].startswith(lift["scene"] + "/") and "/grasp/" in lift["grasp_point"]
    assert lift["contact"] == pytest.approx(next(o for o in oacs if o["action"] == "lift")
                                            ["parameters"]["grasp_points"][0], abs=1e-9)
