"""The command-line modules import one way: main on top, shared helpers at the bottom."""

from __future__ import annotations

import ast

from tests.conftest import REPO

CLI = REPO / "wba_rules" / "cli"


def _cli_imports() -> dict[str, set[str]]:
    """Module -> the wba_rules.cli modules it imports anywhere (functions included)."""
    graph: dict[str, set[str]] = {}
    for path in CLI.glob("*.py"):
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                if node.module == "wba_rules.cli":
                    found.update(alias.name for alias in node.names)
                elif node.module.startswith("wba_rules.cli."):
                    found.add(node.module.rsplit(".", 1)[1])
            elif isinstance(node, ast.Import):
                found.update(a.name.rsplit(".", 1)[1] for a in node.names if a.name.startswith("wba_rules.cli."))
        graph[path.stem] = found - {path.stem}
    return graph


def test_no_cli_module_imports_main_and_there_is_no_cycle():
    graph = _cli_imports()
    assert {"main", "rules", "common"} <= set(graph)
    assert not [m for m, imported in graph.items() if "main" in imported]
    assert graph["common"] <= set()  # below every command module
    done: set[str] = set()

    def visit(module: str, path: tuple[str, ...]) -> None:
        assert module not in path, f"import cycle: {' -> '.join((*path, module))}"
        if module in done:
            return
        for imported in graph.get(module, ()):
            visit(imported, (*path, module))
        done.add(module)

    for module in graph:
        visit(module, ())
