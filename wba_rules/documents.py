"""The JSON documents wba-rules reads back: parsed with bounds, then checked against their schema.

Every problem is one :class:`~wba_rules.errors.FormatError` whose message starts with the JSON
path of the offending value, e.g. ``primitives[3].radius: must be > 0, got -0.1``. The checks
run before a reader builds anything, so nothing downstream sees a malformed value.
"""

from __future__ import annotations

import functools
import json
import math
import re
from pathlib import Path
from typing import Any, Iterable

from wba_rules.errors import FormatError

__all__ = ["MAX_DEPTH", "load_json", "check_values", "validate", "load_schema", "json_path", "read_versioned"]

# Far above the deepest value the formats hold (4 levels); deeper nesting is an attack or a
# bug, and bounding it keeps every later recursive walk (json.dumps, jsonschema) safe.
MAX_DEPTH = 32
# Integers beyond int64 cannot be counts, indices or seeds, and overflow NumPy and floats.
_INT_LIMIT = 2 ** 63
_PLAIN_KEY = re.compile(r"[A-Za-z0-9_-]+")


def load_json(path: str | Path) -> Any:
    """The parsed document, or FormatError naming the file and why it is not JSON."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError("no such file", source=str(path)) from None
    except IsADirectoryError:
        raise FormatError("is a directory, not a file", source=str(path)) from None
    except UnicodeDecodeError as exc:
        raise FormatError(f"not a JSON file: not UTF-8 text (byte {exc.start})", source=str(path)) from None
    except OSError as exc:
        raise FormatError(f"cannot read: {exc.strerror or exc}", source=str(path)) from None
    try:
        return json.loads(text)
    except RecursionError:
        raise FormatError(f"not a JSON file: nested too deeply (more than {MAX_DEPTH} levels are refused)",
                          source=str(path)) from None
    except json.JSONDecodeError as exc:
        raise FormatError(f"not a JSON file: {exc}", source=str(path)) from None
    except ValueError:  # an integer of more digits than Python converts
        raise FormatError("not a JSON file: a number too long to read", source=str(path)) from None


def json_path(parts: Iterable[Any]) -> str:
    """``primitives[3].radius`` from the keys and indices leading to a value."""
    out = ""
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        elif _PLAIN_KEY.fullmatch(part):
            out += f".{part}" if out else part
        else:  # a key with spaces, dots or control characters, quoted so the message stays one line
            out += f"[{json.dumps(part)}]"
    return out


def _show(value: Any) -> str:
    text = json.dumps(value) if isinstance(value, (dict, list)) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _bad_scalar(value: Any) -> str | None:
    if isinstance(value, float) and not math.isfinite(value):
        return f"must be a finite number, got {value}"
    if isinstance(value, int) and not isinstance(value, bool) and not -_INT_LIMIT <= value < _INT_LIMIT:
        return f"integer out of range, got {_show(value)}"
    return None


def check_values(data: Any) -> None:
    """Refuse what JSON Schema cannot see: nesting beyond MAX_DEPTH, NaN and infinities, huge integers.

    Iterative, so the depth being checked cannot exhaust the stack; paths are only built for
    the value reported (a million-range file is checked in a fraction of a second).
    """
    if type(data) is not dict and type(data) is not list:
        if _bad_scalar(data):
            _report(data)
        return
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        value, depth = stack.pop()  # its items are at depth + 1
        if depth >= MAX_DEPTH and value:
            _report(data)
        for item in (value.values() if isinstance(value, dict) else value):
            kind = type(item)
            if kind is dict or kind is list:
                stack.append((item, depth + 1))
            elif kind is float or kind is int:
                if _bad_scalar(item):
                    _report(data)


def _report(data: Any) -> None:
    """Walk again, with paths, to the first value check_values refused, and raise for it."""
    stack: list[tuple[Any, tuple]] = [(data, ())]
    while stack:
        value, where = stack.pop()
        if len(where) > MAX_DEPTH:
            raise FormatError(f"{json_path(where[:2])}...: nested too deeply (more than {MAX_DEPTH} levels)")
        if isinstance(value, dict):
            stack.extend((v, (*where, k)) for k, v in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend((v, (*where, i)) for i, v in reversed(list(enumerate(value))))
        else:
            problem = _bad_scalar(value)
            if problem:
                raise FormatError(f"{json_path(where)}: {problem}")
    raise AssertionError("check_values found a problem that _report did not")  # pragma: no cover


@functools.lru_cache(maxsize=None)
def load_schema(path: Path):
    """A validator for the JSON Schema in ``path`` (a shipped file), built once."""
    import jsonschema

    schema = json.loads(path.read_text(encoding="utf-8"))
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


_TYPE_NAMES = {"object": "an object", "array": "a list", "string": "a string", "number": "a number",
               "integer": "an integer", "boolean": "true or false", "null": "null"}


def _message(error) -> str:
    """One line for a jsonschema error, in the words the other readers use."""
    kind, expected, instance = error.validator, error.validator_value, error.instance
    if kind == "type":
        names = [expected] if isinstance(expected, str) else list(expected)
        return f"expected {' or '.join(_TYPE_NAMES.get(n, n) for n in names)}, got {_show(instance)}"
    if kind == "required":
        missing = [k for k in expected if k not in instance]
        return f"missing key {missing[0]!r}" if missing else error.message
    if kind == "additionalProperties":
        known = set(error.schema.get("properties", {}))
        extra = sorted(k for k in instance if k not in known)
        return f"unknown key {extra[0]!r}" + (f"; expected one of {', '.join(sorted(known))}" if known else "") \
            if extra else error.message
    bounds = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=", "exclusiveMaximum": "<"}
    if kind in bounds:
        return f"must be {bounds[kind]} {expected:g}, got {_show(instance)}"
    if kind in ("minItems", "maxItems"):
        schema = error.schema
        if schema.get("minItems") == schema.get("maxItems"):
            return f"expected {expected} items, got {len(instance)}"
        return f"expected {'at least' if kind == 'minItems' else 'at most'} {expected} items, got {len(instance)}"
    if kind in ("minLength", "maxLength"):
        return "must not be empty" if kind == "minLength" and expected == 1 else \
            f"expected {'at least' if kind == 'minLength' else 'at most'} {expected} characters, got {len(instance)}"
    if kind == "pattern":
        return f"must match {expected}, got {_show(instance)}"
    if kind == "const":
        return f"expected {_show(expected)}, got {_show(instance)}"
    if kind == "enum":
        return f"unknown value {_show(instance)}; expected one of {', '.join(map(str, expected))}"
    return error.message.splitlines()[0]


def validate(data: Any, schema_file: Path) -> None:
    """FormatError for the first value in ``data`` the schema refuses (its JSON path, then why)."""
    check_values(data)
    error = next(iter(load_schema(schema_file).iter_errors(data)), None)
    if error is not None:
        where = json_path(error.absolute_path)
        raise FormatError(f"{where}: {_message(error)}" if error.absolute_path else _message(error))


def read_versioned(path: str | Path, format_name: str, format_version: int, schema_file: Path, label: str) -> Any:
    """A document of ``"format": format_name`` and a ``format_version`` up to ``format_version``, checked
    against ``schema_file``; FormatError names the file, the JSON path and the problem. A newer version is
    refused, not misread."""
    path = Path(path)
    data = load_json(path)
    try:
        if not isinstance(data, dict) or data.get("format") != format_name:
            raise FormatError(f"not {label} file (expected \"format\": \"{format_name}\")")
        version = data.get("format_version")
        if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= format_version:
            raise FormatError(f"format_version {version!r} is not supported (this is wba-rules reading version "
                              f"{format_version}; upgrade wba-rules for newer files)")
        validate(data, schema_file)
    except FormatError as exc:
        raise FormatError(exc.message, source=str(path)) from None
    return data
