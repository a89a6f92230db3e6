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
    assert shipped["$id"] == "https://w3id.org/wba-rules/schema/primitives/1"
    assert shipped["properties"]["format_version"] == {"const": 1}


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
    (_set(("world_from_input",), np.diag([2.0, 1, 1, 1]).tolist()), "world_from_input: not a rigid transform"),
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
    (_set(("primitives", 0, "segment"), 10**30), "primitives[0].segment: integer out of range"),
    (_set(("sensor_position",), "here"), "sensor_position: expected a list, got 'here'"),
    (_set(("frame", "method"), "guess"), "frame.method: unknown value 'guess'; expected one of auto, vector, pose"),
    (_drop(("primitives",)), "missing key 'primitives'"),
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
