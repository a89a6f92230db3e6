"""The mutation-testing runner (tests/mutation/run.py): names, scores and the equivalent-mutant lists."""

from __future__ import annotations

import ast

import pytest

from tests.conftest import REPO
from tests.mutation import run


@pytest.mark.parametrize("mutant, module, function", [
    ("wba_rules.rules.engine.x_derive__mutmut_3", "wba_rules/rules/engine.py", "derive"),
    ("wba_rules.perception.records.x__check_geometry__mutmut_128", "wba_rules/perception/records.py",
     "_check_geometry"),
    ("wba_rules.rules.engine.xǁDerivationǁrecords__mutmut_2", "wba_rules/rules/engine.py", "Derivation.records"),
    ("wba_rules.rules.x_derive_into__mutmut_4", "wba_rules/rules/__init__.py", "derive_into"),
    ("wba_rules.kb.store.xǁKnowledgeBaseǁ__enter____mutmut_1", "wba_rules/kb/store.py", "KnowledgeBase.__enter__"),
])
def test_mutant_names_map_to_their_module_and_function(mutant, module, function):
    assert run.module_of(mutant) == module
    assert run.function_of(mutant) == function


def test_the_score_leaves_equivalent_mutants_out_and_counts_the_rest():
    rows = ([{"module": "m.py", "status": "killed"}] * 8 + [{"module": "m.py", "status": "equivalent"}] * 2
            + [{"module": "m.py", "status": "survived"}, {"module": "m.py", "status": "no tests"},
               {"module": "m.py", "status": "not run"}])  # a run stopped part way
    (counts,) = run.summary(rows)
    assert (counts["mutants"], counts["killed"], counts["equivalent"], counts["not run"]) == (13, 8, 2, 1)
    assert counts["score"] == pytest.approx(8 / 10)


def _functions(module: str) -> set[str]:
    """Every function and Class.method defined in a module, read from its source."""
    tree = ast.parse((REPO / module).read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.ClassDef):
            names |= {f"{node.name}.{item.name}" for item in node.body
                      if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef))}
    return names


def test_each_equivalent_mutant_names_a_function_that_exists_and_a_reason():
    entries = run.load_equivalent()
    assert entries, "the equivalent-mutant lists are empty"
    for entry in entries:
        assert (REPO / entry["module"]).is_file(), entry
        assert entry["function"] in _functions(entry["module"]), f"stale entry: {entry}"
        assert len(entry["reason"].split()) >= 3, entry


def test_each_group_names_test_files_that_exist():
    for name, group in run.GROUPS.items():
        for path in group.tests:
            assert (REPO / path).is_file(), (name, path)
        assert all(list(REPO.glob(pattern)) for pattern in group.mutate), name
