"""The same KB API against a real SPARQL 1.1 Protocol server: Oxigraph on loopback."""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from wba_rules import KnowledgeBaseError, QueryError
from wba_rules.kb import KnowledgeBase
from wba_rules.kb.remote import RemoteKnowledgeBase
from tests.helpers import synthetic_document


def _oxigraph() -> str:
    # The test extra installs the oxigraph package; its binary sits beside this Python.
    candidate = Path(sys.executable).with_name("oxigraph")
    found = str(candidate) if candidate.exists() else shutil.which("oxigraph")
    assert found, "the oxigraph server is missing: install the test extra (make test does)"
    return found


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    port = _free_port()
    location = tmp_path_factory.mktemp("oxigraph")
    process = subprocess.Popen([_oxigraph(), "serve", "--location", str(location), "--bind", f"127.0.0.1:{port}"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 20
    while True:
        try:
            urllib.request.urlopen(f"{url}/query?query=ASK%7B%7D", timeout=1).read()
            break
        except OSError:
            if process.poll() is not None or time.monotonic() > deadline:
                process.kill()
                raise RuntimeError(f"oxigraph did not start: {process.stderr.read().decode()[:500]}")
            time.sleep(0.1)
    yield url
    process.terminate()
    process.wait(timeout=10)


@pytest.fixture(scope="module")
def document():
    return synthetic_document(2)


@pytest.fixture
def remote(server):
    with RemoteKnowledgeBase.open(server) as kb:
        kb.update("DELETE WHERE { ?s ?p ?o }")
        yield kb


def test_assert_and_count_remotely_without_duplicates(remote, document):
    remote.assert_primitives(document)
    first = remote.stats()
    remote.assert_primitives(document)
    assert remote.stats() == first
    assert first["scenes"] == 1 and first["primitives"] == len(document.primitives)


def test_remote_and_embedded_give_the_same_answers(remote, document):
    remote.assert_primitives(document)
    with KnowledgeBase.open() as local:
        local.assert_primitives(document)
        text = "SELECT ?p ?r WHERE { ?p a wba:Cylinder ; wba:radius ?r FILTER(?r < ?max) } ORDER BY ?p"
        there = remote.query(text, {"max": 0.1})
        here = local.query(text, {"max": 0.1})
        assert there.engine == "remote" and there.rows and [tuple(map(str, r)) for r in there.rows] == \
            [tuple(map(str, r)) for r in here.rows]
        remote_table, local_table = remote.primitives(), local.primitives()
        assert list(remote_table["iri"]) == list(local_table["iri"])
        assert (remote_table["centroid"] == local_table["centroid"]).all()


def test_remote_update_ask_and_export(remote, document):
    remote.assert_primitives(document)
    remote.update("INSERT DATA { wbad:h1 a wba:AffordanceHypothesis , wba:Hold ; wba:confidence 0.9 }")
    assert remote.query("ASK { wbad:h1 a wba:Hold }").boolean
    assert "wba-rules/data/h1" in remote.export("nt")


def test_malformed_query_is_caught_before_the_server(remote):
    with pytest.raises(QueryError, match="line 1"):
        remote.query("SELECT ?s WHERE { ?s a wba:Plane ")


def test_an_endpoint_that_is_not_there():
    with pytest.raises(KnowledgeBaseError, match="cannot reach the SPARQL endpoint"):
        RemoteKnowledgeBase.open(f"http://127.0.0.1:{_free_port()}")


def test_cli_against_the_endpoint(server, tmp_path, document, capsys):
    from wba_rules.cli.main import main
    from wba_rules.perception.records import write_primitives

    path = tmp_path / "p.json"
    write_primitives(document, path)
    with RemoteKnowledgeBase.open(server) as kb:
        kb.update("DELETE WHERE { ?s ?p ?o }")
    assert main(["kb", "assert", str(path), "--endpoint", server]) == 0
    assert main(["kb", "stats", "--endpoint", server]) == 0
    assert f"primitives: {len(document.primitives)}" in capsys.readouterr().out
    assert main(["query", "--endpoint", server, "SELECT ?s WHERE { ?s a wba:Sphere }", "--format", "csv"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3  # header and the two balls
