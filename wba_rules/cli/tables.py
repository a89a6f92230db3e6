"""Human-readable tables of primitives for the terminal."""

from __future__ import annotations

from typing import Iterable

from wba_rules.perception.primitive import Primitive

__all__ = ["primitive_table", "primitive_columns", "model_summary"]


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:+.2f}" for x in v) + ")"


def model_summary(p: Primitive) -> str:
    """The model parameters in one short phrase, with units."""
    if p.type == "plane":
        return f"n={_vec(p.normal)} d={p.offset:+.3f} m"
    if p.type == "cylinder":
        return f"r={100 * p.radius:.1f} cm len={100 * p.length:.1f} cm axis={_vec(p.axis)}"
    return f"r={100 * p.radius:.1f} cm c={_vec(p.center)}"


def primitive_table(primitives: Iterable[Primitive]) -> str:
    header = ("id", "type", "model", "area m2", "inliers", "rms mm", "cover", "centroid m")
    rows = [header]
    for p in primitives:
        rows.append((p.id, p.type, model_summary(p), f"{p.area:.4f}", str(p.inlier_count), f"{1000 * p.rms:.1f}",
                     f"{p.coverage:.2f}", _vec(p.centroid)))
    widths = [max(len(r[k]) for r in rows) for k in range(len(header))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


_VECTORS = ("centroid", "extent", "normal", "point", "axis", "center")
_SCALARS = ("area", "inlier_count", "rms", "coverage", "segment", "offset", "radius", "length")


def primitive_columns(primitives: Iterable[Primitive]) -> tuple[list[str], list[list]]:
    """Every scalar and vector component of each primitive, exact, for CSV (empty where it does not apply)."""
    parts = {v: ("major", "middle", "minor") if v == "extent" else ("x", "y", "z") for v in _VECTORS}
    columns = ["id", "type", *_SCALARS, *(f"{v}_{c}" for v in _VECTORS for c in parts[v])]
    rows = []
    for p in primitives:
        row = [p.id, p.type, *(getattr(p, k) for k in _SCALARS)]
        for v in _VECTORS:
            value = getattr(p, v)
            row += [None] * 3 if value is None else [float(x) for x in value]
        rows.append(row)
    return columns, rows
