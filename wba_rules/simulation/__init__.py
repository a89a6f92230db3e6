"""The seed paper's experiment in simulation (issue 11, point 7): a MuJoCo scene of a chair, a box and a
pipe between a robot and its goal, seen by ray-cast depth (:mod:`~wba_rules.simulation.depth`) and
touched by a probe (:mod:`~wba_rules.simulation.probe`).

MuJoCo (``pip install wba-rules[sim]``) is imported only here, and only when a scene is built.
"""

from wba_rules.simulation.depth import DepthCamera, kinect_noise, look_at, ray_cast_cloud
from wba_rules.simulation.probe import ProbeReading, grasp_probe, push_probe
from wba_rules.simulation.scene import ClearPathScene, clear_path_scene

__all__ = ["ClearPathScene", "clear_path_scene", "DepthCamera", "look_at", "ray_cast_cloud", "kinect_noise",
           "ProbeReading", "push_probe", "grasp_probe"]
