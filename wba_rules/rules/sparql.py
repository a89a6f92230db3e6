"""Store-native evaluation: a ruleset compiled to SPARQL 1.1 Update, one INSERT ... WHERE per rule.

Each rule becomes a WHERE clause that matches the primitives of its shape with the measures
its conditions read, FILTERs on the crisp tests, and BINDs the degrees, the fit quality and
the confidence with the formulas of :mod:`wba_rules.rules.engine`; the INSERT template
writes the same hypothesis facts as the NumPy path (IRIs, provenance, status), except the
explanation, which is JSON the NumPy engine writes (``wba rules explain --ruleset``
recomputes it). Every number is written as an exact ``xsd:double`` (``repr``), or bound as one
(:func:`bound_rule`, what :func:`derive_in_store` runs), so the store computes with the same
doubles as NumPy. Only SPARQL 1.1 built-ins are used (``IF``,
``ABS``, ``IRI``, ``CONCAT``, ``STRAFTER``), so the text runs on the embedded KB and on any
endpoint.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from rdflib import XSD, Literal, URIRef

from wba_rules.kb.namespace import DATA, WBA
from wba_rules.rules.engine import MEASURE_COLUMNS, condition_terms
from wba_rules.rules.hypotheses import affordance_class, derivation_facts, now, ruleset_iri
from wba_rules.rules.ruleset import Condition, Rule, Ruleset

__all__ = ["compile_rule", "compile_ruleset", "bound_rule", "bound_ruleset", "BoundRule", "derive_in_store",
           "stored_hypotheses", "MEASURE_PROPERTY", "DIRECTION_PROPERTY"]

_SHAPE_CLASS = {"plane": "wba:Plane", "cylinder": "wba:Cylinder", "sphere": "wba:Sphere"}
# Measure -> the ontology property holding it; direction -> the property of its z component.
MEASURE_PROPERTY = {"area": "area", "radius": "radius", "length": "length", "height": "centroidZ",
             "extent_major": "extentMajor", "extent_middle": "extentMiddle", "extent_minor": "extentMinor",
             "coverage": "coverage"}
DIRECTION_PROPERTY = {"normal": "normalZ", "axis": "axisZ"}
assert set(MEASURE_PROPERTY) == set(MEASURE_COLUMNS)


def _d(x: float) -> str:
    """An exact xsd:double literal."""
    return f'"{float(x)!r}"^^xsd:double'


class BoundRule(NamedTuple):
    """A compiled rule whose values are variables (``?k0``, ``?k1``, ...), and the values to bind to them."""

    rule: str
    text: str
    values: dict[str, URIRef | Literal]


class _Values:
    """How a compiled rule writes the values that differ from rule to rule: in place, or as variables.

    The constants of the formulas themselves (0, 1, 0.5) are written in place either way. As variables,
    the text depends only on the rule's shape (its primitive's class, its conditions' kinds and bounds), so
    rules and rulesets of one shape share one parse: the shipped rulesets' 40 rules have 12 shapes, and
    rdflib takes about a third of a second to parse each text.
    """

    def __init__(self, bound: bool) -> None:
        self.bound = bound
        self.values: dict[str, URIRef | Literal] = {}

    def _value(self, term: URIRef | Literal, written: str) -> str:
        if not self.bound:
            return written
        name = f"k{len(self.values)}"
        self.values[name] = term
        return f"?{name}"

    def double(self, x: float) -> str:
        return self._value(Literal(float(x)), _d(x))

    def iri(self, iri: str, written: str | None = None) -> str:
        return self._value(URIRef(iri), written or f"<{iri}>")

    def string(self, text: str) -> str:
        return self._value(Literal(text), Literal(text).n3())


def _clip01(expr: str) -> str:
    return f"IF({expr} < {_d(0)}, {_d(0)}, IF({expr} > {_d(1)}, {_d(1)}, {expr}))"


def _min(exprs: list[str]) -> str:
    out = exprs[0]
    for e in exprs[1:]:
        out = f"IF({e} < {out}, {e}, {out})"
    return out


def _condition(c: Condition, k: int, values: _Values) -> tuple[list[str], list[str], list[str]]:
    """(triple patterns, filters, binds) of one condition; its degree is bound to ?d{k}."""
    terms = condition_terms(c)
    binds: list[str] = []

    def ramp(raw: str, name: str) -> str:  # clip(0.5 + raw, 0, 1), bound once, as the engine's _ramp
        binds.append(f"BIND(({_d(0.5)} + {raw}) AS ?{name}r)")
        binds.append(f"BIND({_clip01(f'?{name}r')} AS ?{name})")
        return f"?{name}"

    if c.kind == "direction":
        var, threshold, width = f"?v{k}", values.double(terms["threshold"]), values.double(terms["width"])
        pattern = f"?p wba:{DIRECTION_PROPERTY[c.subject]} {var} ."
        if c.relation == "parallel_to":
            test = f"{var} >= {threshold}"
            ramp(f"(({var} - {threshold}) / {width})", f"d{k}")
        else:
            test = f"ABS({var}) <= {threshold}"
            ramp(f"(({threshold} - ABS({var})) / {width})", f"d{k}")
        return [pattern], [test], binds
    var, width = f"?m{k}", values.double(terms["width"])
    pattern = f"?p wba:{MEASURE_PROPERTY[c.subject]} {var} ."
    tests, ramps = [], []
    if c.lower is not None:
        lower = values.double(c.lower)
        tests.append(f"{var} >= {lower}")
        ramps.append(ramp(f"(({var} - {lower}) / {width})", f"d{k}lo"))
    if c.upper is not None:
        upper = values.double(c.upper)
        tests.append(f"{var} <= {upper}")
        ramps.append(ramp(f"(({upper} - {var}) / {width})", f"d{k}hi"))
    # The engine starts from a degree of 1 and takes the minimum with each bound's ramp.
    binds.append(f"BIND({_min([_d(1), *ramps])} AS ?d{k})")
    return [pattern], tests, binds


def _compiled(ruleset: Ruleset, rule: Rule, scene_term: str | None, time_term: str, values: _Values) -> str:
    base = ruleset_iri(ruleset)
    patterns = [f"?p a {_SHAPE_CLASS[rule.shape]} ; wba:rms ?rms ."]
    if scene_term is not None:
        patterns.append(f"?p wba:inScene {scene_term} .")
    filters, binds = [], []
    for k, c in enumerate(rule.conditions):
        p, f, b = _condition(c, k, values)
        patterns += p
        filters += f
        binds += b
    # the engine's fit_error; a primitive asserted before wba:expectedRms existed has its rms alone
    patterns.append("OPTIONAL { ?p wba:expectedRms ?expectedRms }")
    binds.append("BIND(IF(BOUND(?expectedRms) && ?expectedRms > ?rms, ?expectedRms, ?rms) AS ?err)")
    quality = _clip01(f"({_d(1)} - (?err / {values.double(ruleset.rms_limit_m)}))")
    degrees = _min([f"?d{k}" for k in range(len(rule.conditions))])
    binds += [f"BIND({quality} AS ?q)", f"BIND((({values.double(rule.prior)} * {degrees}) * ?q) AS ?conf)",
              f'BIND(IRI(CONCAT({values.string(f"{base}/hypothesis/{rule.name}/")}, '
              f'STRAFTER(STR(?p), "{DATA}"))) AS ?h)']
    strategy = values.iri(str(WBA[f"strategy{rule.strategy}"]), f"wba:strategy{rule.strategy}")
    template = "\n    ".join([
        f"?h a wba:AffordanceHypothesis , {values.iri(affordance_class(ruleset, rule.affordance))} ;",
        "wba:onPrimitive ?p ; prov:wasDerivedFrom ?p ; wba:confidence ?conf ; wba:belief ?conf ;",
        f"wba:hasStatus wba:hypothesized ; wba:derivedByRule {values.iri(f'{base}/rule/{rule.name}')} ;",
        f"wba:derivedWithRuleset {values.iri(base)} ; wba:validatedBy {strategy} ;",
        f"prov:wasGeneratedBy {values.iri(f'{base}/derivation')} ; prov:generatedAtTime {time_term} ."])
    where = "\n  ".join([*patterns, f"FILTER({' && '.join(filters)})", *binds])
    return f"INSERT {{\n    {template}\n}}\nWHERE {{\n  {where}\n}}"


def compile_rule(ruleset: Ruleset, rule: Rule, scene: str | None = None, generated_at: str | None = None) -> str:
    """The SPARQL Update that derives ``rule``'s hypotheses (on one scene, or all), every value written in."""
    scene_term = None if scene is None else f"<{scene}>"
    return f"# {ruleset.name} {ruleset.version}: rule {rule.name}\n" + \
        _compiled(ruleset, rule, scene_term, f'"{generated_at or now()}"^^xsd:dateTime', _Values(False))


def compile_ruleset(ruleset: Ruleset, scene: str | None = None, generated_at: str | None = None) -> list[str]:
    """One update per rule (see :func:`compile_rule`)."""
    generated_at = generated_at or now()
    return [compile_rule(ruleset, rule, scene, generated_at) for rule in ruleset.rules]


def bound_rule(ruleset: Ruleset, rule: Rule, scene: str | None = None) -> BoundRule:
    """The update :func:`compile_rule` gives, with the rule's values, the scene (when one is given) and the time
    as variables: ``?k0``, ``?k1``, ... bound to ``values``, ``?scene`` and ``?generatedAt`` for the caller to
    bind. The text is the same for every rule of the same shape; unlike :func:`compile_rule`'s, it has no
    comment naming the rule (the caller's ``source`` does)."""
    values = _Values(True)
    text = _compiled(ruleset, rule, None if scene is None else "?scene", "?generatedAt", values)
    return BoundRule(rule.name, text, values.values)


def bound_ruleset(ruleset: Ruleset, scene: str | None = None) -> list[BoundRule]:
    """One bound update per rule (see :func:`bound_rule`): what :func:`derive_in_store` runs."""
    return [bound_rule(ruleset, rule, scene) for rule in ruleset.rules]


def derive_in_store(kb, ruleset: Ruleset, scene: str | None = None, *,
                    generated_at: str | None = None) -> list[dict[str, Any]]:
    """Derive inside the store (embedded or remote) with the compiled updates; returns what was stored.

    The ruleset's own facts (rules, derivation) and the removal of its earlier hypotheses on
    these scenes go through :meth:`~wba_rules.kb.base.FactStore.replace_derived`, as for the NumPy path.
    """
    from wba_rules.rules.engine import Derivation

    generated_at = generated_at or now()
    scenes = [str(scene)] if scene else kb.scenes()
    empty = Derivation(ruleset, {"iri": [], "id": [], "type": [], "rms": []}, ())
    facts, described = derivation_facts(empty, generated_at)
    kb.replace_derived(ruleset_iri(ruleset), scenes, facts, described)
    from wba_rules.validation.ledger import observed_hypotheses, rederived_beliefs, sync_oacs, write_beliefs

    # the rule's values, the scene and the time bound, not written in: one text per shape of rule for every
    # derivation, parsed once (kb.sparql.check_update keeps parses by text; rdflib takes a third of a second each)
    bindings = {"generatedAt": Literal(generated_at, datatype=XSD.dateTime)}
    if scene:
        bindings["scene"] = URIRef(str(scene))
    for bound in bound_ruleset(ruleset, scene or None):
        kb.update(bound.text, {**bound.values, **bindings}, source=f"{ruleset.name}: compiled rule {bound.rule}")
    stored = stored_hypotheses(kb, ruleset)
    # observations outlive a re-derivation, as on the NumPy path
    observed = observed_hypotheses(kb)
    beliefs = rederived_beliefs(kb, {r["iri"]: r["confidence"] for r in stored if r["iri"] in observed})
    write_beliefs(kb, beliefs)
    if observed:
        sync_oacs(kb, beliefs)
    return stored


def stored_hypotheses(kb, ruleset: Ruleset) -> list[dict[str, Any]]:
    """The hypotheses of ``ruleset`` in a store, as records sorted by primitive and rule."""
    result = kb.query("SELECT ?h ?p ?rule ?type ?c WHERE { ?h wba:derivedWithRuleset ?rs ; wba:onPrimitive ?p ; "
                      "wba:derivedByRule ?r ; wba:confidence ?c ; a ?type . ?r wba:ruleName ?rule . "
                      "FILTER(?type != wba:AffordanceHypothesis) }", {"rs": URIRef(ruleset_iri(ruleset))})
    out = [{"iri": str(h), "primitive": str(p), "rule": str(rule), "affordance": str(t).rsplit("#", 1)[-1].rsplit(
        "/", 1)[-1], "confidence": float(c)} for h, p, rule, t, c in result.rows]
    out.sort(key=lambda r: (r["primitive"], r["rule"]))
    return out

