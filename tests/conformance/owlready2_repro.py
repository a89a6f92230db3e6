"""Minimal reproductions of owlready2's native SPARQL engine answering otherwise than SPARQL (rdflib as reference).

Run: .venv/bin/python tests/conformance/owlready2_repro.py  (prints: case, query, rdflib, owlready2 native)
See docs/owlready2-native-engine.md; wba_rules/kb/routing.py keeps these shapes off the native engine.
"""

import owlready2, rdflib
world = owlready2.World()
onto = world.get_ontology("http://example.org/o#")
g = world.as_rdflib_graph()
data = """@prefix : <http://example.org/o#> .
:a a :Plane ; :area 0.5 ; :p :x . :b a :Plane ; :area 2.0 .
:x1 :p 1 . :x2 :p 1 . :x3 :q 2 ."""
with onto:
    for t in rdflib.Graph().parse(data=data, format="turtle"):
        g.add(t)
P = "PREFIX : <http://example.org/o#>\n"
cases = {
 "FILTER on an unbound variable": "SELECT ?s WHERE { ?s :area ?a FILTER(?a > ?min) }",
 "variable predicate": "SELECT ?p WHERE { :b ?p ?o }",
 "sub-select": "SELECT ?s ?m WHERE { { SELECT (MAX(?v) AS ?m) WHERE { ?x :area ?v } } ?s :area ?m }",
 "pattern without variables": "SELECT * WHERE { :a :p :x }",
}
for name, q in cases.items():
    ref = [tuple(str(t) for t in r) for r in rdflib.Graph().parse(data=data, format="turtle").query(P + q)]
    try:
        nat = [tuple(str(t) for t in r) for r in world.sparql(P + q)]
    except Exception as e:
        nat = f"{type(e).__name__}: {str(e).splitlines()[0][:80]}"
    print(f"{name}\t{q}\t{ref}\t{nat}")
