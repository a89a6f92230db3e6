"""The pipeline on slambook2's five dining-room frames: time per stage, trajectory error, surface thickness.

Issue 12's targets: the five frames registered, segmented and turned into hypotheses in under
10 s on 2 cores; ATE RMSE under 3 cm against the dataset's ``pose.txt``. Printed side by side in
one run:

* the pipeline as shipped (feature-started hybrid odometry, pose graph, TSDF), and with voxel
  averaging instead of the TSDF;
* the baseline: Open3D's hybrid RGB-D odometry from the identity between consecutive frames (what
  a reader gets from Open3D's tutorial), with its trajectory error;
* the merge methods on the dataset's own poses, to compare the surfaces without the
  registration's error: the rms thickness of the floor and of the table top (the largest level
  planes at 0 and 0.6-0.9 m), which decides the default.

    .venv/bin/python benchmarks/pipeline.py [--repeat N]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.validation import machine  # noqa: E402 (after the path insert)
from wba_rules.input.sequence import read_frames  # noqa: E402
from wba_rules.pipeline import PipelineSettings, run_pipeline  # noqa: E402
from wba_rules.registration import read_trajectory, trajectory_error  # noqa: E402
from wba_rules.registration.pairs import pinhole, to_open3d_rgbd  # noqa: E402
from wba_rules.rules import load_ruleset  # noqa: E402

FRAMES = ROOT / "examples" / "data" / "slambook2-rgbd"


def frames():
    return read_frames(FRAMES / "depth" / "*.pgm", color=FRAMES / "color" / "*.png",
                       intrinsics="518,519,325.5,253.5", depth_scale=1000)


def identity_odometry(sequence) -> tuple[float, np.ndarray]:
    """The baseline: hybrid RGB-D odometry from the identity, chained."""
    import open3d as o3d

    start = time.perf_counter()
    images = [to_open3d_rgbd(f) for f in sequence]
    camera = pinhole(sequence[0].intrinsics, sequence[0].shape)
    poses = [np.eye(4)]
    for k in range(1, len(sequence)):
        _, motion, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
            images[k], images[k - 1], camera, np.eye(4), o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm(),
            o3d.pipelines.odometry.OdometryOption())
        poses.append(poses[-1] @ np.asarray(motion))
    return time.perf_counter() - start, np.stack(poses)


def thickness(extraction) -> tuple[float, float]:
    """rms (mm) of the floor and of the table top: the largest level planes at z = 0 and 0.6-0.9 m."""
    level = [p for p in extraction.primitives if p.type == "plane" and p.normal[2] > 0.98]
    floor = max((p for p in level if abs(p.centroid[2]) < 0.05), key=lambda p: p.area, default=None)
    table = max((p for p in level if 0.6 < p.centroid[2] < 0.9), key=lambda p: p.area, default=None)
    return tuple(1000 * p.rms if p is not None else float("nan") for p in (floor, table))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per variant; the fastest is shown")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    sequence = frames()
    reference = read_trajectory(FRAMES / "pose.txt")
    ruleset = load_ruleset(ROOT / "rulesets" / "armar3.yaml")
    print(machine())
    print(f"slambook2 dining room: {len(sequence)} frames of {sequence[0].shape[1]}x{sequence[0].shape[0]}\n")
    print(f"{'variant':<34} {'registration':>12} {'merging':>8} {'primitives':>10} {'hypotheses':>10} "
          f"{'total s':>8} {'ATE cm':>7} {'RPE cm':>7} {'floor mm':>8} {'table mm':>8}")
    variants = [("pipeline, tsdf (default)", PipelineSettings(), None),
                ("pipeline, voxel averaging", PipelineSettings(merge="voxel"), None),
                ("dataset poses, tsdf", PipelineSettings(), reference),
                ("dataset poses, voxel averaging", PipelineSettings(merge="voxel"), reference)]
    for name, settings, poses in variants:
        best = None
        for _ in range(args.repeat):
            result = run_pipeline(sequence, ruleset=ruleset, settings=settings, poses=poses, reference=reference)
            if best is None or sum(result.timings_s.values()) < sum(best.timings_s.values()):
                best = result
        t = best.timings_s
        floor, table = thickness(best.extraction)
        error = best.trajectory_error
        print(f"{name:<34} {t['registration']:>12.2f} {t['merging']:>8.2f} {t['primitives']:>10.2f} "
              f"{t['hypotheses']:>10.3f} {sum(t.values()):>8.2f} {100 * error.ate_rmse_m:>7.1f} "
              f"{100 * error.rpe_translation_rmse_m:>7.1f} {floor:>8.1f} {table:>8.1f}")
    seconds, poses = min((identity_odometry(sequence) for _ in range(args.repeat)), key=lambda r: r[0])
    error = trajectory_error(poses, reference)
    print(f"{'baseline: odometry from identity':<34} {seconds:>12.2f} {'':>8} {'':>10} {'':>10} {seconds:>8.2f} "
          f"{100 * error.ate_rmse_m:>7.1f} {100 * error.rpe_translation_rmse_m:>7.1f}")
    print("\ntargets: total under 10 s on 2 cores; ATE RMSE under 3 cm against pose.txt")
    return 0


if __name__ == "__main__":
    sys.exit(main())
