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
- module: wba_rules/kb/remote.py
  function: RemoteKnowledgeBase.align
  mutant: "body = rdflib.Graph().parse(path, ).serialize(format=\"nt\")"
  reason: "Without a format rdflib's Graph.parse guesses one from the file name (rdflib.util.guess_format) and falls
    back to Turtle when it cannot; the path is a shipped alignment module of namespace.ALIGNMENTS, whose only file,
    wba-soma.ttl, guesses as turtle: the format the original names."
- module: wba_rules/kb/remote.py
  function: RemoteKnowledgeBase.align
  mutant: "body = rdflib.Graph().parse(path, format=None).serialize(format=\"nt\")"
  reason: "format=None is rdflib's default, so this is the mutant above: the format guessed from wba-soma.ttl's
    name is turtle."

# --- wba_rules/kb/routing.py
- module: wba_rules/kb/routing.py
  function: _check_query
  mutant: "kind = aggregate.name.rstrip(\"XX_XX\")"
  reason: "rstrip takes a set of characters, and {X, _} strips the same as {_} from rdflib's aggregate names
    (Aggregate_Count, Aggregate_Sum, ..., Aggregate_GroupConcat): each ends in a lowercase letter, so neither set
    strips anything."
- module: wba_rules/kb/routing.py
  function: _check_query
  mutant: "kind = aggregate.name.rstrip(None)"
  reason: "rstrip(None) strips whitespace, and rdflib's aggregate names (Aggregate_Count, ..., Aggregate_GroupConcat)
    have none, nor a trailing underscore for the original to strip: the name is the same either way."
- module: wba_rules/kb/routing.py
  function: _check_query
  mutant: "kind = aggregate.name.lstrip(\"_\")"
  reason: "rdflib's aggregate names (Aggregate_Count, ..., Aggregate_GroupConcat) start with A and end with a
    lowercase letter: stripping underscores from either end leaves them as they are."

# --- wba_rules/kb/sparql.py
- module: wba_rules/kb/sparql.py
  function: refuse_datasets
  mutant: "name = getattr(node, \"name\", None)"
  reason: "The name is only compared with \"ServiceGraphPattern\" and \"Graph\": a node without a name is neither,
    whether its name is read as \"\" or as None."
- module: wba_rules/kb/sparql.py
  function: refuse_datasets
  mutant: "name = getattr(node, \"name\", \"XXXX\")"
  reason: "The name is only compared with \"ServiceGraphPattern\" and \"Graph\": a node without a name (a row of
    VALUES) is neither, whether its name is read as \"\" or as \"XXXX\"."
- module: wba_rules/kb/sparql.py
  function: refuse_update_datasets
  mutant: "where = [getattr(node, \"name\", \"XXXX\") for node in _walk(dict.get(operation, \"where\"))]"
  reason: "The names are only searched for \"ServiceGraphPattern\" and \"Graph\": a node without a name (a row of
    VALUES) is neither, whether its name is read as \"\" or as \"XXXX\"."
- module: wba_rules/kb/sparql.py
  function: refuse_update_datasets
  mutant: "where = [getattr(node, \"name\", None) for node in _walk(dict.get(operation, \"where\"))]"
  reason: "The names are only searched for \"ServiceGraphPattern\" and \"Graph\": a node without a name (a row of
    VALUES) is neither, whether its name is read as \"\" or as None."
- module: wba_rules/kb/sparql.py
  function: _ExactLiteral._literal_n3
  mutant: "return super()._literal_n3(None, qname_callback)"
  reason: "rdflib's Literal._literal_n3 only tests use_plain for truth (`if use_plain and ...`), and None is as false
    as False."

# --- wba_rules/kb/store.py
- module: wba_rules/kb/store.py
  function: KnowledgeBase.primitives
  mutant: "rows = [] if ids[\"type\"] is None and not classes else db.execute("
  reason: "Where the two differ the query still finds no rows: with rdf:type unknown it asks for p = NULL, which matches
    nothing, and with no class known SQLite's IN () matches nothing; both give the empty list the original returns."
- module: wba_rules/kb/store.py
  function: KnowledgeBase.primitives
  mutant: "at = np.searchsorted(subjects, s_col, sorter=order).clip(None, n - 1)"
  reason: "np.searchsorted returns positions from 0 to n, never below 0, so a lower bound of 0 in the clip changes
    nothing."
- module: wba_rules/kb/store.py
  function: KnowledgeBase._derived_on
  mutant: "if None in ids.values() and not scene_ids:"
  reason: "Where the two differ the SQL still finds no hypothesis: with an IRI never stored it asks for a column =
    NULL, which matches nothing, and with no scene stored SQLite's IN () matches nothing; both return the empty list
    the original returns."
- module: wba_rules/kb/store.py
  function: _native_row
  mutant: "out.append(None)"
  reason: "Only a \"value\" column is changed, which owlready2 gives to a constant in the SELECT clause; the router
    (routing.py) sends owlready2 only projections of variables bound by the pattern and aggregates of them, whose
    columns are objs or datas, so no query reaches this branch."
- module: wba_rules/kb/store.py
  function: _native_row
  mutant: "i += 2"
  reason: "Only a \"value\" column is changed, which owlready2 gives to a constant in the SELECT clause; the router
    (routing.py) sends owlready2 only projections of variables bound by the pattern and aggregates of them, whose
    columns are objs or datas, so no query reaches this branch."
- module: wba_rules/kb/store.py
  function: KnowledgeBase.align
  mutant: "if not self.query(\"ask { ?o a owl:ontology }\", {\"o\": URIRef(iri)}).boolean:"
  reason: "The lowered ASK never matches, so the module is loaded again on every call; owlready2 loads an
    ontology it holds already as a no-op (686 triples after one call and after two), so only the time differs."
- module: wba_rules/kb/store.py
  function: KnowledgeBase.import_rdf
  mutant: "fmt = EXPORT_FORMATS.get(file_format or path.suffix.rstrip(\".\"), file_format)"
  reason: "With the suffix not found the format is None and rdflib guesses it from the file name, which gives
    the same format as the table for each of its suffixes (rdflib.util.guess_format: turtle, nt, json-ld)."
- module: wba_rules/kb/facts.py
  function: encode_flat_ranges
  mutant: "deltas[3:-2:2] = ends[1:] - ends[:-1]"
  reason: "deltas has an even length 2k + 2, so stepping by 2 from index 3 the stops -1 and -2 take the same odd
    indices, 3 to 2k - 1: the same slice."
- module: wba_rules/kb/store.py
  function: KnowledgeBase.primitives
  mutant: "\"id\": np.full(n, None, dtype=None),"
  reason: "np.full with the fill value None makes an object array whatever dtype says, so the column is the same."
- module: wba_rules/kb/store.py
  function: KnowledgeBase.primitives
  mutant: "subjects = np.array([row[0] for row in rows], dtype=None)"
  reason: "The row ids are Python ints below 2^63, which NumPy stores as int64 without being told; an empty
    list would give float64, but with no rows `place` returns before it uses the array."
- module: wba_rules/kb/facts.py
  function: decode_flat_ranges
  mutant: "raw = stream.decompress(packed, _MAX_DELTA_BYTES + 2)"
  reason: "The limit only bounds how much is inflated: any output longer than _MAX_DELTA_BYTES, one byte or two
    over, is refused by the next line with the same message, and shorter output is the same either way."
