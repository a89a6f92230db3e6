"""A placement kept in the knowledge base, and the OACs that act from it.

``wba reach place --record`` writes the chosen base pose as a ``wba:BasePlacement`` node at
``<grasp point IRI>/placement/<the URDF's sha256, 16 hex digits>``: one per grasp point and
robot model, replaced when placed again. The OACs of the grasp point's primitive are then
rebuilt in the same request, so that their execution parameters carry the best-rated placement
of the primitive as ``base_pose`` (:func:`wba_rules.validation.oacs.oac_of`).
"""

from __future__ import annotations

import json

import rdflib
from rdflib import RDF, Literal, URIRef
from rdflib.namespace import XSD

from wba_rules.kb.namespace import WBA

__all__ = ["placement_iri", "record_placement"]


def placement_iri(grasp_iri: str, urdf_sha256: str) -> str:
    return f"{grasp_iri}/placement/{urdf_sha256[:16]}"


def record_placement(kb, grasp, placement, urdf_sha256: str) -> str:
    """Keep ``placement`` (a :class:`~wba_rules.reach.placement.Placement`) for ``grasp`` (a
    :class:`~wba_rules.kb.base.GraspPointRecord`) and rebuild the OACs of its primitive; the
    placement's IRI. Two updates, the placement first: the OACs are rebuilt from what the KB holds, so
    that they see it. Should the second fail, the placement is kept and the OACs are as they were;
    placing again rebuilds them."""
    from wba_rules.validation.ledger import oac_refresh_update

    iri = placement_iri(grasp.iri, urdf_sha256)
    s = URIRef(iri)
    double = lambda v: Literal(repr(float(v)), datatype=XSD.double)  # noqa: E731 (repr: exact round trip)
    g = rdflib.Graph()
    g.add((s, RDF.type, WBA.BasePlacement))
    g.add((s, WBA.placementFor, URIRef(grasp.iri)))
    x, y, yaw = placement.base
    g.add((s, WBA.baseX, double(x)))
    g.add((s, WBA.baseY, double(y)))
    g.add((s, WBA.baseYaw, double(yaw)))
    g.add((s, WBA.placementScore, double(placement.score)))
    g.add((s, WBA.robotModel, Literal(urdf_sha256)))
    g.add((s, WBA.placementJoints, Literal(json.dumps(dict(zip(placement.joint_names,
                                                                 map(float, placement.joints))), sort_keys=True))))
    kb.update(f"DELETE WHERE {{ <{iri}> ?p ?v }} ;\nINSERT DATA {{\n{g.serialize(format='nt')}\n}}",
              source="placement")
    refresh = oac_refresh_update(kb, grasp.primitive)
    if refresh:
        kb.update(refresh, source="placement")
    return iri
