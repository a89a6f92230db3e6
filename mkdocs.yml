# The user guide, the file formats and the API reference (generated from the docstrings).
# `make docs` builds it into site/; `make test` builds it with warnings as errors.
site_name: wba-rules
site_description: Whole-body affordances from point clouds
docs_dir: docs
# The griffe extensions the API pages use are code, not a page.
exclude_docs: |
  *.py
theme:
  name: readthedocs
  # highlight.js would be fetched from a CDN by every page view; the site works offline without it.
  highlightjs: false
  navigation_depth: 3
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - fenced_code
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            extensions:
              - docs/griffe_extensions.py:SphinxRoles
              - docs/griffe_extensions.py:AttributeDocs
              # KnowledgeBase and RemoteKnowledgeBase implement FactStore's documented methods.
              - griffe_inherited_docstrings
            show_root_heading: true
            show_root_full_path: true
            heading_level: 1
            members_order: source
            filters: public
            show_if_no_docstring: true
            # AttributeDocs moves each entry of a dataclass's Attributes section onto its field.
            show_docstring_attributes: false
            inherited_members: true
            merge_init_into_class: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            show_symbol_type_heading: false
nav:
  - Home: index.md
  - User guide:
      - Extraction: guide/extraction.md
      - Frames, registration and the pipeline: guide/pipeline.md
      - ROS bags: guide/rosbags.md
      - Knowledge base and SPARQL: guide/knowledge-base.md
      - Rulesets and hypotheses: guide/rulesets.md
      - Validation and beliefs: guide/validation.md
      - Scene reports: guide/report.md
      - Reachability and robot placement: guide/reach.md
      - Command line: guide/cli.md
      - Library: guide/library.md
      - Development and tests: guide/development.md
      - "Testing: would the tests catch a bug?": testing.md
  - File formats:
      - Primitives JSON: formats/primitives.md
      - Hypotheses JSON: formats/hypotheses.md
      - OAC JSON: formats/oacs.md
      - Rulesets YAML: formats/rulesets.md
      - Knowledge base file: formats/kb.md
  - Ontology: ontology.md
  - Benchmarks: benchmarks.md
  - owlready2's native engine: owlready2-native-engine.md
  - SPARQL conformance: sparql-conformance.md
  - API reference:
      - Overview: api/index.md
      - wba_rules: api/wba_rules.md
      - wba_rules.input: api/input.md
      - wba_rules.input.sequence and rosbag: api/sequence.md
      - wba_rules.registration: api/registration.md
      - wba_rules.pipeline: api/pipeline.md
      - wba_rules.perception: api/perception.md
      - wba_rules.perception.records: api/records.md
      - wba_rules.perception.noise: api/noise.md
      - wba_rules.perception.cells: api/cells.md
      - wba_rules.perception.range_fitting: api/range-fitting.md
      - wba_rules.perception.segmentation: api/segmentation.md
      - wba_rules.perception.lccp: api/lccp.md
      - wba_rules.perception.supervoxels: api/supervoxels.md
      - wba_rules.perception.sampling: api/sampling.md
      - wba_rules.perception.search: api/search.md
      - wba_rules.perception.capped: api/capped.md
      - wba_rules.perception.merging: api/merging.md
      - wba_rules.perception.claiming: api/claiming.md
      - wba_rules.perception.synthetic: api/synthetic.md
      - wba_rules.perception.evaluation: api/evaluation.md
      - wba_rules.kb: api/kb.md
      - wba_rules.kb.store: api/kb-store.md
      - wba_rules.kb.remote: api/kb-remote.md
      - wba_rules.kb.sparql: api/kb-sparql.md
      - wba_rules.kb.routing: api/kb-routing.md
      - wba_rules.kb.namespace: api/kb-namespace.md
      - wba_rules.rules: api/rules.md
      - wba_rules.rules.sparql: api/rules-sparql.md
      - wba_rules.rules.testing: api/rules-testing.md
      - wba_rules.rules.checks, scenarios and the pytest plugin: api/rules-checks.md
      - wba_rules.validation: api/validation.md
      - wba_rules.validation.beliefs: api/validation-beliefs.md
      - wba_rules.validation.ledger: api/validation-ledger.md
      - wba_rules.validation.planning: api/validation-planning.md
      - wba_rules.validation.oacs: api/validation-oacs.md
      - wba_rules.validation.displacement: api/validation-displacement.md
      - wba_rules.simulation: api/simulation.md
      - wba_rules.report: api/report.md
      - wba_rules.reach: api/reach.md
      - wba_rules.errors: api/errors.md
      - wba_rules.files: api/files.md
