"""``wba``: extract primitives from clouds, keep them in a knowledge base, query it with SPARQL.

Exit status: 0 success, 1 a check found problems, 2 bad input or usage. Errors are one line
on stderr; ``--debug`` shows the traceback too.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Sequence

from wba_rules.errors import WbaError
from wba_rules.params import Interval, Options, describe_params

__all__ = ["main", "build_parser"]

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def _add_extraction_options(parser: argparse.ArgumentParser) -> None:
    from wba_rules.perception.params import ExtractionParams

    group = parser.add_argument_group("extraction parameters (defaults suit a Kinect-class frame)")
    for spec in describe_params(ExtractionParams):
        constraint = spec["constraint"]
        unit = f" [{spec['unit']}]" if spec["unit"] else ""
        kind = constraint.kind if isinstance(constraint, Interval) else str
        choices = constraint.values if isinstance(constraint, Options) else None
        group.add_argument("--" + spec["name"].replace("_", "-"), dest=spec["name"], type=kind, choices=choices,
                           default=None, metavar=None if choices else kind.__name__.upper(),
                           help=f"{spec['doc']}{unit} (default {spec['default']})")


def _add_input_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--units", default="m", help="unit the cloud is written in: m, cm or mm (default m)")
    parser.add_argument("--format", dest="file_format", default=None, help="pcd, ply, xyz or npy "
                        "(default: from the file name)")
    frame = parser.add_mutually_exclusive_group()
    frame.add_argument("--up", default="auto", help="up direction in the cloud's frame as X,Y,Z, or 'auto' "
                       "to take the normal of the dominant plane (default auto)")
    frame.add_argument("--pose", default=None, metavar="FILE", help="4x4 sensor-to-world matrix "
                       "(text, 16 numbers, or .npy)")
    parser.add_argument("--seed", type=int, default=0, help="random seed; the same seed gives the same "
                        "output (default 0)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wba", description="Whole-body affordances from point clouds.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    extract = commands.add_parser("extract", help="find planes, cylinders and spheres in a cloud",
                                  description="Find planes, cylinders and spheres in a point cloud "
                                  "(PCD, PLY, XYZ or NPY), in a z-up world frame.")
    extract.add_argument("cloud", help="the point cloud file")
    extract.add_argument("-o", "--output", default=None, metavar="FILE",
                         help="write the primitives JSON here (default: print a table)")
    _add_input_options(extract)
    _add_extraction_options(extract)
    extract.set_defaults(handler=_extract)

    demo = commands.add_parser("demo", help="run the pipeline on a bundled real scan",
                               description="Extract primitives from the bundled PCL table-top scan "
                               "(a mug on a table, Kinect) and print what was found.")
    demo.add_argument("--data", default=None, metavar="DIR", help="folder of the bundled data "
                      "(default: examples/data of this checkout)")
    demo.add_argument("-o", "--output", default=None, metavar="FILE", help="also write the primitives JSON")
    demo.set_defaults(handler=_demo)

    from wba_rules.cli import kb, rules

    kb.register(commands)
    rules.register(commands, _add_input_options, _add_extraction_options)
    return parser


def _params_from(args: argparse.Namespace):
    from wba_rules.perception.params import ExtractionParams

    given = {spec["name"]: getattr(args, spec["name"]) for spec in describe_params(ExtractionParams)
             if getattr(args, spec["name"], None) is not None}
    return ExtractionParams(**given)


def _run_extraction(cloud_path: str, args: argparse.Namespace, params, *, units: str = "m",
                    up: str = "auto", pose: str | None = None, file_format: str | None = None):
    from wba_rules.input import load_cloud, load_pose, world_frame
    from wba_rules.input.frames import parse_up
    from wba_rules.perception import extract_primitives

    up_value = parse_up(up)  # checked before the cloud is read: a bad --up fails fast
    pose_matrix = load_pose(pose) if pose else None
    cloud = load_cloud(cloud_path, units=units, file_format=file_format)
    frame = world_frame(cloud, up=up_value, pose=pose_matrix, rng=args.seed)
    return extract_primitives(cloud, params, frame=frame, rng=args.seed)


def _extract(args: argparse.Namespace) -> int:
    from wba_rules.cli.tables import primitive_table
    from wba_rules.perception.records import write_primitives

    params = _params_from(args)
    extraction = _run_extraction(args.cloud, args, params, units=args.units, up=args.up, pose=args.pose,
                                 file_format=args.file_format)
    if args.output:
        write_primitives(extraction, args.output)
        print(f"wrote {len(extraction.primitives)} primitives to {args.output}", file=sys.stderr)
    else:
        print(primitive_table(extraction.primitives))
        print(f"\n{len(extraction.primitives)} primitives from {len(extraction.cloud)} points "
              f"({extraction.voxels} voxels) in {sum(extraction.timings_s.values()):.2f} s; "
              f"up from {extraction.frame.method} ({extraction.frame.detail})")
    return EXIT_OK


DEMO_SCAN = Path("pcl") / "table_scene_mug_stereo_textured.pcd"


def default_data_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "examples" / "data"


def _demo(args: argparse.Namespace) -> int:
    from wba_rules.cli.tables import primitive_table
    from wba_rules.perception.params import ExtractionParams
    from wba_rules.perception.records import write_primitives

    data = Path(args.data) if args.data else default_data_dir()
    scan = data / DEMO_SCAN
    args.seed = 0
    extraction = _run_extraction(str(scan), args, ExtractionParams())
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


def _format_warning(message, category, filename, lineno, file=None, line=None) -> str:
    return f"wba: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.formatwarning = _format_warning  # one line, no source location
    try:
        return args.handler(args)
    except WbaError as exc:
        if args.debug:
            raise
        print(f"wba: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into head and the like
        sys.stderr.close()
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
