"""The README's walkthrough works as written: every `wba` command of it exits 0, and the output
it shows is what the commands print."""

from __future__ import annotations

import re
import shlex

from tests.conftest import REPO
from wba_rules.cli.main import main

README = (REPO / "README.md").read_text(encoding="utf-8")
SECTION = README.split("## A walkthrough", 1)[1].split("\n## ", 1)[0]
BLOCKS = re.findall(r"^```(\w*)\n(.*?)^```", SECTION, re.S | re.M)


def test_the_walkthrough_runs_and_prints_what_the_readme_shows(tmp_path, monkeypatch, capsys):
    commands = [line for kind, body in BLOCKS if kind == "sh" for line in body.splitlines()
                if line.startswith("wba ")]
    shown = [body for kind, body in BLOCKS if kind == ""]
    assert len(commands) >= 8 and shown
    # The scene IRI the README shows is derived from the cloud's path as given, relative to the repository.
    monkeypatch.chdir(REPO)
    printed = []
    for command in commands:
        argv = [a.replace("out/", f"{tmp_path}/") for a in shlex.split(command)[1:]]
        status = main(argv)
        out = capsys.readouterr().out
        assert status == 0, f"{command}: exit {status}"
        printed.append(out)
    everything = "\n".join(printed)
    for block in shown:
        for line in block.splitlines():
            if line.strip() and line.strip() != "...":
                assert line.rstrip() in everything, line

