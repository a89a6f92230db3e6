"""Every column the rule engine reads survives document -> KB -> primitives(), on both read paths."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import synthetic_document
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.base import FactStore

VECTORS = ("normal", "point", "axis", "center", "centroid", "extent")
SCALARS = ("offset", "radius", "length", "area", "rms", "coverage")


@pytest.fixture(scope="module")
def document():
    return synthetic_document(3)


@pytest.mark.parametrize("read", ["tables", "sparql"])
def test_every_engine_column_round_trips_through_the_kb(document, read):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        table = kb.primitives() if read == "tables" else FactStore.primitives(kb)
    by_id = {str(i): k for k, i in enumerate(table["id"])}
    assert set(by_id) == {p.id for p in document.primitives}
    kinds = set()
    for p in document.primitives:
        row = by_id[p.id]
        assert table["type"][row] == p.type
        assert str(table["iri"][row]).endswith("/" + p.id)
        for key in VECTORS:
            expected = getattr(p, key)
            got = table[key][row]
            if expected is None:
                assert np.isnan(got).all(), (p.id, key)
            else:
                assert got.tolist() == [float(x) for x in expected], (p.id, key)  # exact: doubles stay doubles
        for key in SCALARS:
            expected = getattr(p, key)
            if expected is None:
                assert np.isnan(table[key][row]), (p.id, key)
            else:
                assert table[key][row] == float(expected), (p.id, key)
        kinds.add(p.type)
    assert kinds == {"plane", "cylinder", "sphere"}  # every kind of record, so every optional column, was seen


@pytest.mark.parametrize("read", ["tables", "sparql"])
def test_a_scene_member_that_is_no_primitive_leaves_the_document_and_the_columns_alone(document, read):
    """Anything else placed in the scene (a note, a label, untyped) is neither a primitive nor an error."""
    from tests.helpers import sparql_only

    with KnowledgeBase.open() as kb:
        scene = kb.assert_primitives(document)
        kb.update('INSERT { wbad:note wba:inScene ?scene ; rdfs:comment "the lab, before the move" ; '
                  'wba:primitiveId "N1" } WHERE { ?scene a wba:Scene }')
        store = kb if read == "tables" else sparql_only(kb)
        assert store.document(scene).to_json() == document.to_json()
        table = store.primitives(scene)
    assert sorted(str(i) for i in table["id"]) == sorted(p.id for p in document.primitives)
