"""Knowledge base: primitives (and later hypotheses, evidence, OACs) as OWL facts, SPARQL 1.1 out.

The names below are imported when first used (PEP 562): ``wba_rules.kb.namespace``, which the
command line reads to build its options, then does not import the store, owlready2 and rdflib's SPARQL.
"""

from typing import TYPE_CHECKING

from wba_rules._lazy import lazy_module

if TYPE_CHECKING:
    from wba_rules.kb.namespace import DATA, ONTOLOGY_IRI, ONTOLOGY_VERSION, ONTOLOGY_VERSION_IRI, PREFIXES, WBA
    from wba_rules.kb.sparql import QueryResult
    from wba_rules.kb.store import EXPORT_FORMATS, KB_FORMAT_VERSION, KnowledgeBase

_LAZY = {**dict.fromkeys(["DATA", "ONTOLOGY_IRI", "ONTOLOGY_VERSION", "ONTOLOGY_VERSION_IRI", "PREFIXES", "WBA"],
                         "namespace"),
         "QueryResult": "sparql", **dict.fromkeys(["EXPORT_FORMATS", "KB_FORMAT_VERSION", "KnowledgeBase"], "store")}

__all__ = ["KnowledgeBase", "QueryResult", "WBA", "DATA", "PREFIXES", "ONTOLOGY_IRI", "ONTOLOGY_VERSION",
           "ONTOLOGY_VERSION_IRI", "KB_FORMAT_VERSION", "EXPORT_FORMATS"]

__getattr__, __dir__ = lazy_module(globals(), _LAZY)
