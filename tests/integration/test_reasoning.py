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
    assert report.reasoner == reasoner and report.inconsistent_classes == ()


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


def _fake_java(folder, version: str, fails_with: str | None = None):
    """A JAVA_HOME whose java reports ``version``, as ``java -version`` does (on stderr).

    With ``fails_with``, running anything else prints those lines on stderr and exits 1, as a
    broken Java installation does.
    """
    java = folder / "bin" / "java"
    java.parent.mkdir(parents=True)
    script = f'#!/bin/sh\necho \'openjdk version "{version}" 2025-04-15\' >&2\n'
    if fails_with is not None:
        script = f'#!/bin/sh\nif [ "$1" = "-version" ]; then\n  echo \'openjdk version "{version}"\' >&2\n' \
            "  exit 0\nfi\n" + "".join(f"echo '{line}' >&2\n" for line in fails_with.splitlines()) + "exit 1\n"
    java.write_text(script)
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


def test_a_new_enough_java_on_path_wins_over_a_newer_installed_one(monkeypatch, tmp_path):
    """The order the docs give: JAVA_HOME, then PATH, and only then the newest JDK installed."""
    monkeypatch.delenv("JAVA_HOME", raising=False)
    monkeypatch.setenv("PATH", str(_fake_java(tmp_path / "on-path", "17.0.15") / "bin"))
    _fake_java(tmp_path / "jvm" / "jdk-21", "21.0.7")
    _fake_java(tmp_path / "jvm" / "jdk-25", "25.0.1")
    monkeypatch.setattr(reasoning, "JVM_FOLDERS", (tmp_path / "jvm",))
    assert reasoning.find_java(17) == reasoning.JavaRuntime(str(tmp_path / "on-path" / "bin" / "java"), 17, "PATH")
    # too old on PATH: the newest installed one, not the first
    assert reasoning.find_java(21) == reasoning.JavaRuntime(str(tmp_path / "jvm" / "jdk-25" / "bin" / "java"), 25,
                                                            str(tmp_path / "jvm"))


def test_an_unknown_reasoner_is_named_with_the_ones_there_are():
    with KnowledgeBase.open() as kb, pytest.raises(KnowledgeBaseError) as error:
        kb.reason("fact++")
    assert str(error.value) == "reason: unknown reasoner 'fact++': expected one of hermit, pellet"


def test_a_java_that_fails_to_run_is_a_one_line_error_with_its_last_words(monkeypatch, tmp_path):
    broken = _fake_java(tmp_path / "jdk", "25.0.1", fails_with="Error occurred during initialization of VM\n"
                        "Could not reserve enough space for object heap")
    monkeypatch.setenv("JAVA_HOME", str(broken))
    with KnowledgeBase.open() as kb:
        for reasoner in ("hermit", "pellet"):
            with pytest.raises(KnowledgeBaseError) as error:
                kb.reason(reasoner)
            assert str(error.value) == f"reason: {reasoner} failed: Could not reserve enough space for object heap"


def test_an_unsatisfiable_class_is_named_in_the_report_and_by_the_cli(tmp_path, document, capsys):
    odd = "https://w3id.org/wba-rules/data/PlaneAndSphere"  # a subclass of two disjoint classes
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.assert_primitives(document)
        kb.update(f"INSERT DATA {{ <{odd}> a owl:Class ; rdfs:subClassOf wba:Plane , wba:Sphere }}")
        report = kb.reason("hermit")
    assert report.reasoner == "hermit" and not report.consistent and odd in report.inconsistent_classes
    assert main(["kb", "reason", "--kb", str(tmp_path / "kb.sqlite")]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("hermit on Java ") and out[1] == "INCONSISTENT" and f"  unsatisfiable: <{odd}>" in out


def test_pellet_says_why_the_kb_is_inconsistent(document, capsys, tmp_path):
    """Pellet prints log lines before its verdict: the report's detail is the verdict, not a log line."""
    with KnowledgeBase.open(tmp_path / "kb.sqlite") as kb:
        kb.assert_primitives(document)
        kb.update("INSERT DATA { wbad:odd a wba:Plane , wba:Sphere }")
        report = kb.reason("pellet")
    assert report.reasoner == "pellet" and not report.consistent and report.inconsistent_classes == ()
    assert report.detail.startswith("ERROR: Ontology is inconsistent"), report.detail
    assert main(["kb", "reason", "--reasoner", "pellet", "--kb", str(tmp_path / "kb.sqlite")]) == 1
    assert capsys.readouterr().out.splitlines()[1] == f"INCONSISTENT: {report.detail}"


def test_of_equally_new_installed_javas_the_first_looked_at_wins(monkeypatch, tmp_path):
    """docs/guide/knowledge-base.md looks in /usr/lib/jvm (the first JVM folder) newest first: of two JDKs of one
    version the one found first is used, Debian's default-java link before the JDK it points to."""
    monkeypatch.delenv("JAVA_HOME", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    system, other = tmp_path / "lib-jvm", tmp_path / "opt-java"
    for jdk in (system / "default-java", system / "java-25-openjdk-amd64", other / "jdk-25"):
        _fake_java(jdk, "25.0.1")
    _fake_java(system / "java-21-openjdk-amd64", "21.0.7")
    monkeypatch.setattr(reasoning, "JVM_FOLDERS", (system, other))
    assert reasoning.find_java(17) == reasoning.JavaRuntime(str(system / "default-java" / "bin" / "java"), 25,
                                                            str(system))
