"""The ontology file: versioned, every term labelled and commented, in step with the namespace module."""

from __future__ import annotations

import rdflib
from rdflib import OWL, RDF, RDFS

from wba_rules.kb import ONTOLOGY_IRI, ONTOLOGY_VERSION_IRI, WBA
from wba_rules.kb.store import ONTOLOGY_FILE, SHAPES_FILE

NS = str(WBA._NS)


def _graph():
    return rdflib.Graph().parse(ONTOLOGY_FILE, format="turtle")


def test_ontology_has_a_stable_iri_and_a_version_iri():
    g = _graph()
    assert (rdflib.URIRef(ONTOLOGY_IRI), RDF.type, OWL.Ontology) in g
    assert (rdflib.URIRef(ONTOLOGY_IRI), OWL.versionIRI, rdflib.URIRef(ONTOLOGY_VERSION_IRI)) in g


def test_every_term_has_a_label_and_a_comment():
    g = _graph()
    terms = {s for s in g.subjects() if isinstance(s, rdflib.URIRef) and str(s).startswith(NS)}
    missing = [t for t in terms if (t, RDFS.label, None) not in g or (t, RDFS.comment, None) not in g]
    assert terms and not missing


def test_namespace_module_lists_exactly_the_ontology_terms():
    g = _graph()
    in_file = {str(s)[len(NS):] for s in g.subjects() if isinstance(s, rdflib.URIRef) and str(s).startswith(NS)}
    in_module = {name for name in WBA.__annotations__}
    assert in_file == in_module


def test_affordance_types_form_a_hierarchy_under_affordance():
    g = _graph()
    for name in ("Support", "Lean", "Grasp", "Hold", "Push", "Lift"):
        assert (WBA[name], RDFS.subClassOf, WBA.Affordance) in g


def test_shapes_parse():
    assert len(rdflib.Graph().parse(SHAPES_FILE, format="turtle")) > 50
