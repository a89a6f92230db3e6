"""Validation: observations of the robot's tests update beliefs in the hypotheses (the seed paper's Sec. III).

Data flow: a :class:`Observation` of a hypothesis (a strategy of
:mod:`~wba_rules.validation.strategies`, and what it measured) becomes :class:`Evidence`
through a :class:`SensorModel`; a belief model (:class:`BayesianBelief`, the default, or
:class:`DempsterShaferBelief`) combines it with the rule's confidence and the earlier evidence;
a :class:`Decision` turns the belief into a status. :func:`observe` does all of it against a
knowledge base and records the observation with its provenance (:mod:`~wba_rules.validation.ledger`).
"""

from wba_rules.validation.beliefs import (BELIEF_MODELS, STATUSES, BayesianBelief, BeliefModel, BeliefState,
                                          Decision, DempsterShaferBelief, Evidence, SensorModel, belief_model)
from wba_rules.validation.displacement import Displacement, perceived_displacement
from wba_rules.validation.ledger import (BeliefUpdate, HypothesisRecord, belief_rows, hypothesis_record, observe,
                                         rederived_beliefs)
from wba_rules.validation.observations import SOURCE_KINDS, Observation
from wba_rules.validation.strategies import PAPER_STRATEGY, STRATEGIES, Strategy, applicable_strategies

__all__ = ["Observation", "SOURCE_KINDS", "Strategy", "STRATEGIES", "PAPER_STRATEGY", "applicable_strategies",
           "SensorModel", "Evidence", "BeliefState", "BeliefModel", "BayesianBelief", "DempsterShaferBelief",
           "BELIEF_MODELS", "belief_model", "Decision", "STATUSES", "observe", "belief_rows", "hypothesis_record",
           "rederived_beliefs", "HypothesisRecord", "BeliefUpdate", "Displacement", "perceived_displacement"]
