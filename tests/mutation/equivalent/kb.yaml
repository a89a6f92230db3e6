# Surviving mutants of wba_rules/kb/ that no test can tell from the original (python -m tests.mutation.run).
# Each entry: the module, the function (Class.method), one line the mutant adds (as `mutmut show`
# prints it, stripped; "deleted: LINE" when it only removes lines) and why no test can tell.
# A survivor not listed here is a gap in the tests.

# --- wba_rules/kb/base.py
- module: wba_rules/kb/base.py
  function: FactStore.primitives
  mutant: "order = np.argsort(table[\"iri\"].astype(str), kind=\"STABLE\")  # engines order IRIs their own way"
  reason: "NumPy reads a sort kind by its first letter, whatever its case, so \"STABLE\" is the same stable sort as
    \"stable\"."
- module: wba_rules/kb/base.py
  function: FactStore.primitives
  mutant: "order = np.argsort(table[\"iri\"].astype(str), kind=None)  # engines order IRIs their own way"
  reason: "Any sort puts distinct IRIs in the same order; only rows with one IRI (a primitive of two classes, or with
    two values of a property) could swap, and their order is whatever the engine's ORDER BY ?p leaves, which SPARQL does
    not define, so no correct test can expect one."

# --- wba_rules/kb/remote.py
- module: wba_rules/kb/remote.py
  function: RemoteKnowledgeBase.replace_derived
  mutant: "if (scenes) or True else []"
  reason: "With no scenes the mutant sends a DELETE over VALUES ?scene { }, valid SPARQL 1.1 (DataBlockValue*) that has
    no solution and so deletes nothing: the same as sending no DELETE
    (tests/integration/test_kb.py::check_replace_derived runs that case on Oxigraph)."

# --- wba_rules/kb/store.py
- module: wba_rules/kb/store.py
  function: KnowledgeBase.primitives
  mutant: "rows = [] if ids[\"type\"] is None and not classes else db.execute("
  reason: "Where the two differ the query still finds no rows: with rdf:type unknown it asks for p = NULL, which matches
    nothing, and with no class known SQLite's IN () matches nothing; both give the empty list the original returns."
