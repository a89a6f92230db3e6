"""Parameters declared once: default, constraint, unit and doc in one place.

A parameter dataclass declares each field with :func:`param`. The same declaration checks
values (with the message "The 'eps' parameter must be a float in (0, 1]. Got -1 instead."),
generates command-line options, documents defaults, and yields invalid values for tests.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any

import numpy as np

from wba_rules.errors import ParameterError

__all__ = ["Interval", "Options", "OptionOrNumber", "Flag", "Subset", "param", "check_params", "describe_params", "params_to_dict", "as_rng"]


@dataclass(frozen=True)
class Interval:
    """A number of ``kind`` (int or float) between ``low`` and ``high`` (None: unbounded)."""

    kind: type
    low: float | None
    high: float | None
    closed: str = "both"  # "both", "left", "right" or "neither"

    def accepts(self, value: Any) -> bool:
        if isinstance(value, bool) or not isinstance(value, Integral if self.kind is int else Real):
            return False
        if not math.isfinite(value):
            return False
        low_ok = self.low is None or (value >= self.low if self.closed in ("both", "left") else value > self.low)
        high_ok = self.high is None or (value <= self.high if self.closed in ("both", "right") else value < self.high)
        return low_ok and high_ok

    def __str__(self) -> str:
        left = "[" if self.closed in ("both", "left") and self.low is not None else "("
        right = "]" if self.closed in ("both", "right") and self.high is not None else ")"
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        return f"{'an int' if self.kind is int else 'a float'} in {left}{low}, {high}{right}"

    def invalid_values(self) -> list[Any]:
        values: list[Any] = [float("nan"), "1"]
        if self.low is not None:
            values.append(self.low - 1 if self.closed in ("both", "left") else self.low)
        if self.kind is float and self.low is not None and self.low > 0 and self.closed in ("both", "left"):
            values.append(self.low / 2)  # positive but below the bound: "positive" alone is not enough
        if self.high is not None:
            values.append(self.high + 1 if self.closed in ("both", "right") else self.high)
        if self.kind is int:
            values.append(1.5)
        return values


@dataclass(frozen=True)
class Options:
    """One of a fixed set of strings."""

    values: tuple[str, ...]
    kind: type = str

    def accepts(self, value: Any) -> bool:
        return isinstance(value, str) and value in self.values

    def __str__(self) -> str:
        return "one of " + ", ".join(repr(v) for v in self.values)

    def invalid_values(self) -> list[Any]:
        return ["no-such-option", 3]


@dataclass(frozen=True)
class OptionOrNumber:
    """One of ``options``, or a number in ``interval`` (also written as text, as the command line gives it)."""

    options: tuple[str, ...]
    interval: Interval
    kind: type = str

    def accepts(self, value: Any) -> bool:
        if isinstance(value, str) and value in self.options:
            return True
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                return False
        return self.interval.accepts(value)

    def __str__(self) -> str:
        return "one of " + ", ".join(repr(v) for v in self.options) + f" or {self.interval}"

    def invalid_values(self) -> list[Any]:
        return ["no-such-option", "nan", *[v for v in self.interval.invalid_values() if not isinstance(v, str)]]


@dataclass(frozen=True)
class Flag:
    """True or False, and nothing else (1, 0 and "yes" are refused)."""

    kind: type = bool

    def accepts(self, value: Any) -> bool:
        return isinstance(value, (bool, np.bool_))

    def __str__(self) -> str:
        return "a bool (True or False)"

    def invalid_values(self) -> list[Any]:
        return [1, "yes", None]


def param(default: Any, constraint: Interval | Options | OptionOrNumber | Flag, doc: str, unit: str | None = None) -> Any:
    """Declare a dataclass field with its constraint, unit and one-line doc."""
    return dataclasses.field(default=default, metadata={"constraint": constraint, "doc": doc, "unit": unit})


def _declared(params_class: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(params_class) if "constraint" in f.metadata]


def check_params(instance: Any) -> None:
    """Raise ParameterError for the first field whose value breaks its constraint."""
    for f in _declared(type(instance)):
        value = getattr(instance, f.name)
        constraint = f.metadata["constraint"]
        if not constraint.accepts(value):
            raise ParameterError(f"The {f.name!r} parameter must be {constraint}. Got {value!r} instead.",
                                 source=type(instance).__name__)


def describe_params(params_class: type) -> list[dict[str, Any]]:
    """Name, default, unit, constraint and doc of each declared field (for docs and the CLI)."""
    return [{"name": f.name, "default": f.default, "unit": f.metadata["unit"],
             "constraint": f.metadata["constraint"], "doc": f.metadata["doc"]} for f in _declared(params_class)]


def params_to_dict(instance: Any) -> dict[str, Any]:
    return {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}


@dataclass(frozen=True)
class Subset:
    """A comma-separated, non-empty subset of ``values`` (e.g. ``"plane,sphere"``)."""

    values: tuple[str, ...]
    kind: type = str

    def accepts(self, value: Any) -> bool:
        if not isinstance(value, str):
            return False
        items = [v.strip() for v in value.split(",")]
        return bool(items) and all(v in self.values for v in items) and len(set(items)) == len(items)

    def __str__(self) -> str:
        return "a comma-separated subset of " + ",".join(self.values)

    def invalid_values(self) -> list[Any]:
        return ["", "plane,torus", "plane,plane"]


def as_rng(seed: Any, source: str = "seed") -> np.random.Generator:
    """A numpy Generator from an int seed >= 0, None (fresh entropy) or a Generator (used as is).

    numpy itself refuses a negative seed with a bare ValueError deep in SeedSequence; the
    ParameterError here names the parameter instead.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, Integral) and not isinstance(seed, bool) and seed >= 0):
        return np.random.default_rng(None if seed is None else int(seed))
    raise ParameterError(f"must be a non-negative integer, got {seed!r}", source=source)
