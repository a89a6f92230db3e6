"""slambook2's dining room, five RGB-D frames: what a person sees once they are registered.

The frames walk 35 to 70 cm and up to 25 degrees apart; ``pose.txt`` is the dataset's own
trajectory. A person looking at the registered cloud sees a level floor, a dining table's top
about 0.75 m above it, chairs, and upright walls.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import DATA, REPO
from wba_rules.input.sequence import read_frames
from wba_rules.pipeline import landmarks, run_pipeline
from wba_rules.registration import read_trajectory
from wba_rules.rules import load_ruleset

pytestmark = pytest.mark.realdata

FRAMES = DATA / "slambook2-rgbd"


@pytest.fixture(scope="module")
def dining_room():
    frames = read_frames(FRAMES / "depth" / "*.pgm", color=FRAMES / "color" / "*.png",
                         intrinsics="518,519,325.5,253.5", depth_scale=1000)
    return run_pipeline(frames, ruleset=load_ruleset(REPO / "rulesets" / "armar3.yaml"),
                        reference=read_trajectory(FRAMES / "pose.txt"))


def test_the_trajectory_is_within_three_centimetres_of_the_datasets(dining_room):
    assert dining_room.poses_from == "estimated"
    assert dining_room.trajectory_error.ate_rmse_m < 0.03


def test_the_floor_is_level_and_the_large_planes_are_level_or_upright(dining_room):
    planes = [p for p in dining_room.extraction.primitives if p.type == "plane"]
    floor = max((p for p in planes if p.normal[2] > 0.9), key=lambda p: p.area)
    assert floor.normal[2] > np.cos(np.deg2rad(3)) and abs(floor.centroid[2]) < 0.03 and floor.area > 2.0
    large = [p for p in planes if p.area > 0.5]
    assert len(large) >= 3
    assert all(p.normal[2] > np.cos(np.deg2rad(5)) or abs(p.normal[2]) < np.sin(np.deg2rad(10)) for p in large)


def test_the_dining_table_top_stands_above_the_floor_and_supports(dining_room):
    tops = [p for p in dining_room.extraction.primitives if p.type == "plane" and p.normal[2] > 0.98
            and 0.65 < p.centroid[2] < 0.85]
    table = max(tops, key=lambda p: p.area)
    assert table.area > 0.4  # a dining table's top, not a chair's seat
    support = [r for r in dining_room.derivation.records() if r["primitive_id"] == table.id
               and r["affordance"] == "Support"]
    assert support and support[0]["confidence"] > 0.5
    said = "\n".join(landmarks(dining_room.extraction, dining_room.derivation))
    assert f"table top: {table.id}" in said and "floor: " in said and "wall: " in said
