"""Damaged queries and updates: a result or a one-line QueryError, never another exception, and the KB unchanged.

Each example query and update is damaged (tokens replaced, dropped or repeated, characters
flipped, truncated) and run through the CLI against a KB file. Whatever the damage, the
command exits 0 or 2 with one line on stderr; a query (a read) leaves the KB's rows exactly
as they were, and a failed update does too.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import sqlite3

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import REPO
from tests.helpers import synthetic_document
from wba_rules.cli.main import main
from wba_rules.perception.records import write_primitives

QUERIES = sorted((REPO / "examples" / "queries").glob("*.rq"))
UPDATES = ['DELETE { ?p wba:rms ?r } WHERE { ?p wba:primitiveId ?id ; wba:rms ?r FILTER(?id = "P001") }',
           'INSERT DATA { wbad:note a wba:Scene ; rdfs:label "a note" }',
           "DELETE WHERE { ?h wba:hasStatus wba:rejected ; ?p ?o }"]
_TOKENS = ["?x", "?min_area", "$p", "<>", "<http://a b>", "<file:///etc/passwd>", "wbad:", "wba:Nope", "nope:x",
           '"', '"""', "'", "\\", "#", "{", "}", "(", ")", ".", ";", ",", "FILTER", "OPTIONAL", "UNION", "MINUS",
           "GRAPH ?g", "SERVICE <http://x>", "FROM <x>", "LOAD <http://x>", "BIND(1/0 AS ?z)", "VALUES ?x { 1 }",
           "SELECT", "ASK", "CONSTRUCT", "DESCRIBE", "WHERE", "LIMIT -1", "OFFSET 99999999999999999999", "1e99999",
           "NaN", "\x00", "\u202e", "é", "*", "+", "/", "^^xsd:double", "@en", "COUNT(*)", "GROUP BY ?x"]
# FUZZ_EXAMPLES=N searches longer (1,200 of each pass).
EXAMPLES = {kind: int(os.environ.get("FUZZ_EXAMPLES", default)) for kind, default in (("query", 150), ("update", 100))}
_WORD = re.compile(r"[ \t]+")  # lines stay lines, so a # comment ends where it did


def _rows(path) -> str:
    with contextlib.closing(sqlite3.connect(path)) as db:
        return hashlib.sha256("\n".join(line for line in db.iterdump() if "sqlite_stat" not in line).encode()).hexdigest()


@pytest.fixture(scope="module")
def kb_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("queryfuzz")
    primitives = folder / "p.json"
    write_primitives(synthetic_document(1), primitives)
    path = folder / "kb.sqlite"
    assert main(["-q", "kb", "assert", str(primitives), "--kb", str(path)]) == 0
    assert main(["-q", "derive", "--kb", str(path), "--ruleset", str(REPO / "rulesets" / "armar3.yaml")]) == 0
    return path


@st.composite
def damaged(draw, texts: list[str]) -> str:
    words = _WORD.split(draw(st.sampled_from(texts)))
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, max(0, len(words) - 1)))
        action = draw(st.sampled_from(["replace", "drop", "insert", "repeat", "flip", "truncate"]))
        if action == "replace" and words:
            words[at] = draw(st.sampled_from(_TOKENS))
        elif action == "drop" and words:
            del words[at]
        elif action == "insert":
            words.insert(at, draw(st.sampled_from(_TOKENS)))
        elif action == "repeat" and words:
            words.insert(at, words[at])
        elif action == "flip" and words and words[at]:
            k = draw(st.integers(0, len(words[at]) - 1))
            words[at] = words[at][:k] + chr(ord(words[at][k]) ^ draw(st.integers(1, 127))) + words[at][k + 1:]
        elif action == "truncate":
            words = words[:at]
    return " ".join(words)


def _one_line_or_nothing(capsys) -> None:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and (not err or err.startswith("wba: ")), err
    assert "Traceback" not in err


@settings(max_examples=EXAMPLES["query"], database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=damaged([q.read_text(encoding="utf-8") for q in QUERIES]),
       bind=st.sampled_from([[], ["--bind", "min_area=0.1"], ["--bind", "primitive=P001"], ["--bind", "x=<a b>"]]))
def test_a_damaged_query_is_answered_or_refused_and_never_writes(kb_file, capsys, text, bind):
    before = _rows(kb_file)
    code = main(["query", text, *bind, "--kb", str(kb_file), "--format", "json"])
    assert code in (0, 2)
    _one_line_or_nothing(capsys)
    assert _rows(kb_file) == before


@settings(max_examples=EXAMPLES["update"], database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=damaged(UPDATES))
def test_a_damaged_update_that_fails_changes_nothing(kb_file, capsys, text):
    before = _rows(kb_file)
    code = main(["update", text, "--kb", str(kb_file)])
    assert code in (0, 2)
    _one_line_or_nothing(capsys)
    if code == 2:
        assert _rows(kb_file) == before
