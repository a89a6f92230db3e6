"""The seed paper's experiment, end to end in simulation: clear a path of a chair, a box and a pipe.

The robot stands at the start and follows the paper's strategy (Sec. III-A):

1-3. **Perceive**: three depth views from its head, merged
   (:func:`~wba_rules.simulation.depth.ray_cast_cloud`), decomposed by the library's extraction,
   asserted into the KB as a new scene, and derived with the ruleset. The simulator's ground
   truth is never used.
4. **Pick** the obstacle. A primitive blocks when at least ``min_blocking_points`` of its
   inliers lie in the corridor from the start to the goal: ``corridor_half_width_m`` either
   side of the line, above the floor and below the robot's height. The floor's plane does not
   block. Among the blocking primitives with a Push or Lift hypothesis still open, the nearest
   along the corridor goes first. A cylinder or sphere is lifted, a plane pushed (as the
   paper lifts the pipe and pushes the chair and the box); a plane with a liftable cylinder or
   sphere of at least half its area at its place (a strip of plane fitted on a pipe) gives
   way to it. A probe that touches nothing records no observation, and that primitive's place
   (``no_contact_m`` around it) is not tried again for that affordance. An affordance rejected once stays
   rejected at that place, ``same_place_m`` around it, in later scenes.
5. **Place** the robot (:mod:`~wba_rules.reach`): a base pose on the floor from which the arm reaches
   the contact, found by inverse reachability on the capability map of the ruleset's robot model,
   clear of every primitive's footprint and checked by inverse kinematics. A push touches the
   plane at the point nearest its centroid that the hand reaches, along its inward normal; a lift
   takes the primitive at one of its Eq. 5 grasp points (from the KB), the nearest to its centroid
   that the arm reaches, along that point's approach, and the placement is kept in the KB
   (``wba:BasePlacement``). Each observation records the base pose it was made from, so the OAC of
   a validated affordance carries it as ``base_pose``. A contact no base pose reaches is
   "unreachable": no probe, and that place is not tried again for that affordance.
6. **Validate** with the rule's strategy: the push probe, or the grasp-and-lift probe
   (:mod:`~wba_rules.simulation.probe`), at that contact, up to 1.5 times the rule's threshold.
   An undecided hypothesis is tested again, up to three times.
7. **Execute** a validated affordance. A push sets the object aside: the hand holds what it
   touched (a weld at the primitive's centroid, so that the push does not slip off a corner)
   and drives it sideways, away from the corridor's centre line, ``push_aside_m``, with at most
   the validated push force. A lift carries it up 20 cm and ``carry_aside_m`` sideways, and puts
   it down.
8. **Repeat** until nothing blocks (the path is clear), or what blocks has no open movable
   hypothesis left (blocked by a fixed obstacle), or ``max_steps``.

Each step is logged: ``{"primitive", "affordance", "strategy", "force_n", "threshold_n",
"belief_before", "belief_after", "decision", "executed", "sim_body", "contact", "approach",
"grasp_point", "base_pose", "joints"}``: the contact and approach the probe used (world frame), the
grasp point's IRI (a lift; None for a push), the base pose ``[x, y, yaw]`` it was reached from and
the arm's joint values that reach it from there (None when unreachable); ``sim_body`` is the body
the probe touched, read from the simulator for evaluation only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from wba_rules.simulation.depth import DepthCamera, look_at, ray_cast_cloud
from wba_rules.simulation.scene import ClearPathScene, clear_path_scene

__all__ = ["ClearPathSettings", "run_clear_path", "perceive", "EYE"]

EYE = (0.0, 0.0, 1.5)  # the robot's head at the start


@dataclass(frozen=True)
class ClearPathSettings:
    """The experiment's parameters (see the module doc)."""

    corridor_half_width_m: float = 0.5
    robot_height_m: float = 1.8
    floor_clearance_m: float = 0.03
    min_blocking_points: int = 30
    same_place_m: float = 0.3
    no_contact_m: float = 0.05
    push_aside_m: float = 1.0
    carry_aside_m: float = 1.2
    max_steps: int = 12
    max_tries: int = 3
    view_targets_y: tuple[float, ...] = field(default=(-1.0, 0.0, 1.0))
    image_size: tuple[int, int] = (320, 240)
    push_approach_tolerance_deg: float = 45.0  # a palm presses along the push within this of its approach axis
    max_grasp_tries: int = 8  # contacts tried for a placement, nearest the primitive's centroid first


def perceive(scene: ClearPathScene, settings: ClearPathSettings, seed: int = 0):
    """Steps 1-3: the views from the start, merged, decomposed by the library; the extraction and the points."""
    import warnings

    from wba_rules.input import cloud_from_array, world_frame
    from wba_rules.perception import extract_primitives

    cameras = [DepthCamera(EYE, look_at(EYE, (2.5, y, 0.2)), *settings.image_size) for y in settings.view_targets_y]
    probe = _body_id(scene, "probe")
    points, _ = ray_cast_cloud(scene.model, scene.data, cameras, rng=seed, exclude_body=probe)
    cloud = cloud_from_array(points, sensor_origin=np.array(EYE))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return extract_primitives(cloud, frame=world_frame(cloud, up=[0.0, 0.0, 1.0]), rng=seed), points


def _body_id(scene: ClearPathScene, name: str) -> int:
    import mujoco

    return mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, name)


def _in_corridor(points: np.ndarray, scene: ClearPathScene, settings: ClearPathSettings) -> np.ndarray:
    (x0, y0), (x1, y1) = scene.start, scene.goal
    axis = np.array([x1 - x0, y1 - y0]) / math.hypot(x1 - x0, y1 - y0)
    rel = points[:, :2] - [x0, y0]
    along = rel @ axis
    across = rel @ [-axis[1], axis[0]]
    length = math.hypot(x1 - x0, y1 - y0)
    return ((along >= 0) & (along <= length) & (np.abs(across) <= settings.corridor_half_width_m)
            & (points[:, 2] > settings.floor_clearance_m) & (points[:, 2] < settings.robot_height_m))


def _push_direction(primitive) -> np.ndarray:
    """Into a plane seen from its sensor side (minus its normal, level), or away from the robot."""
    if primitive.normal is not None:
        inward = -np.asarray(primitive.normal, dtype=np.float64) * [1.0, 1.0, 0.0]
        if np.linalg.norm(inward) > 0.3:
            return inward / np.linalg.norm(inward)
    away = (np.asarray(primitive.centroid, dtype=np.float64) - EYE) * [1.0, 1.0, 0.0]
    return away / np.linalg.norm(away)


def _body_at(scene: ClearPathScene, point, approach) -> str | None:
    """The body a hand closing at ``point`` along ``approach`` takes: the first geom a ray meets, cast
    along the approach from 0.3 m before the point."""
    import mujoco

    geom = np.array([-1], dtype=np.int32)
    approach = np.asarray(approach, dtype=np.float64) / np.linalg.norm(approach)
    origin = np.asarray(point, dtype=np.float64) - 0.3 * approach
    distance = mujoco.mj_ray(scene.model, scene.data, origin, approach, None, 1, _body_id(scene, "probe"), geom)
    if distance < 0 or geom[0] < 0:
        return None
    body = int(scene.model.geom_bodyid[geom[0]])
    return None if body == 0 else mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_BODY, body)


def _push_aside(scene: ClearPathScene, body: str, points: np.ndarray, threshold_n: float,
                settings: ClearPathSettings) -> None:
    """Push the object the probe touched sideways, away from the corridor's centre line, with at most the
    validated push force; the hand keeps hold of the contact (a weld), so that the push does not slip off
    a corner as the object turns."""
    from wba_rules.simulation.probe import carry

    centroid = points.mean(axis=0)
    side = 1.0 if centroid[1] >= 0 else -1.0
    carry(scene, body, centroid, [((0.0, side, 0.0), settings.push_aside_m)], max_force_n=threshold_n,
          ramp_s=0.5, hold_s=6.0, settle_steps=500)


def _carry_aside(scene: ClearPathScene, body: str, grasp_point, threshold_n: float,
                 settings: ClearPathSettings) -> None:
    """Lift ``body`` 20 cm, carry it sideways ``carry_aside_m``, away from the centre line, and put it down."""
    from wba_rules.simulation.probe import carry

    side = 1.0 if grasp_point[1] >= 0 else -1.0
    carry(scene, body, grasp_point, [((0.0, 0.0, 1.0), 0.2), ((0.0, side, 0.2), settings.carry_aside_m)],
          max_force_n=threshold_n, ramp_s=0.5, hold_s=6.0, settle_steps=1000)


@dataclass(frozen=True)
class _Contact:
    """Where and how the probe touches a primitive, and where the robot stands for it."""

    point: np.ndarray
    approach: np.ndarray
    placement: Any = None  # a wba_rules.reach.Placement, or None: unreachable
    grasp: Any = None  # the GraspPointRecord of a lift


class _Reach:
    """The ruleset's robot model and its capability map (from the cache after the first build)."""

    def __init__(self, ruleset) -> None:
        from wba_rules.reach import SHIPPED_URDF, build_map, load_robot

        self.robot = load_robot(ruleset.robot_model or SHIPPED_URDF)
        self.map = build_map(self.robot)

    def place(self, point, approach, primitives, name: str, tolerance_deg: float | None = None):
        from wba_rules.errors import PlacementError
        from wba_rules.reach import place

        try:
            return place(self.map, self.robot, point, approach, primitives=primitives, grasp_id=name,
                         approach_tolerance_deg=tolerance_deg)
        except PlacementError:
            return None


def _spread(points: np.ndarray, start: np.ndarray, count: int, spacing_m: float) -> list[np.ndarray]:
    """Up to ``count`` of ``points``, nearest ``start`` first, each ``spacing_m`` from those taken before it."""
    taken: list[np.ndarray] = []
    for k in np.argsort(np.linalg.norm(points - start, axis=1), kind="stable"):
        if all(np.linalg.norm(points[k] - t) >= spacing_m for t in taken):
            taken.append(points[k])
            if len(taken) == count:
                break
    return taken


def _contact(reach: _Reach, kb, scene_iri, p, pts: np.ndarray, affordance: str, primitives,
             settings: ClearPathSettings) -> _Contact:
    """Where the probe touches ``p`` (``pts``: its inliers, world frame) and the placement that reaches it.

    A push touches the point of the face nearest its centroid among those at heights the hand reaches
    (a 40 cm box's centroid is lower than ARMAR-III's hand gets), along the push direction, with the hand's
    approach axis within ``push_approach_tolerance_deg`` of it (a palm pushes; it need not point); a lift takes
    the grasp point nearest the centroid that a base pose reaches, along its approach. The placement is
    None when no candidate is reachable."""
    centroid = np.asarray(p.centroid, dtype=np.float64)
    tries = settings.max_grasp_tries
    if affordance == "Push":
        direction = _push_direction(p)
        low, high = reach.map.heights_m
        candidates = _spread(pts[(pts[:, 2] >= low) & (pts[:, 2] <= high)], centroid, tries, 0.05)
        for k, point in enumerate(candidates):
            placement = reach.place(point, direction, primitives, f"{p.id}'s contact {k}",
                                    settings.push_approach_tolerance_deg)
            if placement is not None:
                return _Contact(point, direction, placement)
        return _Contact(candidates[0] if candidates else centroid, direction)
    grasps = sorted(kb.grasp_points(primitive=kb.resolve_primitive(p.id, scene_iri)),
                    key=lambda g: (float(np.linalg.norm(np.asarray(g.position) - centroid)), g.index))
    for grasp in grasps[:tries]:
        placement = reach.place(grasp.position, grasp.approach, primitives, f"{p.id}/grasp/{grasp.index}")
        if placement is not None:
            return _Contact(np.asarray(grasp.position), np.asarray(grasp.approach), placement, grasp)
    if grasps:
        return _Contact(np.asarray(grasps[0].position), np.asarray(grasps[0].approach), None, grasps[0])
    return _Contact(centroid, np.array([0.0, 0.0, -1.0]))


def run_clear_path(*, fixed_box: bool = False, kb=None, ruleset=None, seed: int = 0,
                   settings: ClearPathSettings | None = None,
                   report: Callable[[str], None] | None = None, keep_frames: bool = False) -> dict[str, Any]:
    """Run the experiment; returns the log ``{"steps": [...], "path_clear", "blocked_by_fixed", "scenes",
    "timings"}``, the last with the wall time of each perception (``perception_s``: views, extraction,
    assertion, derivation) and of each step's validation and execution (``step_s``).

    ``kb`` is an open store (an in-memory KB if None); ``ruleset`` a loaded ruleset (armar3 if None);
    ``report`` gets one line per step as it happens. With ``keep_frames``, ``log["frames"]`` holds
    each perception's points (a subsample, world frame) and the chosen primitive's inliers, for the
    storyboard (:mod:`~wba_rules.simulation.storyboard`).
    """
    from pathlib import Path

    from wba_rules.kb import KnowledgeBase
    from wba_rules.perception.records import PrimitivesDocument
    from wba_rules.reach.record import record_placement
    from wba_rules.rules import derive_into, load_ruleset
    from wba_rules.simulation.probe import grasp_probe, push_probe
    from wba_rules.validation import belief_rows, hypothesis_record, observe

    settings = settings or ClearPathSettings()
    report = report or (lambda line: None)
    ruleset = ruleset or load_ruleset(Path(__file__).resolve().parents[2] / "rulesets" / "armar3.yaml")
    own_kb = kb is None
    kb = KnowledgeBase.open() if own_kb else kb
    scene = clear_path_scene(fixed_box=fixed_box)
    reach = _Reach(ruleset)
    steps: list[dict[str, Any]] = []
    rejected: list[tuple[str, np.ndarray, float]] = []  # (affordance, where, how far around) not to try again
    scenes, path_clear, blocked = 0, False, False
    timings: dict[str, list[float]] = {"perception_s": [], "step_s": []}
    frames: list[dict[str, Any]] = []
    sampler = np.random.default_rng(0)
    try:
        while len(steps) < settings.max_steps:
            clock = time.perf_counter()
            extraction, _ = perceive(scene, settings, seed + scenes)
            scene_iri = kb.assert_primitives(PrimitivesDocument.from_extraction(extraction))
            derive_into(kb, ruleset, str(scene_iri))
            scenes += 1
            timings["perception_s"].append(time.perf_counter() - clock)
            clock = time.perf_counter()
            world = extraction.frame.apply(extraction.cloud.points)
            if keep_frames:
                frames.append({"points": world[sampler.choice(len(world), min(len(world), 20000), replace=False)],
                               "chosen": None})
            blocking = []
            for p in extraction.primitives:
                if p.type == "plane" and p.normal[2] > 0.9 and abs(p.centroid[2]) < settings.floor_clearance_m:
                    continue  # the floor
                pts = world[np.searchsorted(extraction.cloud.source_indices, p.inlier_indices)]
                inside = _in_corridor(pts, scene, settings)
                if inside.sum() >= settings.min_blocking_points:
                    blocking.append((float(pts[inside][:, 0].min()), p, pts))
            if not blocking:
                path_clear = True
                report(f"scene {scenes}: nothing blocks the corridor: the path is clear")
                break
            hypotheses = {}
            key = str(scene_iri).rsplit("/", 1)[1]  # this scene's: its key is in the hypothesis' IRI
            for row in belief_rows(kb):
                if row["affordance"] in ("Push", "Lift") and row["status"] != "rejected" \
                        and f"/scene/{key}/" in row["hypothesis"]:
                    hypotheses.setdefault(row["primitive"], {})[row["affordance"]] = row["hypothesis"]
            def open_options(p):
                return [(a, h) for a, h in sorted(hypotheses.get(p.id, {}).items()) if not any(
                    a == done and np.linalg.norm(np.asarray(p.centroid) - where) < radius
                    for done, where, radius in rejected)]

            choice = None
            ordered = sorted(blocking, key=lambda item: item[0])
            for _, p, pts in ordered:
                if not open_options(p):
                    continue
                # a curved primitive as large at the same place (a pipe, under strips of plane on it) is lifted first
                curved = [(q, qpts) for _, q, qpts in ordered if q.type != "plane" and dict(open_options(q)).get("Lift")
                          and np.linalg.norm(np.asarray(q.centroid) - p.centroid) < settings.same_place_m
                          and q.area >= 0.5 * p.area]
                if curved:
                    p, pts = curved[0]
                options = dict(open_options(p))
                preferred = ("Lift", "Push") if p.type != "plane" else ("Push", "Lift")
                affordance = next(a for a in preferred if a in options)
                choice = (p, pts, affordance, options[affordance])
                break
            if choice is None:
                blocked = True
                report(f"scene {scenes}: {len(blocking)} primitives block the corridor and none can be moved: "
                       "the path stays blocked by a fixed obstacle")
                break
            p, pts, affordance, hypothesis = choice
            if keep_frames:
                frames[-1]["chosen"] = pts
            record = hypothesis_record(kb, hypothesis)
            before, status, tries, reading = record.belief, "hypothesized", 0, None
            contact = _contact(reach, kb, scene_iri, p, pts, affordance, extraction.primitives, settings)
            if contact.placement is None:
                status = "unreachable"  # no base pose reaches it: nothing is touched, and this place is left alone
            elif contact.grasp is not None:  # kept before validation: the lift's OAC then carries it
                record_placement(kb, contact.grasp, contact.placement, reach.robot.urdf_sha256)
            while status == "hypothesized" and tries < settings.max_tries:
                if affordance == "Push":
                    reading = push_probe(scene, contact.point, contact.approach, max_force_n=1.5 * record.threshold_n)
                else:
                    body = _body_at(scene, contact.point, contact.approach)
                    reading = None if body is None else grasp_probe(scene, body, contact.point,
                                                                    max_force_n=1.5 * record.threshold_n)
                if reading is None or reading.body is None:
                    status = "no contact"  # nothing to read: no observation, and this place is left alone
                    break
                observation = reading.observation(record.strategy, base_pose=contact.placement.base)
                update = observe(kb, hypothesis, observation)
                status, tries = update.status, tries + 1
            executed = False
            if status == "validated":
                if affordance == "Push":
                    _push_aside(scene, reading.body, pts, record.threshold_n, settings)
                else:
                    _carry_aside(scene, reading.body, contact.point, record.threshold_n, settings)
                executed = True
            else:  # rejected, undecided after max_tries, unreachable or not touched: not tried here again
                rejected.append((affordance, np.asarray(p.centroid),
                                 settings.no_contact_m if status == "no contact" else settings.same_place_m))
            after = hypothesis_record(kb, hypothesis).belief
            step = {"primitive": p.id, "scene": str(scene_iri), "affordance": affordance, "strategy": record.strategy,
                    "force_n": None if reading is None else reading.resistance_n, "threshold_n": record.threshold_n,
                    "belief_before": before, "belief_after": after, "decision": status, "executed": executed,
                    "sim_body": None if reading is None else reading.body,
                    "contact": [float(v) for v in contact.point], "approach": [float(v) for v in contact.approach],
                    "grasp_point": None if contact.grasp is None else contact.grasp.iri,
                    "base_pose": None if contact.placement is None else [float(v) for v in contact.placement.base],
                    "joints": None if contact.placement is None else [float(v) for v in contact.placement.joints]}
            steps.append(step)
            timings["step_s"].append(time.perf_counter() - clock)
            report(f"step {len(steps)}: {affordance} {p.id} by {record.strategy}: "
                   + (f"{reading.resistance_n:.1f} N against {record.threshold_n:.1f} N" if reading else "no reading")
                   + f"; belief {before:.2f} -> {after:.2f}, {status}"
                   + (", executed" if executed else "")
                   + (f", from base ({step['base_pose'][0]:.2f}, {step['base_pose'][1]:.2f}, "
                      f"{math.degrees(step['base_pose'][2]):.0f} deg)" if step["base_pose"] else "")
                   + (f" (touched: {step['sim_body']})" if step["sim_body"] else ""))
    finally:
        if own_kb:
            kb.close()
    log = {"steps": steps, "path_clear": path_clear, "blocked_by_fixed": blocked, "scenes": scenes,
           "timings": timings}
    if keep_frames:
        log["frames"] = frames
    return log
