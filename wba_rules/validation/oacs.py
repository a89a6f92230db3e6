"""Object-Action Complexes: a validated affordance made executable (the seed paper, after Krüger et al. 2011).

An OAC couples an object, the primitive, with an action; the validated affordance is its
precondition. Each validated hypothesis has one, at ``<hypothesis>/oac``, written in the same
update that validates the hypothesis and removed when it is no longer validated. Its
execution parameters are for a robot controller, in the world frame (z up, metres, newtons):

* ``contact_points`` (push, support, lean) or ``grasp_points`` (grasp, hold, lift): the
  validating observation's contact point; else, for a hand's action, the primitive's grasp
  points (Eq. 5, :mod:`wba_rules.perception.grasp`) when it has some; else its centroid;
* ``base_pose``, where the robot stands to act (world frame, metres and radians): where it stood
  for the validating observation, ``{"x", "y", "yaw", "observation"}`` (format 3), when the
  observation says (``Observation.base_pose``, ``wba observe --base``); else, once ``wba reach
  place --record`` placed the robot for one of the primitive's grasp points, the best-rated
  placement ``{"x", "y", "yaw", "score", "grasp_point", "robot_model"}`` (format 2; the URDF's
  sha256; :mod:`wba_rules.reach`);
* ``direction``: where the force goes. A push goes along the validating observation's
  direction, else horizontally away from the plane's sensor side (minus its normal). A lift
  goes up, a support or hold load goes down, and a lean goes into the wall (minus the normal);
* ``approach``: the direction in which the hand comes in. For a push and a lean it is the
  force's direction; for a grasp, hold or lift it is horizontal, from the robot (the scene's
  sensor) toward the primitive; for a support it is down;
* ``force_limit_n``: the rule's validation threshold. A push or lift should need less than
  it; a support, lean or hold carries that much.

The effect predicted: a push moves the primitive along the direction by at least the sensor
model's displacement threshold; a lift takes it off its support (up, at least 5 cm); a
support, lean or hold carries the load; a grasp holds the primitive in the hand.

``wba oac export`` writes them as a versioned JSON document (:data:`FORMAT_NAME`,
:data:`FORMAT_VERSION`; schema ``oacs.schema.json`` beside this module); :func:`read_oacs`
reads it back.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import rdflib
from rdflib import RDF, Literal, URIRef
from rdflib.namespace import PROV

from wba_rules.documents import read_versioned
from wba_rules.errors import ObservationError
from wba_rules.files import write_text_safely
from wba_rules.kb.namespace import WBA
from wba_rules.validation.observations import check_iri

__all__ = ["ACTIONS", "FORMAT_NAME", "FORMAT_VERSION", "SCHEMA_FILE", "oac_iri", "oac_of", "oac_graph", "list_oacs",
           "oacs_document", "write_oacs", "read_oacs", "best_placement"]

FORMAT_NAME = "wba-rules/oacs"
FORMAT_VERSION = 3  # 2: parameters may carry base_pose; 3: from the validating observation too
SCHEMA_FILE = Path(__file__).with_name("oacs.schema.json")
# The built-in affordance -> the action its OAC executes.
ACTIONS = {"Support": "support", "Lean": "lean", "Grasp": "grasp", "Hold": "hold", "Push": "push", "Lift": "lift"}
_LIFT_HEIGHT_M = 0.05
_UP = np.array([0.0, 0.0, 1.0])


def oac_iri(hypothesis: str) -> str:
    return f"{hypothesis}/oac"


def _unit(v) -> np.ndarray | None:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else None


def _horizontal(v) -> np.ndarray | None:
    v = np.asarray(v, dtype=np.float64).copy()
    v[2] = 0.0
    return _unit(v)


def _geometry(store, primitive: str) -> dict[str, Any]:
    result = store.query(
        "SELECT ?cx ?cy ?cz ?nx ?ny ?nz ?sx ?sy ?sz WHERE { "
        f"<{primitive}> wba:centroidX ?cx ; wba:centroidY ?cy ; wba:centroidZ ?cz . "
        f"OPTIONAL {{ <{primitive}> wba:normalX ?nx ; wba:normalY ?ny ; wba:normalZ ?nz }} "
        f"OPTIONAL {{ <{primitive}> wba:inScene ?s . ?s wba:sensorX ?sx ; wba:sensorY ?sy ; wba:sensorZ ?sz }} }}",
        source="oac")
    if not result.rows:
        raise ObservationError(f"the primitive has no centroid: {primitive}", source=store.location or "oac")
    values = [None if v is None else float(v) for v in result.rows[0]]
    vec = lambda a, b, c: None if values[a] is None else np.array(values[a:c + 1])  # noqa: E731
    return {"centroid": vec(0, 1, 2), "normal": vec(3, 4, 5), "sensor": vec(6, 7, 8)}


_BEST_PLACEMENT = """SELECT ?g ?x ?y ?yaw ?score ?model WHERE {{
  ?placement a wba:BasePlacement ; wba:placementFor ?g ; wba:baseX ?x ; wba:baseY ?y ; wba:baseYaw ?yaw ;
             wba:placementScore ?score ; wba:robotModel ?model .
  ?g wba:graspPointOf <{primitive}> }} ORDER BY DESC(?score) ?placement LIMIT 1"""


def best_placement(store, primitive: str) -> dict[str, Any] | None:
    """The best-rated base placement recorded for one of the primitive's grasp points, or None."""
    rows = store.query(_BEST_PLACEMENT.format(primitive=check_iri(primitive, "primitive")), source="oac").rows
    if not rows:
        return None
    g, x, y, yaw, score, model = rows[0]
    return {"x": float(x), "y": float(y), "yaw": float(yaw), "score": float(score), "grasp_point": str(g),
            "robot_model": str(model)}


def _grasp_positions(store, primitive: str) -> list[list[float]]:
    finder = getattr(store, "grasp_points", None)
    return [list(map(float, g.position)) for g in finder(primitive=primitive)] if finder is not None else []


def oac_of(store, record, *, direction=None, contact_point=None, base_pose=None, observation: str | None = None,
           displacement_threshold_m: float = 0.01, belief: float | None = None) -> dict[str, Any]:
    """The OAC of a validated hypothesis (a :class:`~wba_rules.validation.ledger.HypothesisRecord`), as its
    JSON record; ``direction``, ``contact_point`` and ``base_pose`` (x, y, yaw) come from ``observation``,
    the observation that validated it."""
    action = ACTIONS.get(record.base_affordance or "", "act")
    g = _geometry(store, record.primitive)
    centroid, normal, sensor = g["centroid"], g["normal"], g["sensor"]
    toward = _horizontal(centroid - sensor) if sensor is not None else None
    away = _horizontal(-normal) if normal is not None else None
    tested = _unit(direction) if direction is not None else None
    if action == "push":
        force = tested if tested is not None else away if away is not None else toward
    elif action == "lift":
        force = _UP
    elif action in ("support", "hold"):
        force = tested if tested is not None and action == "hold" else -_UP
    elif action == "lean":
        force = tested if tested is not None else (-normal if normal is not None else toward)
    else:
        force = tested if tested is not None else toward
    force = force if force is not None else np.array([1.0, 0.0, 0.0])
    approach = force if action in ("push", "lean") else -_UP if action == "support" else \
        (toward if toward is not None else force)
    hand = action in ("grasp", "hold", "lift")
    points = [list(map(float, contact_point))] if contact_point is not None else \
        (_grasp_positions(store, record.primitive) if hand else []) or [list(map(float, centroid))]
    parameters = {("grasp_points" if hand else "contact_points"): points,
                  "direction": [float(v) for v in force], "approach": [float(v) for v in approach],
                  "force_limit_n": float(record.threshold_n), "frame": "world"}
    # where the robot stood when the action worked, before where a planner would put it
    placement = {"x": float(base_pose[0]), "y": float(base_pose[1]), "yaw": float(base_pose[2]),
                 "observation": str(observation)} if base_pose is not None and observation is not None \
        else best_placement(store, record.primitive)
    if placement is not None:
        parameters["base_pose"] = placement
    if action == "push":
        effect = {"kind": "moves", "direction": parameters["direction"], "min_displacement_m": displacement_threshold_m}
    elif action == "lift":
        effect = {"kind": "leaves_support", "direction": [0.0, 0.0, 1.0], "min_height_m": _LIFT_HEIGHT_M}
    elif action == "grasp":
        effect = {"kind": "held_in_hand"}
    else:
        effect = {"kind": "carries_load", "load_n": float(record.threshold_n)}
    preconditions = [{"kind": "validated_affordance", "hypothesis": record.iri, "affordance": record.affordance,
                      "belief": float(record.belief if belief is None else belief)}]
    return {"oac": oac_iri(record.iri), "affordance": record.affordance, "primitive": record.primitive,
            "primitive_id": record.primitive_id, "action": action, "parameters": parameters,
            "preconditions": preconditions, "effect": effect}


def oac_graph(oac: dict[str, Any], validated_by: str | None = None) -> rdflib.Graph:
    """The OAC's facts: its class, hypothesis, primitive, action, and the JSON texts."""
    g = rdflib.Graph()
    s = URIRef(oac["oac"])
    g.add((s, RDF.type, WBA.ObjectActionComplex))
    g.add((s, WBA.instantiates, URIRef(oac["preconditions"][0]["hypothesis"])))
    g.add((s, WBA.actsOn, URIRef(oac["primitive"])))
    g.add((s, WBA.oacAction, Literal(oac["action"])))
    g.add((s, WBA.executionParameters, Literal(json.dumps(oac["parameters"], sort_keys=True))))
    g.add((s, WBA.preconditions, Literal(json.dumps(oac["preconditions"], sort_keys=True))))
    g.add((s, WBA.predictedEffect, Literal(json.dumps(oac["effect"], sort_keys=True))))
    if validated_by is not None:
        g.add((s, PROV.wasGeneratedBy, URIRef(validated_by)))
    return g


def list_oacs(store, oac: str | None = None) -> list[dict[str, Any]]:
    """The OACs in the store (or the one named), as their JSON records, ordered by IRI."""
    where = f"VALUES ?o {{ <{check_iri(oac, 'oac')}> }} " if oac else ""
    result = store.query(
        f"SELECT ?o ?h ?type ?p ?pid ?action ?params ?pre ?effect WHERE {{ {where}?o a wba:ObjectActionComplex ; "
        "wba:instantiates ?h ; wba:actsOn ?p ; wba:oacAction ?action ; wba:executionParameters ?params ; "
        "wba:preconditions ?pre ; wba:predictedEffect ?effect . "
        "OPTIONAL { ?h a ?type . FILTER(?type != wba:AffordanceHypothesis) } "
        "OPTIONAL { ?p wba:primitiveId ?pid } } ORDER BY ?o", source="oac")
    out = {}
    for o, h, typ, p, pid, action, params, pre, effect in zip(*(result.column(v) for v in result.variables)):
        out.setdefault(o, {"oac": o, "affordance": None if typ is None else str(typ).rsplit("#", 1)[-1].rsplit(
            "/", 1)[-1], "primitive": p, "primitive_id": pid, "action": action, "parameters": json.loads(params),
            "preconditions": json.loads(pre), "effect": json.loads(effect)})
    return list(out.values())


def oacs_document(store, generated_at: str | None = None) -> dict[str, Any]:
    """The versioned JSON document ``wba oac export`` writes."""
    from wba_rules.rules.hypotheses import now

    return {"format": FORMAT_NAME, "format_version": FORMAT_VERSION, "generated_at": generated_at or now(),
            "source": store.location, "oacs": list_oacs(store)}


def write_oacs(document: dict[str, Any], path: str | Path) -> None:
    write_text_safely(path, json.dumps(document, indent=1) + "\n")


def read_oacs(path: str | Path) -> dict[str, Any]:
    """An OAC document written by ``wba oac export``, checked against its schema (FormatError otherwise)."""
    return read_versioned(path, FORMAT_NAME, FORMAT_VERSION, SCHEMA_FILE, "an OAC")
