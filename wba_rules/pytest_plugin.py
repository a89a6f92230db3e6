"""A pytest plugin for ruleset authors (registered as ``wba_rules`` through the ``pytest11`` entry point; it imports
the rules and their checks only in a run that checks a ruleset).

It gives:

* ``--wba-ruleset PATH`` (repeatable), with ``--wba-scenarios FILE``: every built-in property of
  ``wba rules check`` (:mod:`wba_rules.rules.checks`), and the scenarios, become test items of the run,
  named ``PATH::PROPERTY``; a failing one prints its counterexample;
* the marker ``pytestmark = pytest.mark.wba_ruleset("my-robot.yaml", scenarios="my-robot-scenarios.yaml")``
  on a test module (paths relative to the test file): the same items for that ruleset, and the
  ``ruleset`` fixture below loads it;
* the ``ruleset`` fixture: the resolved :class:`~wba_rules.rules.ruleset.Ruleset` of the module's
  marker, else of the first ``--wba-ruleset``; module-scoped, so Hypothesis tests may take it.

The properties search ``--wba-examples`` primitives each (default: the ``max_examples`` of the
Hypothesis profile loaded, so a CI profile sets how many), from ``--wba-seed`` (default 0). A
property that cannot be checked here (SWRL without Java 25) is skipped with the reason.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from wba_rules.rules.checks import PropertyResult

# wba_rules.rules.checks (Hypothesis, the rules engine, the extraction: 1.8 s) is imported only by a run that checks
# a ruleset: every pytest run of an environment with wba-rules installed loads this plugin.
MARKER = "wba_ruleset"


def pytest_addoption(parser) -> None:
    group = parser.getgroup("wba-rules", "wba-rules: ruleset checks")
    group.addoption("--wba-ruleset", action="append", default=[], metavar="PATH",
                    help="run wba rules check's properties on this ruleset as test items (repeatable)")
    group.addoption("--wba-scenarios", default=None, metavar="FILE", help="with --wba-ruleset: a scenario file")
    group.addoption("--wba-examples", type=int, default=None, metavar="N",
                    help="primitives per property (default: the Hypothesis profile's max_examples)")
    group.addoption("--wba-seed", type=int, default=0, metavar="S", help="the properties' seed (default 0)")


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", f"{MARKER}(path, scenarios=None): the ruleset the `ruleset` fixture loads; "
                            "wba rules check's properties on it become test items")


def _marked_path(node, value: str | None) -> Path | None:
    if value is None:
        return None
    path = Path(value)
    return path if path.is_absolute() else Path(node.path).parent / path


@pytest.fixture(scope="module")
def ruleset(request):
    """The resolved ruleset of the module's ``wba_ruleset`` marker, else of the first ``--wba-ruleset``."""
    from wba_rules.rules import load_ruleset

    marker = request.node.get_closest_marker(MARKER)
    if marker is not None:
        return load_ruleset(_marked_path(request.node, marker.args[0]))
    given = request.config.getoption("wba_ruleset")
    if not given:
        raise pytest.UsageError(f"the ruleset fixture needs @pytest.mark.{MARKER}(PATH) or --wba-ruleset PATH")
    return load_ruleset(given[0])


class PropertyFailure(Exception):
    def __init__(self, result: PropertyResult) -> None:
        super().__init__(result.detail)
        self.result = result


class RulesetChecks(pytest.File):
    """The properties of one ruleset (and its scenarios): one item each."""

    def collect(self):
        yield from ()


class PropertyItem(pytest.Item):
    def __init__(self, *, prop: str, scenarios: Path | None, examples: int, seed: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.prop, self.scenarios, self.examples, self.seed = prop, scenarios, examples, seed

    def runtest(self) -> None:
        from wba_rules.rules.checks import check_ruleset

        report = check_ruleset(self.path, examples=self.examples, seed=self.seed,
                               properties=() if self.prop == "scenarios" else (self.prop,),
                               scenarios=self.scenarios if self.prop == "scenarios" else None)
        (result,) = report.results
        if result.holds is None:
            pytest.skip(result.detail)
        if result.holds is False:
            raise PropertyFailure(result)

    def repr_failure(self, excinfo, style=None):
        if not isinstance(excinfo.value, PropertyFailure):
            return super().repr_failure(excinfo, style)
        result = excinfo.value.result
        lines = [f"{self.path}: {result.name} fails: {result.detail}"]
        c = result.counterexample
        if c is not None:
            if c.primitive:
                lines.append("  primitive: " + ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
                                                        for k, v in c.primitive.items()))
            if c.rule:
                lines.append(f"  rule:      {c.rule}")
            lines += [f"  expected:  {c.expected}", f"  got:       {c.got}"]
        return "\n".join(lines)

    def reportinfo(self):
        return self.path, None, f"wba rules check {self.path.name} --property {self.prop}"


def _examples(config) -> int:
    given = config.getoption("wba_examples")
    if given is not None:
        return given
    from hypothesis import settings

    return int(settings().max_examples)


@pytest.hookimpl(tryfirst=True)  # before -k and -m deselect, so that they apply to these items too
def pytest_collection_modifyitems(session, config, items) -> None:
    targets: dict[tuple[Path, Path | None], None] = {}
    for value in config.getoption("wba_ruleset"):
        scenarios = config.getoption("wba_scenarios")
        targets[(Path(value).resolve(), Path(scenarios).resolve() if scenarios else None)] = None
    for item in items:
        marker = item.get_closest_marker(MARKER)
        if marker is not None:
            path = _marked_path(item, marker.args[0]).resolve()
            scenarios = _marked_path(item, marker.kwargs.get("scenarios"))
            targets[(path, scenarios.resolve() if scenarios else None)] = None
    if not targets:
        return
    from wba_rules.rules.checks import PROPERTIES

    examples, seed = _examples(config), config.getoption("wba_seed")
    for path, scenarios in targets:
        parent = RulesetChecks.from_parent(session, path=path)
        for prop in (*PROPERTIES, *(("scenarios",) if scenarios else ())):
            items.append(PropertyItem.from_parent(parent, name=prop, prop=prop, scenarios=scenarios,
                                                  examples=examples, seed=seed))
