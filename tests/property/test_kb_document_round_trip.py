"""Every field of a primitives document survives extract -> JSON -> KB -> document() -> JSON.

Random documents (tests/strategies.py: every field, optional keys present, null or left out,
awkward strings and floats) go to a JSON file, are read back, asserted into a KB in memory and
one on a file, and come back out with ``kb.document()``: the JSON must be equal, and written
again, the same bytes. ``kb.primitives()``, which the rules read, is checked field by field
against the same document, and the generic SPARQL read (what a remote store runs) against the
embedded store's own.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given, settings

from tests.helpers import sparql_only
from tests.strategies import documents
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.facts import scene_iri, scene_key
from wba_rules.perception.primitive import MODEL_KEYS
from wba_rules.perception.records import read_primitives, write_primitives

VECTORS = ("normal", "point", "axis", "center", "centroid", "extent")
SCALARS = ("offset", "radius", "length", "area", "rms", "expected_rms", "coverage")


def check_columns(table: dict, document) -> None:
    """``primitives()`` columns equal the document's fields, exactly, NaN where a key does not apply."""
    by_id = {str(i): k for k, i in enumerate(table["id"])}
    assert set(by_id) == {p.id for p in document.primitives}  # a primitive lost or invented
    for p in document.primitives:
        row = by_id[p.id]
        assert table["type"][row] == p.type  # a cylinder read back as a plane
        assert str(table["iri"][row]).endswith("/" + p.id)
        assert str(table["scene"][row]) == str(scene_iri(scene_key(document)))  # a primitive in another scene
        for key in VECTORS:
            expected = getattr(p, key)
            if expected is None:
                assert np.isnan(table[key][row]).all(), (p.id, key)  # a model key on the wrong type
            else:
                # exact, sign of zero included: a component rounded, swapped, or written as a float32
                assert [float(v).hex() for v in table[key][row]] == [float(v).hex() for v in expected], (p.id, key)
        for key in SCALARS:
            expected = getattr(p, key)
            if expected is None:
                assert np.isnan(table[key][row]), (p.id, key)
            else:
                assert float(table[key][row]).hex() == float(expected).hex(), (p.id, key)
        assert set(MODEL_KEYS[p.type]) <= {k for k in (*VECTORS, *SCALARS) if getattr(p, k) is not None}


def round_trip(kb, document, folder: Path) -> None:
    first = folder / "first.json"
    write_primitives(document, first)
    read = read_primitives(first)
    scene = kb.assert_primitives(read)
    back = kb.document(scene)
    # The whole document, every field: catches a field dropped (segment, extent_axes, ...), a null
    # turned into a value or a key left out turned into null, a string escaped twice, an int read
    # back as a float, primitives out of order
    assert back.to_json() == read.to_json()
    second = folder / "second.json"
    write_primitives(back, second)
    # ... and what equality of values misses: 1 against 1.0, -0.0 against 0.0, key order
    assert second.read_bytes() == first.read_bytes()
    # The inliers as arrays, as the document holds them (to_json writes them as ranges)
    for mine, theirs in zip(back.primitives, read.primitives):
        assert mine.inlier_indices.dtype == np.int64 and np.array_equal(mine.inlier_indices, theirs.inlier_indices)
    check_columns(kb.primitives(scene), read)
    check_columns(sparql_only(kb).primitives(scene), read)
    # The generic SPARQL read, which the remote store uses, gives the same document as the tables
    assert sparql_only(kb).document(scene).to_json() == back.to_json()


@settings(max_examples=100)
@given(documents())
def test_a_document_survives_the_kb_in_memory(document):
    with tempfile.TemporaryDirectory() as folder, KnowledgeBase.open() as kb:
        round_trip(kb, document, Path(folder))
        # With one scene in the KB, no scene needs naming
        assert kb.document().to_json() == kb.document(str(scene_iri(scene_key(document)))).to_json()


@settings(max_examples=20)
@given(documents())
def test_a_document_survives_a_kb_file_closed_and_opened_again(document):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "kb.sqlite"
        with KnowledgeBase.open(path) as kb:
            scene = kb.assert_primitives(document)
        with KnowledgeBase.open(path) as kb:  # committed, and read by another connection
            assert kb.document(scene).to_json() == document.to_json()
            round_trip(kb, document, Path(folder))
