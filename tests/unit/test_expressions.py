"""The ruleset expression language: parsed, never eval'd, with units."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, strategies as st

from wba_rules.rules.expressions import (METRE, NEWTON, UNITLESS, ExpressionError, Quantity, Unit, evaluate,
                                         parse_unit)

SCOPE = {"hand_span": Quantity(0.2, METRE), "body_mass": Quantity(70.0, Unit((0, 1, 0, 0))),
         "gravity": Quantity(9.80665, Unit((1, 0, -2, 0)))}


def test_arithmetic_with_units():
    q = evaluate("2 * hand_span * hand_span", SCOPE)
    assert q.value == pytest.approx(0.08) and q.unit == parse_unit("m^2")
    assert evaluate("body_mass * gravity", SCOPE).unit == NEWTON
    assert evaluate("sqrt(hand_span * hand_span)", SCOPE).unit == METRE
    assert evaluate("min(hand_span, 0.5 * hand_span)", SCOPE).value == pytest.approx(0.1)
    assert evaluate("-hand_span ** 2", SCOPE).value == pytest.approx(-0.04)
    assert evaluate(3, SCOPE) == Quantity(3.0, UNITLESS)


@pytest.mark.parametrize("text, message, column", [
    ("hand_spam * 2", "unknown name 'hand_spam'", 0),
    ("2 * (hand_span / 0)", "division by zero", 17),
    ("hand_span + body_mass", "cannot add or subtract m and kg", 0),
    ("__import__('os')", "unknown function '__import__'", 0),
    ("__import__('os').system('true')", "call is not allowed", 0),
    ("hand_span.real", "attribute is not allowed", 0),
    ("[hand_span][0]", "subscript is not allowed", 0),
    ("hand_span if 1 else 2", "ifexp is not allowed", 0),
    ("'text'", "constant is not allowed", 0),
    ("hand_span ** hand_span", "exponent must be unitless", 13),
    ("hand_span ** 0.5", "has no unit", 0),
    ("min(hand_span, body_mass)", "different units", 0),
    ("2 *", "not an expression", None),
    ("10.0 ** 400", "too large for a double", 0),
    ("1" + "+1" * 300, "longer than 400 characters", 0),
])
def test_bad_expressions_name_the_problem_and_column(text, message, column):
    with pytest.raises(ExpressionError, match=message) as caught:
        evaluate(text, SCOPE)
    assert column is None or caught.value.column == column


def test_units_parse_and_print():
    assert str(parse_unit("m^2")) == "m^2" and str(parse_unit("kg m / s^2")) == "N"
    with pytest.raises(ExpressionError, match="unknown unit 'furlong'"):
        parse_unit("furlong")


@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(0.01, 1e3))
def test_evaluation_matches_python_arithmetic(a, b, c):
    text = f"({a!r} * hand_span + {b!r} * hand_span) / {c!r}"
    expected = (a * 0.2 + b * 0.2) / c
    got = evaluate(text, SCOPE)
    assert math.isclose(got.value, expected, rel_tol=1e-12, abs_tol=1e-12) and got.unit == METRE
