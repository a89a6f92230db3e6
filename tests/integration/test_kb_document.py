"""kb.document(): the scene it picks, KBs it refuses (older ones, several scenes, broken facts), and
the new facts as SPARQL and SHACL see them."""

from __future__ import annotations

import base64
import dataclasses
import json
import zlib

import numpy as np
import pytest
import rdflib

from tests.helpers import sparql_only, synthetic_document
from wba_rules import KnowledgeBaseError
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.facts import scene_iri, scene_key

# What the facts of an older wba-rules lacked (it wrote everything else as now).
ADDED_PRIMITIVE_FACTS = ("primitiveIndex", "segment", "extentAxes", "inlierRanges")
ADDED_SCENE_FACTS = ("sourcePoints", "sourceValidPoints", "sourceWidth", "sourceHeight", "sourceUnits", "upInInput",
                     "frameDetail", "extractionParameters", "extractionSeed", "voxelCount", "skippedSegments",
                     "generator", "omittedKeys")


@pytest.fixture(scope="module")
def document():
    return synthetic_document(3)


@pytest.fixture(scope="module")
def other():
    return synthetic_document(2)


def as_before(kb) -> None:
    """Remove the facts this version added: the KB as an older wba-rules left it."""
    for name in (*ADDED_PRIMITIVE_FACTS, *ADDED_SCENE_FACTS):
        kb.update(f"DELETE WHERE {{ ?s wba:{name} ?o }}")


@pytest.mark.parametrize("read", ["tables", "sparql"])
def test_the_document_comes_back_whole_on_both_read_paths(document, read):
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        back = kb.document(scene) if read == "tables" else sparql_only(kb).document(scene)
    assert back.to_json() == document.to_json()
    assert back == document  # PrimitivesDocument's own equality agrees


def test_one_scene_needs_no_name_several_do(document, other):
    with KnowledgeBase.open() as kb:
        with pytest.raises(KnowledgeBaseError, match=r":memory:: the KB has no scene"):
            kb.document()
        first = kb.assert_primitives(document)
        assert kb.document().to_json() == document.to_json()
        second = kb.assert_primitives(other)
        with pytest.raises(KnowledgeBaseError) as error:
            kb.document()
        assert "has 2 scenes" in str(error.value) and str(first) in str(error.value) and str(second) in str(error.value)
        # by IRI, by key, and the one asked for, not the other
        assert kb.document(second).to_json() == other.to_json()
        assert kb.document(str(first).rsplit("/", 1)[1]).to_json() == document.to_json()
        with pytest.raises(KnowledgeBaseError, match="no scene 'nope' in the KB"):
            kb.document("nope")


def test_a_kb_written_before_is_refused_naming_what_it_lacks_and_still_works(document):
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        before = kb.primitives()
        as_before(kb)
        with pytest.raises(KnowledgeBaseError) as error:
            kb.document()
        message = str(error.value)
        assert message.startswith(f":memory:: scene <{scene}> was asserted by an older wba-rules") and "\n" not in message
        for name in ("generator", "extractionParameters", "voxelCount", "skippedSegments", "extentAxes",
                     "inlierRanges", "segment", "primitiveIndex"):
            assert f"wba:{name}" in message, name
        assert (f"wba:primitiveIndex, wba:segment, wba:extentAxes, wba:inlierRanges on all its "
                f"{len(document.primitives)} primitives") in message
        assert "assert its primitives JSON again" in message
        # Everything else still works as before: the rules' columns, queries, SHACL names the gaps
        after = kb.primitives()
        assert all((before[k] == after[k]).all() if before[k].dtype == object else
                   ((before[k] == after[k]) | (before[k] != before[k])).all() for k in before)
        conforms, report = kb.validate()
        assert not conforms and "wba:extentAxes" in report and "wba:generator" in report
        # Asserting it again gives the document back, under the same IRI
        assert kb.assert_primitives(document) == scene
        assert kb.document().to_json() == document.to_json()


def test_one_missing_fact_is_named_with_how_many_primitives_lack_it(document):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        first = f"<{scene_iri(scene_key(document))}/{document.primitives[0].id}>"
        kb.update(f"DELETE WHERE {{ {first} wba:segment ?o }}")
        with pytest.raises(KnowledgeBaseError) as error:
            kb.document()
        # Not "an older wba-rules", which lacked every added fact on every primitive
        assert str(error.value).endswith(f"lacks facts a primitives document needs: wba:segment on 1 of its "
                                         f"{len(document.primitives)} primitives")


def test_facts_missing_from_every_primitive_alone_are_no_older_kb(document):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        for name in ADDED_PRIMITIVE_FACTS:
            kb.update(f"DELETE WHERE {{ ?s wba:{name} ?o }}")
        with pytest.raises(KnowledgeBaseError) as error:
            kb.document()
        # the scene has what an older wba-rules never wrote: something else removed these
        assert "lacks facts a primitives document needs: wba:primitiveIndex, wba:segment, wba:extentAxes, " \
               f"wba:inlierRanges on all its {len(document.primitives)} primitives" in str(error.value)


@pytest.mark.parametrize("update, words", [
    ("DELETE {{ ?p wba:inlierRanges ?r }} INSERT {{ ?p wba:inlierRanges '5 3' }} WHERE {{ ?p wba:primitiveId 'P001' ; "
     "wba:inlierRanges ?r }}", ["/P001>", "a malformed fact", "does not start with 'z1:'"]),
    ("DELETE {{ ?p wba:extentAxes ?r }} INSERT {{ ?p wba:extentAxes '1 0 0' }} WHERE {{ ?p wba:primitiveId 'P001' ; "
     "wba:extentAxes ?r }}", ["/P001>", "holds 3 numbers, not 9"]),
    ("INSERT {{ ?p wba:segment 7 }} WHERE {{ ?p wba:primitiveId 'P002' }}", ["several values of wba:segment"]),
    ("DELETE {{ ?s wba:extractionParameters ?j }} INSERT {{ ?s wba:extractionParameters '[1]' }} WHERE {{ "
     "?s wba:extractionParameters ?j }}", ["wba:extractionParameters is not a JSON object"]),
    ("DELETE WHERE {{ ?s wba:worldFromInput ?m }}", ["lacks facts a primitives document needs: wba:worldFromInput"]),
    ("INSERT {{ ?g wba:positionX 7.0e0 }} WHERE {{ ?g wba:graspPointOf ?p ; wba:graspIndex 0 . ?p wba:primitiveId "
     "'P001' }}", ["several values of wba:positionX"]),
    ("DELETE {{ ?g wba:graspIndex ?k }} WHERE {{ ?g wba:graspPointOf ?p ; wba:graspIndex ?k . ?p wba:primitiveId "
     "'P001' }}", ["has grasp points without wba:graspIndex: not a document"]),
])
def test_broken_facts_give_an_error_not_a_wrong_document(document, update, words):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.update(update.format())
        for read in (kb.document, lambda: sparql_only(kb).document()):
            with pytest.raises(KnowledgeBaseError) as error:
                read()
            for word in words:
                assert word in str(error.value), str(error.value)


def test_a_class_a_user_adds_to_a_primitive_is_no_second_value(document):
    """rdf:type may hold several values (a user tags a primitive, a reasoner adds a class); the document ignores
    the classes that are not a primitive's shape, and is the one asserted."""
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.update("INSERT { ?p a <http://example.org/Inspected> } WHERE { ?p wba:primitiveId 'P001' }")
        for read in (kb.document, lambda: sparql_only(kb).document()):
            assert read().to_json() == document.to_json()


def z1(deltas, tail: bytes = b"") -> str:
    """A wba:inlierRanges value of these deltas, as docs/formats/kb.md describes it."""
    data = zlib.compress(np.array(deltas, dtype="<i8").tobytes()) + tail
    return "z1:" + base64.b64encode(data).decode("ascii")


@pytest.mark.parametrize("value, words", [
    ("z1:eF5jYIAAR!gNAAAYAAI=", "is not base64"),
    ("z1:" + base64.b64encode(b"no zlib").decode(), "is not zlib data"),
    (z1([0, 5], tail=b"!"), "followed by extra bytes"),
    ("z1:" + base64.b64encode(zlib.compress(bytes(12))).decode(), "12 bytes, not pairs of 8-byte integers"),
    (z1([-1, 5]), "below 0"),
    (z1([4, 0]), "start >= stop"),
    (z1([10, 5, -7, 3]), "starts before the previous one stops"),
])
def test_a_malformed_inlier_ranges_value_is_a_one_line_error_naming_the_primitive(document, value, words):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.update("DELETE { ?p wba:inlierRanges ?r } INSERT { ?p wba:inlierRanges ?value } WHERE { "
                  "?p wba:primitiveId 'P002' ; wba:inlierRanges ?r }", {"value": value})
        for read in (kb.document, lambda: sparql_only(kb).document()):
            with pytest.raises(KnowledgeBaseError) as error:
                read()
            message = str(error.value)
            assert "/P002>: a malformed fact, not a primitives document: wba:inlierRanges" in message, message
            assert words in message and "\n" not in message, message


@pytest.mark.parametrize("indices, problem", [([5, 3, 4], "indices not sorted and unique"),
                                              ([-1, 0, 1], "a negative index"), ([-2], "a negative index")])
def test_inlier_indices_no_value_could_hold_are_refused_on_assertion(document, indices, problem):
    """docs/formats/kb.md: inlier ranges are increasing indices from 0 into the input's points."""
    bad = dataclasses.replace(document.primitives[1], inlier_indices=np.array(indices))
    with KnowledgeBase.open() as kb:
        with pytest.raises(KnowledgeBaseError) as error:
            kb.assert_primitives(dataclasses.replace(document, primitives=(document.primitives[0], bad)))
        assert str(error.value) == f"primitives[1].inlier_indices ({bad.id}): {problem}"
        assert kb.scenes() == []


def test_the_inlier_ranges_are_compact_text_sparql_can_still_filter(document):
    assert all(len(p.inlier_indices) for p in document.primitives)
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        values = kb.query("SELECT ?r WHERE { ?p wba:inScene ?s ; wba:inlierRanges ?r }", {"s": scene}).column("r")
        assert len(values) == len(document.primitives) and all(str(v).startswith("z1:") for v in values)
        assert kb.query("ASK { ?p wba:inlierRanges ?r FILTER(STRSTARTS(?r, 'z1:')) }").boolean
        kb.update("DELETE { ?p wba:inlierRanges ?r } INSERT { ?p wba:inlierRanges '' } WHERE { "
                  "?p wba:primitiveId 'P001' ; wba:inlierRanges ?r }")
        # a primitive without inliers: the empty string, told apart from the rest by SPARQL
        assert kb.query("SELECT ?id WHERE { ?p wba:primitiveId ?id ; wba:inlierRanges '' }").column("id") == ["P001"]
        assert len(kb.document().primitives[1].inlier_indices) == 0


def test_nulls_and_left_out_keys_have_no_fact_and_come_back_apart(document):
    changed = dataclasses.replace(document, source={"path": None, "points": document.source["points"],
                                                    "width": None},
                                  frame={"method": "vector", "detail": ""}, seed=None)
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(changed)
        facts = {str(p).rsplit("#", 1)[1]: o.toPython() for p, o in
                 kb.query("SELECT ?p ?o WHERE { ?s ?p ?o FILTER(STRSTARTS(STR(?p), STR(wba:))) }",
                          {"s": scene}).rows}
        # null path, null width, null seed: no fact; the keys left out are listed
        assert "sourcePath" not in facts and "sourceWidth" not in facts and "extractionSeed" not in facts
        assert facts["omittedKeys"] == "source.valid_points source.height source.units frame.up_in_input"
        assert facts["frameDetail"] == "" and facts["sourcePoints"] == document.source["points"]
        back = kb.document()
        assert back.source == {"path": None, "points": document.source["points"], "width": None}
        assert back.frame == {"method": "vector", "detail": ""} and back.seed is None
        assert back.to_json() == changed.to_json()
        assert kb.validate()[0]


def test_the_new_facts_are_typed_queryable_and_conform(document):
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        assert kb.validate()[0]
        row = kb.query("SELECT ?points ?voxels ?seed ?parameters ?skipped ?up ?generator WHERE { ?s "
                       "wba:sourcePoints ?points ; wba:voxelCount ?voxels ; wba:extractionSeed ?seed ; "
                       "wba:extractionParameters ?parameters ; wba:skippedSegments ?skipped ; wba:upInInput ?up ; "
                       "wba:generator ?generator }", {"s": scene}).rows[0]
        points, voxels, seed, parameters, skipped, up, generator = (t.toPython() for t in row)
        assert (points, voxels, seed) == (document.source["points"], document.voxels, document.seed)
        assert all(type(v) is int for v in (points, voxels, seed))  # xsd:integer, not strings or doubles
        assert json.loads(parameters) == document.parameters and json.loads(skipped) == []
        assert up == "0.0 0.0 1.0" and generator == document.generator
        # A filter on a segment number works as on any number
        segment = document.primitives[0].segment
        found = kb.query("SELECT ?id WHERE { ?p wba:segment ?s ; wba:primitiveId ?id FILTER(?s = ?wanted) }",
                         {"wanted": segment}).column("id")
        assert sorted(found) == sorted(p.id for p in document.primitives if p.segment == segment)
        order = kb.query("SELECT ?id WHERE { ?p wba:primitiveIndex ?k ; wba:primitiveId ?id } ORDER BY ?k").column("id")
        assert order == [p.id for p in document.primitives]


def test_an_integer_beyond_64_bits_is_refused_on_assertion_and_nothing_is_written(document):
    with KnowledgeBase.open() as kb:
        with pytest.raises(KnowledgeBaseError, match=r"seed: 18446744073709551616 does not fit in the 64-bit"):
            kb.assert_primitives(dataclasses.replace(document, seed=2 ** 64))
        huge = dataclasses.replace(document.primitives[1], segment=2 ** 63)
        with pytest.raises(KnowledgeBaseError, match=r"primitives\[1\]\.segment: 9223372036854775808 does not"):
            kb.assert_primitives(dataclasses.replace(document, primitives=(document.primitives[0], huge)))
        assert kb.scenes() == []


def _grasps(document) -> dict:
    return {p.id: p.grasp_points for p in document.primitives}


@pytest.mark.parametrize("read", ["tables", "sparql"])
def test_grasp_points_come_back_in_order_and_asserting_again_leaves_none_stale(document, read):
    assert sum(len(p.grasp_points) for p in document.primitives) > 10  # extraction gave them
    fewer = dataclasses.replace(document, primitives=tuple(
        dataclasses.replace(p, grasp_points=p.grasp_points[:1]) for p in document.primitives))
    with KnowledgeBase.open() as kb:
        store = kb if read == "tables" else sparql_only(kb)
        scene = kb.assert_primitives(document)
        assert _grasps(store.document(scene)) == _grasps(document)
        kb.assert_primitives(fewer)  # the same scene, fewer grasp points: the others go with the old facts
        assert _grasps(store.document(scene)) == _grasps(fewer)
        count = kb.query("SELECT (COUNT(?g) AS ?n) WHERE { ?g a wba:GraspPoint }").rows[0][0].toPython()
        assert count == len(document.primitives)
        orphans = kb.query("SELECT ?s WHERE { ?s ?p ?o FILTER(STRSTARTS(STR(?s), STR(?scene))) "
                           "FILTER NOT EXISTS { ?s wba:inScene ?scene } FILTER NOT EXISTS { ?s wba:graspPointOf ?x } "
                           "FILTER(?s != ?scene) }", {"scene": scene}).rows
        assert not orphans


def test_grasp_points_are_nodes_of_their_primitive_that_sparql_filters_and_shacl_checks(document):
    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        assert kb.validate()[0]
        plane = next(p for p in document.primitives if p.type == "plane")
        iri = f"{scene}/{plane.id}"
        rows = kb.query("SELECT ?g ?k ?z WHERE { ?g wba:graspPointOf ?p ; wba:graspIndex ?k ; wba:positionZ ?z } "
                        "ORDER BY ?k", {"p": rdflib.URIRef(iri)}).rows
        assert [str(r[0]) for r in rows] == [f"{iri}/grasp/{k}" for k in range(len(plane.grasp_points))]
        assert [r[2].toPython() for r in rows] == [g.position[2] for g in plane.grasp_points]  # exact doubles
        records = kb.grasp_points(plane.id)
        assert [(r.iri, r.primitive_id, r.index, r.position, r.approach) for r in records] == [
            (f"{iri}/grasp/{k}", plane.id, k, g.position, g.approach) for k, g in enumerate(plane.grasp_points)]
        assert records == sparql_only(kb).grasp_points(plane.id)
        assert kb.resolve_grasp_point(f"{plane.id}/grasp/1") == rdflib.URIRef(f"{iri}/grasp/1")
        assert kb.resolve_grasp_point(f"<{iri}/grasp/1>") == rdflib.URIRef(f"{iri}/grasp/1")
        with pytest.raises(KnowledgeBaseError, match=f"no grasp point '{plane.id}/grasp/99'"):
            kb.resolve_grasp_point(f"{plane.id}/grasp/99")
        # a hand-made fault of each kind is a violation
        first = f"<{iri}/grasp/0>"
        for update, message in (
                (f'DELETE {{ {first} wba:approachX ?x }} INSERT {{ {first} wba:approachX "0.5"^^xsd:double }} '
                 f'WHERE {{ {first} wba:approachX ?x }}', "the approach is not a unit vector"),
                (f'DELETE {{ {first} wba:positionY ?x }} INSERT {{ {first} wba:positionY "NaN"^^xsd:double }} '
                 f'WHERE {{ {first} wba:positionY ?x }}', "Value is not <"),
                (f"DELETE WHERE {{ {first} wba:graspPointOf ?p }}", "Less than 1 values on"),
        ):
            with KnowledgeBase.open() as broken:
                broken.assert_primitives(document)
                broken.update(update)
                conforms, report = broken.validate()
                assert not conforms and message in report, report
