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

    with _open_store(args) as kb:
        records = kb.grasp_points(args.primitive, args.scene)
        if not records:
            what, whose = ((f"primitive {args.primitive} has", "it was") if args.primitive is not None else
                           (f"scene {args.scene} holds", "its primitives were") if args.scene is not None else
                           ("the KB holds", "its primitives were"))
            raise KnowledgeBaseError(NO_GRASP_POINTS.format(what=what, whose=whose), source=kb.location)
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
