"""Bulk writes into owlready2's quadstore: a scene's facts in a few ``executemany`` calls.

Going through owlready2's rdflib store costs several SQL statements and Python calls per
triple (about 21,000 triples/s, so 86 s for 10^5 primitives). Here a scene's facts arrive
as columns (one predicate, many subjects; :class:`~wba_rules.kb.facts.SceneFacts`), IRIs
are abbreviated once per distinct IRI, and the rows go into owlready2's ``objs`` and
``datas`` tables with exactly the values its rdflib store would write (see
``owlready2.rdflib_store._rdflib_2_owlready``). This writes plain facts only: no Python
entity of owlready2 is created or updated, which is right for individuals wba-rules
asserts and never loads as owlready2 objects.

Most of the remaining time is SQLite maintaining owlready2's three indexes per table row by
row. When one write brings more rows than a table holds, dropping those indexes and
building them again afterwards is about a third faster; it happens inside the write's
transaction, so a crash leaves the old indexes in place.
"""

from __future__ import annotations

from itertools import repeat
from typing import Iterable

import owlready2

from wba_rules.kb.facts import SceneFacts

__all__ = ["insert_scene", "delete_subjects", "storid_of"]

_CHUNK = 500


def storid_of(world: owlready2.World, iri: str) -> int | None:
    """The row id of an IRI, or None if the store has never seen it."""
    row = world.graph.db.execute("SELECT storid FROM resources WHERE iri=? LIMIT 1", (iri,)).fetchone()
    return row[0] if row else None


class _Abbreviator:
    """IRIs to owlready2 row ids, handing out new ids for IRIs the store has not seen."""

    def __init__(self, db) -> None:
        self.db = db
        self.cache: dict[str, int] = {}
        self.absent: set[str] = set()  # looked up, not in the store
        self.new: list[tuple[int, str]] = []
        self.current = db.execute("SELECT current_resource FROM store").fetchone()[0]

    def preload(self, prefix: str) -> None:
        """Look up every known IRI that starts with ``prefix`` in one range scan."""
        upper = prefix[:-1] + chr(ord(prefix[-1]) + 1)
        self.cache.update((iri, storid) for storid, iri in self.db.execute(
            "SELECT storid, iri FROM resources WHERE iri >= ? AND iri < ?", (prefix, upper)))

    def lookup(self, iris) -> None:
        """Look up many IRIs in a few queries: a range scan per shared prefix (the primitives of
        one scene), chunks of ``IN (...)`` for the rest."""
        missing = [iri for iri in set(iris) if iri not in self.cache]
        by_prefix: dict[str, int] = {}
        for iri in missing:
            prefix = iri.rsplit("/", 1)[0] + "/"
            by_prefix[prefix] = by_prefix.get(prefix, 0) + 1
        for prefix, count in by_prefix.items():
            if count >= _CHUNK:
                self.preload(prefix)
        missing = [iri for iri in missing if iri not in self.cache]
        for start in range(0, len(missing), _CHUNK):
            chunk = missing[start:start + _CHUNK]
            self.cache.update((iri, storid) for storid, iri in self.db.execute(
                f"SELECT storid, iri FROM resources WHERE iri IN ({','.join('?' * len(chunk))})", chunk))
        self.absent.update(iri for iri in missing if iri not in self.cache)

    def __call__(self, iri: str, known_absent: bool = False) -> int:
        storid = self.cache.get(iri)
        if storid is None:
            known_absent = known_absent or iri in self.absent
            row = None if known_absent else self.db.execute(
                "SELECT storid FROM resources WHERE iri=? LIMIT 1", (iri,)).fetchone()
            if row is None:
                self.current += 1
                storid = self.current
                self.new.append((storid, iri))
            else:
                storid = row[0]
            self.cache[iri] = storid
        return storid

    def flush(self) -> None:
        self.db.executemany("INSERT INTO resources VALUES (?, ?)", self.new)
        self.db.execute("UPDATE store SET current_resource = ?", (self.current,))
        self.new = []


def insert_scene(world: owlready2.World, ontology: owlready2.Ontology, table: SceneFacts) -> int:
    """Insert a scene's facts into ``ontology``; returns the number of triples written.

    Subjects are expected under ``table.scene + "/"`` (looked up in one range scan); others
    are looked up one by one.
    """
    db = world.graph.db
    context = ontology.graph.c
    abbreviate = _Abbreviator(db)
    abbreviate.preload(table.scene + "/")
    subject_ids = [abbreviate(table.subjects[0])]
    subject_ids += [abbreviate(iri, known_absent=iri not in abbreviate.cache) for iri in table.subjects[1:]]
    objs = [c for c in table.columns if c.datatype is None]
    datas = [c for c in table.columns if c.datatype is not None]
    abbreviate.lookup(iri for c in objs for iri in c.objects)
    object_ids = {iri: abbreviate(iri) for c in objs for iri in set(c.objects)}
    abbreviate.flush()  # also opens the transaction before any index is dropped
    with _indexes_rebuilt_if_larger(db, "objs", sum(len(c.subjects) for c in objs)):
        for c in objs:
            db.executemany("INSERT OR IGNORE INTO objs VALUES (?, ?, ?, ?)",
                           zip(repeat(context), map(subject_ids.__getitem__, c.subjects),
                               repeat(abbreviate(c.predicate)), map(object_ids.__getitem__, c.objects)))
    with _indexes_rebuilt_if_larger(db, "datas", sum(len(c.subjects) for c in datas)):
        for c in datas:
            datatype = abbreviate(c.datatype) if c.datatype else 0  # 0: a plain string
            db.executemany("INSERT OR IGNORE INTO datas VALUES (?, ?, ?, ?, ?)",
                           zip(repeat(context), map(subject_ids.__getitem__, c.subjects),
                               repeat(abbreviate(c.predicate)), c.objects, repeat(datatype)))
    abbreviate.flush()  # predicates or datatypes seen for the first time
    return len(table)


class _indexes_rebuilt_if_larger:
    """Drop ``table``'s indexes for the block when ``incoming`` rows outnumber those it holds."""

    def __init__(self, db, table: str, incoming: int) -> None:
        self.db, self.table, self.indexes = db, table, []
        held = db.execute(f"SELECT max(rowid) FROM {table}").fetchone()[0] or 0
        if incoming > max(held, 10_000):
            self.indexes = db.execute("SELECT name, sql FROM sqlite_master WHERE type = 'index' AND tbl_name = ? "
                                      "AND sql IS NOT NULL", (table,)).fetchall()

    def __enter__(self) -> None:
        if self.indexes:
            assert self.db.in_transaction  # DDL outside a transaction would commit the drop at once
        for name, _ in self.indexes:
            self.db.execute(f'DROP INDEX "{name}"')

    def __exit__(self, *exc_info) -> None:
        for _, sql in self.indexes:
            self.db.execute(sql)


def delete_subjects(world: owlready2.World, subjects: Iterable[int]) -> None:
    """Delete every triple whose subject is one of these row ids."""
    db = world.graph.db
    rows = [(s,) for s in subjects]
    db.executemany("DELETE FROM objs WHERE s = ?", rows)
    db.executemany("DELETE FROM datas WHERE s = ?", rows)
