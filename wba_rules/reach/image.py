"""The paper's Fig. 7: candidate robot locations for a grasp point, seen from above.

At each (x, y) cell where the robot can stand, a fan (a wedge) spans the headings from which
it reaches the grasp point, coloured by the best rating among them (turbo colour map: hotter is
better, blue 0, dark red 1); poses whose footprint collides with the scene are grey fans. The
obstacles' footprints are grey outlines, the grasp point a red dot with a short line along its
approach, and the chosen pose the robot's footprint in black with an arrow along its heading.
Drawn by matplotlib's Agg renderer (no display).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PatchCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle, Wedge

from wba_rules.reach.placement import Placement
from wba_rules.reach.robot import Footprint

__all__ = ["placement_image", "write_placement_image"]

_FAN_RADIUS = 0.48  # of a grid cell: neighbouring fans do not overlap
_APPROACH_LINE_M = 0.12
_FANS_ACROSS = 28


def _fans(x: np.ndarray, y: np.ndarray, yaw_index: np.ndarray, score: np.ndarray, grid: float, steps: int):
    """Per (x, y) cell: wedges over each run of consecutive headings, with the cell's best score."""
    cells = {}
    for cx, cy, k, s in zip(np.round(x / grid).astype(int), np.round(y / grid).astype(int), yaw_index, score):
        entry = cells.setdefault((cx, cy), [set(), 0.0])
        entry[0].add(int(k))
        entry[1] = max(entry[1], float(s))
    step_deg = 360.0 / steps
    for (cx, cy), (headings, best) in cells.items():
        if len(headings) == steps:
            yield (cx * grid, cy * grid), 0.0, 360.0, best
            continue
        starts = [k for k in sorted(headings) if (k - 1) % steps not in headings]
        for start in starts:
            stop = start
            while (stop + 1) % steps in headings:
                stop = (stop + 1) % steps
            length = (stop - start) % steps + 1
            # heading k is yaw -180 + k * step; the fan covers half a step either side of each heading
            first = -180.0 + start * step_deg - step_deg / 2
            yield (cx * grid, cy * grid), first, first + length * step_deg, best


def _footprint_patch(footprint: Footprint, base) -> object:
    x, y, yaw = base
    c, s = np.cos(yaw), np.sin(yaw)
    cx = x + c * footprint.center[0] - s * footprint.center[1]
    cy = y + s * footprint.center[0] + c * footprint.center[1]
    style = {"fill": False, "edgecolor": "black", "linewidth": 1.6, "zorder": 5}
    if footprint.shape == "circle":
        return Circle((cx, cy), footprint.radius_m, **style)
    angle = yaw + footprint.yaw
    corner = np.array([cx, cy]) - np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]) @ [
        footprint.length_m / 2, footprint.width_m / 2]
    return Rectangle(tuple(corner), footprint.length_m, footprint.width_m, angle=float(np.degrees(angle)), **style)


def placement_image(placement: Placement, *, footprint: Footprint | None = None, title: str | None = None,
                    size_in: tuple[float, float] = (8.0, 7.0), dpi: int = 100) -> bytes:
    """The PNG bytes of the figure (see the module doc).

    Parameters
    ----------
    placement : Placement
        From :func:`~wba_rules.reach.placement.place`.
    footprint : Footprint, optional
        Drawn at the chosen pose; none when not given.
    title : str, optional
    """
    figure = Figure(figsize=size_in, dpi=dpi)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot(1, 1, 1)
    candidates = placement.candidates
    steps = int(round(2 * np.pi / candidates.yaw_step))
    yaw_index = np.round((candidates.yaw + np.pi) / candidates.yaw_step).astype(int) % steps
    norm = Normalize(0.0, 1.0)
    # Fans on a grid of about _FANS_ACROSS cells across the candidates (never finer than the query's grid),
    # so that each is large enough to show its headings.
    span = float(max(np.ptp(candidates.x), np.ptp(candidates.y))) if len(candidates) else 0.0
    cell = max(candidates.grid_m, span / _FANS_ACROSS)
    for excluded in (True, False):
        keep = candidates.collides == excluded
        fans = list(_fans(candidates.x[keep], candidates.y[keep], yaw_index[keep], candidates.score[keep],
                          cell, steps))
        if not fans:
            continue
        radius = _FAN_RADIUS * cell
        patches = [Wedge(centre, radius, first, last) for centre, first, last, _ in fans]
        if excluded:
            collection = PatchCollection(patches, facecolor=(0.6, 0.6, 0.6, 0.45), edgecolor="none", zorder=2)
        else:
            collection = PatchCollection(patches, cmap=colormaps["turbo"], norm=norm, edgecolor="none", zorder=3)
            collection.set_array(np.array([best for *_, best in fans]))
        axes.add_collection(collection)
        if not excluded:
            figure.colorbar(collection, ax=axes, shrink=0.8, label="rating (orientation coverage)")
    for obstacle in placement.obstacles:
        polygon = obstacle.polygon
        if len(polygon) >= 3:
            axes.add_patch(Polygon(polygon, closed=True, facecolor=(0.3, 0.3, 0.3, 0.25), edgecolor="0.25",
                                   linewidth=1.0, zorder=4))
        else:
            axes.plot(polygon[:, 0], polygon[:, 1], color="0.25", linewidth=2.5, zorder=4)
        centre = polygon.mean(axis=0)
        axes.annotate(obstacle.id, centre, fontsize=7, color="0.2", ha="center", va="center", zorder=6)
    if footprint is not None:
        axes.add_patch(_footprint_patch(footprint, placement.base))
    x, y, yaw = placement.base
    arrow = 0.3 if footprint is None else max(0.15, footprint.radius_m or footprint.length_m / 2)
    axes.annotate("", (x + arrow * np.cos(yaw), y + arrow * np.sin(yaw)), (x, y),
                  arrowprops={"arrowstyle": "->", "color": "black", "linewidth": 1.6}, zorder=6)
    grasp, approach = placement.grasp_position, placement.grasp_approach
    flat = approach[:2]
    if np.linalg.norm(flat) > 1e-6:
        tail = grasp[:2] - _APPROACH_LINE_M * flat / np.linalg.norm(flat)
        axes.plot([tail[0], grasp[0]], [tail[1], grasp[1]], color="red", linewidth=1.5, zorder=7)
    axes.scatter([grasp[0]], [grasp[1]], s=70, color="red", edgecolor="darkred", zorder=8, label="grasp point")
    points = np.vstack([np.column_stack([candidates.x, candidates.y]), grasp[None, :2],
                        *[o.polygon for o in placement.obstacles]])
    low, high = points.min(axis=0), points.max(axis=0)
    margin = 0.1 * max(float((high - low).max()), 0.5)
    axes.set_xlim(low[0] - margin, high[0] + margin)
    axes.set_ylim(low[1] - margin, high[1] + margin)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.grid(True, color="0.9", zorder=0)
    axes.set_title(title or f"Robot placements for the grasp point ({grasp[0]:.2f}, {grasp[1]:.2f}, {grasp[2]:.2f})\n"
                   f"best {placement.score:.2f} at x {x:.2f}, y {y:.2f}, yaw {np.degrees(yaw):.0f} deg; "
                   f"{int(candidates.collides.sum())} of {len(candidates)} poses collide (grey)", fontsize=9)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def write_placement_image(placement: Placement, path: str | Path, **options) -> Path:
    """:func:`placement_image` written to ``path`` (atomically); returns the path."""
    from wba_rules.files import write_bytes_safely

    write_bytes_safely(path, placement_image(placement, **options))
    return Path(path)
