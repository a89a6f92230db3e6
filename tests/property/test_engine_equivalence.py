"""The fast engine (issue 14, point 6) derives exactly what the engine before it derived: the same hypotheses,
confidences to the bit, and measured values and degrees per condition, on random tables of primitives in any
row order, with missing values and without a noise model, for every shipped ruleset."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tests.conftest import REPO
from tests.helpers import random_primitive_table
from tests.reference_engine import reference_derive
from wba_rules.rules import derive, load_ruleset

RULESETS = {name: load_ruleset(REPO / "rulesets" / f"{name}.yaml") for name in ("base", "armar3", "small-humanoid")}


def random_table(size: int, seed: int, *, shuffled: bool, holes: bool, noise_column: bool) -> dict[str, np.ndarray]:
    """``size`` primitives spread across the shipped rulesets' thresholds (metres, square metres)."""
    rng = np.random.default_rng(seed)
    kinds = np.array(["plane", "cylinder", "sphere"], dtype=object)[rng.integers(0, 3, size)]
    ids = [f"P{k:04d}" for k in range(size)]
    table = random_primitive_table(rng, kinds, "https://w3id.org/wba-rules/data/scene/s", ids)
    if noise_column:
        table["expected_rms"] = np.where(rng.random(size) < 0.5, rng.uniform(0, 0.03, size), np.nan)
    if holes:  # a value the KB lacks: NaN, which fails every condition on it
        for key in ("area", "rms", "radius", "coverage"):
            table[key] = np.where(rng.random(size) < 0.1, np.nan, table[key])
        table["normal"] = np.where(rng.random((size, 1)) < 0.1, np.nan, table["normal"])
    if shuffled:
        order = rng.permutation(size)
        table = {k: v[order] for k, v in table.items()}
    return table


def _found(derivation) -> list[tuple]:
    table = derivation.table
    return sorted(((str(table["iri"][row]), result.rule.name, float(result.confidence[k]),
                    tuple((float(m), float(d)) for m, d in zip(result.measured[k], result.degrees[k])))
                   for result in derivation.results for k, row in enumerate(result.rows)),
                  key=lambda h: (h[0], h[1]))


def _same(a: list[tuple], b: list[tuple]) -> bool:
    """Equal, NaN measured values (a missing coverage, say) counting as equal to each other."""
    return len(a) == len(b) and all(
        x[:3] == y[:3] and len(x[3]) == len(y[3]) and all(
            (m1 == m2 or (np.isnan(m1) and np.isnan(m2))) and d1 == d2 for (m1, d1), (m2, d2) in zip(x[3], y[3]))
        for x, y in zip(a, b))


@settings(max_examples=60, deadline=None)
@given(size=st.integers(0, 300), seed=st.integers(0, 2**32 - 1), shuffled=st.booleans(), holes=st.booleans(),
       noise_column=st.booleans(), name=st.sampled_from(sorted(RULESETS)))
def test_the_engine_derives_what_the_engine_before_it_derived(size, seed, shuffled, holes, noise_column, name):
    table = random_table(size, seed, shuffled=shuffled, holes=holes, noise_column=noise_column)
    derivation = derive(RULESETS[name], table)
    assert _same(_found(derivation), reference_derive(RULESETS[name], table))
    iris = [str(i) for i in derivation.table["iri"]]
    assert iris == sorted(iris)  # the derivation's table is in IRI order, whatever order it was given in
    for result in derivation.results:  # each rule's hypotheses in that order too
        assert list(result.rows) == sorted(result.rows)


@pytest.mark.parametrize("shuffled", [False, True])
def test_a_large_table_gives_the_same_hypotheses_in_either_order(shuffled):
    table = random_table(20_000, 7, shuffled=shuffled, holes=True, noise_column=True)
    got = _found(derive(RULESETS["armar3"], table))
    assert len(got) > 1000 and _same(got, reference_derive(RULESETS["armar3"], table))
