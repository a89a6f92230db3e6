"""Every declared parameter rejects its invalid values with a message naming it."""

from __future__ import annotations

import pytest

from wba_rules import ParameterError
from wba_rules.params import describe_params
from wba_rules.perception import ExtractionParams

CASES = [(spec["name"], bad) for spec in describe_params(ExtractionParams)
         for bad in spec["constraint"].invalid_values()]


@pytest.mark.parametrize("name, bad", CASES, ids=[f"{n}={b!r}" for n, b in CASES])
def test_invalid_value_is_refused_with_its_name(name, bad):
    with pytest.raises(ParameterError, match=f"The '{name}' parameter must be"):
        ExtractionParams(**{name: bad})


def test_defaults_are_valid_and_documented():
    ExtractionParams()
    for spec in describe_params(ExtractionParams):
        assert spec["doc"], spec["name"]


@pytest.mark.parametrize("low, high", [("min_cylinder_radius_m", "max_cylinder_radius_m"),
                                       ("min_sphere_radius_m", "max_sphere_radius_m"), ("tau_min", "tau_max")])
def test_range_bounds_must_be_ordered(low, high):
    with pytest.raises(ParameterError, match="must be smaller than"):
        ExtractionParams(**{low: getattr(ExtractionParams(), high), high: getattr(ExtractionParams(), high)})
