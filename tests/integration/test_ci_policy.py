"""Under CI=true a skipped test fails the run; elsewhere it is only reported."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.conftest import REPO


@pytest.mark.parametrize("workers", [[], ["-n", "2", "--dist", "loadfile"]], ids=["one process", "xdist"])
@pytest.mark.parametrize("ci, expected", [("true", 1), ("", 0)])
def test_a_skip_fails_only_under_ci(tmp_path, ci, expected, workers):
    """Also on the workers `make test` runs the suite on: their skips reach the controller's guard."""
    (tmp_path / "test_skipping.py").write_text("import pytest\n\ndef test_x():\n    pytest.skip('no server')\n")
    (tmp_path / "test_passing.py").write_text("def test_y():\n    pass\n")
    env = {**os.environ, "CI": ci, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-m", "pytest", "-p", "tests.ci_no_skips", "-p", "no:cacheprovider",
                             "-p", "no:dash", *workers, str(tmp_path)], cwd=tmp_path, env=env, capture_output=True,
                            text=True)
    assert result.returncode == expected, result.stdout


MODULE_SKIPS = ["import pytest\npytest.importorskip('no_such_module_anywhere')\n\ndef test_x():\n    pass\n",
                "import pytest\npytest.skip('no server', allow_module_level=True)\n\ndef test_x():\n    pass\n"]


@pytest.mark.parametrize("source", MODULE_SKIPS, ids=["importorskip", "module-level skip"])
@pytest.mark.parametrize("ci, expected", [("true", 1), ("", 5)])  # 5: pytest's "no tests ran"
def test_a_skip_at_collection_fails_under_ci_with_the_projects_configuration(tmp_path, source, ci, expected):
    """Run with the project's own pytest configuration, as for examples/: the guard comes with it."""
    (tmp_path / "test_skipping_module.py").write_text(source)
    env = {**os.environ, "CI": ci}
    result = subprocess.run([sys.executable, "-m", "pytest", "-c", str(REPO / "pyproject.toml"), "--rootdir",
                             str(REPO), "-p", "no:cacheprovider", str(tmp_path)], cwd=REPO, env=env,
                            capture_output=True, text=True)
    assert result.returncode == expected, result.stdout + result.stderr
    if ci:
        assert "at collection" in result.stdout
