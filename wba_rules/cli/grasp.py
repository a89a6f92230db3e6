"""``wba grasp``: the grasp points (the seed paper's Eq. 5) a knowledge base holds, read through SPARQL."""

from __future__ import annotations

import argparse
import json

__all__ = ["register", "grasp_rows"]

FORMATS = ("table", "json")
# What a KB asserted from an older primitives JSON lacks, and how to get it.
NO_GRASP_POINTS = ("{what} no grasp points: {whose} extracted before wba-rules computed them (primitives JSON "
                   "format_version 3); extract the cloud again (wba extract CLOUD -o FILE) and assert the new file "
                   "(wba kb assert FILE --kb KB)")


def register(commands) -> None:
    from wba_rules.cli.kb import _add_store

    grasp = commands.add_parser(
        "grasp", help="list the grasp points of a KB's primitives (Eq. 5), in the world frame",
        description="List the grasp-point hypotheses of the primitives in a knowledge base: vertices of the convex "
        "hull of each primitive's inliers projected onto its boundary (a plane's edge, a cylinder's rims and "
        "silhouette lines, a sphere's circle facing the sensor), each with the unit direction to approach it "
        "along, in the world frame (metres). Read through SPARQL, so any store answers. The JSON is a list of "
        "{\"id\": the grasp point's IRI, \"primitive\": its primitive's id, \"position\": [x, y, z], "
        "\"approach\": [x, y, z]}; the table shows the short id PRIMITIVE/grasp/K.")
    _add_store(grasp)
    grasp.add_argument("--primitive", default=None, metavar="ID", help="only this primitive's: its IRI, or its "
                       "short id (P005) when one scene has it")
    grasp.add_argument("--scene", default=None, help="only this scene's (its IRI, or its key)")
    grasp.add_argument("--reachable-from", default=None, metavar="X,Y,YAW", help="keep only the grasp points the "
                       "arm reaches from this base pose on the floor (metres, degrees), by --map")
    grasp.add_argument("--map", default=None, metavar="FILE", help="the capability map for --reachable-from "
                       "(wba reach build)")
    grasp.add_argument("--format", dest="result_format", default="table", choices=FORMATS,
                       help="table (rounded) or json (exact)")
    grasp.set_defaults(handler=_grasp)


def grasp_rows(records) -> list[dict]:
    """The JSON of ``wba grasp``: one object per grasp point (:class:`~wba_rules.kb.base.GraspPointRecord`)."""
    return [{"id": r.iri, "primitive": r.primitive_id, "position": list(r.position), "approach": list(r.approach)}
            for r in records]


def _vector(v, digits: int) -> str:
    return "(" + ", ".join(f"{x:+.{digits}f}" for x in v) + ")"


def _grasp(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.cli.output import print_rows
    from wba_rules.errors import KnowledgeBaseError

    from wba_rules.errors import ParameterError

    if (args.reachable_from is None) != (args.map is None):
        raise ParameterError("--reachable-from and --map go together", source="--reachable-from")
    base = _base_pose(args.reachable_from) if args.reachable_from is not None else None
    reach_map = None
    if args.map is not None:
        from wba_rules.reach import load_map

        reach_map = load_map(args.map)
    with _open_store(args) as kb:
        records = kb.grasp_points(args.primitive, args.scene)
        if not records:
            what, whose = ((f"primitive {args.primitive} has", "it was") if args.primitive is not None else
                           (f"scene {args.scene} holds", "its primitives were") if args.scene is not None else
                           ("the KB holds", "its primitives were"))
            raise KnowledgeBaseError(NO_GRASP_POINTS.format(what=what, whose=whose), source=kb.location)
    if reach_map is not None:
        from wba_rules.cli.output import info
        from wba_rules.reach.placement import reach_scores

        # The paper's use of a reachability map: discard what the arm cannot reach from where it stands.
        scores = reach_scores(reach_map, base, [r.position for r in records], [r.approach for r in records])
        kept = [r for r, score in zip(records, scores) if score > 0]
        info(f"{len(kept)} of {len(records)} grasp points reachable from base ({base[0]:g}, {base[1]:g}, "
             f"{args.reachable_from.split(',')[2].strip()} deg)")
        records = kept
    if args.result_format == "json":
        print(json.dumps(grasp_rows(records), indent=1))
        return 0
    print_rows(["grasp point", "primitive", "position m", "approach"],
               [[r.short_id, r.primitive_id, _vector(r.position, 3), _vector(r.approach, 2)] for r in records])
    scenes = sorted({r.scene for r in records})
    owners = len({r.primitive for r in records})
    print(f"\n{len(records)} grasp point{'s' * (len(records) != 1)} of {owners} primitive{'s' * (owners != 1)}"
          + (f" in scene <{scenes[0]}>" if len(scenes) == 1 else f" in {len(scenes)} scenes" if scenes else ""))
    return 0


def _base_pose(text: str) -> tuple[float, float, float]:
    """``X,Y,YAW`` (metres, degrees) as (x, y, yaw in radians); ParameterError naming the option."""
    import math

    from wba_rules.errors import ParameterError

    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"expected X,Y,YAW (metres, degrees), got {text!r}", source="--reachable-from") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise ParameterError(f"expected three finite numbers, got {text!r}", source="--reachable-from")
    return x, y, math.radians(yaw)
