"""Durability with real processes: a writer killed mid-write loses nothing committed, and two
writers on one KB file neither corrupt it nor lose writes (one waits for the other)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from tests.conftest import REPO
from tests.helpers import synthetic_document
from wba_rules import KnowledgeBaseError
from wba_rules.kb import KnowledgeBase
from wba_rules.perception.records import write_primitives

WRITER = textwrap.dedent("""
    import dataclasses, sys
    from wba_rules.kb import KnowledgeBase
    from wba_rules.perception.records import read_primitives

    path, document, name, count, hold = sys.argv[1], read_primitives(sys.argv[2]), sys.argv[3], int(sys.argv[4]), \\
        float(sys.argv[5])
    for i in range(count):
        scene = dataclasses.replace(document, source={**document.source, "path": f"{name}-{i}.xyz"})
        with KnowledgeBase.open(path, wait_s=60) as kb:  # one open per scene, as the CLI does
            kb.assert_primitives(scene)
            print(f"committed {i}", flush=True)
            if hold:
                import time
                time.sleep(hold)
""")


@pytest.fixture(scope="module")
def primitives_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("durable") / "p.json"
    write_primitives(synthetic_document(0, spacing_m=0.02), path)
    return path


def _writer(kb_path, primitives_file, name, count, hold=0.0):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen([sys.executable, "-c", WRITER, str(kb_path), str(primitives_file), name, str(count),
                             str(hold)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def test_a_killed_writer_loses_nothing_committed(tmp_path, primitives_file):
    kb_path = tmp_path / "kb.sqlite"
    writer = _writer(kb_path, primitives_file, "killed", 200)
    committed = -1
    for line in writer.stdout:
        committed = int(line.split()[1])
        if committed >= 3:
            time.sleep(0.05)  # let it get into the middle of the next write
            break
    writer.send_signal(signal.SIGKILL)
    writer.wait(timeout=30)
    assert committed >= 3, writer.stderr.read()
    with KnowledgeBase.open(kb_path) as kb:
        paths = {str(v) for v in kb.query("SELECT ?p WHERE { ?s wba:sourcePath ?p }").column("p")}
        assert {f"killed-{i}.xyz" for i in range(committed + 1)} <= paths
        assert kb.validate()[0]


def test_two_writers_neither_corrupt_nor_lose_writes(tmp_path, primitives_file):
    kb_path = tmp_path / "kb.sqlite"
    writers = [_writer(kb_path, primitives_file, name, 6) for name in ("left", "right")]
    for writer in writers:
        _, err = writer.communicate(timeout=300)
        assert writer.returncode == 0, err
    with KnowledgeBase.open(kb_path) as kb:
        assert kb.stats()["scenes"] == 12
        assert kb.validate()[0]


def test_a_busy_kb_makes_the_other_process_fail_clearly_after_waiting(tmp_path, primitives_file):
    kb_path = tmp_path / "kb.sqlite"
    holder = _writer(kb_path, primitives_file, "holder", 1, hold=2.0)  # long enough for the 0.5 s wait below to run out
    assert holder.stdout.readline().startswith("committed 0")  # it holds the KB now
    started = time.monotonic()
    with pytest.raises(KnowledgeBaseError, match=r"kb.sqlite: in use by process \d+; waited 0.5 s"):
        KnowledgeBase.open(kb_path, wait_s=0.5)
    assert time.monotonic() - started >= 0.5
    holder.wait(timeout=30)
    with KnowledgeBase.open(kb_path, wait_s=5) as kb:
        assert kb.stats()["scenes"] == 1


HALF_WRITE = """
import os, sqlite3, sys
db = sqlite3.connect(sys.argv[1])
db.execute("PRAGMA cache_size = 1")  # pages spill into the file before the commit
db.execute("BEGIN")
db.execute("DELETE FROM wba_meta")
db.executemany("INSERT INTO datas VALUES (?, ?, ?, ?, ?)", [(1, 2, 3, i, 0) for i in range(50000)])
os._exit(0)  # no commit, no rollback: the journal stays hot
"""


def test_a_kb_with_a_hot_journal_opens_as_last_committed(tmp_path, primitives_file):
    kb_path = tmp_path / "kb.sqlite"
    with KnowledgeBase.open(kb_path) as kb:
        kb.assert_primitives(primitives_file)
        before = kb.stats()
    subprocess.run([sys.executable, "-c", HALF_WRITE, str(kb_path)], check=True)
    assert kb_path.with_name("kb.sqlite-journal").exists()
    with KnowledgeBase.open(kb_path) as kb:
        assert kb.stats() == before


def test_the_lock_file_names_the_holder_while_open_and_nobody_once_closed(tmp_path, primitives_file):
    """docs/formats/kb.md: KB.lock names the holder (process PID) while the KB is open, and is empty after."""
    kb_path = tmp_path / "kb.sqlite"
    lock = tmp_path / "kb.sqlite.lock"
    for _ in range(2):  # a second holder, too, leaves no name behind
        with KnowledgeBase.open(kb_path) as kb:
            kb.assert_primitives(primitives_file)
            assert lock.read_text() == f"process {os.getpid()}"
        assert lock.read_text() == ""
