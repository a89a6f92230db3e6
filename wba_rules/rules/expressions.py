"""The ruleset expression language: arithmetic over body parameters and constants, with units.

An expression is parsed by Python's ``ast`` module in ``eval`` mode and then only walked:
numbers, names, ``+ - * /``, ``**`` with a constant exponent, unary minus, parentheses and
the functions ``min``, ``max``, ``sqrt`` and ``abs`` are allowed; anything else (attribute
access, calls of other names, subscripts, comparisons, strings, lambdas, ...) is an
:class:`ExpressionError` naming the column. Nothing is ever passed to ``eval``.

Every value carries a unit, a vector of exponents over metre, kilogram, second and radian,
so ``lambda_1: 2 * foot_length * foot_width`` is known to be an area and a rule comparing it
with a radius is refused.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass
from typing import Callable, Mapping

__all__ = ["Unit", "Quantity", "ExpressionError", "parse_unit", "evaluate", "names_in", "UNITLESS"]


class ExpressionError(ValueError):
    """A problem in one expression; ``column`` is 0-based within the expression text."""

    def __init__(self, message: str, column: int = 0) -> None:
        super().__init__(message)
        self.column = column


_BASE = ("m", "kg", "s", "rad")


@dataclass(frozen=True)
class Unit:
    """Exponents of metre, kilogram, second and radian."""

    exponents: tuple[int, int, int, int] = (0, 0, 0, 0)

    def __mul__(self, other: "Unit") -> "Unit":
        return Unit(tuple(a + b for a, b in zip(self.exponents, other.exponents)))

    def __truediv__(self, other: "Unit") -> "Unit":
        return Unit(tuple(a - b for a, b in zip(self.exponents, other.exponents)))

    def __pow__(self, power: float) -> "Unit":
        scaled = [e * power for e in self.exponents]
        if any(abs(e - round(e)) > 1e-9 for e in scaled):
            raise ExpressionError(f"{self} to the power {power:g} has no unit")
        return Unit(tuple(int(round(e)) for e in scaled))

    def __str__(self) -> str:
        if self == NEWTON:
            return "N"
        parts = [name if e == 1 else f"{name}^{e}" for name, e in zip(_BASE, self.exponents) if e]
        return " ".join(parts) or "1"


UNITLESS = Unit()
METRE = Unit((1, 0, 0, 0))
KILOGRAM = Unit((0, 1, 0, 0))
NEWTON = Unit((1, 1, -2, 0))
RADIAN = Unit((0, 0, 0, 1))
_NAMED_UNITS = {"1": UNITLESS, "m": METRE, "kg": KILOGRAM, "s": Unit((0, 0, 1, 0)), "N": NEWTON, "rad": RADIAN}


def parse_unit(text: str) -> Unit:
    """``m``, ``m^2``, ``kg``, ``N``, ``m/s``, ``1`` ... as a Unit; ExpressionError if unknown."""
    text = str(text).strip()
    numerator, _, denominator = text.partition("/")
    unit = UNITLESS
    for part, sign in ((numerator, 1), (denominator, -1)):
        for factor in part.replace("*", " ").split():
            name, _, power = factor.partition("^")
            if name not in _NAMED_UNITS:
                raise ExpressionError(f"unknown unit {name!r} (known: {', '.join(_NAMED_UNITS)})")
            try:
                exponent = int(power) if power else 1
            except ValueError:
                raise ExpressionError(f"bad exponent in unit {factor!r}") from None
            unit = unit * (_NAMED_UNITS[name] ** (sign * exponent))
    return unit


@dataclass(frozen=True)
class Quantity:
    value: float
    unit: Unit = UNITLESS


_FUNCTIONS: dict[str, Callable[..., Quantity]] = {}


def _same_unit(name: str, args: list[Quantity], column: int) -> Unit:
    units = {a.unit for a in args}
    if len(units) != 1:
        raise ExpressionError(f"{name}() of values in different units ({', '.join(sorted(map(str, units)))})", column)
    return units.pop()


def _call(name: str, args: list[Quantity], column: int) -> Quantity:
    if name in ("min", "max"):
        if not args:
            raise ExpressionError(f"{name}() needs at least one argument", column)
        unit = _same_unit(name, args, column)
        return Quantity((min if name == "min" else max)(a.value for a in args), unit)
    if len(args) != 1:
        raise ExpressionError(f"{name}() takes one argument", column)
    (arg,) = args
    if name == "abs":
        return Quantity(abs(arg.value), arg.unit)
    if arg.value < 0:
        raise ExpressionError(f"sqrt() of a negative value ({arg.value:g})", column)
    return Quantity(math.sqrt(arg.value), arg.unit ** 0.5)


FUNCTIONS = ("min", "max", "sqrt", "abs")


MAX_LENGTH = 400  # characters: rulesets hold short formulas, and this bounds parser recursion


def _tree(text: str) -> ast.expr:
    if len(str(text)) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    try:
        return ast.parse(str(text).strip(), mode="eval").body
    except SyntaxError as exc:
        raise ExpressionError(f"not an expression: {exc.msg}", max((exc.offset or 1) - 1, 0)) from None


def names_in(text: str) -> list[tuple[str, int]]:
    """The names an expression refers to, with their columns (functions excluded)."""
    out = []
    for node in ast.walk(_tree(text)):
        if isinstance(node, ast.Name) and node.id not in FUNCTIONS:
            out.append((node.id, node.col_offset))
    return out


def evaluate(text: str | int | float, scope: Mapping[str, Quantity]) -> Quantity:
    """The value and unit of an expression; names are looked up in ``scope``."""
    if isinstance(text, bool):
        raise ExpressionError("expected a number or an expression, got a boolean")
    if isinstance(text, (int, float)):
        if not math.isfinite(text):
            raise ExpressionError(f"{text} is not a finite number")
        return Quantity(float(text))
    return _walk(_tree(text), scope)


def _walk(node: ast.expr, scope: Mapping[str, Quantity]) -> Quantity:
    column = node.col_offset
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return Quantity(float(node.value))
    if isinstance(node, ast.Name):
        if node.id not in scope:
            raise ExpressionError(f"unknown name {node.id!r}", column)
        return scope[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _walk(node.operand, scope)
        return Quantity(-inner.value if isinstance(node.op, ast.USub) else inner.value, inner.unit)
    if isinstance(node, ast.BinOp):
        left, right = _walk(node.left, scope), _walk(node.right, scope)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            if left.unit != right.unit:
                raise ExpressionError(f"cannot add or subtract {left.unit} and {right.unit}", column)
            value = left.value + right.value if isinstance(node.op, ast.Add) else left.value - right.value
            return Quantity(value, left.unit)
        if isinstance(node.op, ast.Mult):
            return Quantity(left.value * right.value, left.unit * right.unit)
        if isinstance(node.op, ast.Div):
            if right.value == 0:
                raise ExpressionError("division by zero", node.right.col_offset)
            return Quantity(left.value / right.value, left.unit / right.unit)
        if isinstance(node.op, ast.Pow):
            if right.unit != UNITLESS:
                raise ExpressionError(f"an exponent must be unitless, not {right.unit}", node.right.col_offset)
            if left.value < 0 and not float(right.value).is_integer():
                raise ExpressionError("a negative value to a fractional power", column)
            try:
                unit = left.unit ** right.value
            except ExpressionError as exc:
                raise ExpressionError(str(exc), column) from None
            try:
                return Quantity(float(left.value ** right.value), unit)
            except OverflowError:
                raise ExpressionError("the value is too large for a double", column) from None
            except ZeroDivisionError:
                raise ExpressionError("zero to a negative power", column) from None
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        if node.func.id not in FUNCTIONS:
            raise ExpressionError(f"unknown function {node.func.id!r} (known: {', '.join(FUNCTIONS)})", column)
        return _call(node.func.id, [_walk(a, scope) for a in node.args], column)
    raise ExpressionError(f"{type(node).__name__.lower()} is not allowed in an expression (numbers, names, "
                          f"+ - * / **, and {', '.join(FUNCTIONS)})", column)
