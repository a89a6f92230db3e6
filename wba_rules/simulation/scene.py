"""The clear-path scene of the seed paper's experiment (Sec. III-A), as MuJoCo XML.

A floor, and between the robot's start (the origin, looking along +x) and its goal (4 m
ahead) three obstacles: a chair (a seat, a back and four legs), a box and a pipe standing on its
end (ARMAR-III's hand reaches no lower than about 0.28 m above the floor, by the shipped URDF's
capability map: a pipe lying on the floor, 10 cm high, could not be grasped). The
bodies are named ``chair``, ``box`` and ``pipe``; each is free to move (a free joint), except
the box with ``fixed_box``, which is welded to the world. Sizes are those of everyday objects
(a 45 cm chair seat, a 40 cm box, a pipe 5 cm in radius and 0.7 m long), so that an ARMAR-III-sized
ruleset finds a push on the chair's back and the box's faces, and a lift on the pipe. A probe
(:mod:`~wba_rules.simulation.probe`), a damped fingertip, waits out of view.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["ClearPathScene", "clear_path_scene", "OBSTACLES", "PARK", "PROBE_RADIUS_M"]

OBSTACLES = ("chair", "box", "pipe")
# Where the probe waits between tests: beside the start, outside the cameras' field of view.
PARK = (0.0, -3.0, 0.5)
PROBE_RADIUS_M = 0.03


@dataclass(frozen=True)
class ClearPathScene:
    """The MuJoCo model and data of the scene, and where things are (world frame, z up, metres)."""

    model: object
    data: object
    start: tuple[float, float] = (0.0, 0.0)
    goal: tuple[float, float] = (4.0, 0.0)
    corridor_half_width_m: float = 0.5
    fixed_box: bool = False
    bodies: tuple[str, ...] = field(default=OBSTACLES)

    def body_position(self, name: str) -> tuple[float, float, float]:
        import mujoco

        return tuple(float(v) for v in self.data.xpos[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)])


def _xml(fixed_box: bool) -> str:
    box_joint = "" if fixed_box else '<freejoint name="box_free"/>'
    legs = "".join(
        f'<geom name="chair_leg{k}" type="cylinder" size="0.02 0.225" pos="{x} {y} 0.225" rgba="0.5 0.3 0.2 1"/>'
        for k, (x, y) in enumerate(((0.2, 0.2), (0.2, -0.2), (-0.2, 0.2), (-0.2, -0.2))))
    return f"""
<mujoco model="clear-path">
  <option gravity="0 0 -9.81" timestep="0.002"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="chair" pos="1.4 0.35 0">
      <freejoint name="chair_free"/>
      <geom name="chair_seat" type="box" size="0.23 0.23 0.02" pos="0 0 0.47" mass="2" rgba="0.5 0.3 0.2 1"/>
      <geom name="chair_back" type="box" size="0.02 0.23 0.22" pos="0.21 0 0.71" mass="1" rgba="0.5 0.3 0.2 1"/>
      {legs}
    </body>
    <body name="box" pos="2.2 -0.3 0.2">
      {box_joint}
      <geom name="box_geom" type="box" size="0.2 0.2 0.2" mass="3" rgba="0.7 0.5 0.3 1"/>
    </body>
    <body name="pipe" pos="3.0 0.1 0.35">
      <freejoint name="pipe_free"/>
      <geom name="pipe_geom" type="cylinder" size="0.05 0.35" mass="1" rgba="0.4 0.4 0.5 1"/>
    </body>
    <!-- the robot's probe (a fingertip on a compliant arm): parked out of the cameras' view; the
         damping keeps it from hitting what it touches, the gravity compensation keeps it up -->
    <body name="probe" pos="{PARK[0]} {PARK[1]} {PARK[2]}" gravcomp="1">
      <joint name="probe_free" type="free" damping="50"/>
      <geom name="probe_tip" type="sphere" size="{PROBE_RADIUS_M}" mass="0.5" rgba="0.2 0.8 0.2 1"/>
    </body>
  </worldbody>
  <!-- a grasp: the probe welded to what it holds, switched on by the lift probe -->
  <equality>
    <weld name="grasp_chair" body1="probe" body2="chair" active="false"/>
    <weld name="grasp_box" body1="probe" body2="box" active="false"/>
    <weld name="grasp_pipe" body1="probe" body2="pipe" active="false"/>
  </equality>
</mujoco>
"""


def clear_path_scene(*, fixed_box: bool = False) -> ClearPathScene:
    """The scene, built and settled (a few hundred steps, so that the objects rest on the floor)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(_xml(fixed_box))
    data = mujoco.MjData(model)
    for _ in range(300):
        mujoco.mj_step(model, data)
    return ClearPathScene(model, data, fixed_box=fixed_box)
