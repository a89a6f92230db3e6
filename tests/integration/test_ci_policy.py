"""Under CI=true a skipped test fails the run; elsewhere it is only reported."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.conftest import REPO


@pytest.mark.parametrize("ci, expected", [("true", 1), ("", 0)])
def test_a_skip_fails_only_under_ci(tmp_path, ci, expected):
    (tmp_path / "test_skipping.py").write_text("import pytest\n\ndef test_x():\n    pytest.skip('no server')\n")
    env = {**os.environ, "CI": ci, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-m", "pytest", "-p", "tests.ci_no_skips", "-p", "no:cacheprovider",
                             "-p", "no:dash", str(tmp_path)], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert result.returncode == expected, result.stdout
