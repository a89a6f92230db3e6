"""How every command prints: messages by verbosity, and results as a table, CSV or JSON.

Tables round numbers to four significant digits (a person reads them); CSV and JSON keep
every digit (a program reads them). Messages go to stderr so that stdout holds results only.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from typing import Any, Iterable, Sequence

__all__ = ["RESULT_FORMATS", "set_verbosity", "info", "detail", "table_cell", "render_rows", "print_rows"]

RESULT_FORMATS = ("table", "csv", "json")
_VERBOSITY = {"level": 1}  # 0 quiet, 1 normal, 2 verbose


def set_verbosity(quiet: bool = False, verbose: bool = False) -> None:
    _VERBOSITY["level"] = 0 if quiet else 2 if verbose else 1


def info(message: str) -> None:
    """A message about what was done (wrote a file, asserted a scene); silenced by -q."""
    if _VERBOSITY["level"] >= 1:
        print(message, file=sys.stderr)


def detail(message: str) -> None:
    """A message about how it was done (engine, timings); shown by -v."""
    if _VERBOSITY["level"] >= 2:
        print(message, file=sys.stderr)


def table_cell(value: Any) -> str:
    """A value as a table shows it: floats to four significant digits, None as empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.4g}"
    return str(value)


def render_rows(columns: Sequence[str], rows: Iterable[Sequence[Any]], result_format: str = "table") -> str:
    """Rows of plain values as a table (rounded), CSV or a JSON list of objects (exact)."""
    rows = [list(r) for r in rows]
    if result_format == "json":
        return json.dumps([dict(zip(columns, r)) for r in rows], indent=1, default=str) + "\n"
    if result_format == "csv":
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(columns)
        writer.writerows(["" if v is None else v for v in r] for r in rows)
        return out.getvalue()
    cells = [list(columns)] + [[table_cell(v) for v in r] for r in rows]
    widths = [max(len(r[k]) for r in cells) for k in range(len(columns))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n"


def print_rows(columns: Sequence[str], rows: Iterable[Sequence[Any]], result_format: str = "table") -> None:
    sys.stdout.write(render_rows(columns, rows, result_format))
