"""The ruleset expression language: parsed, never eval'd, with units."""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import given, strategies as st

from wba_rules.rules.expressions import (METRE, NEWTON, UNITLESS, ExpressionError, Quantity, Unit, evaluate,
                                         names_in, parse_unit)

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


KILOGRAM = Unit((0, 1, 0, 0))
SQUARE_METRE = Unit((2, 0, 0, 0))


# Each function of the language with the value and unit the docs give it: min and max of values in one unit
# (any number of them), abs keeps the unit, sqrt halves its exponents.
@pytest.mark.parametrize("text, value, unit", [
    ("min(hand_span, 0.5 * hand_span, 3 * hand_span)", 0.1, METRE),
    ("max(hand_span, 0.5 * hand_span, 3 * hand_span)", 0.6, METRE),
    ("max(-hand_span)", -0.2, METRE),
    ("abs(-2 * hand_span)", 0.4, METRE),
    ("abs(body_mass)", 70.0, KILOGRAM),
    ("sqrt(4 * hand_span * hand_span)", 0.4, METRE),
    ("sqrt(hand_span * hand_span - hand_span * hand_span)", 0.0, METRE),
    ("sqrt(16)", 4.0, UNITLESS),
])
def test_each_function_gives_its_value_and_unit(text, value, unit):
    q = evaluate(text, SCOPE)
    assert q.value == pytest.approx(value, abs=1e-15) and q.unit == unit


# Operators: the value and the unit of each, from the arithmetic and the units of its operands.
@pytest.mark.parametrize("text, value, unit", [
    ("+hand_span", 0.2, METRE),
    ("-hand_span", -0.2, METRE),
    ("hand_span - 0.5 * hand_span", 0.1, METRE),
    ("hand_span + hand_span", 0.4, METRE),
    ("body_mass / hand_span", 350.0, Unit((-1, 1, 0, 0))),
    ("hand_span * body_mass", 14.0, Unit((1, 1, 0, 0))),
    ("hand_span ** 2", 0.04, SQUARE_METRE),
    ("hand_span ** -1", 5.0, Unit((-1, 0, 0, 0))),
    ("(hand_span * hand_span * hand_span) ** (1 / 3)", 0.2, METRE),
    ("(-2) ** 3", -8.0, UNITLESS),
    ("0 ** 0.5", 0.0, UNITLESS),
])
def test_each_operator_gives_its_value_and_unit(text, value, unit):
    q = evaluate(text, SCOPE)
    assert q.value == pytest.approx(value, rel=1e-12) and q.unit == unit


# The column is where the failing part starts within the expression (0-based): the ruleset loader adds it to the
# value's column in file:line:col, so each case puts the failing part away from column 0.
@pytest.mark.parametrize("text, message, column", [
    ("1 + min()", "min() needs at least one argument", 4),
    ("1 + max()", "max() needs at least one argument", 4),
    ("1 + abs(1, 2)", "abs() takes one argument", 4),
    ("1 + sqrt()", "sqrt() takes one argument", 4),
    ("1 + sqrt(-4)", "sqrt() of a negative value (-4)", 4),
    ("1 + min(hand_span, body_mass, 2)", "min() of values in different units (1, kg, m)", 4),
    ("1 + max(hand_span, 2)", "max() of values in different units (1, m)", 4),
    ("1 + pow(2)", "unknown function 'pow' (known: min, max, sqrt, abs)", 4),
    ("1 + min(hand_span, key=1)", "call is not allowed in an expression (numbers, names, + - * / **, "
                                  "and min, max, sqrt, abs)", 4),
    ("hand_span * True", "constant is not allowed", 12),
    ("(hand_span + body_mass)", "cannot add or subtract m and kg", 1),
    ("2 * hand_spam", "unknown name 'hand_spam'", 4),
    ("1 + (-8) ** 0.5", "a negative value to a fractional power", 4),
    ("1 + 0 ** -1", "zero to a negative power", 4),
    ("1 + 10.0 ** 400", "the value is too large for a double", 4),
    ("1 + hand_span ** 0.5", "m to the power 0.5 has no unit", 4),
    ("1 + hand_span ** body_mass", "an exponent must be unitless, not kg", 17),
    ("2 * hand_span)", "not an expression: unmatched ')'", 13),
    ("(2", "not an expression: '(' was never closed", 0),
    ("2 *", "not an expression", 0),  # incomplete: Python gives no offset; the column is the expression's start
])
def test_errors_give_the_exact_message_and_column(text, message, column):
    with pytest.raises(ExpressionError) as caught:
        evaluate(text, SCOPE)
    assert str(caught.value).startswith(message) and caught.value.column == column, (str(caught.value),
                                                                                      caught.value.column)


@pytest.mark.parametrize("value, message", [
    (True, "expected a number or an expression, got a boolean"),
    (math.inf, "inf is not a finite number"),
    (math.nan, "nan is not a finite number"),
])
def test_a_boolean_or_a_non_finite_number_is_refused(value, message):
    with pytest.raises(ExpressionError, match=f"^{message}$"):
        evaluate(value, SCOPE)


def test_the_length_limit_is_400_characters():
    text = "1" + "+1" * 199 + " "  # 400 characters
    assert len(text) == 400 and evaluate(text, SCOPE).value == 200.0
    with pytest.raises(ExpressionError, match="^expression longer than 400 characters$"):
        evaluate(text + " ", SCOPE)


def test_names_in_gives_every_name_with_its_column_but_not_the_functions():
    assert sorted(names_in("2 * hand_span + min(a, sqrt(b))")) == [("a", 20), ("b", 28), ("hand_span", 4)]
    assert names_in("abs(3)") == []


@pytest.mark.parametrize("text, exponents, printed", [
    ("m/s", (1, 0, -1, 0), "m s^-1"),
    ("kg/m^3", (-3, 1, 0, 0), "m^-3 kg"),
    ("s^2/m", (-1, 0, 2, 0), "m^-1 s^2"),
    ("N/m", (0, 1, -2, 0), "kg s^-2"),
    ("kg m / s^2", (1, 1, -2, 0), "N"),
    ("m*kg", (1, 1, 0, 0), "m kg"),
    (" m ", (1, 0, 0, 0), "m"),
    ("rad", (0, 0, 0, 1), "rad"),
    ("1", (0, 0, 0, 0), "1"),
])
def test_units_parse_to_exponents_and_print_back(text, exponents, printed):
    unit = parse_unit(text)
    assert unit.exponents == exponents and str(unit) == printed


@pytest.mark.parametrize("text, message", [
    ("furlong", "unknown unit 'furlong' (known: 1, m, kg, s, N, rad)"),
    ("m^x", "bad exponent in unit 'm^x'"),
    ("m^2^3", "bad exponent in unit 'm^2^3'"),
])
def test_bad_units_are_named(text, message):
    with pytest.raises(ExpressionError, match=f"^{re.escape(message)}$"):
        parse_unit(text)
