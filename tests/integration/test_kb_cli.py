"""wba kb assert / export / stats and wba query from the command line."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from wba_rules.cli.main import main
from wba_rules.perception.synthetic import make_scene


@pytest.fixture(scope="module")
def primitives_json(tmp_path_factory):
    folder = tmp_path_factory.mktemp("kbcli")
    cloud = folder / "scene.xyz"
    scene = make_scene(1, noise_m=0.002, spacing_m=0.01)
    np.savetxt(cloud, scene.points - scene.sensor)  # an XYZ file's sensor is at its origin
    out = folder / "p.json"
    assert main(["extract", str(cloud), "--up", "0,0,1", "-o", str(out)]) == 0
    return out


@pytest.fixture
def kb_file(tmp_path, primitives_json):
    path = tmp_path / "kb.sqlite"
    assert main(["kb", "assert", str(primitives_json), "--kb", str(path)]) == 0
    return path


def test_assert_is_idempotent_and_stats_count(kb_file, primitives_json, capsys):
    main(["kb", "stats", "--kb", str(kb_file)])
    first = capsys.readouterr().out
    main(["kb", "assert", str(primitives_json), "--kb", str(kb_file)])
    main(["kb", "stats", "--kb", str(kb_file)])
    assert capsys.readouterr().out == first
    stats = dict(line.split(None, 1) for line in first.splitlines()[2:])
    assert stats["scenes"] == "1" and stats["spheres"] == "2"
    main(["kb", "stats", "--kb", str(kb_file), "--format", "json"])
    as_json = json.loads(capsys.readouterr().out)
    assert as_json["spheres"] == 2 and as_json["triples"] > 0
    main(["kb", "stats", "--kb", str(kb_file), "--format", "csv"])
    assert "scenes,1" in capsys.readouterr().out.splitlines()


@pytest.mark.parametrize("fmt, check", [
    ("table", lambda out: out.splitlines()[0].split() == ["p", "r"]),
    ("csv", lambda out: out.splitlines()[0] == "p,r"),
    ("json", lambda out: json.loads(out)["head"]["vars"] == ["p", "r"]),
])
def test_query_formats(kb_file, capsys, fmt, check):
    assert main(["query", "--kb", str(kb_file), "SELECT ?p ?r WHERE { ?p a wba:Sphere ; wba:radius ?r }",
                 "--format", fmt]) == 0
    assert check(capsys.readouterr().out)


def test_query_file_with_a_bound_value(kb_file, capsys):
    from tests.conftest import REPO

    assert main(["query", "--kb", str(kb_file), str(REPO / "examples/queries/large-support-surfaces.rq"),
                 "--bind", "min_area=1.0", "--format", "csv"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2  # header and the floor


@pytest.mark.parametrize("fmt", ["ttl", "nt", "jsonld"])
def test_export(kb_file, tmp_path, fmt):
    out = tmp_path / f"kb.{fmt}"
    assert main(["kb", "export", "--kb", str(kb_file), "--format", fmt, "-o", str(out)]) == 0
    assert "https://w3id.org/wba-rules/data/scene/" in out.read_text()


def _run(*args):
    return subprocess.run([sys.executable, "-m", "wba_rules.cli.main", *args], capture_output=True, text=True)


@pytest.mark.parametrize("args, message", [
    (["query", "SELECT ?s WHERE {\n ?s a wba:Plane .\n FILTER(?x > }"], "line 3"),
    (["query", "SELECT ?s WHERE { ?s a nope:Plane }"], "unknown prefix 'nope'"),
    (["query", "missing.rq"], "missing.rq: no such query file"),
])
def test_bad_queries_exit_2(kb_file, args, message):
    result = _run(*args, "--kb", str(kb_file))
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


def test_not_a_kb_exits_2(tmp_path):
    (tmp_path / "x.sqlite").write_text("not a database")
    result = _run("kb", "stats", "--kb", str(tmp_path / "x.sqlite"))
    assert result.returncode == 2 and "not a wba-rules knowledge base" in result.stderr


def test_bad_primitives_file_writes_nothing(tmp_path):
    (tmp_path / "bad.json").write_text("{}")
    result = _run("kb", "assert", str(tmp_path / "bad.json"), "--kb", str(tmp_path / "kb.sqlite"))
    assert result.returncode == 2 and "not a primitives file" in result.stderr
    assert not (tmp_path / "kb.sqlite").exists()


def test_kb_primitives_takes_the_scene_as_wba_query_prints_it(kb_file, primitives_json, tmp_path, capsys):
    """A scene IRI pasted from a query's table, in angle brackets, names the scene as its bare IRI and key do."""
    assert main(["query", "--kb", str(kb_file), "SELECT ?s WHERE { ?s a wba:Scene }"]) == 0
    (printed,) = [line for line in capsys.readouterr().out.splitlines() if line.startswith("<")]
    iri = printed[1:-1]
    for k, scene in enumerate((printed, iri, iri.rsplit("/", 1)[1])):
        out = tmp_path / f"back-{k}.json"
        assert main(["kb", "primitives", "--kb", str(kb_file), "--scene", scene, "-o", str(out)]) == 0, scene
        assert out.read_bytes() == primitives_json.read_bytes(), scene
