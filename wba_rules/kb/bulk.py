"""Bulk writes into owlready2's quadstore: many triples in a few ``executemany`` calls.

Going through owlready2's rdflib store costs several SQL statements and Python calls per
triple (about 21,000 triples/s, so 86 s for 10^5 primitives). Here IRIs are abbreviated in
one pass with a local cache, new ones are inserted together, and the rows go into
owlready2's ``objs`` and ``datas`` tables in one ``executemany`` each, with exactly the
values its rdflib store would write (see ``owlready2.rdflib_store._rdflib_2_owlready``). This
writes plain facts only: no Python entity of owlready2 is created or updated, which is right
for individuals wba-rules asserts and never loads as owlready2 objects.
"""

from __future__ import annotations

from typing import Iterable

import owlready2

__all__ = ["insert_facts", "delete_subjects", "storid_of"]


def storid_of(world: owlready2.World, iri: str) -> int | None:
    """The row id of an IRI, or None if the store has never seen it."""
    row = world.graph.db.execute("SELECT storid FROM resources WHERE iri=? LIMIT 1", (iri,)).fetchone()
    return row[0] if row else None


def insert_facts(world: owlready2.World, ontology: owlready2.Ontology, facts: Iterable[tuple]) -> int:
    """Insert facts (:data:`wba_rules.kb.facts.Fact` tuples) into ``ontology``; returns the count."""
    db = world.graph.db
    context = ontology.graph.c
    cache: dict[str, int] = {}
    new_resources: list[tuple[int, str]] = []
    current = db.execute("SELECT current_resource FROM store").fetchone()[0]

    def abbreviate(iri: str) -> int:
        nonlocal current
        storid = cache.get(iri)
        if storid is None:
            storid = storid_of(world, iri)
            if storid is None:
                current += 1
                storid = current
                new_resources.append((storid, iri))
            cache[iri] = storid
        return storid

    objs: list[tuple] = []
    datas: list[tuple] = []
    for s, p, o, datatype in facts:
        if datatype is None:
            objs.append((context, abbreviate(s), abbreviate(p), abbreviate(o)))
        elif datatype == "":
            datas.append((context, abbreviate(s), abbreviate(p), o, 0))  # a plain string
        else:
            datas.append((context, abbreviate(s), abbreviate(p), o, abbreviate(datatype)))
    db.executemany("INSERT INTO resources VALUES (?, ?)", new_resources)
    db.execute("UPDATE store SET current_resource = ?", (current,))
    db.executemany("INSERT OR IGNORE INTO objs VALUES (?, ?, ?, ?)", objs)
    db.executemany("INSERT OR IGNORE INTO datas VALUES (?, ?, ?, ?, ?)", datas)
    return len(objs) + len(datas)


def delete_subjects(world: owlready2.World, subjects: Iterable[int]) -> None:
    """Delete every triple whose subject is one of these row ids."""
    db = world.graph.db
    rows = [(s,) for s in subjects]
    db.executemany("DELETE FROM objs WHERE s = ?", rows)
    db.executemany("DELETE FROM datas WHERE s = ?", rows)
