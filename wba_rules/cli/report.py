"""``wba report``: the images and the interactive 3-D view of a scene in a knowledge base."""

from __future__ import annotations

import argparse

from wba_rules.cli.output import info

__all__ = ["register"]


def register(commands) -> None:
    report = commands.add_parser(
        "report", help="draw a scene of a KB: PNG images and an interactive HTML 3-D view",
        description="Write the report of one scene of a knowledge base into a folder: cloud.png (the cloud read "
        "again from the scene's source file), primitives.png (inliers by type, with ids), affordances.png (the "
        "hypotheses with confidence, belief and status) and scene.html (one self-contained interactive page). "
        "Without the source file the primitives are drawn as their surfaces. Nothing is written when the KB, "
        "the scene or the folder is refused (exit 2).")
    report.add_argument("--kb", required=True, help="the KB file (never created)")
    report.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="the folder to write into (created when missing)")
    report.add_argument("--scene", default=None, help="the scene (its IRI, or its key); needed when the KB has "
                        "several")
    report.set_defaults(handler=_report)


def _report(args: argparse.Namespace) -> int:
    from wba_rules.cli.kb import _open_store
    from wba_rules.report import report_from_kb

    with _open_store(args) as kb:
        written = report_from_kb(kb, args.output, scene=args.scene)
    for path in written:
        info(f"wrote {path}")
    return 0
