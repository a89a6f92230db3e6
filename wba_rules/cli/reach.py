"""``wba reach``: capability maps of a robot's arm from its URDF, and where the robot should stand to grasp."""

from __future__ import annotations

import argparse
import json
import math

from wba_rules.cli.output import detail, info, print_rows

__all__ = ["register"]


def register(commands) -> None:
    reach = commands.add_parser(
        "reach", help="reachability maps from a URDF, and robot placement for a grasp point",
        description="build: sample a URDF's arm into a capability map (reachability index and orientation "
        "coverage per voxel), kept in a cache. place: invert a map for a grasp point of a KB into scored base poses "
        "on the floor, exclude those whose footprint collides with the scene, and solve the arm's inverse "
        "kinematics from the best.")
    actions = reach.add_subparsers(dest="reach_command", required=True, metavar="ACTION")

    build = actions.add_parser(
        "build", help="sample a URDF's arm into a capability map",
        description="Sample the joint space of the chain from --base to --ee uniformly within its limits and "
        "voxelise the end effector's positions and approach directions in the base frame. The map is cached by the "
        "URDF's sha256 and the parameters ($XDG_CACHE_HOME/wba-rules/reach, or ~/.cache/wba-rules/reach): building "
        "again loads it. Nothing is written when the URDF or a link is refused (exit 2).")
    build.add_argument("urdf", nargs="?", default=None, help="the URDF file ('shipped' for wba-rules' ARMAR-III-like "
                       "upper body); or --ruleset")
    build.add_argument("--ruleset", default=None, metavar="R", help="the robot model its body.model names, instead "
                       "of a URDF")
    build.add_argument("--base", default=None, metavar="LINK", help="the base link (default: the URDF's root)")
    build.add_argument("--ee", default=None, metavar="LINK",
                       help="the end effector link (default: the tip of the longest chain below the base)")
    build.add_argument("--samples", type=int, default=None, metavar="N", help="joint configurations (default 500000)")
    build.add_argument("--voxel", type=float, default=None, metavar="M", help="voxel side, metres (default 0.05)")
    build.add_argument("--directions", type=int, default=None, metavar="B",
                       help="bins on the sphere of approach directions (default 100)")
    build.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    build.add_argument("-o", "--output", default=None, metavar="FILE",
                       help="also write the map here (.npz; default: the cache only)")
    build.add_argument("--cache-dir", default=None, metavar="DIR", help="the cache folder")
    build.add_argument("--no-cache", action="store_true", help="neither read nor write the cache (needs -o)")
    build.set_defaults(handler=_build)

    place = actions.add_parser(
        "place", help="where the robot should stand to reach a grasp point",
        description="Invert a capability map for a grasp point (its position and approach, world frame, the floor "
        "at z = 0) into scored base poses (x, y, yaw) on the floor, exclude those whose footprint collides with "
        "the primitives of the grasp point's scene, and solve the arm's inverse kinematics from the best. The map "
        "is checked against the URDF by its sha256 (--urdf, default the shipped one). Nothing is written when "
        "the KB, the grasp point, the map or the URDF is refused, or no base pose reaches the grasp point "
        "(exit 2).")
    from wba_rules.cli.kb import _add_store

    _add_store(place, "the KB file with the grasp point and its scene (never created)", required=False)
    place.add_argument("--grasp", default=None, metavar="ID",
                       help="the grasp point: its IRI or P005/grasp/3 (wba grasp lists them)")
    place.add_argument("--scene", default=None, help="the scene, when the grasp id is in several")
    place.add_argument("--position", default=None, metavar="X,Y,Z",
                       help="instead of --grasp: the grasp point's position, metres (world frame)")
    place.add_argument("--approach", default=None, metavar="X,Y,Z",
                       help="with --position: the direction the hand moves in to reach it")
    place.add_argument("--map", required=True, metavar="FILE", help="the capability map (wba reach build)")
    place.add_argument("--urdf", default=None, metavar="FILE",
                       help="the URDF the map was built from (default, or 'shipped': the ARMAR-III-like upper body)")
    place.add_argument("--footprint", default=None, metavar="R|LxW",
                       help="the base's outline: a circle's radius or a rectangle's length x width, metres "
                       "(default: from the URDF's root link)")
    place.add_argument("--yaw-steps", type=int, default=36, metavar="K", help="headings tried (default 36)")
    place.add_argument("--approach-tolerance-deg", type=float, default=None, metavar="DEG",
                       help="how far the hand's approach may be from the grasp's (default: the map's direction bins' "
                       "spacing; a push may allow 45)")
    place.add_argument("--image", default=None, metavar="FILE.png",
                       help="also draw the candidate poses as fans coloured by rating (the paper's Fig. 7)")
    place.add_argument("--record", action="store_true", help="keep the placement in the KB (a wba:BasePlacement "
                       "of the grasp point) and put it on the OACs of its primitive as base_pose; needs --grasp")
    place.add_argument("--format", dest="result_format", default="table", choices=("table", "json"),
                       help="table (rounded) or json (exact)")
    place.set_defaults(handler=_place)


def _build(args: argparse.Namespace) -> int:
    from wba_rules.errors import ParameterError
    from wba_rules.files import check_writable
    from wba_rules.reach import MapParams, build_map, load_robot

    if args.no_cache and not args.output:
        raise ParameterError("--no-cache keeps the map nowhere: give -o FILE", source="--no-cache")
    if args.output:
        check_writable(args.output)  # before the sampling, not after
    defaults = MapParams()
    params = MapParams(samples=defaults.samples if args.samples is None else args.samples,
                       voxel_m=defaults.voxel_m if args.voxel is None else args.voxel,
                       directions=defaults.directions if args.directions is None else args.directions, seed=args.seed)
    robot = load_robot(_urdf_of(args), base=args.base, ee=args.ee)
    reach_map = build_map(robot, params, cache_dir=False if args.no_cache else args.cache_dir, output=args.output)
    how = "read from the cache" if reach_map.from_cache else f"built in {reach_map.build_s:.2f} s"
    info(f"{robot.name}: {robot.base} -> {robot.ee}, {robot.dof} joints; {params.samples} samples {how}")
    detail(f"joints: {', '.join(robot.joint_names)}")
    print(f"{reach_map.path}: {len(reach_map.voxels)} voxels of {params.voxel_m} m, {params.directions} directions, "
          f"mean reachability index {float(reach_map.scores.mean()) if len(reach_map.scores) else 0.0:.3f}")
    return 0


def _urdf_of(args: argparse.Namespace):
    """The URDF given, or the one the ruleset's body.model names; ParameterError for neither or both."""
    from wba_rules.errors import ParameterError
    from wba_rules.reach import SHIPPED_URDF

    if (args.urdf is None) == (args.ruleset is None):
        raise ParameterError("give the robot one way: a URDF (or 'shipped'), or --ruleset R whose body names its "
                             "model", source="reach build")
    if args.ruleset is not None:
        from wba_rules.rules import load_ruleset

        ruleset = load_ruleset(args.ruleset)
        if ruleset.robot_model is None:
            raise ParameterError(f"{ruleset.name} names no robot model: add body: {{model: NAME or URDF}}",
                                 source=args.ruleset)
        return ruleset.robot_model
    return SHIPPED_URDF if args.urdf == "shipped" else args.urdf


def _vector(text: str, option: str):
    from wba_rules.errors import ParameterError

    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(abs(v) < float("inf") for v in values):
        raise ParameterError(f"must be three numbers X,Y,Z, got {text!r}", source=option)
    return tuple(values)


def _footprint(text: str):
    from wba_rules.errors import ParameterError
    from wba_rules.reach import Footprint

    try:
        parts = [float(v) for v in text.lower().split("x")]
    except ValueError:
        parts = []
    if len(parts) not in (1, 2) or not all(0 < v < 100 for v in parts):
        raise ParameterError(f"must be a radius R or a rectangle LxW in metres, got {text!r}", source="--footprint")
    if len(parts) == 1:
        return Footprint("circle", radius_m=parts[0])
    return Footprint("rectangle", length_m=parts[0], width_m=parts[1])


def _place(args: argparse.Namespace) -> int:
    from wba_rules.errors import ParameterError
    from wba_rules.files import check_writable
    from wba_rules.reach import SHIPPED_URDF, load_map, load_robot, place
    from wba_rules.reach.robot import check_urdf
    from wba_rules.reach.image import write_placement_image
    from wba_rules.reach.scene import grasp_from_kb, scene_primitives

    if (args.grasp is None) == (args.position is None):
        raise ParameterError("give the grasp point: --grasp ID (with --kb), or --position and --approach",
                             source="--grasp")
    in_kb = bool(args.kb or args.endpoint)
    if args.grasp is not None and not in_kb:
        raise ParameterError("--grasp needs --kb (or --endpoint), the KB it is in", source="--grasp")
    if args.record and args.grasp is None:
        raise ParameterError("--record keeps the placement of a grasp point of the KB: give --grasp ID",
                             source="--record")
    if (args.position is None) != (args.approach is None):
        raise ParameterError("--position and --approach go together", source="--approach")
    footprint = _footprint(args.footprint) if args.footprint else None
    position = _vector(args.position, "--position") if args.position else None
    approach = _vector(args.approach, "--approach") if args.approach else None
    if args.image:
        check_writable(args.image)  # before any work: a bad path fails first
    urdf = SHIPPED_URDF if args.urdf in (None, "shipped") else args.urdf
    check_urdf(urdf)  # a broken URDF is that, not "a map for another URDF"
    reach_map = load_map(args.map, urdf=urdf)
    robot = load_robot(urdf, base=reach_map.base, ee=reach_map.ee)
    primitives, name = (), "the grasp point"
    if in_kb:
        from wba_rules.cli.kb import _open_store

        with _open_store(args) as kb:
            if args.grasp is not None:
                target = grasp_from_kb(kb, args.grasp, args.scene)
                position, approach, name = target.position, target.approach, f"grasp point {target.short_id}"
                primitives = scene_primitives(kb, target.scene)
            else:
                primitives = scene_primitives(kb, args.scene)
            placement = place(reach_map, robot, position, approach, primitives=primitives, footprint=footprint,
                              yaw_steps=args.yaw_steps, grasp_id=name,
                          approach_tolerance_deg=args.approach_tolerance_deg)
            if args.record:
                from wba_rules.reach.record import record_placement

                info(f"kept the placement as <{record_placement(kb, target, placement, robot.urdf_sha256)}>")
    else:
        placement = place(reach_map, robot, position, approach, primitives=primitives, footprint=footprint,
                          yaw_steps=args.yaw_steps, grasp_id=name,
                          approach_tolerance_deg=args.approach_tolerance_deg)
    if args.image:
        write_placement_image(placement, args.image, footprint=footprint or reach_map.footprint)
        info(f"wrote {args.image}")
    record = placement.to_dict()
    detail(f"{record['candidates']} base poses, {record['excluded']} colliding; {placement.ik_attempts} tried by "
           "inverse kinematics")
    if args.result_format == "json":
        print(json.dumps(record, indent=1))
        return 0
    x, y, yaw = placement.base
    print_rows(["x", "y", "yaw_deg", "score", "ee_x", "ee_y", "ee_z", "error_mm", "approach_deg", "query_ms"],
               [[x, y, math.degrees(yaw), placement.score, *map(float, placement.ee_position),
                 1000 * placement.position_error_m, placement.approach_error_deg, placement.query_ms]], "table")
    print("joints: " + ", ".join(f"{n} {v:.4g}" for n, v in zip(placement.joint_names, placement.joints)))
    return 0
