"""The robot's touch in simulation: strategies 1a and 1b (touch and push along a direction), and 2a and
2b (grasp and pull or lift).

The probe, a fingertip on a damped free joint with gravity compensation, starts a little
short of the contact point and is pushed along the tested direction by a force ramped from 0
to ``max_force_n`` over ``ramp_s`` seconds (``xfrc_applied``), then held. The resistance is the
largest normal contact force between the fingertip and what it touches (``mj_contactForce``),
read until the touched body has moved ``moved_m`` (it gave way) or the ramp and hold are over
(it resisted). The body touched is read from the simulator, for evaluation only: the robot's
decision uses the force. Afterwards the probe goes back to its parking place.

A grasp (:func:`grasp_probe`) welds the probe to the body under the grasp point (a MuJoCo weld
equality switched on where the probe is, so nothing jumps; the fingertip's own contacts off
meanwhile) and pulls along the direction (up, for a lift) with the same ramp. The resistance
is the force the weld transmits (its constraint force), read until the body has moved
``moved_m`` or the ramp and hold are over; then the grasp opens and the body settles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wba_rules.simulation.scene import PARK, PROBE_RADIUS_M, ClearPathScene
from wba_rules.validation import Observation

__all__ = ["ProbeReading", "push_probe", "grasp_probe", "carry"]


@dataclass(frozen=True)
class ProbeReading:
    """What one touch measured: the resistance along the direction, the force applied at the end, how
    far the touched body moved, how long it took, where the fingertip first touched, and the body
    touched (the simulator's name for it, or None when nothing was touched)."""

    resistance_n: float
    applied_n: float
    moved_m: float
    duration_s: float
    direction: tuple[float, float, float]
    contact_point: tuple[float, float, float] | None
    body: str | None

    def observation(self, strategy: str, time: str | None = None, source: str = "simulator:mujoco",
                    base_pose=None) -> Observation:
        """The reading as a validation observation of ``strategy`` (1a, 1b, 2a or 2b), made from ``base_pose``
        (x, y, yaw) when given."""
        return Observation(strategy, force_n=self.resistance_n, direction=self.direction,
                           applied_force_n=self.applied_n, contact_point=self.contact_point,
                           base_pose=base_pose, duration_s=self.duration_s, time=time, source=source)


def push_probe(scene: ClearPathScene, contact_point, direction, *, max_force_n: float, ramp_s: float = 1.5,
               hold_s: float = 0.5, moved_m: float = 0.01, standoff_m: float = 0.02) -> ProbeReading:
    """Touch at ``contact_point`` and push along ``direction`` (world frame) up to ``max_force_n``."""
    import mujoco

    m, d = scene.model, scene.data
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    probe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "probe")
    tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "probe_tip")
    qpos, qvel = m.jnt_qposadr[m.body_jntadr[probe]], m.jnt_dofadr[m.body_jntadr[probe]]
    d.qpos[qpos:qpos + 3] = np.asarray(contact_point, dtype=np.float64) - direction * (PROBE_RADIUS_M + standoff_m)
    d.qpos[qpos + 3:qpos + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[qvel:qvel + 6] = 0.0
    mujoco.mj_forward(m, d)
    start = d.xpos.copy()
    force = np.zeros(6)
    resistance, applied, touched, first_contact, t = 0.0, 0.0, None, None, 0.0
    moved = 0.0
    while t < ramp_s + hold_s:
        applied = max_force_n * min(t / ramp_s, 1.0)
        d.xfrc_applied[probe, :3] = applied * direction
        mujoco.mj_step(m, d)
        t += m.opt.timestep
        for k in range(d.ncon):
            contact = d.contact[k]
            if tip not in (contact.geom1, contact.geom2):
                continue
            other = contact.geom2 if contact.geom1 == tip else contact.geom1
            mujoco.mj_contactForce(m, d, k, force)
            if force[0] > resistance:
                resistance = float(force[0])
            if touched is None:
                touched = int(m.geom_bodyid[other])
                first_contact = tuple(float(v) for v in contact.pos)
        if touched is not None and touched != 0:  # the world body (the floor) never moves
            moved = float(np.linalg.norm(d.xpos[touched] - start[touched]))
            if moved >= moved_m:
                break
    _park(m, d, probe, qpos, qvel)
    name = None if touched is None else mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, touched)
    return ProbeReading(resistance, float(applied), moved, float(t), tuple(float(v) for v in direction),
                        first_contact, name)


def _park(m, d, probe: int, qpos: int, qvel: int) -> None:
    import mujoco

    d.xfrc_applied[probe, :3] = 0.0
    d.qpos[qpos:qpos + 3] = PARK
    d.qpos[qpos + 3:qpos + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[qvel:qvel + 6] = 0.0
    mujoco.mj_forward(m, d)


def grasp_probe(scene: ClearPathScene, body: str, grasp_point, direction=(0.0, 0.0, 1.0), *, max_force_n: float,
                ramp_s: float = 2.5, hold_s: float = 0.5, moved_m: float = 0.01,
                settle_steps: int = 300) -> ProbeReading:
    """Grasp ``body`` at ``grasp_point`` and pull along ``direction`` (up by default) up to ``max_force_n``.

    ``body`` is the simulator's body under the grasp point: in the experiment the hand closes on
    what it touches, and the simulator says what that is.
    """
    return carry(scene, body, grasp_point, [(direction, moved_m)], max_force_n=max_force_n, ramp_s=ramp_s,
                 hold_s=hold_s, settle_steps=settle_steps)


def carry(scene: ClearPathScene, body: str, grasp_point, legs, *, max_force_n: float, ramp_s: float = 2.5,
          hold_s: float = 0.5, settle_steps: int = 300) -> ProbeReading:
    """Grasp ``body`` at ``grasp_point`` and pull it along each ``(direction, distance_m)`` of ``legs`` in turn,
    each with a force ramped to ``max_force_n``, without letting go between them; then put it down.
    The reading is the first leg's (the resistance before the body moved)."""
    import mujoco

    m, d = scene.model, scene.data
    probe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "probe")
    tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "probe_tip")
    target = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
    weld = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"grasp_{body}")
    if target < 0 or weld < 0:
        raise ValueError(f"no graspable body {body!r} in the scene")
    qpos, qvel = m.jnt_qposadr[m.body_jntadr[probe]], m.jnt_dofadr[m.body_jntadr[probe]]
    contype, conaffinity = int(m.geom_contype[tip]), int(m.geom_conaffinity[tip])
    m.geom_contype[tip] = m.geom_conaffinity[tip] = 0
    d.qpos[qpos:qpos + 3] = np.asarray(grasp_point, dtype=np.float64)
    d.qpos[qpos + 3:qpos + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[qvel:qvel + 6] = 0.0
    mujoco.mj_forward(m, d)
    # the weld holds the body where it is now, relative to the probe: no jump when it closes
    rotation = d.xmat[probe].reshape(3, 3)
    inverse, relative = np.zeros(4), np.zeros(4)
    mujoco.mju_negQuat(inverse, d.xquat[probe])
    mujoco.mju_mulQuat(relative, inverse, d.xquat[target])
    m.eq_data[weld, 3:6] = rotation.T @ (d.xpos[target] - d.xpos[probe])
    m.eq_data[weld, 6:10] = relative
    d.eq_active[weld] = 1
    first = None
    for direction, distance in legs:
        direction = np.asarray(direction, dtype=np.float64)
        direction = direction / np.linalg.norm(direction)
        start = d.xpos[target].copy()
        resistance, applied, moved, t = 0.0, 0.0, 0.0, 0.0
        while t < ramp_s + hold_s:
            applied = max_force_n * min(t / ramp_s, 1.0)
            d.xfrc_applied[probe, :3] = applied * direction
            mujoco.mj_step(m, d)
            t += m.opt.timestep
            rows = np.flatnonzero((d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == weld))
            if len(rows) >= 3:
                resistance = max(resistance, float(np.linalg.norm(d.efc_force[rows[:3]])))
            moved = float(np.linalg.norm(d.xpos[target] - start))
            if moved >= distance:
                break
        if first is None:
            first = ProbeReading(resistance, float(applied), moved, float(t), tuple(float(v) for v in direction),
                                 tuple(float(v) for v in grasp_point), body)
    d.eq_active[weld] = 0
    m.geom_contype[tip], m.geom_conaffinity[tip] = contype, conaffinity
    _park(m, d, probe, qpos, qvel)
    for _ in range(settle_steps):
        mujoco.mj_step(m, d)
    return first
