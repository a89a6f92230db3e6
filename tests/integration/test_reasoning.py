"""HermiT and Pellet through owlready2, with the Java each needs found on the machine."""

from __future__ import annotations

import pytest

from tests.helpers import synthetic_document
from wba_rules import KnowledgeBaseError
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.kb import reasoning


@pytest.fixture(scope="module")
def document():
    return synthetic_document(0, spacing_m=0.02)


@pytest.mark.parametrize("reasoner, minimum", [("hermit", 17), ("pellet", 25)])
def test_a_fresh_kb_is_consistent(document, reasoner, minimum):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        report = kb.reason(reasoner)
    assert report.consistent and report.java.major >= minimum


def test_a_primitive_that_is_both_plane_and_sphere_is_inconsistent(document):
    with KnowledgeBase.open() as kb:
        kb.assert_primitives(document)
        kb.update("INSERT DATA { wbad:odd a wba:Plane , wba:Sphere }")
        assert not kb.reason("hermit").consistent


def test_cli_exit_status(tmp_path, document, capsys):
    from wba_rules.perception.records import write_primitives

    write_primitives(document, tmp_path / "p.json")
    main(["kb", "assert", str(tmp_path / "p.json"), "--kb", str(tmp_path / "kb.sqlite")])
    assert main(["kb", "reason", "--kb", str(tmp_path / "kb.sqlite")]) == 0
    assert "consistent" in capsys.readouterr().out
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.update("INSERT DATA { wbad:odd a wba:Cylinder , wba:Sphere }")
    assert main(["kb", "reason", "--kb", str(tmp_path / "kb.sqlite")]) == 1


def _fake_java(folder, version: str):
    """A JAVA_HOME whose java reports ``version``, as ``java -version`` does (on stderr)."""
    java = folder / "bin" / "java"
    java.parent.mkdir(parents=True)
    java.write_text(f'#!/bin/sh\necho \'openjdk version "{version}" 2025-04-15\' >&2\n')
    java.chmod(0o755)
    return folder


def test_java_too_old_names_both_versions(monkeypatch, tmp_path):
    monkeypatch.setenv("JAVA_HOME", str(_fake_java(tmp_path / "jdk17", "17.0.15")))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.setattr(reasoning, "JVM_FOLDERS", ())
    with pytest.raises(KnowledgeBaseError, match=r"needs Java 25 or newer, found Java 17 \(JAVA_HOME"):
        reasoning.find_java(25)


def test_old_version_strings_are_read(monkeypatch, tmp_path):
    monkeypatch.setenv("JAVA_HOME", str(_fake_java(tmp_path / "jdk8", "1.8.0_392")))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.setattr(reasoning, "JVM_FOLDERS", ())
    with pytest.raises(KnowledgeBaseError, match="found Java 8"):
        reasoning.find_java(17)


def test_no_java_at_all(monkeypatch, tmp_path):
    monkeypatch.delenv("JAVA_HOME", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(reasoning, "JVM_FOLDERS", ())
    with pytest.raises(KnowledgeBaseError, match="needs Java 17 or newer, found no Java at all"):
        reasoning.find_java(17)


def test_java_home_wins_when_new_enough(monkeypatch):
    newest = reasoning.find_java(25)
    monkeypatch.setenv("JAVA_HOME", str(reasoning.Path(newest.executable).parents[1]))
    assert reasoning.find_java(17).found_in == "JAVA_HOME"
