"""A write that fails part way leaves the file that was there: outputs go to a temporary file first."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import REPO
from tests.helpers import synthetic_document
from wba_rules.perception.records import write_primitives

# The child may write at most 4 KiB into any file: the document is larger, so its write fails
# after the first 4 KiB, as on a disk that fills up.
CHILD = """
import resource, signal, sys
sys.path.insert(0, sys.argv[3])
from wba_rules.perception.records import read_primitives, write_primitives
from wba_rules.errors import WbaError
document = read_primitives(sys.argv[1])
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
try:
    write_primitives(document, sys.argv[2])
except WbaError as exc:
    print("refused:", exc)
"""


def test_a_primitives_write_that_fails_part_way_leaves_the_old_file(tmp_path):
    source = tmp_path / "source.json"
    write_primitives(synthetic_document(1), source)
    assert source.stat().st_size > 3 * 4096
    target = tmp_path / "primitives.json"
    target.write_text('{"previous": "a result someone needs"}')
    before = target.read_bytes()
    done = subprocess.run([sys.executable, "-c", CHILD, str(source), str(target), str(REPO)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("refused:") and str(target) in done.stdout
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["primitives.json", "source.json"]  # no temporary left
