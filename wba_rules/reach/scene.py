"""What a placement query reads from a knowledge base: a grasp point, and the primitives of its scene.

Grasp points are ``wba:GraspPoint`` nodes linked to their primitive by ``wba:graspPointOf``,
with ``wba:graspIndex`` (their place along the primitive's boundary), ``wba:positionX/Y/Z`` and
``wba:approachX/Y/Z`` (world frame): the store's
:meth:`~wba_rules.kb.base.FactStore.grasp_points` reads them, through SPARQL, from any store. A grasp point is named by its IRI (``<primitive IRI>/grasp/K``) or by the end of it
after the scene's (``P005/grasp/3``), as ``wba grasp`` prints them.
"""

from __future__ import annotations

from wba_rules.errors import KnowledgeBaseError
from wba_rules.kb.base import GraspPointRecord

__all__ = ["grasp_from_kb", "scene_primitives"]

# A few grasp points' short ids, to name in the error for one the KB does not have.
_SOME_GRASPS_QUERY = ("SELECT ?id ?index WHERE { ?grasp a wba:GraspPoint ; wba:graspPointOf ?primitive ; "
                      "wba:graspIndex ?index . ?primitive wba:primitiveId ?id } LIMIT 4")


def grasp_from_kb(kb, grasp: str, scene: str | None = None) -> GraspPointRecord:
    """The grasp point ``grasp`` (its IRI or ``P005/grasp/3``) of the KB, or of ``scene`` (IRI or key).

    KnowledgeBaseError when there is none (naming some the KB has, or saying how to get them),
    or when the short id is in several scenes and no scene is given
    (:meth:`~wba_rules.kb.base.FactStore.resolve_grasp_point`).
    """
    text = str(grasp).strip().strip("<>")
    try:
        iri = str(kb.resolve_grasp_point(text, scene))
    except KnowledgeBaseError as exc:
        if not exc.message.startswith("no grasp point"):
            raise
        some = [f"{r[0]}/grasp/{r[1]}" for r in kb.query(_SOME_GRASPS_QUERY, source="grasp point").rows]
        listed = ", ".join(some[:3]) + (" ..." if len(some) > 3 else "")
        raise KnowledgeBaseError(
            f"no grasp point {text!r}" + (f" in scene {scene}" if scene else "") + " in the KB "
            + (f"(it has {listed}; wba grasp lists them)" if some else
               "(it has none: extract and assert the scene again with a wba-rules that finds them)"),
            source=kb.location) from None
    owner = iri.rsplit("/grasp/", 1)[0]
    return next(r for r in kb.grasp_points(primitive=owner) if r.iri == iri)


def scene_primitives(kb, scene: str) -> tuple:
    """The primitives of a scene of the KB (world frame): the obstacles of a placement."""
    return tuple(kb.document(scene).primitives)
