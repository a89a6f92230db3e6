"""A real extraction survives the KB byte for byte: wba extract -> kb assert -> kb primitives, embedded and
through an Oxigraph server, on the bundled TUM office frame (a depth image: organized 640x480, long inlier
ranges; planes, cylinders and the globe, a sphere)."""

from __future__ import annotations

import json

import pytest

from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.oxigraph import serve
from wba_rules.perception.records import read_primitives

pytestmark = pytest.mark.realdata


@pytest.fixture(scope="module")
def extracted(tmp_path_factory, data_dir):
    path = tmp_path_factory.mktemp("real") / "office.json"
    assert main(["-q", "extract", str(data_dir / "tum-nyu-sun" / "TUM_depth.png"), "--intrinsics", "525,525,319.5,239.5",
                 "--depth-encoding", "tum", "-o", str(path)]) == 0
    return path


def test_the_extraction_is_all_there_is_to_check(extracted):
    # What makes this file a test of every field: an organized cloud, the frame found by 'auto',
    # every parameter, primitives of every type (each has fields of its own) from several segments,
    # and inliers that are many ranges.
    data = json.loads(extracted.read_text())
    assert data["source"]["width"] == 640 and data["source"]["height"] == 480 and data["frame"]["method"] == "auto"
    assert data["frame"]["detail"] and len(data["parameters"]) > 10 and data["seed"] == 0
    assert max(len(r["inlier_indices"]) for r in data["primitives"]) > 100
    assert len({r["segment"] for r in data["primitives"]}) > 1 and len(data["primitives"]) >= 10
    assert {r["type"] for r in data["primitives"]} == {"plane", "cylinder", "sphere"}


def test_a_real_extraction_comes_back_byte_for_byte_from_a_kb_file(extracted, tmp_path):
    kb = tmp_path / "kb.sqlite"
    assert main(["-q", "kb", "assert", str(extracted), "--kb", str(kb)]) == 0
    assert main(["kb", "primitives", "--kb", str(kb), "-o", str(tmp_path / "back.json")]) == 0
    assert (tmp_path / "back.json").read_bytes() == extracted.read_bytes()
    with KnowledgeBase.open(kb) as store:
        from tests.property.test_kb_document_round_trip import check_columns

        check_columns(store.primitives(), read_primitives(extracted))
        conforms, report = store.validate()
        assert conforms, report


def test_a_real_extraction_comes_back_byte_for_byte_from_oxigraph(extracted, tmp_path):
    with serve(tmp_path / "oxigraph") as url:
        assert main(["-q", "kb", "assert", str(extracted), "--endpoint", url]) == 0
        assert main(["kb", "primitives", "--endpoint", url, "-o", str(tmp_path / "back.json")]) == 0
    assert (tmp_path / "back.json").read_bytes() == extracted.read_bytes()
