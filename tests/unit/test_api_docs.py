"""The documentation site builds with warnings as errors: a docstring reference, a link or an anchor
that no longer resolves fails the test suite, not a reader."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import REPO


def test_mkdocs_builds_the_site_strictly(tmp_path):
    site = tmp_path / "site"
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "-d", str(site)],
                         cwd=REPO, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    for page in ("index.html", "api/kb-store/index.html", "guide/cli/index.html", "ontology/index.html"):
        assert (site / page).is_file(), page
    store = (site / "api/kb-store/index.html").read_text(encoding="utf-8")
    assert 'id="wba_rules.kb.store.KnowledgeBase.query"' in store
