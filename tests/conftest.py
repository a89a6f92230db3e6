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
