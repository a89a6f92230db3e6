"""Belief models: the properties issue 11 asks of them, checked with Hypothesis, and closed forms."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wba_rules.errors import ParameterError
from wba_rules.validation import (STRATEGIES, BayesianBelief, Decision, DempsterShaferBelief, Evidence,
                                  SensorModel, belief_model)

MODELS = [BayesianBelief(), DempsterShaferBelief()]
priors = st.floats(0.0, 1.0)
supports = st.floats(0.0, 1.0)
reliabilities = st.floats(0.01, 0.99)
evidence = st.builds(Evidence, supports, reliabilities)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
@settings(max_examples=200, deadline=None)
@given(prior=priors, items=st.lists(evidence, max_size=12))
def test_beliefs_are_bounded_and_plausibility_is_at_least_belief(model, prior, items):
    state = model.combine(prior, items)
    assert 0.0 <= state.belief <= state.plausibility + 1e-12 <= 1.0 + 1e-12
    assert 0.0 <= state.conflict <= 1.0


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
@settings(max_examples=200, deadline=None)
@given(prior=priors, items=st.lists(evidence, min_size=1, max_size=8), data=st.data())
def test_the_order_of_independent_observations_does_not_matter(model, prior, items, data):
    shuffled = data.draw(st.permutations(items))
    a, b = model.combine(prior, items), model.combine(prior, shuffled)
    assert a.belief == pytest.approx(b.belief, abs=1e-9)
    assert a.plausibility == pytest.approx(b.plausibility, abs=1e-9)
    assert a.conflict == pytest.approx(b.conflict, abs=1e-9)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
@settings(max_examples=200, deadline=None)
@given(prior=st.floats(0.01, 0.99), items=st.lists(evidence, max_size=6), low=supports, high=supports,
       reliability=reliabilities)
def test_more_support_never_lowers_the_belief(model, prior, items, low, high, reliability):
    low, high = sorted((low, high))
    weaker = model.combine(prior, [*items, Evidence(low, reliability)])
    stronger = model.combine(prior, [*items, Evidence(high, reliability)])
    assert stronger.belief >= weaker.belief - 1e-12
    assert stronger.plausibility >= weaker.plausibility - 1e-12


@pytest.mark.parametrize("strategy, direction", [("1a", +1), ("2a", +1), ("1b", -1), ("2b", -1)])
@settings(max_examples=100, deadline=None)
@given(threshold=st.floats(1.0, 2000.0), f1=st.floats(0.0, 5000.0), f2=st.floats(0.0, 5000.0))
def test_a_larger_resistance_supports_resisting_strategies_and_counts_against_yielding_ones(strategy, direction,
                                                                                            threshold, f1, f2):
    sensor = SensorModel()
    low, high = sorted((f1, f2))
    q_low = sensor.evidence(STRATEGIES[strategy], threshold, low, None).support
    q_high = sensor.evidence(STRATEGIES[strategy], threshold, high, None).support
    assert (q_high - q_low) * direction >= -1e-12


@settings(max_examples=200, deadline=None)
@given(prior=priors, items=st.lists(evidence, max_size=12))
def test_dempster_shafer_masses_sum_to_one(prior, items):
    state = DempsterShaferBelief().combine(prior, items)
    holds, none = state.belief, 1.0 - state.plausibility
    unknown = state.plausibility - state.belief
    assert holds >= -1e-12 and none >= -1e-12 and unknown >= -1e-12
    assert holds + none + unknown == pytest.approx(1.0, abs=1e-12)


def test_bayes_in_closed_form():
    # one observation of support q and reliability r moves the odds by (r q + (1-r)/2) / (r (1-q) + (1-r)/2)
    prior, q, r = 0.6, 0.9, 0.8
    odds = prior / (1 - prior) * (r * q + (1 - r) / 2) / (r * (1 - q) + (1 - r) / 2)
    assert BayesianBelief().combine(prior, [Evidence(q, r)]).belief == pytest.approx(odds / (1 + odds), rel=1e-12)
    assert BayesianBelief().combine(prior, []).belief == pytest.approx(prior)
    # evidence at the threshold (q = 1/2) says nothing
    assert BayesianBelief().combine(prior, [Evidence(0.5, 0.95)] * 5).belief == pytest.approx(prior)


def test_dempster_shafer_in_closed_form():
    # prior {A: 0.6, Theta: 0.4}; observation {A: 0.1, N: 0.8, Theta: 0.1}: conflict 0.6 * 0.8 = 0.48
    state = DempsterShaferBelief().combine(0.6, [Evidence(1 / 9, 0.9)])
    k = 0.6 * 0.8
    assert state.conflict == pytest.approx(k)
    assert state.belief == pytest.approx((0.6 * 0.1 + 0.6 * 0.1 + 0.4 * 0.1) / (1 - k))
    assert 1 - state.plausibility == pytest.approx(0.4 * 0.8 / (1 - k))


def test_conflicting_observations_raise_the_conflict_and_do_not_crash():
    model = DempsterShaferBelief()
    one = model.combine(0.99, [Evidence(0.0, 0.99)])
    two = model.combine(0.99, [Evidence(0.0, 0.99), Evidence(1.0, 0.99), Evidence(0.0, 0.99)])
    assert 0.9 < one.conflict < 1.0 and two.conflict > one.conflict
    assert all(math.isfinite(v) for v in (two.belief, two.plausibility, two.conflict))
    # a certain prior against a certain reading is kept off the undefined case
    extreme = model.combine(1.0, [Evidence(0.0, 1.0)])
    assert math.isfinite(extreme.belief) and 0.0 <= extreme.belief <= 1.0


def test_the_sensor_model_is_a_logistic_in_sigmas():
    sensor = SensorModel(force_sigma_fraction=0.1, force_sigma_min_n=1.0)
    resist = STRATEGIES["1a"]
    # at the threshold one half; one sigma above, the logistic of pi / sqrt(3)
    assert sensor.evidence(resist, 100.0, 100.0, None).support == pytest.approx(0.5)
    assert sensor.evidence(resist, 100.0, 110.0, None).support == pytest.approx(1 / (1 + math.exp(-math.pi / 3**0.5)))
    assert sensor.evidence(STRATEGIES["1b"], 100.0, 110.0, None).support == pytest.approx(
        1 / (1 + math.exp(math.pi / 3**0.5)))
    # a small threshold keeps at least the sigma floor
    assert sensor.force_sigma_n(2.0) == 1.0
    moved = sensor.evidence(STRATEGIES["3"], 10.0, None, sensor.displacement_threshold_m + sensor.displacement_sigma_m)
    assert moved.support == pytest.approx(1 / (1 + math.exp(-math.pi / 3**0.5)))


def test_decisions_follow_the_evidence_and_a_rejection_stays():
    decision = Decision(validate_at=0.9, reject_at=0.1)
    model = BayesianBelief()
    push, against = Evidence(0.999, 0.95), Evidence(0.001, 0.95)
    assert decision.status(model.combine(0.6, [push]), "hypothesized", push) == "validated"
    assert decision.status(model.combine(0.6, [against]), "hypothesized", against) == "rejected"
    later = model.combine(0.6, [against, push, push, push])
    assert later.belief > 0.9 and decision.status(later, "rejected", push) == "rejected"
    # a zero prior is not rejected by a reading that supports it
    assert decision.status(model.combine(0.0, [push]), "hypothesized", push) == "hypothesized"


@pytest.mark.parametrize("bad", [dict(reliability=1.0), dict(reliability=0.0), dict(force_sigma_fraction=0.0),
                                 dict(displacement_sigma_m=float("nan"))])
def test_a_sensor_model_out_of_range_is_refused(bad):
    with pytest.raises(ParameterError):
        SensorModel(**bad)


def test_unknown_models_and_thresholds_are_refused():
    with pytest.raises(ParameterError, match="unknown belief model 'fuzzy'"):
        belief_model("fuzzy")
    with pytest.raises(ParameterError, match="reject_at < validate_at"):
        Decision(validate_at=0.2, reject_at=0.3)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
def test_long_runs_of_conflicting_evidence_stay_finite(model):
    # 20,000 readings alternating between clear support and clear refutation: no underflow, no division by zero
    items = [Evidence(1.0, 0.99), Evidence(0.0, 0.99)] * 10_000
    state = model.combine(0.6, items)
    assert all(math.isfinite(v) for v in (state.belief, state.plausibility, state.conflict))
    assert 0.0 <= state.belief <= state.plausibility <= 1.0


def _mutual_information(belief: float, reliability: float) -> float:
    """I(A; O) from the joint table, sum of p(a, o) log2 p(a, o) / (p(a) p(o)): a second way to the gain."""
    joint = {(1, 1): belief * (1 + reliability) / 2, (1, 0): belief * (1 - reliability) / 2,
             (0, 1): (1 - belief) * (1 - reliability) / 2, (0, 0): (1 - belief) * (1 + reliability) / 2}
    pa = {a: joint[a, 1] + joint[a, 0] for a in (0, 1)}
    po = {o: joint[1, o] + joint[0, o] for o in (0, 1)}
    return sum(p * math.log2(p / (pa[a] * po[o])) for (a, o), p in joint.items() if p > 0)


@settings(max_examples=300, deadline=None)
@given(belief=priors, reliability=st.floats(0.0, 1.0))
def test_the_expected_gain_is_the_mutual_information_and_at_most_the_entropy(belief, reliability):
    from wba_rules.validation.planning import expected_gain

    gain = expected_gain(belief, reliability)
    assert gain == pytest.approx(_mutual_information(belief, reliability), abs=1e-9)
    entropy = -sum(p * math.log2(p) for p in (belief, 1 - belief) if p > 0)
    assert -1e-12 <= gain <= entropy + 1e-12
    assert gain == pytest.approx(expected_gain(1 - belief, reliability), abs=1e-9)


def test_the_expected_gain_in_closed_form():
    from wba_rules.validation.planning import expected_gain

    assert expected_gain(0.5, 1.0) == pytest.approx(1.0)  # a perfect test of a coin flip: one bit
    assert expected_gain(0.0, 0.95) == 0.0 and expected_gain(1.0, 0.95) == 0.0
    assert expected_gain(0.5, 0.0) == pytest.approx(0.0)  # a test that says nothing
    assert expected_gain(0.5, 0.9) > expected_gain(0.5, 0.6) > expected_gain(0.9, 0.6)
