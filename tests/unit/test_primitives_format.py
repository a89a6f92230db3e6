"""The primitives JSON: its published schema, and every read document checked against it and for geometry."""

from __future__ import annotations

import copy
import json
import re

import jsonschema
import numpy as np
import pytest

from tests.conftest import REPO
from tests.helpers import random_document, synthetic_document
from wba_rules.cli.main import main
from wba_rules.errors import FormatError
from wba_rules.perception.primitive import MODEL_KEYS
from wba_rules.perception.records import SCHEMA_FILE, read_primitives, write_primitives
from wba_rules.perception.records_schema import primitives_schema

ARMAR = str(REPO / "rulesets" / "armar3.yaml")


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    """A valid document as written: records 0, 1, 2 are a plane, a cylinder and a sphere."""
    path = tmp_path_factory.mktemp("valid") / "p.json"
    write_primitives(random_document(5, 6), path)
    data = json.loads(path.read_text())
    assert [r["type"] for r in data["primitives"][:3]] == ["plane", "cylinder", "sphere"]
    return data


def _read(tmp_path, data=None, text=None):
    path = tmp_path / "primitives.json"
    path.write_text(text if text is not None else json.dumps(data))
    return read_primitives(path)


def test_the_shipped_schema_is_published_versioned_and_generated():
    shipped = json.loads(SCHEMA_FILE.read_text())
    assert shipped == primitives_schema()  # regenerate with: wba rules schema primitives -o <SCHEMA_FILE>
    jsonschema.Draft202012Validator.check_schema(shipped)
    assert shipped["$id"] == "https://w3id.org/wba-rules/schema/primitives/3"
    assert shipped["properties"]["format_version"] == {"enum": [1, 2, 3]}


def test_what_extraction_writes_follows_the_schema_key_for_key():
    document = synthetic_document(0).to_json()
    jsonschema.validate(document, json.loads(SCHEMA_FILE.read_text()))  # jsonschema itself, not the reader
    defs = primitives_schema()["$defs"]
    for record in document["primitives"]:
        assert set(record) == set(defs[record["type"]]["properties"])
    assert {r["type"] for r in document["primitives"]} == set(MODEL_KEYS)


def _set(path, value):
    def change(data):
        *parents, last = path
        node = data
        for key in parents:
            node = node[key]
        node[last] = value
    return change


def _drop(path):
    def change(data):
        *parents, last = path
        node = data
        for key in parents:
            node = node[key]
        del node[last]
    return change


# Each expected message is the documented constraint, with the JSON path of the value.
@pytest.mark.parametrize("change, expected", [
    (_set(("world_from_input",), [[1, 2], [3]]), "world_from_input: expected 4 items, got 2"),
    (_set(("world_from_input",), [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 1]]),
     "world_from_input: expected 4 items, got 5"),
    (_set(("world_from_input",), np.diag([2.0, 1, 1, 1]).tolist()), "world_from_input: not a rigid transform (a "
                                                                     "rotation and a translation, last row [0, 0, 0, "
                                                                     "1])"),
    (_set(("world_from_input",), np.diag([-1.0, 1, 1, 1]).tolist()), "world_from_input: not a rigid transform"),
    (_set(("primitives", 1, "radius"), -0.1), "primitives[1].radius: must be > 0, got -0.1"),
    (_set(("primitives", 2, "radius"), 0), "primitives[2].radius: must be > 0, got 0"),
    (_set(("primitives", 0, "area"), -1.5), "primitives[0].area: must be >= 0, got -1.5"),
    (_set(("primitives", 0, "coverage"), 1.5), "primitives[0].coverage: must be <= 1, got 1.5"),
    (_set(("primitives", 0, "normal"), [0, 0, 0]), "primitives[0].normal: must be a unit vector, got length 0"),
    (_set(("primitives", 1, "axis"), [0, 0, 2]), "primitives[1].axis: must be a unit vector, got length 2"),
    (_set(("primitives", 1, "axis"), [0, 1]), "primitives[1].axis: expected 3 items, got 2"),
    (_set(("primitives", 2, "extent_axes", 1), [1, 0, 0]), "primitives[2].extent_axes: the three axes must be "
                                                           "orthogonal"),
    (_set(("primitives", 2, "extent"), [0.1, 0.2, 0.05]), "primitives[2].extent: must be longest first"),
    (_set(("primitives", 0, "inlier_indices"), [[5, 3]]), "primitives[0].inlier_indices[0]: a range is "
                                                          "[start, stop) with start < stop, got [5, 3]"),
    (_set(("primitives", 0, "inlier_indices"), [[-5, 3]]), "primitives[0].inlier_indices[0][0]: must be >= 0, got -5"),
    (_set(("primitives", 0, "inlier_indices"), [[0, 5], [3, 8]]), "primitives[0].inlier_indices[1]: ranges must "
                                                                  "increase without overlapping"),
    (_set(("primitives", 0, "inlier_indices"), [[0, 10**12]]), "primitives[0].inlier_indices: more than"),
    (lambda data: (_set(("source",), {"path": "x.pcd", "points": 10})(data),
                   _set(("primitives", 0, "inlier_indices"), [[0, 4], [8, 11]])(data)),
     "primitives[0].inlier_indices[1]: [8, 11) runs past the 10 points of source.points"),
    (_set(("primitives", 0, "inlier_indices"), [[0, 1.5]]), "primitives[0].inlier_indices[0][1]: expected an "
                                                            "integer, got 1.5"),
    (_set(("primitives", 0, "id"), 'P 0 "> <x'), "primitives[0].id: must match ^[A-Za-z0-9_.-]+$, got 'P 0 \"> <x'"),
    (_set(("primitives", 3, "id"), "R00000"), "primitives[3]: duplicate id 'R00000'"),
    (_set(("primitives", 0, "radius"), 0.1), "primitives[0]: unknown key 'radius'"),
    (_drop(("primitives", 1, "length")), "primitives[1]: missing key 'length'"),
    (_set(("primitives", 0, "rms"), True), "primitives[0].rms: expected a number, got True"),
    (_set(("primitives", 0, "expected_rms"), -0.001), "primitives[0].expected_rms: must be >= 0, got -0.001"),
    (_drop(("primitives", 2, "expected_rms")), "primitives[2]: 'expected_rms' is required in format_version 3"),
    (lambda data: (_set(("format_version",), 2)(data), _drop(("primitives", 2, "expected_rms"))(data)),
     "primitives[2]: 'expected_rms' is required in format_version 2"),
    (_set(("format_version",), 1), "primitives[0]: 'expected_rms' is not a key of format_version 1 (it came with "
                                   "version 2)"),
    (_set(("format_version",), 4), "format_version 4 is not supported (this is wba-rules reading version 3; "
                                   "upgrade wba-rules for newer files)"),
    (_set(("primitives", 0, "grasp_points"), [{"position": [0, 0, 1], "approach": [0, 0, 2]}]),
     "primitives[0].grasp_points[0].approach: must be a unit vector, got length 2"),
    (_set(("primitives", 1, "grasp_points"), [{"position": [0, 0, 1], "approach": [1, 0, 0]},
                                                    {"position": [0, 0], "approach": [1, 0, 0]}]),
     "primitives[1].grasp_points[1].position: expected 3 items, got 2"),
    (_set(("primitives", 1, "grasp_points"), [{"position": [0, 0, 1]}]),
     "primitives[1].grasp_points[0]: missing key 'approach'"),
    (_set(("primitives", 2, "grasp_points"), [{"position": [0, 0, 1], "approach": [1, 0, 0], "width": 0.1}]),
     "primitives[2].grasp_points[0]: unknown key 'width'"),
    (_set(("primitives", 2, "grasp_points"), {"position": [0, 0, 1], "approach": [1, 0, 0]}),
     "primitives[2].grasp_points: expected a list"),
    (lambda data: (_set(("format_version",), 2)(data),
                   _set(("primitives", 0, "grasp_points"), [{"position": [0, 0, 1], "approach": [1, 0, 0]}])(data)),
     "primitives[0]: 'grasp_points' is not a key of format_version 2 (it came with version 3)"),
    (_set(("primitives", 0, "segment"), 10**30), "primitives[0].segment: integer out of range"),
    (_set(("sensor_position",), "here"), "sensor_position: expected a list, got 'here'"),
    (_set(("frame", "method"), "guess"), "frame.method: unknown value 'guess'; expected one of auto, vector, pose"),
    (_drop(("primitives",)), "missing key 'primitives'"),
    # The reader skips the schema for ranges that look plain (for speed): each way of not being plain
    # must still reach the schema's message, not a crash.
    (_set(("primitives", 0, "inlier_indices"), [[3, 3]]), "primitives[0].inlier_indices[0]: a range is "
                                                          "[start, stop) with start < stop, got [3, 3]"),
    (_set(("primitives", 0, "inlier_indices"), [[0, 1, 2]]), "primitives[0].inlier_indices[0]: expected 2 items, "
                                                             "got 3"),
    (_set(("primitives", 0, "inlier_indices"), [{"a": 1, "b": 2}]), "primitives[0].inlier_indices[0]: expected a "
                                                                    "list"),
    (_set(("primitives", 0, "inlier_indices"), [[0, 2**63]]), "primitives[0].inlier_indices[0][1]: integer out of "
                                                              "range"),
    (_set(("primitives", 0, "inlier_indices"), [[2**63, 2**63 + 1]]), "primitives[0].inlier_indices[0][0]: integer "
                                                                      "out of range"),
    (_set(("primitives", 0, "inlier_indices"), [[2**63, 5]]), "primitives[0].inlier_indices[0][0]: integer out of "
                                                              "range"),
    (_set(("primitives", 0), [1, 2]), "primitives[0]: expected an object, got [1, 2]"),
    (_set(("primitives", 2, "extent_axes", 0), [2, 0, 0]), "primitives[2].extent_axes[0]: must be a unit vector, "
                                                           "got length 2"),
    # The bound is on the whole file: two records of 6 x 10^7 each exceed it, neither alone does.
    (lambda data: (_set(("primitives", 0, "inlier_indices"), [[0, 60_000_000]])(data),
                   _set(("primitives", 1, "inlier_indices"), [[5, 60_000_005]])(data)),
     "primitives[1].inlier_indices: more than 100000000 inliers in the file"),
])
def test_each_bad_value_is_refused_with_its_json_path(tmp_path, valid, change, expected):
    data = copy.deepcopy(valid)
    change(data)
    with pytest.raises(FormatError) as caught:
        _read(tmp_path, data)
    assert str(caught.value).startswith(f"{tmp_path / 'primitives.json'}: {expected}"), str(caught.value)


@pytest.mark.parametrize("literal, value", [("NaN", "nan"), ("Infinity", "inf"), ("1e400", "inf")])
def test_non_finite_numbers_are_refused_where_they_are(tmp_path, valid, literal, value):
    text = json.dumps(valid).replace(f'"rms": {json.dumps(valid["primitives"][2]["rms"])}', f'"rms": {literal}', 1)
    with pytest.raises(FormatError, match=re.escape(f"primitives[2].rms: must be a finite number, got {value}")):
        _read(tmp_path, text=text)


@pytest.mark.parametrize("depth", [40, 900, 100_000])
def test_deep_nesting_is_refused_not_a_recursion_error(tmp_path, valid, depth):
    text = json.dumps({**valid, "world_from_input": None}).replace("null", "[" * depth + "]" * depth, 1)
    with pytest.raises(FormatError, match="nested too deeply"):
        _read(tmp_path, text=text)


def test_a_refused_file_stores_nothing_and_derives_nothing(tmp_path, valid, capsys):
    good = tmp_path / "good.json"
    good.write_text(json.dumps(valid))
    bad = copy.deepcopy(valid)
    bad["primitives"][1]["radius"] = -0.1  # a negative-radius cylinder used to get Grasp
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    kb = tmp_path / "kb.sqlite"
    assert main(["kb", "assert", str(good), str(tmp_path / "bad.json"), "--kb", str(kb)]) == 2
    assert not kb.exists()
    assert main(["derive", str(tmp_path / "bad.json"), "--ruleset", ARMAR]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"wba: error: {tmp_path / 'bad.json'}: primitives[1].radius: must be > 0, got -0.1"] * 2


# Values at the edge of each constraint that the format allows (the documented constraint, not the code,
# says which side of the edge they are on).
@pytest.mark.parametrize("change", [
    pytest.param(lambda data: (_set(("source",), {"path": "x.pcd", "points": 10})(data),
                               _set(("primitives", 0, "inlier_indices"), [[0, 4], [8, 10]])(data)),
                 id="a range ending at source.points"),
    pytest.param(_set(("primitives", 0, "inlier_indices"), [[0, 3], [3, 5]]), id="adjacent ranges"),
    pytest.param(_set(("primitives", 0, "inlier_indices"), [[0, 1]]), id="one index"),
    pytest.param(_set(("primitives", 0, "inlier_indices"), []), id="no indices"),
    pytest.param(_set(("primitives", 2, "extent"), [0.2, 0.2, 0.2]), id="equal extents"),
    # Three significant digits, as a hand-edited file holds them (UNIT_TOLERANCE = 1e-3).
    pytest.param(_set(("world_from_input",), [[0.866, -0.5, 0, 1], [0.5, 0.866, 0, 2], [0, 0, 1, 3],
                                              [0, 0, 0.0004, 1.0004]]), id="a rotation to three digits"),
    pytest.param(_set(("primitives", 2, "extent_axes"), [[0.866, -0.5, 0], [0.5, 0.866, 0], [0, 0, 1]]),
                 id="extent axes to three digits"),
    pytest.param(_set(("primitives", 0, "normal"), [0, 0.6, 0.8009]), id="a normal of length 1.0007"),
])
def test_values_at_the_edge_of_a_constraint_are_accepted(tmp_path, valid, change):
    data = copy.deepcopy(valid)
    change(data)
    document = _read(tmp_path, data)
    record = data["primitives"][0]
    expected = [i for start, stop in record["inlier_indices"] for i in range(start, stop)]
    indices = document.primitives[0].inlier_indices
    assert indices.dtype == np.int64 and indices.tolist() == expected


def test_optional_keys_left_out_read_as_their_documented_defaults(tmp_path, valid):
    data = {key: valid[key] for key in ("format", "format_version", "world_from_input", "sensor_position",
                                        "primitives")}  # the schema's required keys only
    document = _read(tmp_path, data)
    assert (document.source, document.frame, document.parameters) == ({}, {}, {})
    assert (document.seed, document.voxels, document.skipped_segments, document.generator) == (None, 0, (), "")
    assert len(document.primitives) == len(valid["primitives"])


def test_a_version_1_file_reads_with_no_expected_noise_and_is_written_as_version_3(tmp_path, valid):
    data = copy.deepcopy(valid)
    data["format_version"] = 1
    for record in data["primitives"]:
        del record["expected_rms"]  # version 1 had no such key
    document = _read(tmp_path, data)
    assert [p.expected_rms for p in document.primitives] == [0.0] * len(valid["primitives"])
    assert [p.rms for p in document.primitives] == [r["rms"] for r in valid["primitives"]]
    again = document.to_json()
    assert again["format_version"] == 3 and {r["expected_rms"] for r in again["primitives"]} == {0.0}


def test_a_version_2_file_reads_without_grasp_points_and_is_written_as_version_3_without_them(tmp_path):
    data = synthetic_document(0).to_json()
    assert all(r["grasp_points"] for r in data["primitives"])  # what extraction writes now
    data["format_version"] = 2
    for record in data["primitives"]:
        del record["grasp_points"]  # version 2 had no such key
    document = _read(tmp_path, data)
    assert all(p.grasp_points == () for p in document.primitives)
    again = document.to_json()
    assert again["format_version"] == 3 and not any("grasp_points" in r for r in again["primitives"])


def test_grasp_points_read_back_exactly_and_an_empty_list_reads_as_none(tmp_path, valid):
    data = copy.deepcopy(valid)
    grasps = [{"position": [0.1, -0.0, 5e-324], "approach": [0.6, 0.8, 0.0]}, {"position": [1, 2, 3],
                                                                             "approach": [0, 0, -1]}]
    data["primitives"][0]["grasp_points"] = grasps
    data["primitives"][1]["grasp_points"] = []
    document = _read(tmp_path, data)
    first = document.primitives[0].grasp_points
    assert [g.position for g in first] == [(0.1, -0.0, 5e-324), (1.0, 2.0, 3.0)]
    assert [g.approach for g in first] == [(0.6, 0.8, 0.0), (0.0, 0.0, -1.0)]
    assert document.primitives[1].grasp_points == ()
    again = document.to_json()["primitives"]
    assert again[0]["grasp_points"] == grasps and "grasp_points" not in again[1]
    write_primitives(document, tmp_path / "again.json")
    assert read_primitives(tmp_path / "again.json") == document


def test_an_integer_transform_is_read_as_floats_and_written_as_floats(tmp_path, valid):
    data = {**copy.deepcopy(valid), "world_from_input": [[1, 0, 0, 5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}
    document = _read(tmp_path, data)
    assert document.world_from_input.dtype == np.float64
    write_primitives(document, tmp_path / "again.json")
    assert json.loads((tmp_path / "again.json").read_text())["world_from_input"][0] == [1.0, 0.0, 0.0, 5.0]


def test_documents_are_equal_exactly_when_their_json_is(tmp_path, valid):
    first, same = _read(tmp_path, valid), _read(tmp_path, copy.deepcopy(valid))
    changed = copy.deepcopy(valid)
    changed["primitives"][0]["rms"] += 1e-9
    assert first == same
    assert first != _read(tmp_path, changed)
    assert first != valid  # a dict with the same content is not a document
    with pytest.raises(TypeError):
        hash(first)


@pytest.fixture(scope="module")
def extraction():
    from wba_rules import extract_primitives
    from wba_rules.input import cloud_from_array, world_frame
    from wba_rules.perception.synthetic import make_scene

    scene = make_scene(1, noise_m=0.002, spacing_m=0.02)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor, source="scene.xyz")
    return extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=3)


def test_an_extraction_is_written_with_everything_it_records(tmp_path, extraction):
    import dataclasses

    from wba_rules import __version__
    from wba_rules.perception.extraction import SkippedSegment

    extraction = dataclasses.replace(extraction, skipped_segments=(SkippedSegment(4, 17, "fewer points than "
                                                                                          "min_points"),))
    write_primitives(extraction, tmp_path / "direct.json")  # an Extraction, not a document
    data = json.loads((tmp_path / "direct.json").read_text())
    assert data["seed"] == 3 and extraction.seed == 3
    assert data["skipped_segments"] == [{"segment": 4, "points": 17, "reason": "fewer points than min_points"}]
    assert data["generator"] == f"wba-rules {__version__}"
    assert data["source"]["path"] == "scene.xyz" and data["source"]["points"] == len(extraction.cloud.points)
    assert [r["id"] for r in data["primitives"]] == [p.id for p in extraction.primitives]
    assert read_primitives(tmp_path / "direct.json").to_json() == data
