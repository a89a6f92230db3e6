"""Observations and beliefs in the knowledge base: the record that validation keeps.

An observation is a ``wba:ValidationObservation`` (a PROV activity) at
``<hypothesis>/observation/<n>``, numbered from 1 in the order recorded:

* ``wba:observes`` the hypothesis, ``wba:usedStrategy`` the strategy,
  ``prov:wasAssociatedWith`` the agent that ran it (a ``wba:Robot``, a ``prov:SoftwareAgent``
  for a simulator, or a ``prov:Person``; also ``wba:byRobot`` for a robot),
  ``prov:startedAtTime`` and, with a duration, ``prov:endedAtTime``;
* the readings: ``wba:measuredForceN`` (the resistance along the tested direction),
  ``wba:appliedForceN``, ``wba:forceDirection``, ``wba:contactPoint``, ``wba:durationS``,
  ``wba:displacementM``, and the threshold they were compared with (``wba:thresholdForceN`` or,
  for strategy 3, ``wba:thresholdDisplacementM``);
* the evidence: ``wba:supportProbability`` and ``wba:reliability`` (the sensor model's output,
  see :mod:`wba_rules.validation.beliefs`), and ``wba:beliefBefore`` / ``wba:beliefAfter``.

The hypothesis then carries the belief recomputed from its confidence and all its
observations, in the order recorded (``wba:belief``, ``wba:plausibility``, ``wba:conflict``,
``wba:beliefModel``) and its status. The evidence is stored, so re-deriving with another
ruleset recomputes the belief from the new confidence without the readings being judged
again (:func:`rederived_beliefs`). Each recording is one update request: it lands whole or
not at all.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any, Iterable

import rdflib
from rdflib import RDF, RDFS, Literal, URIRef
from rdflib.namespace import PROV, XSD

from wba_rules.errors import ObservationError
from wba_rules.kb.namespace import DATA, WBA
from wba_rules.validation.beliefs import (BeliefModel, BeliefState, Decision, Evidence, SensorModel,
                                          belief_model)
from wba_rules.validation.oacs import oac_graph, oac_iri, oac_of
from wba_rules.validation.observations import Observation, check_iri
from wba_rules.validation.strategies import base_affordance, check_applicable

__all__ = ["HypothesisRecord", "BeliefUpdate", "hypothesis_record", "observe", "belief_rows", "rederived_beliefs",
           "observation_evidence", "observed_hypotheses", "write_beliefs", "class_parents", "sync_oacs"]

_AGENT_CLASS = {"robot": WBA.Robot, "simulator": PROV.SoftwareAgent, "person": PROV.Person}
_DEFAULT_MODEL = "bayes"


@dataclass(frozen=True)
class HypothesisRecord:
    """What the KB holds about one hypothesis, for validation."""

    iri: str
    primitive: str
    primitive_id: str | None
    affordance: str  # the hypothesis' affordance class, its local name
    base_affordance: str | None  # the built-in affordance it is (or specialises), None if none
    rule: str
    strategy: str  # the strategy its rule declares
    threshold_n: float
    confidence: float
    belief: float
    status: str
    model: str
    observations: int


@dataclass(frozen=True)
class BeliefUpdate:
    """What one recorded observation changed."""

    hypothesis: str
    observation: str
    evidence: Evidence
    before: float
    after: BeliefState
    status_before: str
    status: str
    model: str


def _local(iri: str) -> str:
    return re.split(r"[#/]", iri)[-1]


def hypothesis_record(store, hypothesis: str) -> HypothesisRecord:
    """The hypothesis' rule, strategy, threshold, confidence, belief and status; ObservationError if the KB has none."""
    h = f"<{check_iri(hypothesis)}>"
    result = store.query(
        "SELECT ?conf ?belief ?status ?strategy ?rule ?name ?threshold ?prim ?pid ?model WHERE { "
        f"{h} a wba:AffordanceHypothesis ; wba:confidence ?conf ; wba:hasStatus ?status ; "
        f"wba:validatedBy ?strategy ; wba:derivedByRule ?rule ; wba:onPrimitive ?prim . "
        "?rule wba:ruleName ?name ; wba:ruleForceThresholdN ?threshold . "
        f"OPTIONAL {{ {h} wba:belief ?belief }} OPTIONAL {{ ?prim wba:primitiveId ?pid }} "
        f"OPTIONAL {{ {h} wba:beliefModel ?model }} }}", source="hypothesis")
    if not result.rows:
        raise ObservationError(f"no such hypothesis: {hypothesis}", source=store.location or "hypothesis")
    row = dict(zip(result.variables, result.rows[0]))
    types = [str(t) for t in store.query(f"SELECT ?t WHERE {{ {h} a ?t }}", source="hypothesis").column("t")]
    affordance = next((t for t in types if t != str(WBA.AffordanceHypothesis)), str(WBA.AffordanceHypothesis))
    count = store.query(f"SELECT (COUNT(?o) AS ?n) WHERE {{ ?o wba:observes {h} }}", source="hypothesis").column("n")

    def value(key: str):
        term = row[key]
        return None if term is None else term.toPython() if isinstance(term, Literal) else str(term)

    return HypothesisRecord(
        iri=hypothesis, primitive=value("prim"), primitive_id=value("pid"), affordance=_local(affordance),
        base_affordance=base_affordance(affordance, class_parents(store)), rule=value("name"),
        strategy=_local(value("strategy"))[len("strategy"):], threshold_n=float(value("threshold")),
        confidence=float(value("conf")),
        belief=float(value("belief") if value("belief") is not None else value("conf")),
        status=_local(value("status")), model=value("model") or _DEFAULT_MODEL, observations=int(count[0] or 0))


def class_parents(store) -> dict[str, str]:
    """Each class's rdfs:subClassOf (the ontology's and the rulesets' own affordance types)."""
    result = store.query("SELECT ?c ?p WHERE { ?c rdfs:subClassOf ?p }", source="affordance types")
    return {c: p for c, p in zip(result.column("c"), result.column("p")) if isinstance(c, str) and isinstance(p, str)}


def observation_evidence(store, hypotheses: Iterable[str]) -> dict[str, list[Evidence]]:
    """The stored evidence of each hypothesis' observations, in the order recorded."""
    wanted = [check_iri(h) for h in hypotheses]
    if not wanted:
        return {}
    values = " ".join(f"<{h}>" for h in wanted)
    result = store.query(
        f"SELECT ?h ?o ?q ?r WHERE {{ VALUES ?h {{ {values} }} ?o wba:observes ?h ; wba:supportProbability ?q ; "
        "wba:reliability ?r }", source="observations")
    found: dict[str, list[tuple[int, Evidence]]] = {}
    for h, o, q, r in zip(result.column("h"), result.column("o"), result.column("q"), result.column("r")):
        found.setdefault(h, []).append((_index(o), Evidence(float(q), float(r))))
    return {h: [e for _, e in sorted(items, key=lambda item: item[0])] for h, items in found.items()}


def _index(observation: str) -> int:
    tail = observation.rsplit("/observation/", 1)[-1]
    return int(tail) if tail.isdigit() else 0


def _replay(model: BeliefModel, prior: float, evidence: list[Evidence], decision: Decision) -> tuple[BeliefState, str]:
    """The belief after all the evidence, and the status reached observation by observation (rejected stays)."""
    state, status = model.combine(prior, []), "hypothesized"
    for state, item in zip(model.fold(prior, evidence), evidence):
        status = decision.status(state, status, item)
    return state, status


def observe(store, hypothesis: str, observation: Observation, *, model: str | None = None,
            sensor: SensorModel | None = None, decision: Decision | None = None) -> BeliefUpdate:
    """Record ``observation`` of ``hypothesis`` and update its belief and status.

    ``model`` is the belief model (``bayes`` or ``dempster-shafer``): the one the hypothesis
    already uses by default, else ``bayes``; a different one recomputes its belief from all its
    observations. Raises ObservationError for an unknown hypothesis, a bad reading, or a
    strategy that does not test its affordance; nothing is written then.
    """
    sensor, decision = sensor or SensorModel(), decision or Decision()
    checked = observation.checked()
    record = hypothesis_record(store, hypothesis)
    strategy = check_applicable(checked.strategy, record.base_affordance, record.strategy,
                                store.location or "strategy")
    chosen = belief_model(model or record.model)
    evidence = sensor.evidence(strategy, record.threshold_n, checked.force_n, checked.displacement_m)
    history = observation_evidence(store, [hypothesis]).get(hypothesis, [])
    after, status = _replay(chosen, record.confidence, [*history, evidence], decision)
    iri = f"{hypothesis}/observation/{_next_index(store, hypothesis)}"
    graph = _observation_graph(iri, hypothesis, checked, record, evidence, sensor, after)
    _hypothesis_state(graph, hypothesis, after, status, chosen.name)
    if status == "validated":  # its OAC, from the observation that validated it
        if evidence.support > 0.5:
            source = (iri, checked.direction, checked.contact_point, checked.base_pose)
        else:
            source = _latest_support(store, hypothesis)
        graph += _oac(store, replace(record, belief=after.belief), source, sensor)
    store.update(_replace_state(hypothesis) + f" ;\nDELETE WHERE {{ <{oac_iri(hypothesis)}> ?p ?v }}"
                 " ;\nINSERT DATA {\n" + graph.serialize(format="nt") + "\n}", source="observe")
    return BeliefUpdate(hypothesis, iri, evidence, record.belief, after, record.status, status, chosen.name)


def _oac(store, record: HypothesisRecord, source: tuple, sensor: SensorModel) -> rdflib.Graph:
    validated_by, direction, contact, base = source
    oac = oac_of(store, record, direction=direction, contact_point=contact, base_pose=base,
                 observation=validated_by, displacement_threshold_m=sensor.displacement_threshold_m)
    return oac_graph(oac, validated_by)


def _latest_support(store, hypothesis: str) -> tuple:
    """The last observation in favour of the hypothesis, with its direction, contact point and base pose (or
    Nones)."""
    result = store.query(
        f"SELECT ?o ?d ?c ?b WHERE {{ ?o wba:observes <{hypothesis}> ; wba:supportProbability ?q . FILTER(?q > 0.5) "
        "OPTIONAL { ?o wba:forceDirection ?d } OPTIONAL { ?o wba:contactPoint ?c } OPTIONAL { ?o wba:basePose ?b } }",
        source="observe")
    rows = sorted(zip(*(result.column(v) for v in ("o", "d", "c", "b"))), key=lambda row: _index(row[0]))
    if not rows:
        return None, None, None, None
    o, d, c, b = rows[-1]
    numbers = lambda text: None if text is None else tuple(float(v) for v in str(text).split())  # noqa: E731
    return o, numbers(d), numbers(c), numbers(b)


def oac_refresh_update(store, primitive: str, sensor: SensorModel | None = None) -> str | None:
    """The update that rebuilds the OACs of the validated hypotheses on one primitive (after a placement
    was recorded for it, say), or None when it has none."""
    result = store.query(f"SELECT ?h ?b WHERE {{ ?h wba:onPrimitive <{check_iri(primitive, 'primitive')}> ; "
                         "wba:hasStatus wba:validated ; wba:belief ?b }", source="oacs")
    if not result.rows:
        return None
    sensor = sensor or SensorModel()
    graph = rdflib.Graph()
    parts = []
    for h, b in result.rows:
        parts.append(f"DELETE WHERE {{ <{oac_iri(str(h))}> ?p ?v }}")
        record = replace(hypothesis_record(store, str(h)), belief=float(b))
        graph += _oac(store, record, _latest_support(store, str(h)), sensor)
    parts.append("INSERT DATA {\n" + graph.serialize(format="nt") + "\n}")
    return " ;\n".join(parts)


def sync_oacs(store, beliefs: dict[str, dict[str, Any]], sensor: SensorModel | None = None) -> None:
    """After a re-derivation: the OACs of these hypotheses (from :func:`rederived_beliefs`) follow their
    new status, and OACs whose hypothesis is gone are removed; one update request."""
    sensor = sensor or SensorModel()
    graph = rdflib.Graph()
    parts = [f"DELETE WHERE {{ <{oac_iri(h)}> ?p ?v }}" for h in beliefs]
    parts.append("DELETE { ?o ?p ?v } WHERE { ?o a wba:ObjectActionComplex ; wba:instantiates ?h ; ?p ?v . "
                 "FILTER NOT EXISTS { ?h a wba:AffordanceHypothesis } }")
    for h, b in beliefs.items():
        if b["status"] == "validated":
            record = replace(hypothesis_record(store, h), belief=b["belief"])
            graph += _oac(store, record, _latest_support(store, h), sensor)
    if len(graph):
        parts.append("INSERT DATA {\n" + graph.serialize(format="nt") + "\n}")
    store.update(" ;\n".join(parts), source="oacs")


def _next_index(store, hypothesis: str) -> int:
    existing = store.query(f"SELECT ?o WHERE {{ ?o wba:observes <{hypothesis}> }}", source="observe").column("o")
    return max((_index(o) for o in existing), default=0) + 1


def _observation_graph(iri: str, hypothesis: str, o: Observation, record: HypothesisRecord, evidence: Evidence,
                       sensor: SensorModel, after: BeliefState) -> rdflib.Graph:
    g = rdflib.Graph()
    s = URIRef(iri)
    agent = URIRef(f"{DATA}agent/{o.source_kind}/{re.sub(r'[^A-Za-z0-9_.-]', '_', o.source_name)}")
    double = lambda v: Literal(repr(float(v)), datatype=XSD.double)  # noqa: E731 (repr: exact round trip)
    text = lambda v: Literal(" ".join(repr(float(x)) for x in v))  # noqa: E731
    g.add((s, RDF.type, WBA.ValidationObservation))
    g.add((s, RDF.type, PROV.Activity))
    g.add((s, WBA.observes, URIRef(hypothesis)))
    g.add((s, WBA.usedStrategy, WBA["strategy" + o.strategy]))
    g.add((s, PROV.wasAssociatedWith, agent))
    g.add((agent, RDF.type, PROV.Agent))
    g.add((agent, RDF.type, _AGENT_CLASS[o.source_kind]))
    g.add((agent, RDFS.label, Literal(o.source_name)))
    if o.source_kind == "robot":
        g.add((s, WBA.byRobot, agent))
    g.add((s, PROV.startedAtTime, Literal(o.time, datatype=XSD.dateTime)))
    if o.ended() is not None:
        g.add((s, PROV.endedAtTime, Literal(o.ended(), datatype=XSD.dateTime)))
    for predicate, value in ((WBA.measuredForceN, o.force_n), (WBA.appliedForceN, o.applied_force_n),
                             (WBA.displacementM, o.displacement_m), (WBA.durationS, o.duration_s)):
        if value is not None:
            g.add((s, predicate, double(value)))
    if o.direction is not None:
        g.add((s, WBA.forceDirection, text(o.direction)))
    if o.contact_point is not None:
        g.add((s, WBA.contactPoint, text(o.contact_point)))
    if o.base_pose is not None:
        g.add((s, WBA.basePose, text(o.base_pose)))
    if o.strategy == "3":
        g.add((s, WBA.thresholdDisplacementM, double(sensor.displacement_threshold_m)))
    else:
        g.add((s, WBA.thresholdForceN, double(record.threshold_n)))
    g.add((s, WBA.supportProbability, double(evidence.support)))
    g.add((s, WBA.reliability, double(evidence.reliability)))
    g.add((s, WBA.beliefBefore, double(record.belief)))
    g.add((s, WBA.beliefAfter, double(after.belief)))
    return g


def _hypothesis_state(graph: rdflib.Graph, hypothesis: str, state: BeliefState, status: str, model: str) -> None:
    h = URIRef(hypothesis)
    graph.add((h, WBA.belief, Literal(repr(float(state.belief)), datatype=XSD.double)))
    graph.add((h, WBA.plausibility, Literal(repr(float(state.plausibility)), datatype=XSD.double)))
    graph.add((h, WBA.conflict, Literal(repr(float(state.conflict)), datatype=XSD.double)))
    graph.add((h, WBA.beliefModel, Literal(model)))
    graph.add((h, WBA.hasStatus, WBA[status]))


def _replace_state(hypothesis: str) -> str:
    return " ;\n".join(f"DELETE WHERE {{ <{hypothesis}> {p.n3()} ?v }}" for p in
                       (WBA.belief, WBA.plausibility, WBA.conflict, WBA.beliefModel, WBA.hasStatus))


def observed_hypotheses(store) -> set[str]:
    """The hypotheses (IRIs) that have at least one observation."""
    return {h for h in store.query("SELECT DISTINCT ?h WHERE { ?o wba:observes ?h }", source="observations")
            .column("h") if isinstance(h, str)}


def rederived_beliefs(store, hypotheses: dict[str, float],
                      decision: Decision | None = None) -> dict[str, dict[str, Any]]:
    """For re-derived hypotheses (IRI -> the new confidence) that have observations: their belief,
    plausibility, conflict, model and status recomputed from the new confidence and the stored evidence."""
    decision = decision or Decision()
    evidence = observation_evidence(store, hypotheses)
    if not evidence:
        return {}
    values = " ".join(f"<{h}>" for h in evidence)
    models = dict(zip(*[store.query(f"SELECT ?h ?m WHERE {{ VALUES ?h {{ {values} }} ?h wba:beliefModel ?m }}",
                                    source="derive").column(k) for k in ("h", "m")]))
    out = {}
    for h, items in evidence.items():
        model = belief_model(models.get(h) or _DEFAULT_MODEL)
        state, status = _replay(model, hypotheses[h], items, decision)
        out[h] = {"belief": state.belief, "plausibility": state.plausibility, "conflict": state.conflict,
                  "model": model.name, "status": status}
    return out


def write_beliefs(store, beliefs: dict[str, dict[str, Any]]) -> None:
    """Store beliefs from :func:`rederived_beliefs` on their hypotheses, in one update request."""
    if not beliefs:
        return
    graph = rdflib.Graph()
    for h, b in beliefs.items():
        _hypothesis_state(graph, check_iri(h), BeliefState(b["belief"], b["plausibility"], b["conflict"]),
                          b["status"], b["model"])
    deletes = " ;\n".join(_replace_state(h) for h in beliefs)
    store.update(deletes + " ;\nINSERT DATA {\n" + graph.serialize(format="nt") + "\n}", source="beliefs")


def belief_rows(store, status: str | None = None) -> list[dict[str, Any]]:
    """Every hypothesis with its belief: ``{"hypothesis", "primitive", "affordance", "rule", "confidence",
    "belief", "status", "observations"}``, ordered by hypothesis IRI; only ``status`` ones if given."""
    filter_status = f"FILTER(?status = wba:{status})" if status else ""
    result = store.query(
        "SELECT ?h ?pid ?prim ?type ?name ?conf ?belief ?status (COUNT(?o) AS ?n) WHERE { "
        "?h a wba:AffordanceHypothesis ; a ?type ; wba:onPrimitive ?prim ; wba:derivedByRule ?rule ; "
        "wba:confidence ?conf ; wba:hasStatus ?status . ?rule wba:ruleName ?name . "
        "FILTER(?type != wba:AffordanceHypothesis) "
        f"{filter_status} OPTIONAL {{ ?h wba:belief ?belief }} OPTIONAL {{ ?prim wba:primitiveId ?pid }} "
        "OPTIONAL { ?o wba:observes ?h } } GROUP BY ?h ?pid ?prim ?type ?name ?conf ?belief ?status ORDER BY ?h",
        source="beliefs")
    rows = []
    for h, pid, prim, typ, name, conf, belief, st, n in zip(*(result.column(v) for v in result.variables)):
        rows.append({"hypothesis": h, "primitive": pid or prim, "affordance": _local(typ), "rule": name,
                     "confidence": float(conf), "belief": float(belief if belief is not None else conf),
                     "status": _local(st), "observations": int(n or 0)})
    return rows
