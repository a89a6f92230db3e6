"""Every -o of the command line: checked before any work, one-line errors, nothing half-done."""

from __future__ import annotations

import json
import os
import stat
import threading

import pytest

from tests.conftest import REPO
from tests.helpers import random_document
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.perception.records import write_primitives

ARMAR = str(REPO / "rulesets" / "armar3.yaml")


@pytest.fixture
def inputs(tmp_path):
    primitives = tmp_path / "p.json"
    write_primitives(random_document(5, 12), primitives)
    kb = tmp_path / "kb.sqlite"
    assert main(["kb", "assert", str(primitives), "--kb", str(kb)]) == 0
    # Not a cloud: a command that reads it before checking its output fails on the cloud instead.
    garbage = tmp_path / "cloud.pcd"
    garbage.write_bytes(b"\x00garbage" * 10)
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "a_dir").mkdir()
    return {"primitives": str(primitives), "kb": str(kb), "cloud": str(garbage)}


def _triples(kb) -> int:
    with KnowledgeBase.open(kb) as store:
        return store.stats()["triples"]


COMMANDS = {
    "extract": lambda f: ["extract", f["cloud"]],
    "demo": lambda f: ["demo"],
    "rules schema": lambda f: ["rules", "schema"],
    "derive json": lambda f: ["derive", f["primitives"], "--ruleset", ARMAR],
    "derive kb": lambda f: ["derive", "--kb", f["kb"], "--ruleset", ARMAR],
    "derive kb sparql": lambda f: ["derive", "--kb", f["kb"], "--ruleset", ARMAR, "--engine", "sparql"],
    "run": lambda f: ["run", f["cloud"], "--ruleset", ARMAR, "--kb", f["kb"]],
}


@pytest.mark.parametrize("output, problem", [
    ("missing/out.json", "no such folder 'TMP/missing'"),
    ("a_dir", "is a directory"),
    ("a_file/out.json", "'TMP/a_file' is a file, not a folder"),
])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_an_unwritable_output_fails_first_and_changes_nothing(tmp_path, inputs, capsys, command, output, problem):
    triples = _triples(inputs["kb"])
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    target = tmp_path / output
    assert main([*COMMANDS[command](inputs), "-o", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"wba: error: {target}: {problem.replace('TMP', str(tmp_path))}"]
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before  # no .a_dir.tmp, no new file
    assert _triples(inputs["kb"]) == triples  # derive and run commit nothing


def test_derive_writes_a_named_pipe_in_place(tmp_path, inputs):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    received = []
    reader = threading.Thread(target=lambda: received.append(pipe.read_text()), daemon=True)
    reader.start()
    assert main(["derive", inputs["primitives"], "--ruleset", ARMAR, "-o", str(pipe)]) == 0
    reader.join(timeout=10)
    assert json.loads(received[0])["format"] == "wba-rules/hypotheses"
    assert stat.S_ISFIFO(os.lstat(pipe).st_mode)


def test_dash_writes_to_stdout(tmp_path, inputs, capsys):
    assert main(["derive", inputs["primitives"], "--ruleset", ARMAR, "-o", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["format"] == "wba-rules/hypotheses"
    assert not (tmp_path / "-").exists()
    assert main(["rules", "schema", "primitives", "-o", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["$id"] == "https://w3id.org/wba-rules/schema/primitives/3"


@pytest.mark.parametrize("argv, command", [
    ([], "wba"),
    (["frobnicate"], "wba"),
    (["extract"], "wba extract"),
    (["extract", "c.pcd", "--voxel-size-m", "big"], "wba extract"),
    (["rules", "lint"], "wba rules lint"),
    (["kb", "assert"], "wba kb assert"),
])
def test_a_usage_error_is_one_line_and_points_to_the_help(capsys, argv, command):
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wba: error: ") and lines[0].endswith(f"(see {command} --help)")
    assert "usage:" not in captured.err and captured.out == ""


def test_help_still_prints_the_usage_and_exits_0(capsys):
    assert main(["derive", "--help"]) == 0
    assert "usage: wba derive" in capsys.readouterr().out
