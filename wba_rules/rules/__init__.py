"""Rulesets and the rule engine: affordance hypotheses with confidence from primitives.

:func:`load_ruleset` reads and checks a YAML ruleset; :func:`derive` evaluates it over a
table of primitives (NumPy, all at once); :func:`derive_into` does that for the primitives of
a knowledge base and asserts the hypotheses there with their provenance.
"""

from __future__ import annotations

from wba_rules.rules.engine import Derivation, derive, table_from_document
from wba_rules.rules.hypotheses import (derivation_facts, hypotheses_document, hypothesis_iri, read_hypotheses,
                                       ruleset_iri, write_hypotheses)
from wba_rules.rules.ruleset import Rule, Ruleset, lint_ruleset, load_ruleset

__all__ = ["Ruleset", "Rule", "load_ruleset", "lint_ruleset", "derive", "derive_into", "Derivation",
           "table_from_document", "hypotheses_document", "write_hypotheses", "read_hypotheses", "ruleset_iri"]


def derive_into(kb, ruleset: Ruleset, scene: str | None = None, *, generated_at: str | None = None,
                before_commit=None) -> Derivation:
    """Derive over the KB's primitives (one scene, or all) and assert the hypotheses.

    Re-deriving replaces this ruleset's hypotheses on those scenes (idempotent); other
    rulesets' hypotheses stay. Their validation observations stay too: a hypothesis that has
    some gets the belief and status they give from its new confidence
    (:func:`wba_rules.validation.rederived_beliefs`). ``before_commit(derivation)``, if given, runs after the
    derivation and before anything is written to the KB (the CLI writes its output file
    there): if it raises, the KB is as it was.
    """
    from wba_rules.validation.ledger import observed_hypotheses, rederived_beliefs, sync_oacs

    table = kb.primitives(scene)
    derivation = derive(ruleset, table)
    if before_commit is not None:
        before_commit(derivation)
    # observations outlive a re-derivation: the beliefs are recomputed from the new confidences
    observed = observed_hypotheses(kb)
    confidences = {hypothesis_iri(ruleset, r["rule"], r["primitive"]): float(r["confidence"])
                   for r in derivation.records()} if observed else {}
    beliefs = rederived_beliefs(kb, {h: c for h, c in confidences.items() if h in observed})
    facts, described = derivation_facts(derivation, generated_at, beliefs)
    scenes = sorted({str(s) for s in table["scene"]} | ({str(scene)} if scene else set()))
    kb.replace_derived(ruleset_iri(ruleset), scenes, facts, described)
    if observed:  # the OACs follow the statuses
        sync_oacs(kb, beliefs)
    return derivation
