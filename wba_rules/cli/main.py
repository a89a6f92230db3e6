"""``wba``: extract primitives from clouds, keep them in a knowledge base, query it with SPARQL.

Exit status: 0 success, 1 a check found problems, 2 bad input or usage. Errors are one line
on stderr; ``--debug`` shows the traceback too.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import NoReturn, Sequence

from wba_rules.cli.common import (EXIT_BAD_INPUT, EXIT_OK, add_extraction_options, add_input_options,
                                  extraction_from_args, run_extraction)
from wba_rules.errors import WbaError
from wba_rules.files import STDOUT, check_writable

from wba_rules.cli.output import RESULT_FORMATS, detail, info, print_rows, set_verbosity

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and a pointer to the help, not the whole usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"wba: error: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from wba_rules import __version__

    parser = _Parser(prog="wba", description="Whole-body affordances from point clouds.")
    parser.add_argument("--version", action="version", version=f"wba-rules {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    loudness = parser.add_mutually_exclusive_group()
    loudness.add_argument("-q", "--quiet", action="store_true", help="print results and errors only")
    loudness.add_argument("-v", "--verbose", action="store_true", help="also say how (engine, timings)")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    extract = commands.add_parser("extract", help="find planes, cylinders and spheres in a cloud",
                                  description="Find planes, cylinders and spheres in a point cloud "
                                  "(PCD, PLY, XYZ or NPY) or a depth image (PNG, PGM or TIFF, with "
                                  "--intrinsics), in a z-up world frame.")
    extract.add_argument("cloud", help="the point cloud file or depth image")
    extract.add_argument("-o", "--output", default=None, metavar="FILE",
                         help="write the primitives JSON here, - for stdout (default: print a table)")
    extract.add_argument("--output-format", default="table", choices=RESULT_FORMATS,
                         help="without -o: table (rounded), csv (exact, one row per primitive) or json (the "
                         "primitives JSON); --format names the cloud's file format")
    add_input_options(extract)
    add_extraction_options(extract)
    extract.set_defaults(handler=_extract)

    segment = commands.add_parser("segment", help="cut a cloud into the segments Algorithm 1 decomposes",
                                  description="Cut a point cloud into segments: LCCP's locally convex parts, "
                                  "euclidean clusters or one segment (--segmentation), on the working voxel "
                                  "points, one label per point of the file.")
    segment.add_argument("cloud", help="the point cloud file or depth image")
    segment.add_argument("-o", "--output", default=None, metavar="FILE",
                         help="FILE.ply: the points with an int 'segment' property; FILE.npy: one label per "
                         "point of the file, -1 for dropped points (default: print the segments' sizes)")
    add_input_options(segment)
    add_extraction_options(segment)
    segment.set_defaults(handler=_segment)

    demo = commands.add_parser("demo", help="run the pipeline on a bundled real scan, or the paper's experiment",
                               description="table-top (the default): extract primitives from the bundled PCL "
                               "table-top scan (a mug on a table, Kinect) and print what was found. dining-room "
                               "(make demo): the whole pipeline on slambook2's five RGB-D frames of a dining room, "
                               "registered, merged, decomposed and given armar3's hypotheses, with a report in "
                               "--report DIR (default wba-demo-report). clear-path: the "
                               "seed paper's experiment in MuJoCo (the 'sim' extra): a robot perceives, validates by "
                               "touch and pushes or lifts a chair, a box and a pipe out of its way.")
    demo.add_argument("scenario", nargs="?", default="table-top", choices=("table-top", "dining-room", "clear-path"))
    demo.add_argument("--data", default=None, metavar="DIR", help="folder of the bundled data "
                      "(default: examples/data of this checkout)")
    demo.add_argument("-o", "--output", default=None, metavar="FILE", help="also write the primitives JSON")
    demo.add_argument("--fixed-box", action="store_true", help="clear-path: the box is welded to the floor")
    demo.add_argument("--kb", default=None, help="clear-path, dining-room: keep the scenes, hypotheses (and "
                      "observations and OACs) in this KB (default: in memory)")
    demo.add_argument("--log", default=None, metavar="FILE", help="clear-path: write the steps as JSON")
    demo.add_argument("--seed", type=int, default=0, help="clear-path: seed of the depth noise (default 0)")
    demo.add_argument("--report", default=None, metavar="DIR", help="clear-path: write DIR/storyboard.png, one row "
                      "per step (perception, validation, what was seen after); dining-room: the pipeline's report "
                      "(default wba-demo-report)")
    demo.set_defaults(handler=_demo)

    from wba_rules.cli import kb, pipeline, report, rules, validation
    from wba_rules.cli import grasp
    from wba_rules.cli import reach

    kb.register(commands)
    rules.register(commands)
    validation.register(commands)
    report.register(commands)
    grasp.register(commands)
    reach.register(commands)
    pipeline.register(commands)
    return parser


def _extract(args: argparse.Namespace) -> int:
    from wba_rules.cli.tables import primitive_columns, primitive_table
    from wba_rules.perception.records import write_primitives

    if args.output:
        check_writable(args.output)  # before minutes of extraction, not after
    extraction = extraction_from_args(args)
    detail("time per stage: " + ", ".join(f"{name} {seconds:.3f} s" for name, seconds in extraction.timings_s.items()))
    if args.output:
        write_primitives(extraction, args.output)
        where = "stdout" if args.output == STDOUT else args.output
        info(f"wrote {len(extraction.primitives)} primitives to {where}")
    elif args.output_format == "json":
        write_primitives(extraction, STDOUT)
    elif args.output_format == "csv":
        print_rows(*primitive_columns(extraction.primitives), "csv")
    else:
        print(primitive_table(extraction.primitives))
        print(f"\n{len(extraction.primitives)} primitives from {len(extraction.cloud)} points "
              f"({extraction.voxels} working points) in {sum(extraction.timings_s.values()):.2f} s; "
              f"up from {extraction.frame.method} ({extraction.frame.detail})")
    return EXIT_OK


def _segment(args: argparse.Namespace) -> int:
    from wba_rules.cli.common import params_from, parse_sensor
    from wba_rules.input import load_cloud
    import numpy as np

    from wba_rules.perception.segmentation import check_segments_path, segment_cloud, write_segments

    if args.output:
        check_segments_path(args.output)  # before the work, not after
    params = params_from(args)
    cloud = load_cloud(args.cloud, units=args.units, file_format=args.file_format, sensor=parse_sensor(args.sensor),
                       intrinsics=args.intrinsics, depth_encoding=args.depth_encoding, depth_scale=args.depth_scale)
    segmentation = segment_cloud(cloud, params)
    labels = segmentation.labels
    if args.output:
        write_segments(segmentation, args.output)
        info(f"wrote {segmentation.segments} segments ({segmentation.method}) of {len(cloud)} points to "
             f"{args.output}")
        return EXIT_OK
    sizes = np.bincount(labels[labels >= 0], minlength=segmentation.segments)
    print_rows(["segment", "points"], [[k, int(n)] for k, n in enumerate(sizes)], "table")
    unlabelled = int((labels[cloud.source_indices] < 0).sum())
    print(f"\n{segmentation.segments} segments ({segmentation.method}) of {len(cloud)} valid points; {unlabelled} "
          f"in no segment, {cloud.n_source_points - len(cloud)} not valid")
    return EXIT_OK


def _clear_path(args: argparse.Namespace) -> int:
    import json

    from wba_rules.errors import ParameterError

    import importlib.util

    if importlib.util.find_spec("mujoco") is None:
        raise ParameterError("needs MuJoCo: pip install 'wba-rules[sim]' (or mujoco)", source="demo clear-path")
    from wba_rules.files import write_text_safely
    from wba_rules.simulation.clear_path import run_clear_path

    if args.log:
        check_writable(args.log)
    storyboard = None
    if args.report:
        Path(args.report).mkdir(parents=True, exist_ok=True)
        storyboard = Path(args.report) / "storyboard.png"
        check_writable(str(storyboard))
    seed = args.seed
    print(f"The seed paper's experiment in MuJoCo: a chair, a {'fixed ' if args.fixed_box else ''}box and a pipe "
          "between the robot and its goal 4 m ahead; ARMAR-III-sized ruleset.")
    if args.kb:
        from wba_rules.kb import KnowledgeBase

        with KnowledgeBase.open(args.kb) as kb:
            log = run_clear_path(fixed_box=args.fixed_box, kb=kb, seed=seed, report=print,
                                 keep_frames=storyboard is not None)
    else:
        log = run_clear_path(fixed_box=args.fixed_box, seed=seed, report=print, keep_frames=storyboard is not None)
    outcome = "the path is clear" if log["path_clear"] else \
        "the path stays blocked by a fixed obstacle" if log["blocked_by_fixed"] else "stopped at the step limit"
    print(f"{len(log['steps'])} steps over {log['scenes']} perceptions: {outcome}")
    if args.log:
        write_text_safely(args.log, json.dumps({"steps": log["steps"], "path_clear": log["path_clear"]}, indent=1)
                          + "\n")
        info(f"wrote {args.log}")
    if storyboard is not None:
        from wba_rules.simulation.storyboard import write_storyboard

        write_storyboard(log, storyboard)
        info(f"wrote {storyboard}")
    return EXIT_OK


DEMO_SCAN = Path("pcl") / "table_scene_mug_stereo_textured.pcd"


def default_data_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "examples" / "data"


DINING_ROOM = Path("slambook2-rgbd")


def _dining_room(args: argparse.Namespace) -> int:
    """``wba pipeline`` on the bundled slambook2 frames, measured against their pose.txt."""
    from wba_rules.cli.pipeline import add_pipeline_options, run_pipeline_command

    data = (Path(args.data) if args.data else default_data_dir()) / DINING_ROOM
    ruleset = default_data_dir().parents[1] / "rulesets" / "armar3.yaml"
    parser = argparse.ArgumentParser(prog="wba demo dining-room")
    add_pipeline_options(parser)
    argv = ["--depth", str(data / "depth" / "*.pgm"), "--color", str(data / "color" / "*.png"),
            "--intrinsics", "518,519,325.5,253.5", "--depth-scale", "1000", "--reference", str(data / "pose.txt"),
            "--ruleset", str(ruleset), "--report", args.report or "wba-demo-report", "--seed", str(args.seed)]
    if args.kb:
        argv += ["--kb", args.kb]
    if args.output:
        argv += ["-o", args.output]
    print(f"Frames: {data} (slambook2, MIT: five RGB-D frames walking through a dining room)")
    return run_pipeline_command(parser.parse_args(argv))


def _demo(args: argparse.Namespace) -> int:
    if args.scenario == "clear-path":
        return _clear_path(args)
    if args.scenario == "dining-room":
        return _dining_room(args)
    from wba_rules.cli.tables import primitive_table
    from wba_rules.perception.params import ExtractionParams
    from wba_rules.perception.records import write_primitives

    if args.output:
        check_writable(args.output)
    data = Path(args.data) if args.data else default_data_dir()
    scan = data / DEMO_SCAN
    args.seed = 0
    extraction = run_extraction(str(scan), args, ExtractionParams())
    print(f"Scan: {scan} (PCL test data, BSD-3; a Kinect view of a mug on a table)")
    print(f"World frame: up from {extraction.frame.method} ({extraction.frame.detail})\n")
    print(primitive_table(extraction.primitives))
    print("\n" + _demo_summary(extraction))
    print("\n" + _demo_knowledge(extraction))
    if args.output:
        write_primitives(extraction, args.output)
        print(f"wrote {args.output}")
    return EXIT_OK


def _desk_and_mug(extraction):
    """The table top (largest upward plane) and the mug (largest upright cylinder on it), or None."""
    planes = [p for p in extraction.primitives if p.type == "plane" and p.normal[2] > 0.9]
    if not planes:
        return None, None
    table = max(planes, key=lambda p: p.area)
    cylinders = [p for p in extraction.primitives if p.type == "cylinder" and abs(p.axis[2]) > 0.8
                 and 0.0 < p.centroid[2] - table.centroid[2] < 0.3]
    return table, max(cylinders, key=lambda p: p.inlier_count) if cylinders else None


def _demo_summary(extraction) -> str:
    """What a person would point at in the scene: the table top and the mug."""
    table, mug = _desk_and_mug(extraction)
    lines = [f"{len(extraction.primitives)} primitives in {sum(extraction.timings_s.values()):.2f} s."]
    if table is not None:
        lines.append(f"Largest upward plane ({table.id}): {table.area:.2f} m2 of visible surface - the table top.")
    if mug is not None:
        lines.append(f"Largest upright cylinder standing on it ({mug.id}): radius {100 * mug.radius:.1f} cm, "
                     f"{100 * mug.length:.1f} cm of it seen - the mug.")
    return "\n".join(lines)


DEMO_QUERY = Path("queries") / "large-support-surfaces.rq"


DEMO_RULESETS = ("armar3", "small-humanoid")


def _demo_knowledge(extraction) -> str:
    """The facts in a knowledge base (in memory), one example SPARQL query, and two bodies' rulesets."""
    from wba_rules.kb import KnowledgeBase
    from wba_rules.perception.records import PrimitivesDocument
    from wba_rules.rules import derive_into, load_ruleset

    examples = default_data_dir().parent
    query_file = examples / DEMO_QUERY
    table, mug = _desk_and_mug(extraction)
    lines = []
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(PrimitivesDocument.from_extraction(extraction))
        result = kb.query(query_file.read_text(encoding="utf-8"), {"min_area": 0.1}, source=str(query_file))
        stats = kb.stats()
        lines += [f"Knowledge base: {stats['primitives']} primitives asserted as OWL facts ({stats['triples']} "
                  f"triples).", f"SPARQL {DEMO_QUERY} with min_area = 0.1 m2:", result.to_table(), ""]
        for name in DEMO_RULESETS:
            derivation = derive_into(kb, load_ruleset(examples.parent / "rulesets" / f"{name}.yaml"))
            records = derivation.records()
            lines.append(f"rulesets/{name}.yaml ({derivation.ruleset.robot}): {len(records)} hypotheses")
            for label, primitive in (("table top", table), ("mug", mug)):
                if primitive is not None:
                    found = [f"{r['affordance']} {r['confidence']:.2f}" for r in records
                             if r["primitive_id"] == primitive.id]
                    lines.append(f"  {label} ({primitive.id}): {', '.join(found) or 'nothing'}")
    return "\n".join(lines)


# A message is one line on the terminal even when a file's keys or values hold line breaks.
_LINE_BREAKS = {ord("\n"): "\\n", ord("\r"): "\\r", 0x0b: "\\x0b", 0x0c: "\\x0c", 0x1c: "\\x1c", 0x1d: "\\x1d",
                0x1e: "\\x1e", 0x85: "\\x85", 0x2028: "\\u2028", 0x2029: "\\u2029"}


def _format_warning(message, category, filename, lineno, file=None, line=None) -> str:
    return f"wba: warning: {str(message).translate(_LINE_BREAKS)}\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error argparse has printed: an exit status to return
        return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_BAD_INPUT)
    warnings.formatwarning = _format_warning  # one line, no source location
    set_verbosity(quiet=args.quiet, verbose=args.verbose)
    try:
        return args.handler(args)
    except WbaError as exc:
        if args.debug:
            raise
        print(f"wba: error: {str(exc).translate(_LINE_BREAKS)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into head and the like
        sys.stderr.close()
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
