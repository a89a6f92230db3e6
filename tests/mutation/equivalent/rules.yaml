# Surviving mutants of wba_rules/rules/ that no test can tell from the original (python -m tests.mutation.run).
# Each entry: the module, the function (Class.method), one line the mutant adds (as `mutmut show`
# prints it, stripped; "deleted: LINE" when it only removes lines) and why no test can tell.
# A survivor not listed here is a gap in the tests.

# --- wba_rules/rules/__init__.py
- module: wba_rules/rules/__init__.py
  function: derive_into
  mutant: "scenes = sorted({str(s) for s in table[\"scene\"]} | ({str(scene)} if (scene) and False else set()))"
  reason: "The stale hypotheses are found through the scene's primitives (?prim wba:inScene ?scene), so a scene given adds nothing to the scenes of the table read from it: one with primitives is already among them, one without has no hypotheses to remove."
- module: wba_rules/rules/__init__.py
  function: derive_into
  mutant: "scenes = sorted({str(s) for s in table[\"scene\"]} | ({str(scene)} if (scene) or True else set()))"
  reason: "Adds the scene IRI \"None\", which no primitive is in: replace_derived finds no hypotheses through it (as above)."
- module: wba_rules/rules/__init__.py
  function: derive_into
  mutant: "scenes = sorted({str(s) for s in table[\"scene\"]} | ({str(None)} if scene else set()))"
  reason: "As above: the scene given is in the table's scenes whenever it has primitives, and \"None\" has none."
# --- wba_rules/rules/engine.py
- module: wba_rules/rules/engine.py
  function: _sorted
  mutant: "order = np.argsort(np.asarray(iris, dtype=str), )"
  reason: The primitives' IRIs in a table are distinct (each names one primitive), so a stable and an unstable sort give the same order.
- module: wba_rules/rules/engine.py
  function: _sorted
  mutant: "order = np.argsort(np.asarray(iris, dtype=str), kind=None)"
  reason: As above, the IRIs are distinct, so the default sort gives the same order as the stable one.
# --- wba_rules/rules/hypotheses.py
- module: wba_rules/rules/hypotheses.py
  function: derivation_facts
  mutant: "rule_rows = list(range(1, 2 + len(rules)))"
  reason: Columns pair subjects with objects by zip, and there is one force threshold per rule, so the extra row gets no fact (only the count insert_scene returns, which replace_derived ignores, grows).
- module: wba_rules/rules/hypotheses.py
  function: write_hypotheses
  mutant: "write_text_safely(path, json.dumps(document, indent=None) + \"\\n\")"
  reason: Layout only; the format is the JSON value, which readers parse.
- module: wba_rules/rules/hypotheses.py
  function: write_hypotheses
  mutant: "write_text_safely(path, json.dumps(document, ) + \"\\n\")"
  reason: "As indent=None: layout only."
- module: wba_rules/rules/hypotheses.py
  function: write_hypotheses
  mutant: "write_text_safely(path, json.dumps(document, indent=2) + \"\\n\")"
  reason: Layout only (two spaces instead of one).
# --- wba_rules/rules/ruleset.py
- module: wba_rules/rules/ruleset.py
  function: _Problems.warn
  mutant: "warnings.warn(PlausibilityWarning(format_problem(where, message)), )"
  reason: The stack level only changes which frame the warning is attributed to; its category and message are the same, and the CLI prints the message alone (no source location).
- module: wba_rules/rules/ruleset.py
  function: _Problems.warn
  mutant: "warnings.warn(PlausibilityWarning(format_problem(where, message)), stacklevel=5)"
  reason: "As the default stack level: only the frame the warning is attributed to changes."
- module: wba_rules/rules/ruleset.py
  function: _body
  mutant: "intended = difflib.get_close_matches(name, list(BODY_PARAMETERS), cutoff=0.6)"
  reason: Only the best match, intended[0], is used, and it is the same whether one or three matches are asked for.
- module: wba_rules/rules/ruleset.py
  function: _rules
  mutant: "ok = None"
  reason: ok is only read as `not ok`, and None is false as False is.
# --- wba_rules/rules/source.py
- module: wba_rules/rules/source.py
  function: _Builder._scalar
  mutant: "return yaml.SafeLoader.construct_scalar(_LOADER, node) if (node.tag == _STR) and False else \\"
  reason: "For a str node construct_object calls construct_yaml_str, which returns construct_scalar(node): the same string."
- module: wba_rules/rules/source.py
  function: _Builder._scalar
  mutant: "_LOADER.construct_object(node, )"
  reason: deep=False is construct_object's default.
# --- wba_rules/rules/sparql.py
- module: wba_rules/rules/sparql.py
  function: _condition
  mutant: "binds.append(f\"BIND({_min([_d(2), *ramps])} AS ?d{k})\")"
  reason: A measure condition has at least one bound, and each bound's ramp is clipped to [0, 1], so the minimum starting from 2 equals the one starting from 1.
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, None, ())"
  reason: The empty derivation has no results, so derivation_facts and records never read its table.
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"XXiriXX\": [], \"id\": [], \"type\": [], \"rms\": []}, ())"
  reason: The empty derivation has no results, so its table's columns are never read.
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"IRI\": [], \"id\": [], \"type\": [], \"rms\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"iri\": [], \"XXidXX\": [], \"type\": [], \"rms\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"iri\": [], \"ID\": [], \"type\": [], \"rms\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"iri\": [], \"id\": [], \"XXtypeXX\": [], \"rms\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"iri\": [], \"id\": [], \"TYPE\": [], \"rms\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"iri\": [], \"id\": [], \"type\": [], \"XXrmsXX\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "empty = Derivation(ruleset, {\"iri\": [], \"id\": [], \"type\": [], \"RMS\": []}, ())"
  reason: "As above: the empty derivation's table is never read."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "facts, described = derivation_facts(empty, None)"
  reason: "derivation_facts uses the time only for prov:generatedAtTime of hypotheses, and the empty derivation has none (the compiled updates get the time separately)."
- module: wba_rules/rules/sparql.py
  function: derive_in_store
  mutant: "facts, described = derivation_facts(empty, )"
  reason: "As above: the empty derivation has no hypotheses to stamp."
- module: wba_rules/rules/sparql.py
  function: stored_hypotheses
  mutant: "\"/\", )[-1], \"confidence\": float(c)} for h, p, rule, t, c in result.rows]"
  reason: rsplit without a limit still gives the last segment as [-1].
- module: wba_rules/rules/sparql.py
  function: stored_hypotheses
  mutant: "out = [{\"iri\": str(h), \"primitive\": str(p), \"rule\": str(rule), \"affordance\": str(t).rsplit(\"#\", )[-1].rsplit("
  reason: "rsplit without a limit still gives the text after the last '#' as [-1]."
- module: wba_rules/rules/sparql.py
  function: stored_hypotheses
  mutant: "out = [{\"iri\": str(h), \"primitive\": str(p), \"rule\": str(rule), \"affordance\": str(t).split(\"#\", 1)[-1].rsplit("
  reason: "A type IRI has at most one '#' (a fragment cannot hold another; ruleset names and versions allow none), so splitting at the first or the last is the same."
- module: wba_rules/rules/sparql.py
  function: stored_hypotheses
  mutant: "out = [{\"iri\": str(h), \"primitive\": str(p), \"rule\": str(rule), \"affordance\": str(t).rsplit(\"#\", 2)[-1].rsplit("
  reason: "rsplit with a limit of 2 still gives the text after the last '#' as [-1]."
- module: wba_rules/rules/sparql.py
  function: stored_hypotheses
  mutant: "\"/\", 2)[-1], \"confidence\": float(c)} for h, p, rule, t, c in result.rows]"
  reason: rsplit with a limit of 2 still gives the last segment as [-1].
# --- wba_rules/rules/swrl.py
- module: wba_rules/rules/swrl.py
  function: add_swrl
  mutant: "alias = type(_LENGTH_ALIAS, (owlready2.DataProperty,), {\"XXnamespaceXX\": onto})"
  reason: "Inside `with onto:` owlready2 puts a class without a namespace in onto: the world gets the same triples (checked by comparing the graphs)."
- module: wba_rules/rules/swrl.py
  function: add_swrl
  mutant: "alias = type(_LENGTH_ALIAS, (owlready2.DataProperty,), {\"NAMESPACE\": onto})"
  reason: "As above: inside `with onto:` the property is created in onto all the same."
- module: wba_rules/rules/swrl.py
  function: add_swrl
  mutant: "cls = type(rule.name, (owlready2.Thing,), {\"XXnamespaceXX\": onto})"
  reason: "As above: inside `with onto:` each rule class is created in onto all the same."
- module: wba_rules/rules/swrl.py
  function: add_swrl
  mutant: "cls = type(rule.name, (owlready2.Thing,), {\"NAMESPACE\": onto})"
  reason: "As above: inside `with onto:` each rule class is created in onto all the same."
- module: wba_rules/rules/swrl.py
  function: add_swrl
  mutant: "owlready2.Imp(namespace=None).set_as_rule(swrl_rule(rule), namespaces=[onto, wba])"
  reason: "Imp's namespace defaults to the current one, onto inside `with onto:`: the same rule triples."
- module: wba_rules/rules/swrl.py
  function: pellet_matches
  mutant: "owlready2.sync_reasoner_pellet(world, infer_property_values=None, infer_data_property_values=False, debug=0)"
  reason: "owlready2 only tests `if infer_property_values:`, and None is false as False is."
- module: wba_rules/rules/swrl.py
  function: pellet_matches
  mutant: "owlready2.sync_reasoner_pellet(world, infer_property_values=False, infer_data_property_values=None, debug=0)"
  reason: "owlready2 only tests `if infer_data_property_values:`, and None is false as False is."
- module: wba_rules/rules/swrl.py
  function: pellet_matches
  mutant: "owlready2.sync_reasoner_pellet(world, infer_data_property_values=False, debug=0)"
  reason: The default of infer_property_values is False.
- module: wba_rules/rules/swrl.py
  function: pellet_matches
  mutant: "owlready2.sync_reasoner_pellet(world, infer_property_values=False, debug=0)"
  reason: The default of infer_data_property_values is False.
- module: wba_rules/rules/swrl.py
  function: pellet_matches
  mutant: "owlready2.sync_reasoner_pellet(world, infer_property_values=True, infer_data_property_values=False, debug=0)"
  reason: "The wba ontology and its alignments declare no property axioms (no inverse, transitive, chained or equivalent object properties, no hasValue superclass) and the SWRL heads are class atoms, so Pellet has no object property value to infer: the world and the matches are the same."
# --- wba_rules/rules/testing.py
- module: wba_rules/rules/testing.py
  function: _in
  mutant: "return st.floats(low, high, allow_nan=None, allow_infinity=False)"
  reason: A Range is two floats and Hypothesis allows NaN with allow_nan=None only when both bounds are None, so no NaN is drawn either way.
- module: wba_rules/rules/testing.py
  function: _in
  mutant: "return st.floats(low, high, allow_infinity=False)"
  reason: "As allow_nan=None (its default): with the bounds given no NaN is drawn."
- module: wba_rules/rules/testing.py
  function: _table
  mutant: "table[key] = np.array([fields.get(key, nan3)], dtype=None)"
  reason: Every vector field is a tuple of Python floats (the drawn values or NaN), so NumPy infers float64 anyway.
- module: wba_rules/rules/testing.py
  function: _table
  mutant: "table[key] = np.array([fields.get(key, nan3)], )"
  reason: "As dtype=None: the vectors are floats, so the array is float64."
- module: wba_rules/rules/testing.py
  function: _table
  mutant: "table[key] = np.array([fields.get(key, math.nan)], dtype=None)"
  reason: Every scalar field is a Python float (drawn, 0.0, or NaN), so NumPy infers float64 anyway.
- module: wba_rules/rules/testing.py
  function: _table
  mutant: "table[key] = np.array([fields.get(key, math.nan)], )"
  reason: "As dtype=None: the scalars are floats, so the array is float64."
- module: wba_rules/rules/testing.py
  function: _table
  mutant: "table[key] = np.array([fields.get(key, None)], dtype=np.float64)"
  reason: "np.array([None], dtype=np.float64) is [nan]: a missing scalar is NaN either way."
- module: wba_rules/rules/testing.py
  function: _table
  mutant: "table[key] = np.array([fields.get(key, )], dtype=np.float64)"
  reason: "As the default None: np.array([None], dtype=np.float64) is [nan]."
- module: wba_rules/rules/engine.py
  function: measure_values
  mutant: "values = np.asarray(table[column], )"
  reason: Table columns are float arrays (table_from_document and the KB both make them so); an integer column given by hand compares and ramps to the same values.
- module: wba_rules/rules/ruleset.py
  function: _text
  mutant: "return \"XXXX\""
  reason: This return follows a problem already added (the value is not a string), so the ruleset is refused either way, and "XXXX" passes the name pattern as "" skips it, adding no problem.
- module: wba_rules/rules/ruleset.py
  function: _uses
  mutant: "if not names and not isinstance(value, str):"
  reason: With no names any() over them is False, and a value that is no string reads as a number, a constant or a container literal without names, so names_in finds none (or fails, which also returns False).
