"""Damaged documents: the primitives and hypotheses JSON readers and the ruleset loader give a
valid result or their typed WbaError, and nothing else.

Each starts from a small valid file made here and reads it after random damage: a value
replaced by random JSON (or YAML), a key or item dropped, a number negated, made NaN, infinite
or huge, a string given quotes and angle brackets, nesting added, the text truncated, bytes
flipped. A document that is accepted must also be usable: the engine derives from it (a
ruleset, or primitives) without an exception.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import warnings

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import REPO
from wba_rules.errors import FormatError, RulesetError, WbaWarning
from wba_rules.perception.primitive import Primitive
from wba_rules.perception.records import PrimitivesDocument, read_primitives, write_primitives
from wba_rules.rules import derive, hypotheses_document, load_ruleset, read_hypotheses

# A few seconds per run; FUZZ_EXAMPLES=2000 searches longer (the same examples, extended).
FUZZ = settings(database=None, derandomize=True, deadline=None, max_examples=int(os.environ.get("FUZZ_EXAMPLES", 120)),
                suppress_health_check=[HealthCheck.too_slow])

_UNIT = (0.0, 0.0, 1.0)
_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _primitive(kind: str, k: int, **model) -> Primitive:
    return Primitive(id=f"P{k:03d}", type=kind, area=0.05 * (k + 1), centroid=(0.1 * k, 0.2, 0.7),
                     extent=(0.3, 0.2, 0.01), extent_axes=_AXES, inlier_count=4,
                     inlier_indices=np.array([3, 4, 5, 9], dtype=np.int64), rms=0.002, coverage=0.6, segment=k, **model)


DOCUMENT = PrimitivesDocument(
    primitives=(_primitive("plane", 0, normal=_UNIT, offset=-0.7),
                _primitive("cylinder", 1, point=(0.3, 0.1, 0.8), axis=_UNIT, radius=0.03, length=0.12),
                _primitive("sphere", 2, center=(0.5, 0.0, 0.75), radius=0.05)),
    source={"path": "scene.pcd", "points": 100, "valid_points": 90, "width": None, "height": None, "units": "m"},
    world_from_input=np.eye(4), frame={"method": "vector", "up_in_input": [0.0, 0.0, 1.0], "detail": "given"},
    sensor_position=(0.0, 0.0, 1.5), parameters={"voxel_size_m": 0.005, "shapes": "plane,cylinder,sphere"},
    seed=0, voxels=40, skipped_segments=({"segment": 3, "points": 7, "reason": "too few points"},),
    generator="wba-rules test")
ARMAR = load_ruleset(REPO / "rulesets" / "armar3.yaml")
HYPOTHESES = hypotheses_document(derive(ARMAR, DOCUMENT), "scene.json", generated_at="2026-01-01T00:00:00+00:00")
SPARQL_HYPOTHESES = {**{k: v for k, v in HYPOTHESES.items() if k != "hypotheses"}, "engine": "sparql",
                     "hypotheses": [{k: r[k] for k in ("iri", "primitive", "rule", "affordance", "confidence")}
                                    for r in HYPOTHESES["hypotheses"]]}
assert HYPOTHESES["hypotheses"], "the seed document must give hypotheses to damage"

# Values chosen to hit the edges: signs, zero, non-finite, beyond int64 and float, IRI breakers.
_EDGE_NUMBERS = [0, -1, -0.1, 1e-300, 1e308, 10**30, 2**63, -2**63 - 1, math.nan, math.inf, -math.inf, True, 0.5]
_HOSTILE_TEXT = ['P 0 "> <x', "<script>", "\"'", "", " ", "../../etc/passwd", "a" * 300, "\u0000", "\ud800",
                 "wba-rules/primitives", "wba-rules/hypotheses", "plane", "cylinder", "Grasp"]
_json = st.recursive(st.none() | st.booleans() | st.sampled_from(_EDGE_NUMBERS) | st.integers() | st.floats()
                     | st.sampled_from(_HOSTILE_TEXT) | st.text(max_size=8),
                     lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                                  max_size=4), max_leaves=12)


def _paths(value, where=()):
    """Every place in a JSON tree, as a path of keys and indices."""
    yield where
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*where, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*where, i))


def _mutate(data, path, kind, replacement):
    """``data`` with one change at ``path``; the tree is copied, the seed is never touched."""
    data = json.loads(json.dumps(data))
    if not path:
        return replacement if kind == "replace" else data
    *parents, last = path
    node = data
    for key in parents:
        node = node[key]
    value = node[last]
    if kind == "drop":
        del node[last]
    elif kind == "negate" and isinstance(value, (int, float)) and not isinstance(value, bool):
        node[last] = -value if value else -1
    elif kind == "nest":
        node[last] = [[[value]]]
    elif kind == "stringify":
        node[last] = str(value)
    else:
        node[last] = replacement
    return data


@st.composite
def damaged_json(draw, seed):
    data = seed
    for _ in range(draw(st.integers(1, 3))):
        places = list(_paths(data))
        path = places[draw(st.integers(0, len(places) - 1))]
        kind = draw(st.sampled_from(["replace", "replace", "drop", "negate", "nest", "stringify"]))
        data = _mutate(data, path, kind, draw(_json))
    text = json.dumps(data, indent=1)  # NaN and Infinity are written as JSON's readers meet them
    text = _damage_text(draw, text)
    return text


def _damage_text(draw, text: str) -> str:
    damage = draw(st.sampled_from(["none"] * 4 + ["truncate", "flip", "insert"]))  # most damage parses
    raw = text.encode("utf-8", "surrogatepass")
    if damage == "truncate":
        raw = raw[:draw(st.integers(0, len(raw)))]
    elif damage == "flip" and raw:
        at = draw(st.integers(0, len(raw) - 1))
        raw = raw[:at] + bytes([raw[at] ^ draw(st.integers(1, 255))]) + raw[at + 1:]
    elif damage == "insert":
        at = draw(st.integers(0, len(raw)))
        inserted = draw(st.sampled_from([b'"', b"<", b">", b"[", b"{", b"-", b"\xff", b"1e999", b"NaN"]))
        raw = raw[:at] + inserted + raw[at:]
    return raw.decode("utf-8", "surrogateescape")


def _write(folder, name: str, text: str):
    path = folder / name
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    return path


def _one_line(error: Exception, path) -> None:
    message = str(error)
    assert len(message.splitlines()) == 1 and message.startswith(str(path)), message


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def test_the_seeds_are_valid(folder):
    path = folder / "seed.json"
    write_primitives(DOCUMENT, path)
    assert read_primitives(path) == DOCUMENT
    for name, document in (("h.json", HYPOTHESES), ("s.json", SPARQL_HYPOTHESES)):
        assert read_hypotheses(_write(folder, name, json.dumps(document))) == document


@FUZZ
@given(st.data())
def test_primitives_reader(folder, data):
    text = data.draw(damaged_json(DOCUMENT.to_json()))
    path = _write(folder, "p.json", text)
    try:
        document = read_primitives(path)
    except FormatError as exc:
        _one_line(exc, path)
        return
    derive(ARMAR, document).records()  # accepted means usable


@FUZZ
@given(st.data(), st.sampled_from([HYPOTHESES, SPARQL_HYPOTHESES]))
def test_hypotheses_reader(folder, data, seed):
    path = _write(folder, "h.json", data.draw(damaged_json(seed)))
    try:
        document = read_hypotheses(path)
    except FormatError as exc:
        _one_line(exc, path)
        return
    assert all(0 <= h["confidence"] <= 1 for h in document["hypotheses"])


# YAML: values written as a ruleset author (or an attacker) might.
_YAML_VALUES = [".nan", ".inf", "-.inf", "-1", "0", "1e400", "!!python/object/apply:os.system [ls]",
                "!!python/name:os.system", "!!binary aGVsbG8=", "!!set {a, b}", '"bad rule \\"> <x"', "[1, 2]",
                "{a: 1}", "~", "yes", "10**10**10", "0x1F", "2001-12-14", "*nowhere", "&anchor 1", "'", "[[[[[[",
                "hand_span * 1000", "hand_span / 0", "sqrt(-1)", "lambda_1 ** 0.5", "__import__('os')", "1" * 5000,
                "{value: 0.54, plausible: false}", "{value: .nan, plausible: false}", "{plausible: maybe}"]


@st.composite
def damaged_yaml(draw, text: str):
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(lines) - 1))
        line = lines[at]
        kind = draw(st.sampled_from(["value", "value", "drop", "indent", "key"]))
        if kind == "value" and ":" in line:
            key, _, _ = line.partition(":")
            lines[at] = f"{key}: {draw(st.sampled_from(_YAML_VALUES))}"
        elif kind == "drop":
            del lines[at]
            lines = lines or [""]
        elif kind == "indent":
            lines[at] = " " * draw(st.integers(0, 5)) + line.lstrip()
        elif kind == "key" and ":" in line:
            _, _, value = line.partition(":")
            indent = len(line) - len(line.lstrip())
            lines[at] = " " * indent + draw(st.sampled_from(['bad rule "> <x', "Bad-Type", "9", "hand_spam", "<<",
                                                             "rules", "body", "enabled"])) + ":" + value
    return _damage_text(draw, "\n".join(lines) + "\n")


@st.composite
def damaged_yaml_tree(draw, text: str):
    tree = yaml.safe_load(text)
    for _ in range(draw(st.integers(1, 3))):
        places = list(_paths(tree))
        path = places[draw(st.integers(0, len(places) - 1))]
        kind = draw(st.sampled_from(["replace", "drop", "negate", "nest", "stringify"]))
        tree = _mutate(tree, path, kind, draw(_json))
    return yaml.safe_dump(tree, allow_unicode=True)


RULESETS = REPO / "rulesets"
CHILD = (RULESETS / "armar3.yaml").read_text()
BASE = (RULESETS / "base.yaml").read_text()


def _load(path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an unexpected warning is a failure too ...
        warnings.simplefilter("ignore", WbaWarning)  # ... but plausibility warnings are the design
        try:
            ruleset = load_ruleset(path)
        except RulesetError as exc:
            assert all(len(p.splitlines()) == 1 for p in exc.problems), exc.problems
            assert all(p.startswith(str(path.parent)) for p in exc.problems), exc.problems
            return
    derive(ruleset, DOCUMENT).records()  # accepted means usable


@pytest.fixture(scope="module")
def ruleset_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rulesets")
    shutil.copy(RULESETS / "base.yaml", folder / "base.yaml")
    return folder


@FUZZ
@given(st.data())
def test_ruleset_loader_on_a_damaged_child(ruleset_folder, data):
    _load(_write(ruleset_folder, "child.yaml", data.draw(damaged_yaml(CHILD))))


@FUZZ
@given(st.data())
def test_ruleset_loader_on_a_damaged_base(ruleset_folder, data):
    folder = ruleset_folder / "damaged"
    folder.mkdir(exist_ok=True)
    text = data.draw(st.one_of(damaged_yaml(BASE), damaged_yaml_tree(BASE)))
    _write(folder, "base.yaml", text)
    _load(_write(folder, "child.yaml", CHILD))
