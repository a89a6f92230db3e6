"""``wba kb ...`` and ``wba query``: the knowledge base from the command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["register"]

RESULT_FORMATS = ("table", "csv", "json")


def register(commands) -> None:
    kb = commands.add_parser("kb", help="assert, export and count facts in a knowledge base",
                             description="The knowledge base: an OWL quadstore in one SQLite file.")
    actions = kb.add_subparsers(dest="kb_command", required=True, metavar="ACTION")

    assert_ = actions.add_parser("assert", help="assert a primitives JSON as facts")
    assert_.add_argument("primitives", nargs="+", help="primitives JSON files (from wba extract -o)")
    _add_store(assert_, "the KB file (created if missing)")
    assert_.set_defaults(handler=_assert)

    export = actions.add_parser("export", help="write the whole KB as RDF")
    _add_store(export)
    export.add_argument("--format", dest="rdf_format", default="ttl", choices=("ttl", "nt", "jsonld"))
    export.add_argument("-o", "--output", default=None, metavar="FILE", help="default: stdout")
    export.set_defaults(handler=_export)

    stats = actions.add_parser("stats", help="count scenes, primitives and triples")
    _add_store(stats)
    stats.set_defaults(handler=_stats)

    reason = actions.add_parser("reason", help="check consistency and classify with HermiT or Pellet",
                                description="Run an OWL reasoner through owlready2 (needs Java: 17+ for "
                                "HermiT, 25+ for Pellet; found via JAVA_HOME, PATH, then the newest JDK "
                                "installed). Exit status 1 when the KB is inconsistent.")
    reason.add_argument("--kb", required=True)
    reason.add_argument("--reasoner", default="hermit", choices=("hermit", "pellet"))
    reason.set_defaults(handler=_reason)

    query = commands.add_parser("query", help="run a SPARQL 1.1 query on a KB",
                                description="Run a SPARQL 1.1 query (text, or a .rq file). The prefixes "
                                "wba, wbad, rdf, rdfs, owl, xsd and prov are predeclared.")
    query.add_argument("query", help="the query text, or a path to a .rq file")
    _add_store(query)
    query.add_argument("--format", dest="result_format", default="table", choices=RESULT_FORMATS,
                       help="table, csv, or json (SPARQL 1.1 Query Results JSON)")
    query.add_argument("--bind", action="append", default=[], metavar="NAME=VALUE",
                       help="bind a variable to a number or string (repeatable); values are never "
                       "spliced into the query")
    query.set_defaults(handler=_query)


def _add_store(parser: argparse.ArgumentParser, kb_help: str = "the KB file") -> None:
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--kb", help=kb_help)
    where.add_argument("--endpoint", metavar="URL", help="a SPARQL 1.1 Protocol endpoint instead of a file: "
                       "an Oxigraph server's base URL, or a query URL with --update-endpoint")
    parser.add_argument("--update-endpoint", metavar="URL", default=None,
                        help="the endpoint's update URL (default: derived for Oxigraph)")


def _open_store(args: argparse.Namespace, *, create: bool = False):
    from wba_rules.errors import KnowledgeBaseError
    from wba_rules.kb import KnowledgeBase
    from wba_rules.kb.remote import RemoteKnowledgeBase

    if getattr(args, "endpoint", None):
        return RemoteKnowledgeBase.open(args.endpoint, args.update_endpoint)
    if not create and not Path(args.kb).is_file():
        raise KnowledgeBaseError("no such knowledge base", source=args.kb)
    return KnowledgeBase.open(args.kb)


def _assert(args: argparse.Namespace) -> int:
    from wba_rules.perception.records import read_primitives

    documents = [read_primitives(p) for p in args.primitives]  # all read before anything is written
    with _open_store(args, create=True) as kb:
        for path, document in zip(args.primitives, documents):
            scene = kb.assert_primitives(document)
            print(f"asserted {len(document.primitives)} primitives of {path} as {scene}", file=sys.stderr)
    return 0


def _export(args: argparse.Namespace) -> int:
    with _open_store(args) as kb:
        text = kb.export(args.rdf_format)
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def _stats(args: argparse.Namespace) -> int:
    with _open_store(args) as kb:
        for key, value in kb.stats().items():
            print(f"{key}: {value}")
    return 0


def _reason(args: argparse.Namespace) -> int:
    with _open_store(args) as kb:
        report = kb.reason(args.reasoner)
    print(f"{report.reasoner} on Java {report.java.major} ({report.java.executable})")
    if report.consistent:
        print("consistent")
        return 0
    print("INCONSISTENT" + (f": {report.detail}" if report.detail else ""))
    for iri in report.inconsistent_classes:
        print(f"  unsatisfiable: {iri}")
    return 1


def _parse_binding(text: str):
    from wba_rules.errors import ParameterError

    name, sep, value = text.partition("=")
    if not sep or not name:
        raise ParameterError(f"expected NAME=VALUE, got {text!r}", source="bind")
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    return name, value


def _query(args: argparse.Namespace) -> int:
    from wba_rules.errors import QueryError

    source = "query"
    text = args.query
    if text.endswith(".rq") or (len(text) < 4096 and Path(text).is_file()):
        path = Path(text)
        if not path.is_file():
            raise QueryError("no such query file", source=text)
        text, source = path.read_text(encoding="utf-8"), str(path)
    bindings = dict(_parse_binding(b) for b in args.bind)
    with _open_store(args) as kb:
        result = kb.query(text, bindings, source=source)
    if args.result_format == "json":
        print(json.dumps(result.to_json(), indent=1))
    elif args.result_format == "csv":
        sys.stdout.write(result.to_csv())
    else:
        print(result.to_table())
    return 0
