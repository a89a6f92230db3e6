"""pytest plugin: with CI=true, any skip makes the run fail (nothing may be skipped).

Skips at collection (``pytest.importorskip`` or ``pytest.skip(allow_module_level=True)`` in
a module) count as much as skipped tests: they hide a whole file.
"""

from __future__ import annotations

import os

_skipped: list[str] = []


def _in_ci() -> bool:
    return os.environ.get("CI", "").lower() == "true"


def pytest_runtest_logreport(report):
    if report.skipped:
        _skipped.append(report.nodeid)


def pytest_collectreport(report):
    if report.skipped:
        _skipped.append(f"{report.nodeid} (at collection)")


def pytest_sessionfinish(session, exitstatus):
    # 5 is "no tests ran", which is what a run whose only module skipped at collection ends with
    if _in_ci() and _skipped and session.exitstatus in (0, 5):
        session.exitstatus = 1


def pytest_terminal_summary(terminalreporter):
    if _in_ci() and _skipped:
        terminalreporter.write_line(f"CI=true: {len(_skipped)} skipped test(s) fail the run: {', '.join(_skipped)}",
                                    red=True)
