"""Knowledge base: primitives (and later hypotheses, evidence, OACs) as OWL facts, SPARQL 1.1 out."""

from wba_rules.kb.namespace import DATA, ONTOLOGY_IRI, ONTOLOGY_VERSION, ONTOLOGY_VERSION_IRI, PREFIXES, WBA
from wba_rules.kb.sparql import QueryResult
from wba_rules.kb.store import EXPORT_FORMATS, KB_FORMAT_VERSION, KnowledgeBase

__all__ = ["KnowledgeBase", "QueryResult", "WBA", "DATA", "PREFIXES", "ONTOLOGY_IRI", "ONTOLOGY_VERSION",
           "ONTOLOGY_VERSION_IRI", "KB_FORMAT_VERSION", "EXPORT_FORMATS"]
