"""The documentation stays true: every parameter with its current default, every ontology term,
every relative link resolving, and the README opening with the two commands."""

from __future__ import annotations

import re
from pathlib import Path

import rdflib
from rdflib import RDF

import wba_rules
import wba_rules.kb
from tests.conftest import REPO
from wba_rules.params import describe_params
from wba_rules.perception import ExtractionParams

DOCS = REPO / "docs"
MARKDOWN = [REPO / "README.md", *sorted(DOCS.rglob("*.md"))]


def _text(relative: str) -> str:
    return (DOCS / relative).read_text(encoding="utf-8")


def test_every_parameter_is_documented_with_its_default():
    guide = _text("guide/extraction.md")
    for spec in describe_params(ExtractionParams):
        row = f"| `--{spec['name'].replace('_', '-')}` | {spec['default']} |"
        assert row in guide, row


def test_readme_opens_with_the_two_commands():
    head = (REPO / "README.md").read_text(encoding="utf-8")[:1500]
    assert "make demo" in head and "make test" in head


def test_every_body_parameter_measure_and_base_constant_is_documented():
    from wba_rules.rules import load_ruleset
    from wba_rules.rules.ruleset import BODY_PARAMETERS, MEASURES

    formats = _text("formats/rulesets.md")
    for name, (unit, (low, high), meaning) in BODY_PARAMETERS.items():
        assert f"| `{name}` | {unit} | {low:g} to {high:g} | {meaning} |" in formats, name
    for name, (unit, shapes, meaning) in MEASURES.items():
        assert f"| `{name}` | {unit} | {', '.join(shapes)} | {meaning} |" in formats, name
    guide = _text("guide/rulesets.md")
    rulesets = [load_ruleset(REPO / "rulesets" / f"{n}.yaml") for n in ("base", "armar3", "small-humanoid")]
    for name, c in rulesets[0].constants.items():
        values = " | ".join(f"{r.constants[name].value:.4g}" for r in rulesets)
        assert f"| `{name}` | `{c.expression}` | {c.unit} | {values} | {c.reason} |" in guide, name


def test_every_ontology_term_is_in_the_ontology_page():
    page = _text("ontology.md")
    namespace = str(wba_rules.kb.WBA._NS)
    graph = rdflib.Graph().parse(REPO / "ontology" / "wba.ttl", format="turtle")
    terms = {str(s)[len(namespace):] for s, _, _ in graph.triples((None, RDF.type, None))
             if isinstance(s, rdflib.URIRef) and str(s).startswith(namespace)}
    missing = sorted(t for t in terms if f"| `wba:{t}` |" not in page)
    assert terms and not missing, missing


def test_the_api_summaries_name_every_reexported_name():
    """The package pages link each re-exported name to where it is documented, instead of repeating it."""
    for module, page in ((wba_rules, "api/wba_rules.md"), (wba_rules.kb, "api/kb.md")):
        text = _text(page)
        missing = [n for n in module.__all__ if f"`{n}`" not in text]
        assert not missing, (page, missing)


_FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
_CODE = re.compile(r"`[^`\n]*`")
_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*$", re.M)


def _links(path: Path) -> list[str]:
    text = _CODE.sub("", _FENCE.sub("", path.read_text(encoding="utf-8")))
    return [target for target in _LINK.findall(text) if not re.match(r"^[a-z][a-z0-9+.-]*:", target)]


def _anchors(path: Path) -> set[str]:
    """Heading anchors as GitHub and mkdocs' toc make them: lower case, punctuation dropped, spaces to -."""
    text = _FENCE.sub("", path.read_text(encoding="utf-8"))
    slugs = set()
    for heading in _HEADING.findall(text):
        plain = re.sub(r"[^\w\- ]", "", heading.replace("`", "")).strip().lower()
        slugs.add(re.sub(r"[ ]+", "-", plain))
    return slugs


def test_every_relative_link_points_at_an_existing_file_and_heading():
    broken = []
    for page in MARKDOWN:
        for target in _links(page):
            file_part, _, anchor = target.partition("#")
            resolved = (page.parent / file_part).resolve() if file_part else page
            where = f"{page.relative_to(REPO)}: {target}"
            if not resolved.exists():
                broken.append(f"{where} (no such file)")
            elif anchor and resolved.suffix == ".md" and anchor not in _anchors(resolved):
                broken.append(f"{where} (no such heading)")
    assert MARKDOWN and not broken, "\n".join(broken)


def test_the_link_checker_sees_links_and_skips_code():
    page = DOCS / "index.md"
    assert "guide/extraction.md" in _links(page)
    assert "what-make-demo-shows" in _anchors(page)
