"""Validation observations in the KB: provenance, beliefs, statuses, re-derivation, the CLI and bad input."""

from __future__ import annotations

import datetime as dt
import json
import math

import pytest
from rdflib import URIRef

from tests.conftest import REPO
from tests.helpers import absolute_extends, load_benchmark, random_document
from wba_rules.cli.main import main
from wba_rules.errors import ObservationError
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.oxigraph import serve
from wba_rules.kb.remote import RemoteKnowledgeBase
from wba_rules.rules import derive_into, load_ruleset
from wba_rules.validation import (BayesianBelief, Evidence, Observation, SensorModel, STRATEGIES, belief_rows,
                                  hypothesis_record, observe)

ARMAR = REPO / "rulesets" / "armar3.yaml"


@pytest.fixture
def kb(hypotheses_kb):
    return hypotheses_kb


@pytest.fixture
def kb_file(hypotheses_kb_file):
    """The KB file, closed, and its most confident Push hypothesis."""
    with KnowledgeBase.open(hypotheses_kb_file) as store:
        return hypotheses_kb_file, _first(store, "Push")["hypothesis"]


def _first(store, affordance):
    """The most confident hypothesis of this affordance."""
    return max((r for r in belief_rows(store) if r["affordance"] == affordance), key=lambda r: r["confidence"])


def test_an_observation_is_stored_with_its_provenance_and_moves_the_belief_as_bayes_says(kb):
    push = _first(kb, "Push")
    record = hypothesis_record(kb, push["hypothesis"])
    assert (record.strategy, record.base_affordance) == ("1b", "Push")  # Table I: push by 1b
    update = observe(kb, push["hypothesis"], Observation(
        "1b", force_n=20.0, direction=(2.0, 0.0, 0.0), applied_force_n=25.0, contact_point=(0.1, 0.2, 0.3),
        duration_s=1.5, time="2026-12-15T10:00:00+00:00", source="robot:armar3"))
    # the expected belief from the closed form, not from the code under test
    sigma = max(1.0, 0.05 * record.threshold_n)
    q = 1 / (1 + math.exp(-(record.threshold_n - 20.0) / sigma * math.pi / math.sqrt(3)))
    odds = record.confidence / (1 - record.confidence) * (0.95 * q + 0.025) / (0.95 * (1 - q) + 0.025)
    assert update.after.belief == pytest.approx(odds / (1 + odds))
    assert update.status == "validated" and update.before == pytest.approx(record.confidence)
    row = kb.query(
        "SELECT ?s ?f ?a ?d ?c ?t0 ?t1 ?agent ?label ?th WHERE { ?o a wba:ValidationObservation ; "
        "wba:observes ?h ; wba:usedStrategy ?s ; wba:measuredForceN ?f ; wba:appliedForceN ?a ; "
        "wba:forceDirection ?d ; wba:contactPoint ?c ; prov:startedAtTime ?t0 ; prov:endedAtTime ?t1 ; "
        "prov:wasAssociatedWith ?agent ; wba:byRobot ?agent ; wba:thresholdForceN ?th . "
        "?agent a wba:Robot ; rdfs:label ?label }", {"h": URIRef(push["hypothesis"])}).rows
    assert len(row) == 1
    s, f, a, d, c, t0, t1, agent, label, th = row[0]
    assert str(s).endswith("strategy1b") and float(f) == 20.0 and float(a) == 25.0
    assert str(d) == "1.0 0.0 0.0" and str(c) == "0.1 0.2 0.3" and str(label) == "armar3"
    assert float(th) == pytest.approx(record.threshold_n)
    assert t1.toPython() - t0.toPython() == dt.timedelta(seconds=1.5)
    stored = hypothesis_record(kb, push["hypothesis"])
    assert stored.status == "validated" and stored.observations == 1 and stored.belief == update.after.belief
    assert kb.validate()[0]


def test_observations_accumulate_and_a_rejection_stays_for_audit(kb):
    push = _first(kb, "Push")["hypothesis"]
    threshold = hypothesis_record(kb, push).threshold_n
    first = observe(kb, push, Observation("1b", force_n=threshold * 3))  # it does not give way: no push
    assert first.status == "rejected"
    later = observe(kb, push, Observation("1b", force_n=0.0))
    later = observe(kb, push, Observation("1b", force_n=0.0))
    assert later.after.belief > first.after.belief  # recorded, and the belief moves back up...
    assert later.status == "rejected"  # ...but the status stays
    assert hypothesis_record(kb, push).observations == 3
    assert [r for r in belief_rows(kb, "rejected")] == [r for r in belief_rows(kb) if r["hypothesis"] == push]


def test_dempster_shafer_records_plausibility_and_conflict(kb):
    lift = _first(kb, "Lift")["hypothesis"]
    threshold = hypothesis_record(kb, lift).threshold_n
    observe(kb, lift, Observation("2b", force_n=0.1 * threshold), model="dempster-shafer")
    update = observe(kb, lift, Observation("2b", force_n=5 * threshold))
    assert update.model == "dempster-shafer" and update.after.conflict > 0.5  # the two disagree
    values = kb.query("SELECT ?p ?c ?m WHERE { ?h wba:plausibility ?p ; wba:conflict ?c ; wba:beliefModel ?m }",
                      {"h": URIRef(lift)}).rows[0]
    assert float(values[1]) == pytest.approx(update.after.conflict) and str(values[2]) == "dempster-shafer"


def test_strategy_three_reads_a_displacement_and_applies_to_what_moves(kb):
    lift = _first(kb, "Lift")["hypothesis"]
    update = observe(kb, lift, Observation("3", displacement_m=0.05, force_n=2.0))
    assert update.evidence.support > 0.99
    support = _first(kb, "Lean")["hypothesis"]
    with pytest.raises(ObservationError, match="strategy 3 does not test Lean"):
        observe(kb, support, Observation("3", displacement_m=0.05))


def test_re_deriving_keeps_the_observations_and_recomputes_the_belief_from_the_new_confidence(kb, tmp_path):
    push = _first(kb, "Push")
    threshold = hypothesis_record(kb, push["hypothesis"]).threshold_n
    observe(kb, push["hypothesis"], Observation("1b", force_n=0.5 * threshold))
    evidence = float(kb.query("SELECT ?q WHERE { ?o wba:observes ?h ; wba:supportProbability ?q }",
                              {"h": URIRef(push["hypothesis"])}).rows[0][0])
    # the same ruleset (name and version, so the same hypothesis IRIs) with a lower prior for push_plane
    changed = tmp_path / "armar3.yaml"
    changed.write_text(absolute_extends(ARMAR.read_text())
                       + "\nrules:\n  push_plane:\n    confidence: 0.2\n")
    derive_into(kb, load_ruleset(changed))
    after = hypothesis_record(kb, push["hypothesis"])
    assert after.observations == 1 and after.confidence < push["confidence"]
    expected = BayesianBelief().combine(after.confidence, [Evidence(evidence, 0.95)]).belief
    assert after.belief == pytest.approx(expected) and after.belief != pytest.approx(after.confidence)
    # and back: the belief follows the confidence again
    derive_into(kb, load_ruleset(ARMAR))
    again = hypothesis_record(kb, push["hypothesis"])
    assert again.confidence == pytest.approx(push["confidence"])
    assert again.belief == pytest.approx(BayesianBelief().combine(again.confidence, [Evidence(evidence, 0.95)]).belief)


def test_the_sparql_engine_keeps_the_observations_too(tmp_path):
    kb_path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(kb_path) as store:
        store.assert_primitives(random_document(2, 45))
        derive_into(store, load_ruleset(ARMAR))
        push = _first(store, "Push")["hypothesis"]
        observe(store, push, Observation("1b", force_n=1.0))
        before = hypothesis_record(store, push)
    assert main(["derive", "--kb", str(kb_path), "--ruleset", str(ARMAR), "--engine", "sparql"]) == 0
    with KnowledgeBase.open(kb_path) as store:
        after = hypothesis_record(store, push)
    assert (after.observations, after.status) == (1, before.status)
    assert after.belief == pytest.approx(before.belief)


BAD = [
    (dict(force_n=float("nan")), "force_n must be a finite number"),
    (dict(force_n=float("inf")), "force_n must be a finite number"),
    (dict(force_n=5.0, duration_s=-1.0), "duration_s must not be negative"),
    (dict(force_n=5.0, direction=(0.0, 0.0, 0.0)), "direction must not be the zero vector"),
    (dict(force_n=5.0, contact_point=(0.0, float("nan"), 1.0)), "contact_point must be three finite numbers"),
    (dict(force_n=5.0, time="2026-12-15T10:00:00"), "time must give its time zone"),
    (dict(force_n=5.0, source="dog"), "source must be KIND or KIND:NAME"),
    (dict(), "strategy 1b reads a force"),
]


@pytest.mark.parametrize("fields, message", BAD, ids=[m for _, m in BAD])
def test_a_bad_reading_is_refused_and_nothing_is_written(kb, fields, message):
    push = _first(kb, "Push")["hypothesis"]
    before = kb.export("nt")
    with pytest.raises(ObservationError, match=message):
        observe(kb, push, Observation("1b", **fields))
    assert kb.export("nt") == before


def test_an_unknown_hypothesis_or_a_strategy_that_does_not_apply_is_refused(kb):
    before = kb.export("nt")
    with pytest.raises(ObservationError, match="no such hypothesis"):
        observe(kb, "https://w3id.org/wba-rules/data/nothing", Observation("1b", force_n=1.0))
    with pytest.raises(ObservationError, match="not an IRI"):
        observe(kb, "not an iri", Observation("1b", force_n=1.0))
    with pytest.raises(ObservationError, match=r"strategy 2a does not test Push .*applicable: 1b, 3"):
        observe(kb, _first(kb, "Push")["hypothesis"], Observation("2a", force_n=1.0))
    assert kb.export("nt") == before


def test_wba_observe_and_wba_beliefs(kb_file, capsys):
    kb_path, push = kb_file
    assert main(["observe", "--kb", str(kb_path), push, "--strategy", "1b", "--force-n", "10", "--format", "json",
                 "--source", "simulator:mujoco"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["status"] == "validated" and printed["belief_after"] > printed["belief_before"]
    assert main(["beliefs", "--kb", str(kb_path), "--status", "validated", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["hypothesis"] for r in rows] == [push]
    assert set(rows[0]) == {"hypothesis", "primitive", "affordance", "rule", "confidence", "belief", "status",
                            "observations"} and rows[0]["observations"] == 1
    assert main(["beliefs", "--kb", str(kb_path), "--format", "csv"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == \
        "hypothesis,primitive,affordance,rule,confidence,belief,status,observations"
    assert main(["observe", "--kb", str(kb_path), push, "--strategy", "1b", "--force-n", "5"]) == 0
    out = capsys.readouterr().out
    assert "belief" in out and "status validated -> validated" in out


@pytest.mark.parametrize("extra, message", [
    (["--force-n", "nan"], "observe: --force-n must be a finite number"),
    (["--force-n", "3", "--duration-s", "-2"], "observe: --duration-s must not be negative"),
    (["--force-n", "3", "--direction", "1,2"], "--direction: expected three finite numbers"),
    ([], "observe: strategy 1b reads a force: give the resistance measured (--force-n)"),
])
def test_wba_observe_refuses_bad_readings_with_exit_2(kb_file, tmp_path, capsys, extra, message):
    kb_path, push = kb_file
    assert main(["observe", "--kb", str(kb_path), push, "--strategy", "1b", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert main(["observe", "--kb", str(kb_path), push + "x", "--strategy", "1b", "--force-n", "1"]) == 2
    assert "no such hypothesis" in capsys.readouterr().err
    assert main(["observe", "--kb", str(tmp_path / "none.sqlite"), push, "--strategy", "1b", "--force-n", "1"]) == 2


def test_observations_in_a_remote_store(tmp_path):
    with serve(tmp_path / "oxigraph") as url, RemoteKnowledgeBase.open(url) as remote:
        remote.assert_primitives(random_document(2, 45))
        derive_into(remote, load_ruleset(ARMAR))
        push = _first(remote, "Push")["hypothesis"]
        update = observe(remote, push, Observation("1b", force_n=1.0, source="person:tester"))
        assert update.status == "validated"
        assert hypothesis_record(remote, push).observations == 1
        assert [r["status"] for r in belief_rows(remote, "validated")] == ["validated"]


def test_the_examples_queries_list_observations_and_beliefs(kb):
    push = _first(kb, "Push")["hypothesis"]
    observe(kb, push, Observation("1b", force_n=1.0, source="robot:armar3"))
    for name in ("observations.rq", "validated-affordances.rq", "beliefs.rq", "oacs.rq"):
        text = (REPO / "examples" / "queries" / name).read_text()
        rows = kb.query(text, source=name).rows
        assert rows, name


def test_the_sensor_models_threshold_matches_the_stored_one(kb):
    # strategy 3's threshold is the sensor model's displacement, stored on the observation
    lift = _first(kb, "Lift")["hypothesis"]
    sensor = SensorModel(displacement_threshold_m=0.02)
    observe(kb, lift, Observation("3", displacement_m=0.05), sensor=sensor)
    stored = kb.query("SELECT ?t WHERE { ?o wba:observes ?h ; wba:thresholdDisplacementM ?t }",
                      {"h": URIRef(lift)}).rows
    assert float(stored[0][0]) == 0.02
    assert STRATEGIES["3"].expects == "move"


def test_the_benchmark_runs_and_the_library_agrees_with_its_numpy_baseline(capsys):
    module = load_benchmark("validation")
    assert module.main(["--observations", "3000", "--recorded", "3", "--no-experiment"]) == 0
    out = capsys.readouterr().out
    assert "library and baseline agree to 1e-9: yes" in out and "Target:" in out
