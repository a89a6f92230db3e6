"""``wba kb ...`` and ``wba query``: the knowledge base from the command line."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["register"]

from wba_rules.cli.output import RESULT_FORMATS, detail, info, print_rows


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

    primitives = actions.add_parser("primitives", help="write a scene's primitives JSON back out of the KB",
                                    description="Write the primitives JSON of one scene, as it was asserted "
                                    "(the same JSON that wba kb assert read).")
    _add_store(primitives)
    primitives.add_argument("--scene", default=None, help="the scene (its IRI, or its key); needed when the KB "
                            "has several")
    primitives.add_argument("-o", "--output", default=None, metavar="FILE", help="default: stdout")
    primitives.set_defaults(handler=_primitives)

    stats = actions.add_parser("stats", help="count scenes, primitives and triples")
    _add_store(stats)
    _add_format(stats)
    stats.set_defaults(handler=_stats)

    reason = actions.add_parser("reason", help="check consistency and classify with HermiT or Pellet",
                                description="Run an OWL reasoner through owlready2 (needs Java: 17+ for "
                                "HermiT, 25+ for Pellet; found via JAVA_HOME, PATH, then the newest JDK "
                                "installed). Exit status 1 when the KB is inconsistent.")
    reason.add_argument("--kb", required=True)
    reason.add_argument("--reasoner", default="hermit", choices=("hermit", "pellet"))
    reason.set_defaults(handler=_reason)

    from wba_rules.kb.namespace import ALIGNMENTS

    align = actions.add_parser("align", help="add a shipped alignment module (soma: SOMA 2.1.0)",
                               description="Add an alignment module from ontology/ to the KB; adding it "
                               "again changes nothing.")
    align.add_argument("name", choices=sorted(ALIGNMENTS))
    _add_store(align)
    align.set_defaults(handler=_align)

    query = commands.add_parser("query", help="run a SPARQL 1.1 query on a KB",
                                description="Run a SPARQL 1.1 query (text, or a .rq file). The prefixes "
                                "wba, wbad, rdf, rdfs, owl, xsd, prov, soma and dul are predeclared.")
    query.add_argument("query", help="the query text, or a path to a .rq file")
    query.add_argument("--describe", action="store_true", help="list the parameters the query declares "
                       "(# param: NAME (TYPE) meaning) and exit")
    _add_store(query, required=False)
    _add_format(query, "table, csv, or json (SPARQL 1.1 Query Results JSON)")
    _add_bind(query)
    query.set_defaults(handler=_query)

    update = commands.add_parser("update", help="run a SPARQL 1.1 Update on a KB",
                                 description="Run a SPARQL 1.1 Update (text, or a .ru file) and commit it. "
                                 "The same prefixes as for query are predeclared.")
    update.add_argument("update", help="the update text, or a path to a .ru file")
    _add_store(update)
    _add_bind(update)
    update.set_defaults(handler=_update)


def _add_format(parser: argparse.ArgumentParser, help_text: str = "table (numbers rounded), csv or json "
                "(exact)") -> None:
    parser.add_argument("--format", dest="result_format", default="table", choices=RESULT_FORMATS, help=help_text)


def _add_bind(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--bind", action="append", default=[], metavar="NAME=VALUE",
                        help="bind a variable to a number, a string, or an IRI written <...> (repeatable); "
                        "values are never spliced into the text")


def _add_store(parser: argparse.ArgumentParser, kb_help: str = "the KB file", required: bool = True) -> None:
    where = parser.add_mutually_exclusive_group(required=required)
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
    path = Path(args.kb)
    if not create:  # a read command never creates a KB, not even from an empty file
        if path.is_dir():
            raise KnowledgeBaseError("is a directory, not a knowledge base", source=args.kb)
        if not path.is_file():
            raise KnowledgeBaseError("no such knowledge base", source=args.kb)
        if path.stat().st_size == 0:
            raise KnowledgeBaseError("an empty file, not a knowledge base", source=args.kb)
    return KnowledgeBase.open(args.kb)


def _assert(args: argparse.Namespace) -> int:
    from wba_rules.perception.records import read_primitives

    documents = [read_primitives(p) for p in args.primitives]  # all read before anything is written
    with _open_store(args, create=True) as kb:
        for path, document in zip(args.primitives, documents):
            scene = kb.assert_primitives(document)
            info(f"asserted {len(document.primitives)} primitives of {path} as <{scene}>")
    return 0


def write_output(text: str, output: str | None) -> int:
    """Write ``text`` to the file ``output`` (atomically where it is a regular file), or to stdout."""
    from wba_rules.files import STDOUT, write_text_safely

    write_text_safely(output or STDOUT, text)
    return 0


def _export(args: argparse.Namespace) -> int:
    from wba_rules.files import check_writable

    if args.output:
        check_writable(args.output)  # before the KB is opened: a bad path fails first
    with _open_store(args) as kb:
        text = kb.export(args.rdf_format)
    return write_output(text, args.output)


def _primitives(args: argparse.Namespace) -> int:
    from wba_rules.files import STDOUT, check_writable
    from wba_rules.perception.records import write_primitives

    if args.output:
        check_writable(args.output)  # before the KB is opened: a bad path fails first
    with _open_store(args) as kb:
        document = kb.document(args.scene)
    write_primitives(document, args.output or STDOUT)
    return 0


def _stats(args: argparse.Namespace) -> int:
    with _open_store(args) as kb:
        stats = kb.stats()
    if args.result_format == "json":
        print(json.dumps(stats, indent=1))
    else:
        print_rows(["property", "value"], stats.items(), args.result_format)
    return 0


def _align(args: argparse.Namespace) -> int:
    with _open_store(args) as kb:
        iri = kb.align(args.name)
    info(f"aligned with {args.name}: <{iri}>")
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
        print(f"  unsatisfiable: <{iri}>")
    return 1


def _parse_binding(text: str):
    from wba_rules.errors import ParameterError

    name, sep, value = text.partition("=")
    if not sep or not name:
        raise ParameterError(f"expected NAME=VALUE, got {text!r}", source="bind")
    if value.startswith("<") and value.endswith(">"):
        from rdflib import URIRef

        return name, URIRef(value[1:-1])
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    return name, value


def _text_or_file(text: str, suffix: str, kind: str) -> tuple[str, str]:
    """(SPARQL text, its source name) from the argument: the text itself, or a file's."""
    from wba_rules.kb.sparql import read_sparql_file

    if text.endswith(suffix) or _is_file(text):
        return read_sparql_file(text, kind), text
    return text, kind


def _is_file(text: str) -> bool:
    """Whether the argument names an existing file (a query text is rarely a valid path)."""
    try:
        return "\n" not in text and "\x00" not in text and Path(text).is_file()
    except OSError:  # too long for a file name, and the like: it is query text
        return False


def _update(args: argparse.Namespace) -> int:
    text, source = _text_or_file(args.update, ".ru", "update")
    bindings = dict(_parse_binding(b) for b in args.bind)
    with _open_store(args) as kb:
        if hasattr(kb, "update_route"):
            engine, why = kb.update_route(text, bindings, source=source)
            detail(f"engine: {engine}" + (f" ({why})" if why else ""))
        kb.update(text, bindings, source=source)
    return 0


def _query(args: argparse.Namespace) -> int:
    from rdflib import URIRef

    from wba_rules.errors import ParameterError
    from wba_rules.kb.sparql import check_query, declared_parameters

    text, source = _text_or_file(args.query, ".rq", "query")
    if args.describe:
        check_query(text, source)
        parameters = declared_parameters(text, source)
        for p in parameters.values():
            print(f"{p.name}\t{p.datatype}\t{p.doc}")
        if not parameters:
            info(f"{source}: declares no parameters")
        return 0
    if not (args.kb or args.endpoint):
        raise ParameterError("give --kb FILE or --endpoint URL (or --describe)", source="query")
    bindings = dict(_parse_binding(b) for b in args.bind)
    declared = declared_parameters(text, source)
    with _open_store(args) as kb:
        for name, value in list(bindings.items()):
            short = isinstance(value, str) and not isinstance(value, URIRef) and ":" not in value
            if name in declared and declared[name].datatype == "iri" and short:
                bindings[name] = kb.resolve_primitive(value)  # a short id (P011) names a primitive when unique
        if hasattr(kb, "route"):
            engine, why = kb.route(text, bindings, source=source)
            detail(f"engine: {engine}" + (f" ({why})" if why else ""))
        started = time.perf_counter()
        result = kb.query(text, bindings, source=source)
        detail(f"{len(result.rows)} rows in {1000 * (time.perf_counter() - started):.1f} ms")
    if args.result_format == "json":
        print(json.dumps(result.to_json(), indent=1))
    elif args.result_format == "csv":
        sys.stdout.write(result.to_csv())
    else:
        print(result.to_table())
    return 0
