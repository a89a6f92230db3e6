"""The SOMA alignment module: loads, stays idempotent, and classifies validated hypotheses."""

from __future__ import annotations

import pytest
import rdflib
from rdflib import OWL
from rdflib.collection import Collection

from tests.helpers import synthetic_document
from wba_rules import KnowledgeBaseError
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.base import alignment_file

SOMA = "http://www.ease-crc.org/ont/SOMA.owl#"
DUL = "http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#"
# Checked against owl/2.1.0/SOMA-OBJ.owl, SOMA.owl and DUL.owl of github.com/ease-crc/soma.
SOMA_2_1_0_TERMS = {SOMA + n for n in ("Disposition", "Graspability", "Deposition", "affordsTask", "hasDisposition",
                                       "Grasping", "Holding", "Pushing", "Lifting")} | \
                   {DUL + n for n in ("Task", "Object", "PhysicalObject", "Plan", "defines")}


def _alignment():
    iri, path = alignment_file("soma")
    return iri, rdflib.Graph().parse(path, format="turtle")


def test_the_module_is_versioned_and_uses_only_real_soma_terms():
    iri, g = _alignment()
    assert (rdflib.URIRef(iri), OWL.versionIRI, rdflib.URIRef(iri + "/0.2.0")) in g
    used = {str(t) for triple in g for t in triple if isinstance(t, rdflib.URIRef)
            and str(t).startswith((SOMA, DUL))}
    assert used == SOMA_2_1_0_TERMS


def test_every_wba_affordance_type_is_mapped():
    _, g = _alignment()
    mapped = {str(c) for c in g.subjects(OWL.intersectionOf, None) for c in Collection(
        g, g.value(c, OWL.intersectionOf)) if isinstance(c, rdflib.URIRef)}
    names = {m.rsplit("#", 1)[1] for m in mapped}
    # Lean has no SOMA disposition or task of its own: the axiom on Affordance covers it. The OAC
    # axioms map the actions that SOMA has tasks for.
    assert names == {"Affordance", "Support", "Grasp", "Hold", "Push", "Lift", "ObjectActionComplex"}


@pytest.fixture(scope="module")
def document():
    return synthetic_document(0, spacing_m=0.02)


HYPOTHESES = """INSERT DATA {
  wbad:g1 a wba:AffordanceHypothesis , wba:Grasp ; wba:hasStatus wba:validated ; wba:onPrimitive ?p .
  wbad:g2 a wba:AffordanceHypothesis , wba:Grasp ; wba:hasStatus wba:rejected .
  wbad:s1 a wba:AffordanceHypothesis , wba:Support ; wba:hasStatus wba:validated .
  wbad:l1 a wba:AffordanceHypothesis , wba:Lean ; wba:hasStatus wba:validated .
  wbad:l2 a wba:AffordanceHypothesis , wba:Lean ; wba:hasStatus wba:hypothesized .
}"""


def test_reasoning_makes_validated_hypotheses_soma_dispositions(document):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.update(HYPOTHESES.replace(" ; wba:onPrimitive ?p", ""))
        kb.align("soma")
        report = kb.reason("hermit")
        assert report.consistent
        # the reasoner keeps only the most specific types: ask along the subclass path
        dispositions = {str(r[0]).rsplit("/", 1)[1] for r in kb.query(
            "SELECT ?h WHERE { ?h a/rdfs:subClassOf* soma:Disposition }").rows}
        assert dispositions == {"g1", "s1", "l1"}  # rejected and unvalidated ones are not
        assert kb.query("ASK { wbad:g1 a soma:Graspability }").boolean
        assert kb.query("ASK { wbad:s1 a soma:Deposition }").boolean
        assert not kb.query("ASK { wbad:g2 a soma:Graspability }").boolean
        assert kb.query("ASK { ?p a wba:Plane ; a/rdfs:subClassOf* dul:PhysicalObject }").boolean


def test_reasoning_makes_an_oac_a_dul_plan_that_defines_its_soma_task(document):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.update("INSERT DATA { wbad:o1 a wba:ObjectActionComplex ; wba:oacAction \"push\" . "
                  "wbad:o2 a wba:ObjectActionComplex ; wba:oacAction \"support\" }")
        kb.align("soma")
        assert kb.reason("hermit").consistent
        assert kb.query("ASK { wbad:o1 a/rdfs:subClassOf* dul:Plan }").boolean
    # the reasoner does not materialise anonymous classes: the axioms, read from the module
    _, g = _alignment()
    tasks = {}
    for node in g.subjects(OWL.intersectionOf, None):
        parts = list(Collection(g, g.value(node, OWL.intersectionOf)))
        if rdflib.URIRef("https://w3id.org/wba-rules/ontology#ObjectActionComplex") in parts:
            action = next(str(g.value(p, OWL.hasValue)) for p in parts if isinstance(p, rdflib.BNode))
            tasks[action] = str(g.value(g.value(node, rdflib.RDFS.subClassOf), OWL.someValuesFrom)).rsplit("#", 1)[1]
    assert tasks == {"grasp": "Grasping", "hold": "Holding", "push": "Pushing", "lift": "Lifting"}


def test_aligning_twice_changes_nothing(tmp_path):
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.align("soma")
        first = kb.stats()["triples"]
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.align("soma")
        assert kb.stats()["triples"] == first > 0


def test_unknown_alignment():
    with KnowledgeBase.open() as kb, pytest.raises(KnowledgeBaseError, match="unknown alignment 'dolce'"):
        kb.align("dolce")


def test_cli(tmp_path, capsys):
    kb = str(tmp_path / "kb.sqlite")
    with KnowledgeBase.open(kb):
        pass
    assert main(["kb", "align", "soma", "--kb", kb]) == 0
    assert "soma-alignment" in capsys.readouterr().err
    assert main(["query", "--kb", kb, "ASK { <https://w3id.org/wba-rules/ontology/soma-alignment> a owl:Ontology }"]) == 0
    assert capsys.readouterr().out.strip() == "yes"
    assert main(["kb", "align", "soma", "--kb", str(tmp_path / "missing.sqlite")]) == 2
