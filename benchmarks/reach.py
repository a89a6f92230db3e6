"""Reachability: capability-map build time and size, and placement query latency, beside a brute-force baseline.

Issue 13's target: a placement query under 50 ms once the map is built. Printed in one run, for
the shipped ARMAR-III-like upper body (10 joints from the platform to the right hand):

* forward kinematics per sample, Pinocchio one configuration at a time against the vectorised
  numpy evaluation the maps use (and that they agree);
* map build time, voxels, mean reachability index and ``.npz`` bytes at two sample counts;
* placement latency (median, p95) over many reachable grasp points, in an empty scene and beside
  a box with a mug on it and a pillar, with how often the returned joints reach the grasp point
  by forward kinematics;
* placement latency on a real scene: the bundled slambook2 dining room through the pipeline (five
  registered frames, its 140-odd primitives all obstacles), at its own Eq. 5 grasp points;
* the baseline without a map: inverse kinematics from every pose of an (x, y, yaw) grid around
  the grasp point (what a robot does without inverse reachability), on fewer grasp points.

    .venv/bin/python benchmarks/reach.py [--samples 100000,500000] [--queries 200] [--baseline 10]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.validation import machine  # noqa: E402 (after the path insert)
from wba_rules.perception.primitive import Primitive  # noqa: E402
from wba_rules.reach import MapParams, build_map, load_robot, place  # noqa: E402
from wba_rules.reach.placement import base_pose_matrix  # noqa: E402


def _plane(pid, centroid, extent):
    c = np.asarray(centroid, dtype=float)
    return Primitive(id=pid, type="plane", area=extent[0] * extent[1], centroid=tuple(c), extent=(*extent, 0.01),
                     extent_axes=((1, 0, 0), (0, 1, 0), (0, 0, 1)), inlier_count=3, inlier_indices=np.arange(3),
                     rms=0.001, coverage=1.0, segment=0, normal=(0.0, 0.0, 1.0), offset=-float(c[2]))


def _cylinder(pid, point, radius, length):
    return Primitive(id=pid, type="cylinder", area=2 * np.pi * radius * length, centroid=tuple(point),
                     extent=(length, 2 * radius, 2 * radius), extent_axes=((0, 0, 1), (1, 0, 0), (0, 1, 0)),
                     inlier_count=3, inlier_indices=np.arange(3), rms=0.001, coverage=0.5, segment=0,
                     point=tuple(point), axis=(0.0, 0.0, 1.0), radius=radius, length=length)


def _scene_around(grasp):
    """A box top under the grasp point (0.1 m below it), a mug at it, and a pillar 0.6 m to its side."""
    x, y, z = grasp
    return [_plane("box", (x + 0.2, y, z - 0.1), (0.6, 0.8)), _cylinder("mug", (x, y, z - 0.05), 0.04, 0.1),
            _cylinder("pillar", (x - 0.4, y + 0.6, 0.75), 0.1, 1.5)]


def _grasps(arm, count: int, seed: int):
    """Reachable grasp points (position, approach) in the world: forward kinematics of random configurations,
    from a robot standing at a random pose."""
    rng = np.random.default_rng(seed)
    poses = arm.forward_batch(rng.uniform(arm.lower, arm.upper, size=(count, arm.dof)))
    found = []
    for pose in poses:
        world = base_pose_matrix(*rng.uniform([-2, -2, -np.pi], [2, 2, np.pi])) @ arm.floor_from_base
        found.append((world[:3, :3] @ pose[:3, 3] + world[:3, 3], world[:3, :3] @ pose[:3, 2]))
    return found


def _reaches(arm, placement, grasp) -> bool:
    pose = base_pose_matrix(*placement.base) @ arm.floor_from_base @ arm.forward(placement.joints)
    return bool(np.linalg.norm(pose[:3, 3] - grasp) < 0.005)


def _brute_force(arm, grasp, approach, step_m=0.15, radius_m=1.2, yaws=8):
    """IK from every pose of a grid around the grasp point; the poses from which it reaches it."""
    start = time.perf_counter()
    offsets = np.arange(-radius_m, radius_m + 1e-9, step_m)
    reached = 0
    for dx in offsets:
        for dy in offsets:
            if dx * dx + dy * dy > radius_m ** 2:
                continue
            for yaw in np.linspace(-np.pi, np.pi, yaws, endpoint=False):
                base_from_world = np.linalg.inv(base_pose_matrix(grasp[0] + dx, grasp[1] + dy, yaw)
                                                @ arm.floor_from_base)
                result = arm.solve_ik(base_from_world[:3, :3] @ grasp + base_from_world[:3, 3],
                                      base_from_world[:3, :3] @ approach, max_iterations=100)
                reached += result.converged
    return time.perf_counter() - start, reached


def _dining_room():
    """The bundled dining room's primitives and their grasp points, through the pipeline (world frame, floor at 0)."""
    from benchmarks.pipeline import frames
    from wba_rules.pipeline import run_pipeline

    primitives = run_pipeline(frames()).extraction.primitives
    grasps = [(np.asarray(g.position), np.asarray(g.approach)) for p in primitives for g in p.grasp_points]
    return primitives, grasps


def _percentile(values, q):
    return float(np.percentile(np.asarray(values), q))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", default="100000,500000", help="two (or more) sample counts, comma-separated")
    parser.add_argument("--queries", type=int, default=200, help="grasp points per placement row")
    parser.add_argument("--baseline", type=int, default=10, help="grasp points for the brute-force baseline")
    args = parser.parse_args(argv)
    counts = [int(c) for c in args.samples.split(",")]
    print(machine())
    arm = load_robot()
    print(f"robot: {arm.name}, {arm.base} -> {arm.ee}, {arm.dof} joints; footprint {arm.footprint.describe()}, "
          f"height {arm.height_m:.2f} m\n")

    q = np.random.default_rng(0).uniform(arm.lower, arm.upper, size=(20_000, arm.dof))
    start = time.perf_counter()
    batch = arm.forward_batch(q)
    batch_s = time.perf_counter() - start
    start = time.perf_counter()
    single = np.array([arm.forward(row) for row in q])
    single_s = time.perf_counter() - start
    print(f"forward kinematics: numpy batch {1e6 * batch_s / len(q):.2f} us/sample, Pinocchio one at a time "
          f"{1e6 * single_s / len(q):.2f} us/sample; largest difference {np.abs(batch - single).max():.1e} m\n")

    print(f"{'samples':>9s} {'voxel m':>7s} {'build s':>8s} {'voxels':>7s} {'mean index':>10s} {'npz bytes':>10s}")
    maps = {}
    for n in counts:
        params = MapParams(samples=n)
        reach_map = build_map(arm, params, cache_dir=False)
        maps[n] = reach_map
        size = len(reach_map.to_bytes())
        print(f"{n:9d} {params.voxel_m:7.2f} {reach_map.build_s:8.2f} {len(reach_map.voxels):7d} "
              f"{reach_map.scores.mean():10.3f} {size:10d}")

    grasps = _grasps(arm, args.queries, seed=1)
    print(f"\nplacement over {len(grasps)} reachable grasp points (query_ms: inversion, collisions, IK and its check)")
    print(f"{'map samples':>11s} {'scene':>10s} {'median ms':>9s} {'p95 ms':>7s} {'max ms':>7s} {'placed':>7s} "
          f"{'reached':>7s} {'mean score':>10s}")
    latencies = {}
    for n, reach_map in maps.items():
        place(reach_map, arm, *grasps[0])  # the first query on a map builds its index
        for scene in ("empty", "box+pillar"):
            times, placed, reached, scores = [], 0, 0, []
            for grasp, approach in grasps:
                try:
                    placement = place(reach_map, arm, grasp, approach,
                                      primitives=_scene_around(grasp) if scene != "empty" else ())
                except Exception as exc:  # noqa: BLE001 (counted, not fatal: a grasp the map misses)
                    if type(exc).__name__ != "PlacementError":
                        raise
                    continue
                placed += 1
                reached += _reaches(arm, placement, grasp)
                times.append(placement.query_ms)
                scores.append(placement.score)
            latencies[(n, scene)] = times
            print(f"{n:11d} {scene:>10s} {statistics.median(times):9.1f} {_percentile(times, 95):7.1f} "
                  f"{max(times):7.1f} {placed:7d} {reached:7d} {statistics.mean(scores):10.3f}")

    primitives, room_grasps = _dining_room()
    chosen = np.random.default_rng(2).choice(len(room_grasps), min(args.queries, len(room_grasps)), replace=False)
    room_map = maps[counts[-1]]
    times, placed, reached, unreachable = [], 0, 0, 0
    for k in chosen:
        grasp, approach = room_grasps[k]
        try:
            placement = place(room_map, arm, grasp, approach, primitives=primitives)
        except Exception as exc:  # noqa: BLE001 (counted: a grasp point too low, too high or walled in)
            if type(exc).__name__ != "PlacementError":
                raise
            unreachable += 1
            continue
        placed += 1
        reached += _reaches(arm, placement, grasp)
        times.append(placement.query_ms)
    latencies[(counts[-1], "dining room")] = times
    print(f"{counts[-1]:11d} {'dining room':>10s} {statistics.median(times):9.1f} {_percentile(times, 95):7.1f} "
          f"{max(times):7.1f} {placed:7d} {reached:7d} {'':>10s}")
    print(f"  (the dining room: {len(primitives)} primitives as obstacles, {len(chosen)} of its {len(room_grasps)} "
          f"grasp points, {unreachable} refused: out of the arm's heights, or every reaching pose collides)")

    print(f"\nbaseline, no map: IK from a grid of base poses (0.15 m, 8 headings, within 1.2 m) on "
          f"{args.baseline} grasp points")
    times, found = [], []
    for grasp, approach in grasps[:args.baseline]:
        seconds, reached = _brute_force(arm, grasp, approach)
        times.append(seconds)
        found.append(reached)
    print(f"  median {1000 * statistics.median(times):.0f} ms per grasp point, p95 {1000 * _percentile(times, 95):.0f} "
          f"ms; reaching poses found: median {statistics.median(found):.0f}, none for "
          f"{sum(f == 0 for f in found)} of {len(found)}")
    met = True
    for scene in ("box+pillar", "dining room"):
        p95 = _percentile(latencies[(counts[-1], scene)], 95)
        met &= p95 < 50
        print(f"{'' if scene == 'dining room' else chr(10)}Target: a placement query under 50 ms once the map is "
              f"built (p95, {scene}, {counts[-1]} samples): {'met' if p95 < 50 else 'MISSED'} ({p95:.1f} ms)")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
