"""Recall and precision of ``wba_rules.extract_primitives`` on ray-cast rooms (issue 10).

Each scene is ``make_room(seed, noise_m=...)``: a 4 x 3 m floor, two walls, a box, a lying
pipe, a pole, a ball and a mug on the box, seen by one Kinect-like 640x480 camera (about
300k points). The extraction gets the known world frame (the points are already z up, so
the transform is the identity), default parameters and ``rng=0`` (``--rng``: each of several
seeds); the time is that call's wall time. Scores are from
``wba_rules.perception.evaluation.match_primitives``: a truth is found when its best match by
inlier IoU has its type and IoU >= 0.5; recall = found truths /
truths, precision = primitives that are some truth's found match / primitives, leaving out the
fits to the scene's parts (a pipe's end disks, the mug's top: surfaces that are there but are no
truths); the "strict" column counts those as errors.

Run it with ``.venv/bin/python benchmarks/rooms.py [--seeds 0 1 2 3] [--noise-mm 2 5]``.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import re
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import wba_rules
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.evaluation import Score, match_primitives
from wba_rules.params import describe_params
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.synthetic import KINECT, NOISE_MODELS, PinholeCamera, make_room, points_in_camera

# ExtractionParams.curved_fit's values, from the parameter itself
CURVED_FITS = next(spec["constraint"].values for spec in describe_params(ExtractionParams)
                   if spec["name"] == "curved_fit")
HEADERS = ["noise", "segments", "cells", "seed", "rng", "noise mm", "points", "truths", "primitives", "found", "recall",
           "precision", "strict", "on parts", "radius err %", "time s"]


def camera_of(size: str) -> PinholeCamera:
    """A WxH camera with the Kinect's field of view (focal lengths and centre scaled with the width)."""
    width, height = (int(v) for v in size.lower().split("x"))
    scale = width / KINECT.width
    return PinholeCamera(width, height, KINECT.fx * scale, KINECT.fy * scale, (width - 1) / 2, (height - 1) / 2)


def radius_error_percent(score: Score, scene) -> str:
    """The median relative radius error of the cylinders and spheres found, in percent."""
    errors = [m.radius_error_m / scene.truths[m.truth].model["radius"] for m in score.matches
              if m.found and m.radius_error_m is not None]
    return f"{100 * statistics.median(errors):.1f}" if errors else "-"


def strict_precision(score: Score) -> float:
    """Precision with the fits to parts counted as errors (this benchmark's precision before parts were left out)."""
    return len({m.primitive for m in score.matches if m.found}) / score.primitives if score.primitives else 1.0


def machine_lines() -> list[str]:
    cpuinfo = Path("/proc/cpuinfo")
    model = re.search(r"^model name\s*:\s*(.+)$", cpuinfo.read_text(), re.M) if cpuinfo.exists() else None
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return [f"CPU: {model.group(1).strip() if model else platform.processor() or 'unknown'}, "
            f"{os.cpu_count()} logical cores, {usable} usable; load average {os.getloadavg()[0]:.2f} at the start",
            f"Python {platform.python_version()}, numpy {np.__version__}, wba_rules {wba_rules.__version__}"]


def room_cloud(seed: int, noise_m: float, noise_model: str, depth_step_per_m: float, camera: PinholeCamera = KINECT):
    """The room, and its cloud with the known frame: in the camera's frame (with its pose) when the depths are
    quantised, since quantisation is along the camera's z; else in the world frame (the identity)."""
    scene = make_room(seed, noise_m=noise_m, noise_model=noise_model, depth_step_per_m=depth_step_per_m,
                      camera=camera, min_truth_points=max(1, round(100 * camera.width * camera.height / 307_200)))
    if depth_step_per_m:
        cloud = cloud_from_array(points_in_camera(scene))
        return scene, cloud, world_frame(cloud, pose=scene.world_from_camera)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    return scene, cloud, world_frame(cloud, up=[0, 0, 1])


def run_scene(seed: int, noise_m: float, noise_model: str, setting: str, segmentation: str,
              depth_step_per_m: float = 0.0, camera: PinholeCamera = KINECT,
              curved_fit: str = ExtractionParams().curved_fit, cells: str = "noise", rng: int = 0,
              room=None) -> tuple[list[str], Score]:
    """One extraction of one room (``room``: what :func:`room_cloud` gave for it, to reuse), scored."""
    scene, cloud, frame = room or room_cloud(seed, noise_m, noise_model, depth_step_per_m, camera)
    start = time.perf_counter()
    params = ExtractionParams(noise=setting, segmentation=segmentation, curved_fit=curved_fit, cells=cells)
    extraction = wba_rules.extract_primitives(cloud, params, frame=frame, rng=rng)
    seconds = time.perf_counter() - start
    score = match_primitives(extraction.primitives, scene.truths, scene.labels, scene.parts, scene.part_labels)
    row = [setting, segmentation, cells, str(seed), str(rng), f"{noise_m * 1e3:g}", f"{len(scene.points):,}",
           str(len(scene.truths)), str(len(extraction.primitives)), str(score.truths_found), f"{score.recall:.2f}",
           f"{score.precision:.2f}", f"{strict_precision(score):.2f}", str(score.on_parts),
           radius_error_percent(score, scene), f"{seconds:.1f}"]
    return row, score


def radius_errors(runs: list[tuple[object, Score]]) -> dict[str, list[float]]:
    """The relative radius error of each cylinder and sphere found over ``runs`` ((scene, score) pairs), by the
    truth's name."""
    errors: dict[str, list[float]] = {}
    for scene, score in runs:
        for m in score.matches:
            if m.found and m.radius_error_m is not None:
                truth = scene.truths[m.truth]
                errors.setdefault(truth.name, []).append(m.radius_error_m / truth.model["radius"])
    return errors


def noise_summary(runs: list[tuple[object, Score]]) -> str:
    """Recall, precision and the pooled median radius error of one setting at one noise level."""
    errors = radius_errors(runs)
    pooled = [e for values in errors.values() for e in values]
    line = (f"mean recall {statistics.mean(s.recall for _, s in runs):.2f}, mean precision "
            f"{statistics.mean(s.precision for _, s in runs):.2f}")
    if pooled:
        by_truth = ", ".join(f"{name} {100 * statistics.median(v):.1f}% (max {100 * max(v):.1f}%)"
                             for name, v in sorted(errors.items()))
        line += (f"; median radius error over the {len(pooled)} cylinders and spheres found "
                 f"{100 * statistics.median(pooled):.1f}% (by truth: {by_truth})")
    return line


def text_table(rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(HEADERS)]
    lines = [HEADERS, ["-" * w for w in widths], *rows]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(line, widths)) for line in lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3], metavar="SEED",
                        help="room seeds (default 0 1 2 3)")
    parser.add_argument("--rng", type=int, nargs="+", default=[0], metavar="SEED",
                        help="extraction seeds (extract_primitives' rng), each run on every room (default 0): "
                             "a truth found with some seeds and not others is a toss-up, which the misses show")
    parser.add_argument("--noise-mm", type=float, nargs="+", default=[2.0, 5.0], metavar="MM",
                        help="range noise sigma in millimetres (default 2 5)")
    parser.add_argument("--noise-model", choices=NOISE_MODELS, default="constant",
                        help="constant sigma, or sigma growing with the square of the range (sigma at 2 m)")
    parser.add_argument("--noise", nargs="+", default=["none", "auto"], metavar="SETTING",
                        help="ExtractionParams.noise settings to compare in the same run (default none auto)")
    parser.add_argument("--segmentation", nargs="+", default=["euclidean"], metavar="METHOD",
                        help="ExtractionParams.segmentation methods to compare in the same run (default euclidean)")
    parser.add_argument("--cells", nargs="+", default=["noise"], metavar="CELLS",
                        help="ExtractionParams.cells settings to compare in the same run (default noise)")
    parser.add_argument("--depth-step-per-m", type=float, default=0.0, metavar="Q",
                        help="quantise depths in disparity steps of Q z^2 (a Kinect: 2.85e-3); default 0, none")
    parser.add_argument("--pixels", default="640x480", metavar="WxH",
                        help="the camera's image size, the Kinect's field of view (default 640x480: about 3e5 points; "
                             "366x274: 1e5; 1280x800: 1e6); min_truth_points scales with it")
    parser.add_argument("--curved-fit", choices=CURVED_FITS, default=ExtractionParams().curved_fit,
                        help="ExtractionParams.curved_fit of our runs (default: the default, "
                             f"{ExtractionParams().curved_fit})")
    parser.add_argument("--cgal", action="store_true", help="also run CGAL's efficient_RANSAC (benchmarks/"
                        "extraction.py's baseline, the 'bench' extra) on each scene, side by side")
    args = parser.parse_args(argv)
    if any(s < 0 for s in args.seeds):
        parser.error("--seeds must be non-negative integers")
    if any(s < 0 for s in args.rng):
        parser.error("--rng must be non-negative integers")
    if any(not np.isfinite(n) or n < 0 for n in args.noise_mm):
        parser.error("--noise-mm must be finite and >= 0")
    try:
        camera = camera_of(args.pixels)
    except ValueError:
        parser.error(f"--pixels must be WxH, two positive integers; got {args.pixels!r}")
    if camera.width < 1 or camera.height < 1:
        parser.error(f"--pixels must be WxH, two positive integers; got {args.pixels!r}")
    print("\n".join(machine_lines()))
    print(f"scene noise: {args.noise_model}, depth step {args.depth_step_per_m:g} z^2; curved fit "
          f"{args.curved_fit}; extract_primitives defaults but noise, frame given (identity, or the camera's "
          f"pose when quantised), rng {' '.join(map(str, args.rng))}\n", flush=True)
    rows, scores = [], {}
    by_noise: dict[str, dict[float, list[tuple[object, Score]]]] = {}  # per setting, per noise: (scene, score)
    missed: dict[str, dict[str, list[str]]] = {}  # per setting, per truth: the scenes that missed it
    started = time.perf_counter()
    for setting, segmentation, cells in itertools.product(args.noise, args.segmentation, args.cells):
        name = f"noise={setting}, segmentation={segmentation}, cells={cells}"
        for noise_mm in args.noise_mm:
            for seed in args.seeds:
                room = room_cloud(seed, noise_mm / 1e3, args.noise_model, args.depth_step_per_m, camera)
                for rng in args.rng:
                    print(f"  noise={setting}, {segmentation}, cells={cells}, seed {seed}, rng {rng}, {noise_mm:g} mm"
                          " ...", file=sys.stderr, flush=True)
                    row, score = run_scene(seed, noise_mm / 1e3, args.noise_model, setting, segmentation,
                                           args.depth_step_per_m, camera, args.curved_fit, cells, rng, room)
                    rows.append(row)
                    scores.setdefault(name, []).append(score)
                    by_noise.setdefault(name, {}).setdefault(noise_mm, []).append((room[0], score))
                    for match in score.matches:
                        if not match.found:
                            missed.setdefault(name, {}).setdefault(room[0].truths[match.truth].name, []).append(
                                f"{seed}/{rng}/{noise_mm:g}")
    if args.cgal:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import extraction as baseline  # benchmarks/extraction.py: the CGAL runner, GPL, never imported by the library

        baseline.load_cgal()
        for noise_mm in args.noise_mm:
            for seed in args.seeds:
                print(f"  CGAL, seed {seed}, {noise_mm:g} mm ...", file=sys.stderr, flush=True)
                scene, cloud, frame = room_cloud(seed, noise_mm / 1e3, args.noise_model, args.depth_step_per_m,
                                                 camera)
                work = baseline.working_cloud(cloud, frame, 1)
                run = baseline.run_cgal(work, 1, truth=scene)
                rows.append(["CGAL", "-", "-", str(seed), "-", f"{noise_mm:g}", f"{len(scene.points):,}",
                             str(len(scene.truths)),
                             str(run.found), str(run.score.truths_found), f"{run.score.recall:.2f}",
                             f"{run.score.precision:.2f}", f"{strict_precision(run.score):.2f}",
                             str(run.score.on_parts), radius_error_percent(run.score, scene),
                             f"{run.seconds:.1f}"])
                scores.setdefault("CGAL efficient_RANSAC", []).append(run.score)
                by_noise.setdefault("CGAL efficient_RANSAC", {}).setdefault(noise_mm, []).append((scene, run.score))
    print(text_table(rows))
    print()
    for setting, found in scores.items():
        print(f"{setting}: mean recall {statistics.mean(s.recall for s in found):.2f}, mean precision "
              f"{statistics.mean(s.precision for s in found):.2f} over {len(found)} runs (rooms x extraction seeds)")
        for truth, runs in sorted(missed.get(setting, {}).items(), key=lambda kv: (-len(kv[1]), kv[0])):
            print(f"  missed {truth}: {len(runs)} of {len(found)} runs (seed/rng/mm: {', '.join(runs)})")
        for noise_mm, runs in by_noise.get(setting, {}).items():
            print(f"  at {noise_mm:g} mm ({len(runs)} runs): {noise_summary(runs)}")
    print("radius err %: the median relative radius error of the cylinders and spheres found in a scene")
    print("'on parts': primitives fitted to a part of the scene (a pipe's end, the mug's top), not scored; 'strict': "
          "the precision with them counted as errors")
    print(f"total time {time.perf_counter() - started:.0f} s (scene generation included)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
