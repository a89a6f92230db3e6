"""``wba pipeline``: frames (depth images, organized PCDs or a ROS bag) to primitives, hypotheses and a report."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from wba_rules.cli.common import EXIT_OK
from wba_rules.cli.output import info, set_verbosity

__all__ = ["register", "add_pipeline_options", "run_pipeline_command"]


def register(commands) -> None:
    pipeline = commands.add_parser(
        "pipeline", help="register RGB-D frames, then segment, find primitives and derive hypotheses",
        description="The paper's Fig. 2 in one command: frames (depth images with intrinsics, organized PCDs, or "
        "a ROS bag) are registered by RGB-D odometry and a pose graph (or placed by known poses), merged into one "
        "cloud, decomposed into planes, cylinders and spheres, and given a ruleset's hypotheses. Every output is "
        "checked before the first is written; a pair of frames that cannot be registered is named and nothing "
        "is merged (exit 2).")
    add_pipeline_options(pipeline)
    pipeline.set_defaults(handler=run_pipeline_command)


def add_pipeline_options(parser: argparse.ArgumentParser) -> None:
    from wba_rules.input.depth import DEPTH_ENCODINGS
    from wba_rules.registration.merge import MERGE_METHODS

    frames = parser.add_argument_group("frames (one of: organized clouds, --depth, --bag)")
    frames.add_argument("clouds", nargs="*", metavar="CLOUD", help="organized point clouds (PCD), one per frame")
    frames.add_argument("--depth", default=None, metavar="GLOB", help="depth images (PNG, PGM, TIFF), in natural "
                        "order: 'frames/depth/*.pgm'")
    frames.add_argument("--color", default=None, metavar="GLOB", help="colour images, one per depth image")
    frames.add_argument("--intrinsics", default=None, metavar="FX,FY,CX,CY|FILE.json",
                        help="the depth camera (required with --depth)")
    depth = frames.add_mutually_exclusive_group()
    depth.add_argument("--depth-encoding", default=None, choices=DEPTH_ENCODINGS,
                       help="what the depth values mean (default mm)")
    depth.add_argument("--depth-scale", type=float, default=None, metavar="S", help="raw depth values per metre")
    frames.add_argument("--units", default="m", help="unit of the organized clouds: m, cm or mm (default m)")
    frames.add_argument("--bag", default=None, metavar="BAG", help="a ROS 1 bag or ROS 2 bag folder")
    frames.add_argument("--depth-topic", default=None, help="bag: sensor_msgs/Image depth (16UC1 mm or 32FC1 m)")
    frames.add_argument("--color-topic", default=None, help="bag: sensor_msgs/Image colour")
    frames.add_argument("--info-topic", default=None, help="bag: sensor_msgs/CameraInfo (default: next to the "
                        "depth topic)")
    frames.add_argument("--cloud-topic", default=None, help="bag: organized sensor_msgs/PointCloud2, instead of "
                        "--depth-topic")
    frames.add_argument("--fixed-frame", default=None, help="bag: the /tf frame poses are in (default: the root of "
                        "the tree, e.g. map)")
    frames.add_argument("--max-frames", type=int, default=None, metavar="N", help="bag: read the first N frames")
    poses = parser.add_argument_group("poses")
    poses.add_argument("--poses", default=None, metavar="FILE|tf", help="known poses instead of registration: a "
                       "TUM trajectory or slambook2 pose.txt (one per frame), or 'tf' for the bag's /tf")
    poses.add_argument("--reference", default=None, metavar="FILE", help="a trajectory to measure the estimate "
                       "against (ATE and RPE, as the TUM benchmark tools)")
    poses.add_argument("--loop-span", type=int, default=2, metavar="K", help="frames up to K apart are registered "
                       "as loop closures (default 2; 1: odometry only)")
    merge = parser.add_argument_group("merging and extraction")
    merge.add_argument("--merge", default="tsdf", choices=MERGE_METHODS, help="TSDF integration or voxel "
                       "averaging (default tsdf: thinner surfaces, docs/benchmarks.md)")
    merge.add_argument("--voxel", type=float, default=0.015, metavar="M", help="merge voxel in metres, also "
                       "Algorithm 1's (default 0.015)")
    merge.add_argument("--depth-max", type=float, default=4.5, metavar="M", help="merge depths up to M metres "
                       "(default 4.5: beyond, a Kinect's noise exceeds 3 cm)")
    merge.add_argument("--up", default="auto", help="up in the fixed frame as X,Y,Z, or auto (default)")
    merge.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    out = parser.add_argument_group("outputs")
    out.add_argument("--ruleset", required=True, help="the ruleset whose hypotheses are derived")
    out.add_argument("--kb", default=None, help="assert the primitives and hypotheses into this KB")
    out.add_argument("--report", default=None, metavar="DIR", help="write PNG images and scene.html (and the "
                     "registered cloud, registered.ply) into DIR")
    out.add_argument("--cloud-out", default=None, metavar="FILE.ply", help="write the registered cloud")
    out.add_argument("--trajectory-out", default=None, metavar="FILE", help="write the camera poses in the TUM "
                     "format (timestamp tx ty tz qx qy qz qw)")
    out.add_argument("-o", "--output", default=None, metavar="FILE", help="write the primitives JSON")
    out.add_argument("--quiet", action="store_true", help="no progress bars, no summary (errors only)")
    out.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")


def _frames(args: argparse.Namespace):
    from wba_rules.errors import ParameterError
    from wba_rules.input.sequence import frames_from_organized_clouds, read_frames

    given = [name for name, value in (("CLOUD", args.clouds), ("--depth", args.depth), ("--bag", args.bag))
             if value]
    if len(given) != 1:
        raise ParameterError("give the frames one way: organized clouds, --depth GLOB or --bag BAG"
                             + (f" (got {' and '.join(given)})" if given else ""), source="pipeline")
    if args.depth:
        return read_frames(args.depth, intrinsics=args.intrinsics, color=args.color,
                           depth_encoding=args.depth_encoding, depth_scale=args.depth_scale)
    if args.bag:
        from wba_rules.input.rosbag import read_bag

        return read_bag(args.bag, depth_topic=args.depth_topic, color_topic=args.color_topic,
                        info_topic=args.info_topic, cloud_topic=args.cloud_topic, fixed_frame=args.fixed_frame,
                        max_frames=args.max_frames)
    return frames_from_organized_clouds(args.clouds, units=args.units)


@contextlib.contextmanager
def _progress(enabled: bool):
    """A rich progress bar per stage on stderr, or nothing."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description:<13}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=Console(stderr=True), transient=False) as progress:
        @contextlib.contextmanager
        def stage(name: str, total: int):
            task = progress.add_task(name, total=total)
            yield lambda: progress.advance(task)
            progress.update(task, completed=total)

        yield stage


def _outputs(args: argparse.Namespace) -> dict[str, Path]:
    """Every file the command will write, checked before any work."""
    from wba_rules.files import check_writable

    outputs = {}
    if args.report:
        outputs["cloud"] = Path(args.report) / "registered.ply"
    if args.cloud_out:
        outputs["cloud"] = Path(args.cloud_out)
    if args.trajectory_out:
        outputs["trajectory"] = Path(args.trajectory_out)
    if args.output:
        outputs["primitives"] = Path(args.output)
    for path in outputs.values():
        if path.parent and not path.parent.exists() and args.report and path.parent == Path(args.report):
            continue  # the report folder is created by the report
        check_writable(path)
    if args.report:
        report = Path(args.report)
        if report.exists() and not report.is_dir():
            from wba_rules.errors import OutputError

            raise OutputError("not a folder", source=str(report))
    return outputs


def run_pipeline_command(args: argparse.Namespace) -> int:
    from wba_rules.pipeline import PipelineSettings, run_pipeline
    from wba_rules.registration import GraphSettings, PairSettings, read_trajectory
    from wba_rules.rules import load_ruleset

    if args.quiet:
        set_verbosity(quiet=True)
    ruleset = load_ruleset(args.ruleset)  # a bad ruleset fails before the frames are read
    settings = PipelineSettings(merge=args.merge, voxel_m=args.voxel, depth_max_m=args.depth_max,
                                graph=GraphSettings(loop_span=args.loop_span, pairs=PairSettings(seed=args.seed)),
                                up=_up(args.up), seed=args.seed)
    outputs = _outputs(args)
    frames = _frames(args)
    poses = reference = None
    if args.poses and args.poses != "tf":
        poses = read_trajectory(args.poses, frames=len(frames))
    if args.reference:
        reference = read_trajectory(args.reference, frames=len(frames))
    show = not args.quiet and not args.json
    # Bars on a terminal only: in a log they would stand between the command and its one-line error.
    with _progress(show and sys.stderr.isatty()) as stage:
        result = run_pipeline(frames, ruleset=ruleset, settings=settings, poses=poses, reference=reference,
                              use_frame_poses=args.poses == "tf", cloud_path=outputs.get("cloud"), stage=stage)
    _write(args, result, outputs)
    summary = result.summary()
    summary["outputs"] = {k: str(v) for k, v in outputs.items()}
    if args.report:
        summary["outputs"]["report"] = str(Path(args.report) / "scene.html")
    if args.kb:
        summary["outputs"]["kb"] = str(args.kb)
    if args.json:
        print(json.dumps(summary, indent=1))
    elif not args.quiet:
        print(describe(result, summary))
    return EXIT_OK


def _up(text: str):
    from wba_rules.input.frames import parse_up

    return parse_up(text)


def _write(args: argparse.Namespace, result, outputs: dict[str, Path]) -> None:
    from wba_rules.perception.records import PrimitivesDocument, write_primitives
    from wba_rules.pipeline import write_cloud
    from wba_rules.registration import write_trajectory

    if "cloud" in outputs:
        outputs["cloud"].parent.mkdir(parents=True, exist_ok=True)
        write_cloud(result.cloud, outputs["cloud"], result.extraction.segment_labels)
        info(f"wrote {outputs['cloud']} ({len(result.cloud)} points)")
    if "trajectory" in outputs:
        write_trajectory(result.trajectory, outputs["trajectory"])
        info(f"wrote {outputs['trajectory']} ({len(result.trajectory)} poses)")
    if "primitives" in outputs:
        write_primitives(result.extraction, outputs["primitives"])
        info(f"wrote {outputs['primitives']}")
    if args.kb:
        from wba_rules.kb import KnowledgeBase
        from wba_rules.rules import derive_into

        with KnowledgeBase.open(args.kb) as kb:
            scene = kb.assert_primitives(PrimitivesDocument.from_extraction(result.extraction))
            derivation = derive_into(kb, result.derivation.ruleset, str(scene))
        info(f"asserted {len(result.extraction.primitives)} primitives and {len(derivation)} hypotheses into "
             f"{args.kb} as <{scene}>")
    if args.report:
        from wba_rules.report import cloud_in_world, write_report

        extraction = result.extraction
        written = write_report(args.report, cloud=cloud_in_world(extraction.cloud, extraction.frame.world_from_input),
                               primitives=extraction.primitives, hypotheses=result.derivation,
                               labels=extraction.segment_labels,
                               title=f"wba pipeline: {len(result.frames)} frames, {Path(result.frames[0].source).name}"
                               " ...")
        info(f"wrote {len(written)} report files into {args.report}")


def describe(result, summary: dict) -> str:
    """What a person reads at the end: stages, trajectory error, and what they would point at."""
    from wba_rules.pipeline import landmarks

    lines = [f"{len(result.frames)} frames, poses {result.poses_from}"
             + (f", {sum(p.source - p.target > 1 for p in result.pairs)} loop closures tried" if result.pairs else "")]
    error = result.trajectory_error
    if error is not None:
        lines.append(f"Trajectory against the reference: ATE RMSE {100 * error.ate_rmse_m:.1f} cm (max "
                     f"{100 * error.ate_max_m:.1f} cm), RPE {100 * error.rpe_translation_rmse_m:.1f} cm / "
                     f"{error.rpe_rotation_rmse_deg:.2f} deg per frame")
    counts = summary["primitives"]
    lines.append(f"Registered cloud: {len(result.cloud)} points; {sum(counts.values())} primitives ("
                 + ", ".join(f"{n} {k}s" for k, n in counts.items()) + f"); {summary['hypotheses']} hypotheses")
    lines.append("Time per stage: " + ", ".join(f"{k} {v:.2f} s" for k, v in result.timings_s.items())
                 + f" (total {sum(result.timings_s.values()):.2f} s)")
    found = landmarks(result.extraction, result.derivation)
    if found:
        lines.append("")
        lines.append("What a person would point at:")
        lines.extend(f"  {line}" for line in found)
    if summary["outputs"].get("report"):
        lines.append("")
        lines.append(f"Report: {summary['outputs']['report']} (and PNG images beside it)")
    return "\n".join(lines)
