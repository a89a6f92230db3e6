"""The ruleset author's pytest plugin (issue 14, point 3): the marker and --wba-ruleset turn wba rules check's
properties into test items, a failing one reports its counterexample, and the ``ruleset`` fixture loads the
marked ruleset."""

from __future__ import annotations

from tests.conftest import REPO

pytest_plugins = ["pytester"]
BROKEN = REPO / "tests" / "data" / "rulesets-broken"


def test_the_marker_adds_the_properties_and_a_failure_shows_its_counterexample(pytester):
    pytester.makepyfile(test_mine=f"""
        import pytest
        pytestmark = pytest.mark.wba_ruleset({str(BROKEN / 'shadowed.yaml')!r})

        def test_my_own_property(ruleset):
            assert ruleset.name == "shadowed"
        """)
    result = pytester.runpytest("-p", "no:cacheprovider", "--wba-examples", "20", "-k", "not sparql and not swrl")
    outcomes = result.parseoutcomes()
    assert outcomes["passed"] == 1 + 7 and outcomes["failed"] == 1 and outcomes["deselected"] == 2
    result.stdout.fnmatch_lines(["*shadowed.yaml: no-shadowed-rule fails: support_floor is shadowed by support_plane",
                                 "*rule:      support_floor",
                                 "*got:       support_plane (Support on planes, prior 0.9) fires wherever*"])


def test_the_option_checks_a_ruleset_and_its_scenarios(pytester):
    pytester.makepyfile(test_nothing="def test_nothing():\n    pass\n")
    result = pytester.runpytest("-p", "no:cacheprovider", "--wba-ruleset", str(REPO / "rulesets" / "armar3.yaml"),
                                "--wba-scenarios", str(REPO / "rulesets" / "scenarios" / "armar3.yaml"),
                                "--wba-examples", "20", "-k", "armar3 and (scenarios or dead or boundaries)", "-v")
    result.assert_outcomes(passed=3, deselected=9)
    result.stdout.fnmatch_lines(["*armar3.yaml::scenarios PASSED*"])


def test_the_fixture_without_a_ruleset_says_how_to_give_one(pytester):
    pytester.makepyfile(test_fixture="def test_it(ruleset):\n    pass\n")
    result = pytester.runpytest("-p", "no:cacheprovider")
    assert result.ret != 0
    result.stdout.fnmatch_lines(["*the ruleset fixture needs @pytest.mark.wba_ruleset(PATH) or --wba-ruleset PATH*"])


def test_the_fixture_loads_the_marked_ruleset_relative_to_the_test_file(pytester):
    folder = pytester.mkdir("robot")
    (folder / "mine.yaml").write_text((REPO / "examples" / "quadruped" / "quadruped-arm.yaml").read_text().replace(
        "extends: ../../rulesets/refinements.yaml", f"extends: {REPO / 'rulesets' / 'refinements.yaml'}"))
    (folder / "test_robot.py").write_text(
        "import pytest\n"
        "from hypothesis import given, settings\n"
        "from wba_rules.rules.testing import affordances_of, planes\n"
        "pytestmark = pytest.mark.wba_ruleset('mine.yaml')\n"
        "@settings(max_examples=20)\n"
        "@given(planes(normal_z=(0.99, 1.0), area=(0.5, 5.0), height=(0.0, 0.0), rms=(0.0, 0.005)))\n"
        "def test_a_floor(ruleset, table):\n"
        "    assert ruleset.name == 'quadruped-arm' and 'Support' in affordances_of(ruleset, table)\n")
    result = pytester.runpytest("-p", "no:cacheprovider", "--wba-examples", "10", "-k", "floor or dead")
    result.assert_outcomes(passed=2, deselected=9)  # the author's property (with Hypothesis), and no-dead-rule


def test_loading_the_plugin_imports_none_of_the_library_s_heavy_parts():
    # every pytest run of an environment with wba-rules installed loads the plugin: it took 1.8 s there (the rules,
    # the KB, the extraction, Hypothesis) before a run that checks no ruleset had any use for them
    import subprocess
    import sys

    heavy = ["wba_rules.rules", "wba_rules.kb", "wba_rules.perception", "wba_rules.input", "hypothesis", "open3d",
             "owlready2", "rdflib", "scipy"]
    probe = f"import sys, wba_rules.pytest_plugin; print([m for m in {heavy!r} if m in sys.modules])"
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"
    # and the public names and the subpackages are there when asked for; other names are not
    probe = ("import wba_rules; from wba_rules import extract_primitives, load_cloud; "
             "print(extract_primitives.__module__, wba_rules.kb.KnowledgeBase.__name__, hasattr(wba_rules, 'nope'))")
    assert subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True).stdout.split() == ["wba_rules.perception.extraction", "KnowledgeBase", "False"]
