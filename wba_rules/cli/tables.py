"""Human-readable tables of primitives for the terminal."""

from __future__ import annotations

from typing import Iterable

from wba_rules.perception.primitive import Primitive

__all__ = ["primitive_table", "model_summary"]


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
