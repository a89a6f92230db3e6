"""Reachability: capability maps of a robot's arm from its URDF, inverted to place the robot (the paper's Sec. II-F).

:mod:`~wba_rules.reach.robot` reads a URDF into a kinematic chain (Pinocchio),
:mod:`~wba_rules.reach.capability` samples it into a capability map (Zacharias et al.) kept in a
cache, :mod:`~wba_rules.reach.placement` inverts the map into scored base poses on the floor for
a grasp point (Vahrenkamp et al.'s inverse reachability), excludes those whose footprint collides
with the scene, and solves the arm's inverse kinematics from the best; :mod:`~wba_rules.reach.image`
draws them as the paper's Fig. 7.
"""

from wba_rules.reach.capability import MapParams, ReachMap, build_map, default_cache_dir, load_map
from wba_rules.reach.placement import (Candidates, Obstacle, Placement, footprint_collides, obstacle_footprints,
                                       place, reach_scores)
from wba_rules.reach.robot import SHIPPED_URDF, Footprint, IkResult, RobotChain, load_robot

__all__ = ["SHIPPED_URDF", "Footprint", "IkResult", "RobotChain", "load_robot", "MapParams", "ReachMap", "build_map",
           "load_map", "default_cache_dir", "Candidates", "Obstacle", "Placement", "place", "reach_scores",
           "obstacle_footprints", "footprint_collides"]
