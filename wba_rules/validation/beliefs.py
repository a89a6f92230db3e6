"""From readings to evidence (the sensor model) and from evidence to belief (two belief models).

**Sensor model.** A reading is compared with its strategy's threshold, with noise near it.
For a force F against a threshold theta with noise sigma_F, the probability that the true
resistance lies on the affordance's side of the threshold is the logistic

    q = 1 / (1 + exp(-(F - theta) / s)),   s = sigma_F sqrt(3) / pi

for strategies that must resist (1a, 2a), and with theta - F for those that must give way (1b,
2b); ``s`` makes the logistic's standard deviation sigma_F, so it stands in for the Gaussian
error of a force sensor. sigma_F is ``force_sigma_fraction`` of the threshold, at least
``force_sigma_min_n``. Strategy 3 reads a displacement D against ``displacement_threshold_m``
the same way, with ``displacement_sigma_m``. A reading one sigma past the threshold gives
q = 0.86, three sigmas 0.996. The test itself is sound (the contact held, the right primitive
was touched) with probability ``reliability``; the rest of its evidence says nothing.

**Bayesian belief** (the default), in log-odds from the hypothesis' confidence c as the prior:

    l = logit(c) + sum_k log(P(reading_k | affordance) / P(reading_k | no affordance)),
    P(reading | affordance) = r q + (1 - r) / 2,  P(reading | none) = r (1 - q) + (1 - r) / 2,

so one observation moves the odds by at most (1 + r) / (1 - r) (39 at r = 0.95), and the
order of independent observations does not matter.

**Dempster-Shafer belief** on the frame {affordance, none}: the rule gives mass c to the
affordance and 1 - c to ignorance; an observation gives r q to the affordance, r (1 - q) to
none and 1 - r to ignorance; Dempster's rule combines them. Belief is the mass on the
affordance, plausibility one minus the mass on none, and conflict one minus the product of
one minus each combination's conflicting mass. Conflicting evidence raises the conflict; it
cannot make the combination undefined, since neither the prior nor an observation is ever
certain (c and r are kept below 1).

**Decisions.** Validated when the belief reaches ``validate_at``, rejected when the
plausibility falls to ``reject_at``; a rejected hypothesis stays rejected (for audit), whatever
is observed after.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Iterator, Protocol, Sequence

from wba_rules.errors import ParameterError
from wba_rules.validation.strategies import Strategy

__all__ = ["SensorModel", "Evidence", "BeliefState", "BeliefModel", "BayesianBelief", "DempsterShaferBelief",
           "BELIEF_MODELS", "belief_model", "Decision", "STATUSES"]

_CERTAIN = 1.0 - 1e-9  # a prior or a reliability is kept below this: no evidence is certain
STATUSES = ("hypothesized", "validated", "rejected")


@dataclass(frozen=True)
class Evidence:
    """What one observation says: ``support`` q, the probability that the reading lies on the
    affordance's side of the threshold, and ``reliability`` r, that the test was sound."""

    support: float
    reliability: float


@dataclass(frozen=True)
class SensorModel:
    """How readings become :class:`Evidence` (see the module doc)."""

    force_sigma_fraction: float = 0.05
    force_sigma_min_n: float = 1.0
    displacement_threshold_m: float = 0.01
    displacement_sigma_m: float = 0.003
    reliability: float = 0.95

    def __post_init__(self) -> None:
        for name in ("force_sigma_fraction", "force_sigma_min_n", "displacement_threshold_m", "displacement_sigma_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"must be a finite number > 0, got {value!r}", source=name)
        if not (math.isfinite(self.reliability) and 0 < self.reliability < 1):
            raise ParameterError(f"must lie in (0, 1), got {self.reliability!r}", source="reliability")

    def force_sigma_n(self, threshold_n: float) -> float:
        return max(self.force_sigma_min_n, self.force_sigma_fraction * threshold_n)

    def evidence(self, strategy: Strategy, threshold_n: float, force_n: float | None,
                 displacement_m: float | None) -> Evidence:
        """The evidence of a reading: a force for strategies 1a to 2b, a displacement for 3."""
        if strategy.expects == "move":
            margin = (displacement_m - self.displacement_threshold_m) / self.displacement_sigma_m
        else:
            margin = (force_n - threshold_n) / self.force_sigma_n(threshold_n)
            if strategy.expects == "yield":
                margin = -margin
        return Evidence(_logistic(margin * math.pi / math.sqrt(3.0)), self.reliability)

    def as_parameters(self) -> dict[str, float]:
        return {"force_sigma_fraction": self.force_sigma_fraction, "force_sigma_min_n": self.force_sigma_min_n,
                "displacement_threshold_m": self.displacement_threshold_m,
                "displacement_sigma_m": self.displacement_sigma_m, "reliability": self.reliability}


def _logistic(x: float) -> float:
    if x >= 0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@dataclass(frozen=True)
class BeliefState:
    """Belief and plausibility in [0, 1] that the affordance holds, and the conflict among the evidence."""

    belief: float
    plausibility: float
    conflict: float = 0.0


class BeliefModel(Protocol):
    """Turns a prior (the rule's confidence) and the evidence so far into a :class:`BeliefState`."""

    name: str

    def fold(self, prior: float, evidence: Iterable[Evidence]) -> Iterator[BeliefState]:
        """The state after each piece of evidence in turn."""
        ...

    def combine(self, prior: float, evidence: Sequence[Evidence]) -> BeliefState:
        """The state after all of it (the prior's own without any)."""
        ...


def _prior(prior: float) -> float:
    if not (math.isfinite(prior) and 0 <= prior <= 1):
        raise ParameterError(f"a prior must lie in [0, 1], got {prior!r}", source="confidence")
    return min(max(prior, 1.0 - _CERTAIN), _CERTAIN)


class BayesianBelief:
    """Log-odds Bayes with the sensor model's likelihoods (the module doc)."""

    name = "bayes"

    def fold(self, prior: float, evidence: Iterable[Evidence]) -> Iterator[BeliefState]:
        p = _prior(prior)
        log_odds = math.log(p / (1.0 - p))
        for e in evidence:
            r = min(e.reliability, _CERTAIN)
            if_holds = r * e.support + (1.0 - r) / 2.0
            if_not = r * (1.0 - e.support) + (1.0 - r) / 2.0
            log_odds += math.log(if_holds / if_not)
            belief = _logistic(log_odds)
            yield BeliefState(belief, belief, 0.0)

    def combine(self, prior: float, evidence: Sequence[Evidence]) -> BeliefState:
        p = _prior(prior)
        return _last(self.fold(prior, evidence), BeliefState(p, p, 0.0))


class DempsterShaferBelief:
    """Dempster's rule on {affordance, none} (the module doc)."""

    name = "dempster-shafer"

    def fold(self, prior: float, evidence: Iterable[Evidence]) -> Iterator[BeliefState]:
        holds, none, unknown = _prior(prior), 0.0, 1.0 - _prior(prior)
        agreement = 1.0  # product of (1 - conflict) over the combinations
        for e in evidence:
            r = min(e.reliability, _CERTAIN)
            o_holds, o_none, o_unknown = r * e.support, r * (1.0 - e.support), 1.0 - r
            conflict = holds * o_none + none * o_holds
            combined = (holds * o_holds + holds * o_unknown + unknown * o_holds,
                        none * o_none + none * o_unknown + unknown * o_none, unknown * o_unknown)
            # normalised by the sum of the three (1 - conflict, exactly), which stays exact where 1 - conflict
            # would cancel; a sum that underflows leaves the masses as they were
            total = sum(combined)
            if total > 0:
                holds, none, unknown = (m / total for m in combined)
            agreement *= max(1.0 - conflict, 0.0)
            yield BeliefState(holds, holds + unknown, 1.0 - agreement)

    def combine(self, prior: float, evidence: Sequence[Evidence]) -> BeliefState:
        return _last(self.fold(prior, evidence), BeliefState(_prior(prior), 1.0, 0.0))


def _last(states: Iterator[BeliefState], default: BeliefState) -> BeliefState:
    state = default
    for state in states:
        pass
    return state


BELIEF_MODELS: dict[str, BeliefModel] = {m.name: m for m in (BayesianBelief(), DempsterShaferBelief())}


def belief_model(name: str) -> BeliefModel:
    try:
        return BELIEF_MODELS[name]
    except KeyError:
        raise ParameterError(f"unknown belief model {name!r}; expected one of {', '.join(BELIEF_MODELS)}",
                             source="model") from None


@dataclass(frozen=True)
class Decision:
    """The thresholds that turn a belief into a status."""

    validate_at: float = 0.95
    reject_at: float = 0.05

    def __post_init__(self) -> None:
        if not (math.isfinite(self.validate_at) and math.isfinite(self.reject_at)
                and 0 <= self.reject_at < self.validate_at <= 1):
            raise ParameterError(f"need 0 <= reject_at < validate_at <= 1, got {self.reject_at!r} and "
                                 f"{self.validate_at!r}", source="decision")

    def status(self, state: BeliefState, previous: str = "hypothesized", evidence: Evidence | None = None) -> str:
        """The status after ``evidence`` brought the belief to ``state``.

        ``rejected`` stays. A status changes only in the direction of the evidence that reached
        the threshold: a prior of 0 is not rejected by a reading that supports it, nor a prior
        of 1 validated by one against it.
        """
        if previous == "rejected":
            return "rejected"
        supports = None if evidence is None else evidence.support > 0.5
        if state.belief >= self.validate_at and supports is not False:
            return "validated"
        if state.plausibility <= self.reject_at and supports is not True:
            return "rejected"
        return previous if previous == "validated" and state.belief >= self.validate_at else "hypothesized"
