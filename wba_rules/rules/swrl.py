"""The crisp part of a ruleset as SWRL, for owlready2 and Pellet users.

SWRL cannot mint new individuals, so a rule cannot create a hypothesis; what it can say is
which primitives a rule matches. Each rule ``NAME`` becomes a class ``<ruleset>/swrl#NAME``
and one SWRL rule whose body is the rule's crisp tests (shape, measures, the z component of
the normal or axis compared with the cosine or sine of the tolerance, as in the engine), and
whose head puts the primitive in that class. Confidences are not expressible (SWRL has no
way to bind a computed value to a new individual's property here); they stay with the NumPy
and SPARQL engines.
"""

from __future__ import annotations

import owlready2

from wba_rules.kb.namespace import WBA
from wba_rules.rules.engine import condition_terms
from wba_rules.rules.hypotheses import ruleset_iri
from wba_rules.rules.ruleset import Condition, Rule, Ruleset
from wba_rules.rules.sparql import DIRECTION_PROPERTY, MEASURE_PROPERTY

__all__ = ["swrl_rule", "swrl_rules", "add_swrl", "swrl_matches", "swrl_namespace", "pellet_matches"]

_SHAPE = {"plane": "Plane", "cylinder": "Cylinder", "sphere": "Sphere"}
# Pellet (through owlready2) matches no value of a property named "length" (an XSD facet
# name); the rules use an equivalent property of the rule ontology instead.
_LENGTH_ALIAS = "axisLength"
_SWRL_PROPERTY = {**MEASURE_PROPERTY, "length": _LENGTH_ALIAS}


def swrl_namespace(ruleset: Ruleset) -> str:
    return f"{ruleset_iri(ruleset)}/swrl#"


def _atoms(c: Condition, k: int) -> list[str]:
    terms = condition_terms(c)
    if c.kind == "direction":
        atoms = [f"{DIRECTION_PROPERTY[c.subject]}(?p, ?v{k})"]
        if c.relation == "parallel_to":
            return atoms + [f"greaterThanOrEqual(?v{k}, {terms['threshold']!r})"]
        return atoms + [f"abs(?a{k}, ?v{k})", f"lessThanOrEqual(?a{k}, {terms['threshold']!r})"]
    atoms = [f"{_SWRL_PROPERTY[c.subject]}(?p, ?m{k})"]
    if c.lower is not None:
        atoms.append(f"greaterThanOrEqual(?m{k}, {c.lower!r})")
    if c.upper is not None:
        atoms.append(f"lessThanOrEqual(?m{k}, {c.upper!r})")
    return atoms


def swrl_rule(rule: Rule) -> str:
    """The rule in owlready2's SWRL syntax (names of the wba ontology and of the rule classes)."""
    body = [f"{_SHAPE[rule.shape]}(?p)", "rms(?p, ?rms)"]
    for k, c in enumerate(rule.conditions):
        body += _atoms(c, k)
    return f"{', '.join(body)} -> {rule.name}(?p)"


def swrl_rules(ruleset: Ruleset) -> str:
    """All rules as text, with the namespaces they use (what ``wba rules swrl`` prints)."""
    lines = [f"# {ruleset.name} {ruleset.version}: the crisp part of each rule as SWRL",
             f"# unprefixed names: classes and properties of {WBA._NS} ; rule classes in {swrl_namespace(ruleset)}",
             f"# {_LENGTH_ALIAS} (in the rule namespace) is declared equivalent to wba:length"]
    lines += [swrl_rule(rule) for rule in ruleset.rules]
    return "\n".join(lines) + "\n"


def add_swrl(world: owlready2.World, ruleset: Ruleset) -> owlready2.Ontology:
    """Add the rule classes and SWRL rules to ``world`` (the KB's), in their own ontology."""
    wba = world.get_ontology(str(WBA._NS))
    onto = world.get_ontology(swrl_namespace(ruleset))
    with onto:
        alias = type(_LENGTH_ALIAS, (owlready2.DataProperty,), {"namespace": onto})
        alias.equivalent_to.append(wba["length"])
        for rule in ruleset.rules:
            cls = type(rule.name, (owlready2.Thing,), {"namespace": onto})
            cls.label = [f"primitives matched by the crisp part of rule {rule.name} of {ruleset.name}"]
        for rule in ruleset.rules:
            owlready2.Imp(namespace=onto).set_as_rule(swrl_rule(rule), namespaces=[onto, wba])
    return onto


def swrl_matches(world: owlready2.World, ruleset: Ruleset) -> set[tuple[str, str]]:
    """(primitive IRI, rule name) for every primitive a reasoner put in a rule class."""
    onto = world.get_ontology(swrl_namespace(ruleset))
    out = set()
    for rule in ruleset.rules:
        cls = onto[rule.name]
        out.update((p.iri, rule.name) for p in cls.instances())
    return out


def pellet_matches(world: owlready2.World, ruleset: Ruleset) -> set[tuple[str, str]]:
    """Add the SWRL rules to ``world``, run Pellet (Java 25+) and return the matches.

    The world is changed (rule classes, inferred memberships): use a copy of the KB.
    """
    from wba_rules.kb.reasoning import REASONERS, find_java

    add_swrl(world, ruleset)
    owlready2.JAVA_EXE = find_java(REASONERS["pellet"]).executable
    owlready2.sync_reasoner_pellet(world, infer_property_values=False, infer_data_property_values=False, debug=0)
    return swrl_matches(world, ruleset)
