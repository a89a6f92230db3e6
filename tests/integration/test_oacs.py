"""Object-Action Complexes (issue 11, point 5): instantiated by validation, removed when it is undone,
kept in step with re-derivation, exported as a versioned JSON that round-trips, and listed by the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rdflib import URIRef

from tests.conftest import REPO
from tests.helpers import absolute_extends
from wba_rules.cli.main import main
from wba_rules.errors import FormatError, ObservationError
from wba_rules.rules import derive_into, load_ruleset
from wba_rules.validation import Observation, belief_rows, hypothesis_record, observe
from wba_rules.validation.oacs import FORMAT_VERSION, list_oacs, oac_iri, oacs_document, read_oacs, write_oacs

ARMAR = REPO / "rulesets" / "armar3.yaml"


@pytest.fixture
def kb(hypotheses_kb):
    return hypotheses_kb


def _best(store, affordance):
    return max((r for r in belief_rows(store) if r["affordance"] == affordance), key=lambda r: r["confidence"])


def _vector(store, primitive, names):
    row = store.query(f"SELECT {' '.join('?' + n for n in names)} WHERE {{ ?p "
                      + " ; ".join(f"wba:{n} ?{n}" for n in names) + " }", {"p": URIRef(primitive)}).rows[0]
    return np.array([float(v) for v in row])


def test_validating_a_push_instantiates_its_oac_with_the_observations_direction_and_contact(kb):
    push = _best(kb, "Push")["hypothesis"]
    record = hypothesis_record(kb, push)
    assert list_oacs(kb) == []
    observe(kb, push, Observation("1b", force_n=0.0, direction=(0.0, 3.0, 0.0), contact_point=(1.0, 2.0, 0.5)))
    (oac,) = list_oacs(kb)
    assert oac["oac"] == oac_iri(push) and oac["action"] == "push" and oac["primitive"] == record.primitive
    assert oac["parameters"]["direction"] == [0.0, 1.0, 0.0] == oac["parameters"]["approach"]
    assert oac["parameters"]["contact_points"] == [[1.0, 2.0, 0.5]]
    assert oac["parameters"]["force_limit_n"] == pytest.approx(record.threshold_n)  # theta_2, the largest push
    assert oac["effect"] == {"kind": "moves", "direction": [0.0, 1.0, 0.0], "min_displacement_m": 0.01}
    assert oac["preconditions"][0]["hypothesis"] == push and oac["preconditions"][0]["kind"] == "validated_affordance"
    assert kb.validate()[0]


def test_without_a_tested_direction_a_push_goes_away_from_the_planes_sensor_side(kb):
    push = _best(kb, "Push")
    observe(kb, push["hypothesis"], Observation("1b", force_n=0.0))
    (oac,) = list_oacs(kb)
    primitive = hypothesis_record(kb, push["hypothesis"]).primitive
    normal = _vector(kb, primitive, ("normalX", "normalY", "normalZ"))
    away = -normal * [1, 1, 0]
    np.testing.assert_allclose(oac["parameters"]["direction"], away / np.linalg.norm(away), atol=1e-12)
    np.testing.assert_allclose(oac["parameters"]["contact_points"][0],
                               _vector(kb, primitive, ("centroidX", "centroidY", "centroidZ")), atol=1e-12)


def test_a_lift_oac_grasps_and_goes_up_and_its_effect_leaves_the_support(kb):
    lift = _best(kb, "Lift")["hypothesis"]
    observe(kb, lift, Observation("2b", force_n=0.0))
    observe(kb, lift, Observation("2b", force_n=0.0))
    (oac,) = list_oacs(kb)
    assert oac["action"] == "lift" and oac["parameters"]["direction"] == [0.0, 0.0, 1.0]
    assert "grasp_points" in oac["parameters"] and oac["parameters"]["approach"][2] == 0.0
    assert oac["effect"]["kind"] == "leaves_support"


def test_an_oac_goes_when_its_hypothesis_is_no_longer_validated(kb):
    push = _best(kb, "Push")["hypothesis"]
    observe(kb, push, Observation("1b", force_n=0.0))
    assert len(list_oacs(kb)) == 1
    threshold = hypothesis_record(kb, push).threshold_n
    update = observe(kb, push, Observation("1b", force_n=3 * threshold))  # it did not give way this time
    assert update.status != "validated" and list_oacs(kb) == []
    assert not kb.query("ASK { ?o a wba:ObjectActionComplex }").boolean


def test_re_deriving_keeps_the_oacs_in_step_with_the_statuses(kb, tmp_path):
    push = _best(kb, "Push")["hypothesis"]
    observe(kb, push, Observation("1b", force_n=0.0))
    derive_into(kb, load_ruleset(ARMAR))  # the same confidence: still validated, one OAC
    assert [o["oac"] for o in list_oacs(kb)] == [oac_iri(push)]
    lower = tmp_path / "armar3.yaml"
    lower.write_text(absolute_extends(ARMAR.read_text())
                     + "\nrules:\n  push_plane:\n    confidence: 0.05\n")
    derive_into(kb, load_ruleset(lower))  # one reading no longer validates it: its OAC goes
    assert hypothesis_record(kb, push).status == "hypothesized" and list_oacs(kb) == []


def test_the_oac_document_round_trips_and_bad_files_are_refused(kb, tmp_path):
    observe(kb, _best(kb, "Push")["hypothesis"], Observation("1b", force_n=0.0, source="robot:armar3"))
    document = oacs_document(kb, generated_at="2026-12-15T10:00:00+00:00")
    assert document["format"] == "wba-rules/oacs" and document["format_version"] == FORMAT_VERSION == 3
    path = tmp_path / "oacs.json"
    write_oacs(document, path)
    assert read_oacs(path) == json.loads(json.dumps(document))
    older = {**document, "format_version": 2}  # a version 2 file (no observed base pose) still reads
    path.write_text(json.dumps(older))
    assert read_oacs(path) == older
    bad = tmp_path / "bad.json"
    observed = {**document["oacs"][0], "parameters": {**document["oacs"][0]["parameters"],
                                                     "base_pose": {"x": 1.0, "y": 2.0, "yaw": 0.5}}}
    for data, message in (({"format": "other"}, "not an OAC file"),
                          ({**document, "format_version": 4}, "format_version 4 is not supported"),
                          ({**document, "oacs": [observed]}, r"oacs\[0\]\.parameters\.base_pose"),
                          ({**document, "oacs": [{**document["oacs"][0], "action": "dance"}]}, r"oacs\[0\]\.action")):
        bad.write_text(json.dumps(data))
        with pytest.raises(FormatError, match=message):
            read_oacs(bad)


def test_an_oac_acts_from_the_base_pose_its_validation_was_made_from(kb):
    """An observation that says where the robot stood puts that pose on the OAC it validates (format 3), and a
    base pose that is no three finite numbers is refused with nothing written."""
    push = _best(kb, "Push")["hypothesis"]
    before = kb.export("nt")
    with pytest.raises(ObservationError, match="base_pose must be three finite numbers X,Y,YAW"):
        observe(kb, push, Observation("1b", force_n=0.0, base_pose=(1.0, float("nan"), 0.0)))
    assert kb.export("nt") == before
    update = observe(kb, push, Observation("1b", force_n=0.0, base_pose=(0.4, -0.2, 1.5)))
    (oac,) = list_oacs(kb)
    assert oac["parameters"]["base_pose"] == {"x": 0.4, "y": -0.2, "yaw": 1.5, "observation": update.observation}
    stored = kb.query("SELECT ?b WHERE { ?o wba:basePose ?b }", {"o": URIRef(update.observation)}).column("b")
    assert [tuple(float(v) for v in str(b).split()) for b in stored] == [(0.4, -0.2, 1.5)]
    assert kb.validate()[0]
    assert oacs_document(kb)["oacs"][0]["parameters"]["base_pose"]["observation"] == update.observation


def test_wba_observe_base_gives_the_oac_its_base_pose(hypotheses_kb_file, capsys):
    from wba_rules.kb import KnowledgeBase

    path = str(hypotheses_kb_file)
    with KnowledgeBase.open(path) as store:
        push = _best(store, "Push")["hypothesis"]
    assert main(["observe", "--kb", path, push, "--strategy", "1b", "--force-n", "0", "--base", "1,2,0.25"]) == 0
    capsys.readouterr()
    assert main(["oac", "list", "--kb", path, "--format", "json"]) == 0
    (oac,) = json.loads(capsys.readouterr().out)
    pose = oac["parameters"]["base_pose"]
    assert (pose["x"], pose["y"], pose["yaw"]) == (1.0, 2.0, 0.25)
    assert main(["observe", "--kb", path, push, "--strategy", "1b", "--force-n", "0", "--base", "1,2"]) == 2
    err = capsys.readouterr().err
    assert "--base" in err and len(err.strip().splitlines()) == 1


def test_wba_oac_list_show_export(hypotheses_kb_file, capsys, tmp_path):
    from wba_rules.kb import KnowledgeBase

    path = str(hypotheses_kb_file)
    with KnowledgeBase.open(path) as store:
        push = _best(store, "Push")["hypothesis"]
        observe(store, push, Observation("1b", force_n=0.0))
    capsys.readouterr()
    assert main(["oac", "list", "--kb", path, "--format", "json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [o["oac"] for o in listed] == [oac_iri(push)]
    assert set(listed[0]) == {"oac", "affordance", "primitive", "primitive_id", "action", "parameters",
                              "preconditions", "effect"}
    assert main(["oac", "list", "--kb", path]) == 0
    assert "push" in capsys.readouterr().out
    assert main(["oac", "show", push, "--kb", path]) == 0  # the hypothesis' IRI finds its OAC
    shown = capsys.readouterr().out
    assert "force_limit_n" in shown and "precondition: validated_affordance" in shown
    out = tmp_path / "oacs.json"
    assert main(["oac", "export", "--kb", path, "-o", str(out)]) == 0
    assert read_oacs(out)["oacs"] == listed
    assert main(["oac", "show", push + "x", "--kb", path]) == 2
    assert "no OAC" in capsys.readouterr().err
    assert main(["oac", "show", "not an iri", "--kb", path]) == 2
