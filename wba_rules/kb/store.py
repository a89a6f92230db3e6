"""The embedded knowledge base: an owlready2 quadstore in one SQLite file (or in memory).

The file holds the ontology, the asserted facts and a small ``wba_meta`` table with the KB
format version, so that a file that is not a KB, or one written by a newer wba-rules, is
refused with a message instead of being misread. SELECT queries run on owlready2's native
SPARQL engine in the shapes where it gives SPARQL's answer (:mod:`wba_rules.kb.routing`),
everything else on rdflib over the same store; updates likewise (:func:`~wba_rules.kb.routing.native_update_refusal`).
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import io
import os
import sqlite3
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import owlready2
import rdflib
from rdflib import RDF, XSD, URIRef
from rdflib.plugins.sparql.sparql import Update

from wba_rules.errors import KnowledgeBaseError, QueryError
from wba_rules.kb.base import ONTOLOGY_FOLDER, FactStore, alignment_file
from wba_rules.kb.bulk import delete_subjects, insert_scene, storid_of
from wba_rules.kb.facts import CLASS_OF_TYPE, SCALAR_PROPERTIES, VECTOR_PROPERTIES, SceneFacts, scene_columns
from wba_rules.kb.namespace import DATA, ONTOLOGY_IRI, ONTOLOGY_VERSION, PREFIXES, WBA
from wba_rules.kb.routing import native_refusal, native_update_refusal
from wba_rules.kb.sparql import (QueryResult, bindings_of, check_bindable_update, check_query, checked_bindings,
                                 evaluation_error, exact_doubles, inline_numbers, prefix_header, refuse_datasets,
                                 refuse_update_datasets)
from wba_rules.perception.records import PrimitivesDocument, read_primitives

__all__ = ["KnowledgeBase", "KB_FORMAT_VERSION", "ONTOLOGY_FILE", "EXPORT_FORMATS"]

KB_FORMAT_VERSION = 1
ONTOLOGY_FILE = ONTOLOGY_FOLDER / "wba.ttl"
SHAPES_FILE = ONTOLOGY_FILE.with_name("shapes.ttl")
EXPORT_FORMATS = {"ttl": "turtle", "nt": "nt", "jsonld": "json-ld"}
_SQLITE_MAGIC = b"SQLite format 3\x00"
_LOCK_POLL_S = 0.05
DEFAULT_WAIT_S = 30.0
_PREPARED_CACHE_SIZE = 256


class _ProcessLock:
    """An exclusive lock on ``KB.lock`` beside the KB file, held while the KB is open.

    owlready2 caches the map from IRIs to row ids in each process, so two processes writing
    one file at once could hand out the same id twice. One process at a time has the file;
    another waits up to ``wait_s`` seconds and then fails with a clear message.
    """

    def __init__(self, path: Path, wait_s: float) -> None:
        self.path = path.with_name(path.name + ".lock")
        try:
            self._file = open(self.path, "a+")
        except OSError as exc:
            raise KnowledgeBaseError(f"cannot open the lock file {self.path}: {exc.strerror}",
                                     source=str(path)) from None
        deadline = time.monotonic() + wait_s
        while True:
            try:
                fcntl.flock(self._file, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    self._file.seek(0)
                    holder = self._file.read().strip() or "another process"
                    self._file.close()
                    raise KnowledgeBaseError(f"in use by {holder}; waited {wait_s:g} s", source=str(path)) from None
                time.sleep(_LOCK_POLL_S)
        self._file.seek(0)
        self._file.truncate()
        self._file.write(f"process {os.getpid()}")
        self._file.flush()

    def release(self) -> None:
        if not self._file.closed:
            self._file.truncate(0)
            fcntl.flock(self._file, fcntl.LOCK_UN)
            self._file.close()


def _check_location(path: Path) -> None:
    """A one-line error for a KB path that cannot hold a file."""
    parent = path.parent
    if path.is_dir():
        raise KnowledgeBaseError("is a directory, not a knowledge base file", source=str(path))
    if parent.exists() and not parent.is_dir():
        raise KnowledgeBaseError(f"{parent} is a file, not a folder", source=str(path))
    if not parent.exists():
        raise KnowledgeBaseError(f"no such folder: {parent}", source=str(path))
    if path.exists() and not path.is_file():
        raise KnowledgeBaseError("not a regular file", source=str(path))


def _check_existing(path: Path) -> None:
    """Refuse a file that is not a wba-rules KB, one of a newer format version, or a corrupted one.

    The connections are read-write, so that SQLite rolls back the journal a killed writer
    left (a read-only connection cannot, and would see no tables); the caller holds the lock.
    """
    with open(path, "rb") as f:
        if f.read(16) != _SQLITE_MAGIC:
            raise KnowledgeBaseError("not a wba-rules knowledge base (not an SQLite file)", source=str(path))
    try:
        try:
            with contextlib.closing(sqlite3.connect(f"file:{path}?mode=rw", uri=True)) as db:
                row = db.execute("SELECT value FROM wba_meta WHERE key = 'format_version'").fetchone()
        except sqlite3.OperationalError:
            raise KnowledgeBaseError("not a wba-rules knowledge base (no wba_meta table)", source=str(path)) from None
        try:
            with contextlib.closing(sqlite3.connect(f"file:{path}?mode=rw", uri=True)) as db:
                problems = [r[0] for r in db.execute("PRAGMA quick_check").fetchall()]
        except sqlite3.DatabaseError as exc:
            problems = [str(exc)]
    except sqlite3.DatabaseError as exc:
        raise KnowledgeBaseError(f"not a readable SQLite database: {exc}", source=str(path)) from None
    if problems != ["ok"]:
        raise KnowledgeBaseError(f"corrupted (SQLite quick_check: {problems[0]}); restore it from a copy",
                                 source=str(path))
    try:
        version = int(row[0]) if row else None
    except (TypeError, ValueError):
        raise KnowledgeBaseError(f"KB format version {row[0]!r} is not a number", source=str(path)) from None
    if version is None or version > KB_FORMAT_VERSION:
        raise KnowledgeBaseError(f"KB format version {version} is newer than this wba-rules reads "
                                 f"({KB_FORMAT_VERSION}); upgrade wba-rules", source=str(path))


_NOT_UNIT_APPROACH = """SELECT ?g WHERE { ?g a wba:GraspPoint ; wba:approachX ?x ; wba:approachY ?y ; wba:approachZ ?z .
  FILTER (!(ABS(?x * ?x + ?y * ?y + ?z * ?z - 1) <= 0.002)) } ORDER BY ?g"""


@functools.lru_cache(maxsize=8)
def _as_ntriples(path: str, mtime_ns: int, size: int) -> bytes:
    """The Turtle file at ``path`` as N-Triples (owlready2 reads no Turtle), parsed once per process and
    file version: rdflib's Turtle parser took most of the 0.1 s a new KB needed to open."""
    return rdflib.Graph().parse(path, format="turtle").serialize(format="nt", encoding="utf-8")


class KnowledgeBase(FactStore):
    """Facts about scenes, primitives and (later) hypotheses, queryable with SPARQL 1.1.

    Use :meth:`open`; the KB is a context manager that saves and closes on exit.
    """

    def __init__(self, world: owlready2.World, path: Path | None, lock: _ProcessLock | None = None) -> None:
        self._world = world
        self._lock = lock
        self.path = path
        self.location = str(path) if path is not None else ":memory:"
        self._data = world.get_ontology(str(DATA))
        self._graph = world.as_rdflib_graph()
        self._native_prepared: dict[str, Any] = {}  # query text -> owlready2 prepared query
        self._numeric_predicates: set[int] | None = None  # storids; None: not known since the last write
        self._used_predicates: set[int] = set()

    # --------------------------------------------------------------- opening and closing
    @classmethod
    def open(cls, path: str | Path | None = None, *, wait_s: float = DEFAULT_WAIT_S) -> "KnowledgeBase":
        """Open (or create) the KB at ``path``; ``None`` keeps it in memory.

        A file KB is held by one process at a time: another process opening it waits up to
        ``wait_s`` seconds, then fails with a KnowledgeBaseError that names the holder.
        """
        path = Path(path) if path is not None else None
        if path is not None:
            _check_location(path)
        lock = _ProcessLock(path, wait_s) if path is not None else None
        try:
            existing = path is not None and path.exists() and path.stat().st_size > 0
            if existing:
                _check_existing(path)
            world = owlready2.World()
            if path is not None:
                try:
                    world.set_backend(filename=str(path), exclusive=False)
                except Exception as exc:  # owlready2 raises plain Exceptions for an odd database
                    raise KnowledgeBaseError(f"cannot open: {exc}", source=str(path)) from None
            kb = cls(world, path, lock)
            if not existing:
                kb._initialise()
            # owlready2 leaves its opening writes uncommitted; commit them, so that a read can
            # roll back whatever it registered without touching anything else
            world.graph.db.commit()
        except BaseException:
            if lock is not None:
                lock.release()
            raise
        return kb

    def _initialise(self) -> None:
        if not ONTOLOGY_FILE.is_file():
            raise KnowledgeBaseError(f"the ontology file is missing: {ONTOLOGY_FILE}")
        self._load_ontology(ONTOLOGY_IRI, ONTOLOGY_FILE)
        db = self._world.graph.db
        db.execute("CREATE TABLE IF NOT EXISTS wba_meta (key TEXT PRIMARY KEY, value TEXT)")
        db.executemany("INSERT OR REPLACE INTO wba_meta VALUES (?, ?)",
                       [("format_version", str(KB_FORMAT_VERSION)), ("ontology_version", ONTOLOGY_VERSION)])
        self.save()

    def _load_ontology(self, iri: str, path: Path) -> None:
        stat = path.stat()
        triples = _as_ntriples(str(path), stat.st_mtime_ns, stat.st_size)
        self._world.get_ontology(iri).load(fileobj=io.BytesIO(triples), format="ntriples")

    def align(self, name: str) -> str:
        iri, path = alignment_file(name)
        if not self.query("ASK { ?o a owl:Ontology }", {"o": URIRef(iri)}).boolean:
            self._load_ontology(iri, path)
            self.save()
        return iri

    def save(self) -> None:
        """Commit: everything asserted so far survives a crash from here on.

        Native prepared queries are dropped too: owlready2 resolves the IRIs of a query when
        it prepares it, and a write may have added IRIs that a cached query resolved to none.
        """
        self._native_prepared.clear()
        self._numeric_predicates = None
        if self.path is not None:
            self._world.save()
        else:
            self._world.graph.db.commit()

    def close(self) -> None:
        try:
            self.save()
            self._world.close()
        finally:
            if self._lock is not None:
                self._lock.release()

    def __enter__(self) -> "KnowledgeBase":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    # --------------------------------------------------------------- facts
    def assert_primitives(self, document: PrimitivesDocument | str | Path) -> URIRef:
        """Assert a scene and its primitives; asserting the same scene again changes nothing.

        Returns the scene's IRI.
        """
        if not isinstance(document, PrimitivesDocument):
            document = read_primitives(document)
        table = scene_columns(document)
        try:
            self._remove_scene(table.scene)
            insert_scene(self._world, self._data, table)
        except BaseException:
            self._world.graph.db.rollback()  # a failed write leaves the KB as it was committed
            raise
        self.save()
        return URIRef(table.scene)

    def primitives(self, scene: str | URIRef | None = None) -> dict[str, np.ndarray]:
        """As :meth:`FactStore.primitives`, read straight from owlready2's tables.

        The generic SPARQL version joins twenty OPTIONALs per primitive (4 s for 10^4);
        this reads each property's rows once and places them with NumPy (tested equal).
        """
        db = self._world.graph.db
        ids = {name: storid_of(self._world, str(iri)) for name, iri in
               (("type", RDF.type), ("in", WBA.inScene), ("id", WBA.primitiveId),
                *((key, cls) for key, cls in CLASS_OF_TYPE.items()))}
        classes = {ids[k]: k for k in CLASS_OF_TYPE if ids[k] is not None}
        rows = [] if ids["type"] is None or not classes else db.execute(
            f"SELECT t.s, t.o, r.iri FROM objs t JOIN resources r ON r.storid = t.s WHERE t.p = ? AND t.o IN "
            f"({','.join('?' * len(classes))})", (ids["type"], *classes)).fetchall()
        scene_of = dict(db.execute("SELECT o.s, r.iri FROM objs o JOIN resources r ON r.storid = o.o WHERE o.p = ?",
                                   (ids["in"],)).fetchall()) if ids["in"] is not None else {}
        rows = [row for row in rows if row[0] in scene_of and (scene is None or scene_of[row[0]] == str(scene))]
        rows.sort(key=lambda row: row[2])
        subjects = np.array([row[0] for row in rows], dtype=np.int64)
        order = np.argsort(subjects)
        n = len(rows)
        table: dict[str, np.ndarray] = {
            "iri": np.array([row[2] for row in rows], dtype=object),
            "scene": np.array([scene_of[row[0]] for row in rows], dtype=object),
            "id": np.full(n, None, dtype=object),
            "type": np.array([classes[row[1]] for row in rows], dtype=object)}
        columns = {f"{key}{c}": (key, k) for key, props in VECTOR_PROPERTIES.items() for k, c in enumerate("XYZ")}
        columns.update({str(p)[len(str(WBA._NS)):]: (key, None) for key, p in SCALAR_PROPERTIES.items()})
        columns.update({name: ("extent", k) for k, name in enumerate(("extentMajor", "extentMiddle", "extentMinor"))})
        for key in (*VECTOR_PROPERTIES, "extent"):
            table[key] = np.full((n, 3), np.nan)
        for key in SCALAR_PROPERTIES:
            table[key] = np.full(n, np.nan)

        def place(predicate: str):
            storid = storid_of(self._world, str(WBA[predicate]))
            if storid is None or not n:
                return None, None
            found = db.execute("SELECT s, o FROM datas WHERE p = ?", (storid,)).fetchall()
            s_col = np.array([r[0] for r in found], dtype=np.int64)
            at = np.searchsorted(subjects, s_col, sorter=order).clip(0, n - 1)
            hit = subjects[order[at]] == s_col
            return order[at[hit]], [r[1] for r, h in zip(found, hit) if h]

        for predicate, (key, component) in columns.items():
            where, values = place(predicate)
            if where is None:
                continue
            values = np.asarray(values, dtype=np.float64)
            if component is None:
                table[key][where] = values
            else:
                table[key][where, component] = values
        where, values = place("primitiveId")
        if where is not None:
            table["id"][where] = values
        return table

    def _document_facts(self, scene: URIRef) -> tuple[list[tuple[str, Any]], list[tuple[str, str, Any]]]:
        """As :meth:`FactStore._document_facts`, read straight from owlready2's tables.

        The two generic queries build an rdflib term per value: 11 s for 10^4 primitives on
        rdflib over this store; this reads the rows once (tested equal).
        """
        db = self._world.graph.db
        scene_id = storid_of(self._world, str(scene))
        in_scene = storid_of(self._world, str(WBA.inScene))
        if scene_id is None:
            return [], []
        iris: dict[int, str] = {}

        def iri(storid: int) -> str:
            if storid not in iris:
                iris[storid] = self._world._unabbreviate(storid)
            return iris[storid]

        scene_rows = [(iri(p), o) for p, o in db.execute("SELECT p, o FROM datas WHERE s = ?", (scene_id,))]
        scene_rows += [(iri(p), iri(o)) for p, o in db.execute("SELECT p, o FROM objs WHERE s = ? AND o > 0",
                                                                (scene_id,))]
        if in_scene is None:
            return scene_rows, []
        subjects = dict(db.execute("SELECT m.s, r.iri FROM objs m JOIN resources r ON r.storid = m.s "
                                   "WHERE m.p = ? AND m.o = ?", (in_scene, scene_id)))
        members = [(subjects[s], iri(p), o) for s, p, o in db.execute(
            "SELECT d.s, d.p, d.o FROM objs m JOIN datas d ON d.s = m.s WHERE m.p = ? AND m.o = ?",
            (in_scene, scene_id))]
        members += [(subjects[s], iri(p), iri(o)) for s, p, o in db.execute(
            "SELECT x.s, x.p, x.o FROM objs m JOIN objs x ON x.s = m.s WHERE m.p = ? AND m.o = ? AND x.o > 0",
            (in_scene, scene_id))]
        grasp_of = storid_of(self._world, str(WBA.graspPointOf))
        if grasp_of is not None:  # the grasp points of those primitives: nodes of their own, not in the scene
            members += [(iri(s), iri(p), o) for s, p, o in db.execute(
                "SELECT d.s, d.p, d.o FROM objs m JOIN objs g ON g.o = m.s AND g.p = ? JOIN datas d ON d.s = g.s "
                "WHERE m.p = ? AND m.o = ?", (grasp_of, in_scene, scene_id))]
            members += [(iri(s), iri(p), iri(o)) for s, p, o in db.execute(
                "SELECT x.s, x.p, x.o FROM objs m JOIN objs g ON g.o = m.s AND g.p = ? JOIN objs x ON x.s = g.s "
                "WHERE m.p = ? AND m.o = ? AND x.o > 0", (grasp_of, in_scene, scene_id))]
        return scene_rows, members

    def replace_derived(self, ruleset: str, scenes: list[str], facts: SceneFacts, described: list[str]) -> None:
        try:
            stale = self._derived_on(ruleset, scenes)
            stale += [s for s in (storid_of(self._world, iri) for iri in described) if s is not None]
            delete_subjects(self._world, stale)
            insert_scene(self._world, self._data, facts)
        except BaseException:
            self._world.graph.db.rollback()
            raise
        self.save()

    def _derived_on(self, ruleset: str, scenes: list[str]) -> list[int]:
        """Row ids of the hypotheses derived with ``ruleset`` on primitives of ``scenes``."""
        ids = {name: storid_of(self._world, str(iri)) for name, iri in
               (("ruleset", ruleset), ("with", WBA.derivedWithRuleset), ("on", WBA.onPrimitive),
                ("in", WBA.inScene))}
        scene_ids = [s for s in (storid_of(self._world, str(iri)) for iri in scenes) if s is not None]
        if None in ids.values() or not scene_ids:
            return []
        marks = ",".join("?" * len(scene_ids))
        return [row[0] for row in self._world.graph.db.execute(
            "SELECT h.s FROM objs h JOIN objs onp ON onp.s = h.s JOIN objs sc ON sc.s = onp.o "
            f"WHERE h.p = ? AND h.o = ? AND onp.p = ? AND sc.p = ? AND sc.o IN ({marks})",
            (ids["with"], ids["ruleset"], ids["on"], ids["in"], *scene_ids))]

    def _remove_scene(self, scene: str) -> None:
        scene_id = storid_of(self._world, str(scene))
        in_scene = storid_of(self._world, str(WBA.inScene))
        if scene_id is None or in_scene is None:
            return
        db = self._world.graph.db
        members = [row[0] for row in db.execute("SELECT s FROM objs WHERE p = ? AND o = ?", (in_scene, scene_id))]
        grasp_of = storid_of(self._world, str(WBA.graspPointOf))
        grasps = [] if grasp_of is None else [row[0] for row in db.execute(
            "SELECT g.s FROM objs m JOIN objs g ON g.o = m.s AND g.p = ? WHERE m.p = ? AND m.o = ?",
            (grasp_of, in_scene, scene_id))]
        delete_subjects(self._world, [*grasps, *members, scene_id])

    # --------------------------------------------------------------- SPARQL
    def query(self, text: str, bindings: Mapping[str, Any] | None = None, *, source: str = "query") -> QueryResult:
        """Run a SPARQL 1.1 query with the project's prefixes predeclared.

        ``bindings`` maps variable names to values (Python numbers and strings, or rdflib
        terms); they are bound, never formatted into the text. The query runs on
        owlready2's native engine only in the shapes where that gives SPARQL's answer
        (:mod:`wba_rules.kb.routing`), on rdflib otherwise. A query never writes: the IRIs
        that either engine registers while resolving the query are rolled back.
        """
        prepared = check_query(text, source)
        refuse_datasets(prepared, source)
        terms = checked_bindings(prepared, bindings, source, text)
        db = self._world.graph.db
        try:
            native_text = self._native_text(text, prepared, terms)
            if native_text is not None:
                native = self._native_select(native_text)
                if native is not None:
                    return native
            try:
                result = self._graph.query(prepared, initBindings=terms)
                return QueryResult.from_rdflib(result, algebra=prepared.algebra)
            except QueryError:
                raise
            except Exception as exc:
                raise evaluation_error(exc, "query", source) from exc
        finally:
            # every write commits or rolls back before it returns, so what is open here is only
            # the IRIs this query registered while resolving its terms
            if db.in_transaction:
                db.rollback()

    def _native_text(self, text: str, prepared, terms) -> str | None:
        """The text owlready2 is to run (bound numbers written in), or None when the query is not for it.

        The router judges the very text the native engine would get, so a bound number is
        proven safe the same way as a number written in the query.
        """
        refusal, native_text = self._native_refusal(text, prepared, terms)
        return None if refusal else native_text

    def _native_refusal(self, text: str, prepared, terms) -> tuple[str, str]:
        """(why the native engine may not answer, '' if it may; the text it would run)."""
        if terms:
            projected = {str(v) for v in prepared.algebra.get("PV") or ()}
            inlined = inline_numbers(text, terms, projected)
            if inlined is None:
                return "bound values other than unprojected numbers", text
            text, prepared = inlined, check_query(inlined)
        return native_refusal(prepared.algebra, self._is_numeric_predicate, _DATA, prepared.prologue), text

    def route(self, text: str, bindings: Mapping[str, Any] | None = None, *,
              source: str = "query") -> tuple[str, str]:
        """The engine that :meth:`query` would use, and why not the native one ('' when native).

        A malformed query or a bad bound value is the error :meth:`query` gives, naming ``source``.
        """
        prepared = check_query(text, source)
        terms = checked_bindings(prepared, bindings, source, text)
        refusal, _ = self._native_refusal(text, prepared, terms)
        return ("rdflib", refusal) if refusal else ("owlready2", "")

    def _is_numeric_predicate(self, predicate: URIRef) -> bool:
        """Whether every stored value of ``predicate`` is an xsd:double (true of one with none).

        Checked on the rows, once per write: a declared range is no guarantee of what an
        update wrote. Cached until the next write (:meth:`save`).
        """
        if self._numeric_predicates is None:
            db = self._world.graph.db
            double = storid_of(self._world, str(XSD.double))
            objects = {row[0] for row in db.execute("SELECT DISTINCT p FROM objs")}
            kinds: dict[int, set] = {}
            for p, d in db.execute("SELECT p, d FROM datas GROUP BY p, d"):
                kinds.setdefault(p, set()).add(d)
            self._numeric_predicates = {p for p, ds in kinds.items() if ds == {double} and p not in objects}
            self._used_predicates = objects | set(kinds)
        storid = storid_of(self._world, str(predicate))
        return storid is None or storid in self._numeric_predicates or storid not in self._used_predicates

    def _native_select(self, text: str) -> QueryResult | None:
        """owlready2's own engine; every value mapped back to its IRI, blank node or literal.

        None when owlready2 cannot prepare the query (it refuses IRIs the store has never
        seen, for one): rdflib answers instead.
        """
        prepared = self._native_prepared.get(text)
        if prepared is None:
            try:
                prepared = self._world.prepare_sparql(prefix_header() + text)
            except Exception:
                return None
            if len(self._native_prepared) < _PREPARED_CACHE_SIZE:
                self._native_prepared[text] = prepared
        variables = tuple(name.lstrip("?") for name in prepared.column_names)
        try:
            raw = prepared.execute_raw().fetchall()
        except sqlite3.Error:  # owlready2 wrote SQL that SQLite refuses: rdflib answers instead
            return None
        rows = tuple(_native_row(self._world, prepared.column_types, row) for row in raw)
        return QueryResult("select", variables, rows, engine="owlready2")

    def update(self, text: str, bindings: Mapping[str, Any] | None = None, *, source: str = "update") -> None:
        """Run a SPARQL 1.1 Update (INSERT DATA, DELETE/INSERT ... WHERE) and commit it.

        owlready2's native engine runs DELETE/INSERT ... WHERE in the shapes where it makes SPARQL's change
        (:mod:`wba_rules.kb.routing`, :meth:`update_route`); everything else (INSERT DATA, DELETE DATA,
        DELETE WHERE, the compiled rules) runs on rdflib over the same store. The text is parsed and
        checked before either runs. ``bindings`` are allowed in a single DELETE/INSERT ... WHERE
        (or DELETE WHERE); rdflib evaluates it with them as ``initBindings``, since
        owlready2's update engine takes no parameters.
        """
        prepared = check_bindable_update(text, bindings, source)
        refuse_update_datasets(prepared, source)
        try:
            with self._data:
                try:
                    if bindings:
                        _modify_with_bindings(self._graph, prepared, bindings_of(bindings))
                    else:
                        self._update_unbound(text, prepared)
                except QueryError:
                    raise
                except Exception as exc:
                    raise evaluation_error(exc, "update", source) from exc
        except BaseException:
            # a request is atomic (SPARQL 1.1 Update, 2): the operations before the failing one are undone
            self._world.graph.db.rollback()
            raise
        self.save()

    def update_route(self, text: str, bindings: Mapping[str, Any] | None = None, *,
                     source: str = "update") -> tuple[str, str]:
        """The engine that :meth:`update` would use, and why not the native one ('' when native).

        A malformed update or a bad bound value is the error :meth:`update` gives, naming ``source``.
        """
        prepared = check_bindable_update(text, bindings, source)
        refuse_update_datasets(prepared, source)
        refusal = "bound values (owlready2's update engine takes none)" if bindings else \
            self._update_refusal(prepared)
        return ("rdflib", refusal) if refusal else ("owlready2", "")

    def _update_refusal(self, prepared) -> str:
        return native_update_refusal(prepared.algebra, self._is_numeric_predicate, _DATA)

    def _update_unbound(self, text: str, prepared) -> None:
        # natively only where the router proves SQL's change SPARQL's (kb/routing.py)
        if not self._update_refusal(prepared):
            try:
                self._world.sparql(prefix_header() + text)
                return
            except Exception:
                self._world.graph.db.rollback()  # whatever part of the request it ran before giving up
        if all(op.name in ("Modify", "DeleteWhere") for op in prepared.algebra):
            _modify_with_bindings(self._graph, prepared, {})
        else:
            # CLEAR/DROP of DEFAULT or ALL (others are refused) clear the one graph: rdflib asks a dataset for
            # ALL and for DROP. New operations, since the prepared update is shared (kb.sparql.check_update).
            operations = [_cleared_default(op) if op.name in ("Clear", "Drop") else op for op in prepared.algebra]
            self._graph.update(Update(prepared.prologue, operations))

    def reason(self, reasoner: str = "hermit"):
        """Consistency check and classification with HermiT or Pellet (see :mod:`wba_rules.kb.reasoning`)."""
        from wba_rules.kb.reasoning import reason

        report = reason(self._world, reasoner)
        self.save()
        return report

    # --------------------------------------------------------------- exchange
    def to_graph(self) -> rdflib.Graph:
        """A copy of the whole KB (ontology and facts) as an in-memory rdflib graph."""
        out = rdflib.Graph()
        for name, iri in PREFIXES.items():
            out.bind(name, iri)
        for triple in self._graph.triples((None, None, None)):
            out.add(triple)
        return out

    def export(self, file_format: str = "ttl") -> str:
        """The whole KB (ontology and facts) as Turtle, N-Triples or JSON-LD."""
        if file_format not in EXPORT_FORMATS:
            raise KnowledgeBaseError(f"unknown export format {file_format!r}: expected one of "
                                     f"{', '.join(EXPORT_FORMATS)}")
        graph = self.to_graph()
        if file_format == "ttl":
            graph = exact_doubles(graph)
        return graph.serialize(format=EXPORT_FORMATS[file_format])

    def validate(self) -> tuple[bool, str]:
        """Check the KB against ``ontology/shapes.ttl`` with pySHACL: (conforms, report text)."""
        import pyshacl

        shapes = rdflib.Graph().parse(SHAPES_FILE, format="turtle")
        conforms, _, report = pyshacl.validate(self.to_graph(), shacl_graph=shapes, inference="none")
        # One query for every grasp point's unit approach (a sh:sparql constraint would run once per node).
        long = self.query(_NOT_UNIT_APPROACH, source="validate").column("g")
        if long:
            conforms = False
            report = str(report) + "".join(
                f"\nConstraint Violation (GraspPointShape): the approach is not a unit vector (squared length off "
                f"1 by more than 2e-3): <{g}>" for g in long)
        return bool(conforms), str(report)

    def snapshot(self, path: str | Path) -> None:
        """Write a consistent copy of the KB (committed state) to a new SQLite file ``path``."""
        self.save()
        target = sqlite3.connect(path)
        try:
            self._world.graph.db.backup(target)
        finally:
            target.close()

    def import_rdf(self, path: str | Path, file_format: str | None = None) -> int:
        """Add the triples of a Turtle, N-Triples or JSON-LD file; returns how many were read."""
        path = Path(path)
        fmt = EXPORT_FORMATS.get(file_format or path.suffix.lstrip("."), file_format)
        try:
            incoming = rdflib.Graph().parse(path, format=fmt)
        except Exception as exc:
            raise KnowledgeBaseError(f"cannot read RDF: {str(exc).splitlines()[0]}", source=str(path)) from None
        with self._data:
            self._graph.addN((s, p, o, self._graph) for s, p, o in incoming)
        self.save()
        return len(incoming)

    def stats(self) -> dict[str, Any]:
        """Counts of scenes, primitives by type and triples, and the KB format version."""
        return {**super().stats(), "format_version": KB_FORMAT_VERSION, "triples": len(self._graph)}


_DATA = str(DATA)


class _DefaultGraphOnly:
    """The dataset rdflib's update code asks for: the KB is one default graph (no named graphs)."""

    def __init__(self, graph) -> None:
        self.default_context = graph

    def get_context(self, name):
        raise QueryError(f"named graphs (GRAPH {name}) are not supported by the embedded KB")


def _cleared_default(operation):
    """A CLEAR DEFAULT in place of a CLEAR or DROP ``operation`` of DEFAULT or ALL, which is left as it is."""
    cleared = operation.clone()
    cleared.name, cleared["graphiri"], cleared.prologue = "Clear", "DEFAULT", operation.prologue
    return cleared


def _modify_with_bindings(graph, prepared, terms: Mapping[str, Any]) -> None:
    """Evaluate a DELETE/INSERT ... WHERE with rdflib and ``initBindings`` over owlready2's graph.

    rdflib's ``Graph.update`` refuses this: it wants a dataset unless the graph is a plain
    ``rdflib.Graph``, and owlready2's is a subclass. The context below answers that request
    with the one graph the KB has.
    """
    from rdflib import Variable
    from rdflib.plugins.sparql.sparql import QueryContext
    from rdflib.plugins.sparql.update import evalDeleteWhere, evalModify

    class Context(QueryContext):
        @property
        def dataset(self):
            return _DefaultGraphOnly(self.graph)

    for operation in prepared.algebra:
        ctx = Context(graph, initBindings={Variable(k): v for k, v in terms.items()})
        ctx.prologue = operation.prologue
        (evalModify if operation.name == "Modify" else evalDeleteWhere)(ctx, operation)


def _native_row(world: owlready2.World, column_types, raw) -> tuple:
    """One row of owlready2's raw SQL result as RDF terms, as owlready2's rdflib store maps them.

    ``column_types`` names each SQL column: a storage id ("objs", "onto"), or the first of
    a (value, datatype) pair, where the datatype is ``'o'`` for a resource, ``'@lang'``, 0
    or '' for a plain literal, or the storage id of the datatype IRI.
    """
    out, i = [], 0
    while i < len(raw):
        kind = column_types[i]
        if kind == "onto":
            out.append(URIRef(world.graph.c_2_onto[raw[i]].base_iri))
            i += 1
        elif kind == "objs":
            out.append(_term(world, raw[i], "o"))
            i += 1
        elif kind == "value":
            out.append(_term(world, raw[i], None))
            i += 1
        else:
            out.append(_term(world, raw[i], raw[i + 1]))
            i += 2
    return tuple(out)


def _term(world: owlready2.World, value, datatype):
    if value is None:
        return None
    if datatype == "o":
        return rdflib.BNode(-value) if value < 0 else URIRef(world._unabbreviate(value))
    if datatype is None:
        return rdflib.Literal(value)
    if isinstance(datatype, str) and datatype.startswith("@"):
        return rdflib.Literal(value, lang=datatype[1:])
    if datatype in ("", 0):
        return rdflib.Literal(value)
    return rdflib.Literal(value, datatype=URIRef(world._unabbreviate(datatype)))
