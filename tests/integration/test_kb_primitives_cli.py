"""wba kb primitives: the asserted file back out of the KB, byte for byte; bad input is one line, exit 2."""

from __future__ import annotations

import pytest

from tests.helpers import synthetic_document
from tests.integration.test_kb_bad_input import digest, refused
from wba_rules.cli.main import main
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.facts import scene_iri, scene_key
from wba_rules.perception.records import read_primitives, write_primitives


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("kbprimitives")
    first, second = folder / "first.json", folder / "second.json"
    write_primitives(synthetic_document(1), first)
    write_primitives(synthetic_document(2), second)
    return first, second


@pytest.fixture
def kb_file(tmp_path, files):
    path = tmp_path / "kb.sqlite"
    assert main(["kb", "assert", str(files[0]), "--kb", str(path)]) == 0
    return path


def test_the_asserted_file_comes_back_byte_for_byte(kb_file, files, tmp_path, capsys):
    out = tmp_path / "back.json"
    capsys.readouterr()
    before = digest(kb_file)
    assert main(["kb", "primitives", "--kb", str(kb_file), "-o", str(out)]) == 0
    assert out.read_bytes() == files[0].read_bytes()
    assert capsys.readouterr().out == ""  # the document went to the file, nothing to stdout
    assert main(["kb", "primitives", "--kb", str(kb_file)]) == 0  # stdout by default
    assert capsys.readouterr().out == files[0].read_text()
    assert main(["kb", "primitives", "--kb", str(kb_file), "-o", "-"]) == 0
    assert capsys.readouterr().out == files[0].read_text()
    assert digest(kb_file) == before  # a read command writes nothing


def test_the_scene_is_chosen_by_iri_or_key_when_there_are_several(kb_file, files, capsys):
    assert main(["kb", "assert", str(files[1]), "--kb", str(kb_file)]) == 0
    capsys.readouterr()
    for path in files:
        iri = str(scene_iri(scene_key(read_primitives(path))))
        for name in (iri, iri.rsplit("/", 1)[1]):
            assert main(["kb", "primitives", "--kb", str(kb_file), "--scene", name]) == 0
            assert capsys.readouterr().out.encode() == path.read_bytes(), name


def test_several_scenes_without_scene_is_refused_listing_them(kb_file, files, capsys):
    assert main(["kb", "assert", str(files[1]), "--kb", str(kb_file)]) == 0
    with KnowledgeBase.open(kb_file) as kb:
        scenes = kb.scenes()
    capsys.readouterr()
    refused(["kb", "primitives", "--kb", str(kb_file)], capsys, str(kb_file), "has 2 scenes", *scenes,
            "give the scene")


@pytest.mark.parametrize("scene", ["nope", "https://w3id.org/wba-rules/data/scene/0000000000000000"])
def test_no_such_scene_is_refused_naming_the_kb_and_the_scene(kb_file, capsys, scene):
    with KnowledgeBase.open(kb_file) as kb:
        (known,) = kb.scenes()
    refused(["kb", "primitives", "--kb", str(kb_file), "--scene", scene], capsys, str(kb_file),
            f"no scene '{scene}'", known)


def test_a_kb_of_an_older_wba_rules_is_refused_naming_the_missing_facts(kb_file, tmp_path, capsys):
    from tests.integration.test_kb_document import as_before

    with KnowledgeBase.open(kb_file) as kb:
        as_before(kb)
    out = tmp_path / "back.json"
    refused(["kb", "primitives", "--kb", str(kb_file), "-o", str(out)], capsys, str(kb_file),
            "was asserted by an older wba-rules", "wba:extentAxes", "wba:inlierRanges", "assert its primitives JSON "
            "again")
    assert not out.exists()  # nothing half-written


@pytest.mark.parametrize("argv, words", [
    (["--kb", "{tmp}/none.sqlite"], ["none.sqlite", "no such knowledge base"]),
    (["--kb", "{kb}", "-o", "{tmp}/no/such/folder/p.json"], ["p.json", "no such folder"]),
])
def test_missing_kb_and_unwritable_output_are_one_line(kb_file, tmp_path, capsys, argv, words):
    argv = [a.format(tmp=tmp_path, kb=kb_file) for a in argv]
    refused(["kb", "primitives", *argv], capsys, *words)
    assert not (tmp_path / "none.sqlite").exists()  # a read command creates no KB
