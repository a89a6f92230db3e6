"""Shared fixtures; under CI=true a skipped test fails the run (nothing may be skipped)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "examples" / "data"

# Derandomized: a property test gives the same examples on every run and machine.
settings.register_profile("default", derandomize=True, deadline=None, max_examples=50,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", derandomize=False, deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))



# The longest files first (their tests' total seconds on a 2-core AMD EPYC, 2026-12-17: 173, 131, 115, 82,
# 82, 80, 65, 60, 58, 54). Under `--dist loadfile` a file runs on one worker, and xdist hands the files out
# in the order they are collected: tests/realdata, collected late, ran alone for minutes at the end of a run.
LONGEST_FIRST = ["tests/realdata/test_scans.py", "tests/realdata/test_depth_scans.py",
                 "tests/integration/test_synthetic_extraction.py", "tests/integration/test_rules_engine.py",
                 "tests/conformance/test_w3c_sparql.py", "tests/property/test_query_routes.py",
                 "tests/integration/test_ci_policy.py", "tests/integration/test_clear_path.py",
                 "tests/integration/test_rules_check.py", "tests/integration/test_readme_walkthrough.py"]


# One thread in each xdist worker, as there is one worker per core: otherwise libgomp (Open3D's normals) and
# OpenBLAS start a thread per core in every worker, and those threads spin waiting for cores the other workers
# hold. On 2 cores, tests/realdata took 293 s of CPU (154 s) with them and 225 s (132 s) with one thread each
# (2026-12-17); the primitives are the same to the bit. Set in the controller, before it starts the workers,
# which inherit its environment; a value the user set is kept.
ONE_THREAD_PER_WORKER = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def pytest_configure(config):
    if getattr(config.option, "numprocesses", None) and "PYTEST_XDIST_WORKER" not in os.environ:
        for name in ONE_THREAD_PER_WORKER:
            os.environ.setdefault(name, "1")


def pytest_collection_modifyitems(config, items):
    rank = {REPO / name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(Path(str(item.path)), len(rank)))  # stable: the rest keep their order


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def hypotheses_kb(tmp_path):
    """An embedded KB holding 45 random primitives and armar3's hypotheses on them (validation tests)."""
    from tests.helpers import random_document
    from wba_rules.kb import KnowledgeBase
    from wba_rules.rules import derive_into, load_ruleset

    store = KnowledgeBase.open(tmp_path / "kb.sqlite")
    store.assert_primitives(random_document(2, 45))
    derive_into(store, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
    yield store
    store.close()


@pytest.fixture
def hypotheses_kb_file(tmp_path):
    """The same KB as ``hypotheses_kb``, as a closed file for the command line to open."""
    from tests.helpers import random_document
    from wba_rules.kb import KnowledgeBase
    from wba_rules.rules import derive_into, load_ruleset

    path = tmp_path / "kb-file.sqlite"
    with KnowledgeBase.open(path) as store:
        store.assert_primitives(random_document(2, 45))
        derive_into(store, load_ruleset(REPO / "rulesets" / "armar3.yaml"))
    return path
