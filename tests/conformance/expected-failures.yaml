# Cases of the W3C SPARQL suites that a store fails, each with the reason.
# tests/conformance/test_w3c_sparql.py fails when a listed case passes or an unlisted
# one fails. Regenerate with: python -m tests.conformance.report --write-expected
embedded:
  data-r2/basic/quotes-3: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/basic/quotes-4: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/basic/term-6: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/basic/term-7: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/distinct/distinct-1: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/distinct/distinct-9: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/distinct/no-distinct-1: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/distinct/no-distinct-9: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/dawg-datatype-1: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/dawg-datatype-2: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/expr-builtin/dawg-lang-3: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/dawg-str-1: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/dawg-str-2: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/sameTerm-eq: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/sameTerm-not-eq: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-builtin/sameTerm-simple: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-equals/eq-2-1: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-equals/eq-2-2: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-equals/eq-graph-1: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-equals/eq-graph-2: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/expr-equals/eq-graph-4: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/open-world/date-1: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/date-3: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-cmp-01: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-cmp-02: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-eq-01: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/open-world/open-eq-02: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/open-world/open-eq-03: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  data-r2/open-world/open-eq-04: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-eq-06: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-eq-08: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-eq-10: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-eq-11: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/open-world/open-eq-12: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/optional-filter/dawg-optional-filter-005-simplified: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/limit-2: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/limit-4: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/offset-1: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/offset-2: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/offset-4: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/slice-2: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/slice-4: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/solution-seq/slice-5: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  data-r2/syntax-sparql1/syntax-lit-08: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql2/syntax-general-08: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql3/blabel-cross-graph-bad: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql3/blabel-cross-optional-bad: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql3/blabel-cross-union-bad: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql3/syn-bad-26: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-34: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-35: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-36: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-37: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-38: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-GRAPH-breaks-BGP: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-OPT-breaks-BGP: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql4/syn-bad-UNION-breaks-BGP: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/aggregates/agg-avg-02: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/aggregates/agg-empty-group: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/aggregates/agg-err-01: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/aggregates/agg-err-02: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/aggregates/agg-max-01: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  sparql11/aggregates/agg-max-02: 'the embedded store answers otherwise than rdflib on its own graph: owlready2''s quadstore keeps literals by value ("01" and "1" become one term), or the router''s engine differs'
  sparql11/aggregates/agg-min-02: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/aggregates/agg-sum-02: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/aggregates/agg08: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/aggregates/agg09: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/aggregates/agg10: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/aggregates/agg11: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/aggregates/agg12: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/csv-tsv-res/tsv03: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/functions/bnode01: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/functions/coalesce01: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/functions/plus-1: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/functions/plus-2: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/functions/strdt01: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/functions/strdt03: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/grouping/group06: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/grouping/group07: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/project-expression/projexp03: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/property-path/pp37: rdflib's evaluator gives this answer on its own in-memory graph too (upstream rdflib)
  sparql11/syntax-query/test_43: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-query/test_44: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-query/test_45: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-query/test_60: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-query/test_61a: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-query/test_62a: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-query/test_65: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-update-1/test_38: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-update-1/test_39: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-update-1/test_40: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-update-1/test_54: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
oxigraph:
  data-r2/basic/term-6: 'Oxigraph''s answer differs from the W3C result: 0 solutions, expected 1 [remote]'
  data-r2/basic/term-7: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/dataset/dawg-dataset-03: 'Oxigraph''s answer differs from the W3C result: 0 solutions, expected 2 [remote]'
  data-r2/dataset/dawg-dataset-06: 'Oxigraph''s answer differs from the W3C result: 0 solutions, expected 1 [remote]'
  data-r2/dataset/dawg-dataset-07: 'Oxigraph''s answer differs from the W3C result: 2 solutions, expected 3 [remote]'
  data-r2/dataset/dawg-dataset-08: 'Oxigraph''s answer differs from the W3C result: 0 solutions, expected 1 [remote]'
  data-r2/dataset/dawg-dataset-11: 'Oxigraph''s answer differs from the W3C result: 4 solutions, expected 8 [remote]'
  data-r2/dataset/dawg-dataset-12b: 'Oxigraph''s answer differs from the W3C result: 6 solutions, expected 12 [remote]'
  data-r2/distinct/distinct-1: 'Oxigraph''s answer differs from the W3C result: 5 solutions, expected 9 [remote]'
  data-r2/distinct/distinct-2: 'Oxigraph''s answer differs from the W3C result: 6 solutions, expected 9 [remote]'
  data-r2/distinct/distinct-9: 'Oxigraph''s answer differs from the W3C result: 13 solutions, expected 20 [remote]'
  data-r2/distinct/no-distinct-1: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.3e0"^^<http://www.w3.org/2001/XMLSchema#float>'',) [remote]'
  data-r2/distinct/no-distinct-9: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.3e0"^^<http://www.w3.org/2001/XMLSchema#float>'',) [remote]'
  data-r2/expr-builtin/dawg-datatype-1: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.0e0"^^<http://www.w3.org/2001/XMLSchema#double>'', ''<http://example.org/things#xd1>'') [remote]'
  data-r2/expr-builtin/dawg-datatype-2: 'Oxigraph''s answer differs from the W3C result: 5 solutions, expected 4 [remote]'
  data-r2/expr-builtin/dawg-str-1: 'Oxigraph''s answer differs from the W3C result: 7 solutions, expected 4 [remote]'
  data-r2/expr-builtin/dawg-str-2: 'Oxigraph''s answer differs from the W3C result: 0 solutions, expected 1 [remote]'
  data-r2/expr-builtin/sameTerm-eq: 'Oxigraph''s answer differs from the W3C result: 24 solutions, expected 14 [remote]'
  data-r2/expr-builtin/sameTerm-not-eq: 'Oxigraph''s answer differs from the W3C result: 18 solutions, expected 28 [remote]'
  data-r2/expr-builtin/sameTerm-simple: 'Oxigraph''s answer differs from the W3C result: 24 solutions, expected 14 [remote]'
  data-r2/expr-equals/eq-2-1: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.0e0"^^<http://www.w3.org/2001/XMLSchema#double>'', ''"1.0"^^<http://www.w3.org/2001/XMLSchema#double>'') [remote]'
  data-r2/expr-equals/eq-2-2: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.0e0"^^<http://www.w3.org/2001/XMLSchema#double>'', ''"1.0"^^<http://www.w3.org/2001/XMLSchema#double>'') [remote]'
  data-r2/expr-equals/eq-graph-1: 'Oxigraph''s answer differs from the W3C result: 3 solutions, expected 2 [remote]'
  data-r2/expr-equals/eq-graph-2: 'Oxigraph''s answer differs from the W3C result: 3 solutions, expected 1 [remote]'
  data-r2/open-world/date-2: 'Oxigraph''s answer differs from the W3C result: 5 solutions, expected 3 [remote]'
  data-r2/open-world/date-3: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example/d3>'', ''"2006-08-23+00:00"^^<http://www.w3.org/2001/XMLSchema#date>'') [remote]'
  data-r2/open-world/open-eq-01: 'Oxigraph''s answer differs from the W3C result: 2 solutions, expected 0 [remote]'
  data-r2/open-world/open-eq-03: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example/ns#z2>'', ''"01"^^<http://www.w3.org/2001/XMLSchema#integer>'') [remote]'
  data-r2/open-world/open-eq-04: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example/ns#z4>'', ''"02"^^<http://www.w3.org/2001/XMLSchema#integer>'') [remote]'
  data-r2/open-world/open-eq-08: 'Oxigraph''s answer differs from the W3C result: different solutions (those with blank nodes) [remote]'
  data-r2/open-world/open-eq-10: 'Oxigraph''s answer differs from the W3C result: different solutions (those with blank nodes) [remote]'
  data-r2/open-world/open-eq-11: 'Oxigraph''s answer differs from the W3C result: different solutions (those with blank nodes) [remote]'
  data-r2/optional-filter/dawg-optional-filter-005-simplified: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"20"^^<http://www.w3.org/2001/XMLSchema#integer>'', ''"TITLE 2"'') [remote]'
  data-r2/solution-seq/limit-2: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/limit-4: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/offset-1: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/offset-2: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/offset-4: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/slice-2: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/slice-4: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/solution-seq/slice-5: 'Oxigraph''s answer differs from the W3C result: solutions in another order (ORDER BY ?v) [remote]'
  data-r2/sort/dawg-sort-7: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"23.0"^^<http://www.w3.org/2001/XMLSchema#float>'', ''"Bob"'') [remote]'
  data-r2/syntax-sparql1/syntax-lit-08: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql2/syntax-esc-04: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql2/syntax-esc-05: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql2/syntax-general-08: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  data-r2/syntax-sparql3/syn-bad-26: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/aggregates/agg-avg-02: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://www.example.org/mixed2>'', ''"2.0E-1"^^<http://www.w3.org/2001/XMLSchema#double>'') [remote]'
  sparql11/aggregates/agg-empty-group: 'Oxigraph''s answer differs from the W3C result: variables [''max'', ''x''], expected [''max''] [remote]'
  sparql11/aggregates/agg-err-02: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example.com/data/#x>'', ''"2.5E0"^^<http://www.w3.org/2001/XMLSchema#double>'') [remote]'
  sparql11/aggregates/agg-max-01: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"3.0E4"^^<http://www.w3.org/2001/XMLSchema#double>'',) [remote]'
  sparql11/aggregates/agg-max-02: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://www.example.org/doubles>'', ''"3.0E4"^^<http://www.w3.org/2001/XMLSchema#double>'') [remote]'
  sparql11/aggregates/agg-min-01: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.0"^^<http://www.w3.org/2001/XMLSchema#decimal>'',) [remote]'
  sparql11/aggregates/agg-min-02: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://www.example.org/decimals>'', ''"1.0"^^<http://www.w3.org/2001/XMLSchema#decimal>'') [remote]'
  sparql11/aggregates/agg-sum-02: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://www.example.org/doubles>'', ''"3.21E4"^^<http://www.w3.org/2001/XMLSchema#double>'') [remote]'
  sparql11/csv-tsv-res/tsv03: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example.org/s3>'', ''<http://example.org/p3>'', ''"-3"^^<http://www.w3.org/2001/XMLSchema#negativeInteger>'') [remote]'
  sparql11/functions/bnode01: 'Oxigraph''s answer differs from the W3C result: different solutions (those with blank nodes) [remote]'
  sparql11/functions/coalesce01: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"2"^^<http://www.w3.org/2001/XMLSchema#integer>'', ''"0.0"^^<http://www.w3.org/2001/XMLSchema#decimal>'', ''"-3"^^<http://www.w3.org/2001/XMLSchema#integer>'', None) [remote]'
  sparql11/functions/plus-1: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.0"^^<http://www.w3.org/2001/XMLSchema#decimal>'', ''"2"^^<http://www.w3.org/2001/XMLSchema#integer>'', ''"3.0"^^<http://www.w3.org/2001/XMLSchema#decimal>'') [remote]'
  sparql11/functions/plus-2: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''"1.0"^^<http://www.w3.org/2001/XMLSchema#decimal>'', ''"2"^^<http://www.w3.org/2001/XMLSchema#integer>'', None) [remote]'
  sparql11/functions/strdt03: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example.org/s6>'', None) [remote]'
  sparql11/functions/strlang03: 'Oxigraph''s answer differs from the W3C result: different solutions; e.g. missing (''<http://example.org/s6>'', None) [remote]'
  sparql11/syntax-update-1/test_38: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-update-1/test_39: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
  sparql11/syntax-update-1/test_40: rdflib's SPARQL parser, which checks every query and update before any engine sees it, decides this syntax test the wrong way (upstream rdflib)
unstable:
  embedded:
    data-r2/open-world/open-eq-07: passes or fails between runs (hash order in rdflib's evaluation of a comparison of unknown datatypes); not yet understood
    data-r2/reduced/reduced-1: 'REDUCED may drop any number of duplicates: the expected result is one of several correct ones'
    data-r2/reduced/reduced-2: 'REDUCED may drop any number of duplicates: the expected result is one of several correct ones'
  oxigraph:
    data-r2/open-world/open-eq-07: passes or fails between runs; not yet understood
    data-r2/reduced/reduced-1: 'REDUCED may drop any number of duplicates: the expected result is one of several correct ones'
    data-r2/reduced/reduced-2: 'REDUCED may drop any number of duplicates: the expected result is one of several correct ones'
