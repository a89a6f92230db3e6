"""Measures of a fitted primitive: footprint area, coverage, oriented extent, span."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from wba_rules.perception.fitting import orthonormal_basis

__all__ = ["oriented_extent", "occupied_area", "surface_coordinates", "plane_hull_area", "axis_span",
           "canonical_axis"]

# occupied_area marks the cells of a span of up to this many cells (64 MiB of flags); a larger one's are sorted
_GRID_CELLS = 1 << 26


def oriented_extent(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lengths (3,) of the principal-axis bounding box, longest first, and its axes (3, 3)."""
    centered = points - points.mean(axis=0)
    # Eigenvectors of the 3x3 scatter: always three axes, however few the points.
    vt = np.linalg.eigh(centered.T @ centered)[1].T
    projected = centered @ vt.T
    lengths = projected.max(axis=0) - projected.min(axis=0)
    order = np.argsort(-lengths, kind="stable")
    axes = vt[order]
    # A fixed sign per axis keeps the record reproducible.
    axes *= np.where(axes[np.arange(3), np.argmax(np.abs(axes), axis=1)] < 0, -1.0, 1.0)[:, None]
    return lengths[order], axes


def canonical_axis(axis: np.ndarray) -> np.ndarray:
    """The axis direction with z >= 0 (then y, then x, for horizontal axes)."""
    for component in (2, 1, 0):
        if abs(axis[component]) > 1e-12:
            return axis if axis[component] > 0 else -axis
    return axis


def surface_coordinates(shape: str, points: np.ndarray, model: dict[str, np.ndarray]) -> np.ndarray:
    """(N, 2) area-preserving coordinates of the points on the unrolled surface, in metres."""
    if shape == "plane":
        e1, e2 = orthonormal_basis(model["normal"])
        return np.column_stack([points @ e1, points @ e2])
    if shape == "cylinder":
        axis = model["axis"]
        e1, e2 = orthonormal_basis(axis)
        diff = points - model["point"]
        theta = np.arctan2(diff @ e2, diff @ e1)
        return np.column_stack([model["radius"] * theta, diff @ axis])
    # Sphere: Lambert azimuthal equal-area projection about the inliers' mean direction.
    radius = model["radius"]
    unit = points - model["center"]
    unit /= np.maximum(np.linalg.norm(unit, axis=1, keepdims=True), 1e-15)
    pole = unit.mean(axis=0)
    pole = pole / np.linalg.norm(pole) if np.linalg.norm(pole) > 1e-9 else np.array([0.0, 0.0, 1.0])
    e1, e2 = orthonormal_basis(pole)
    z = np.clip(unit @ pole, -1.0 + 1e-9, 1.0)
    scale = radius * np.sqrt(2.0 / (1.0 + z))
    return np.column_stack([scale * (unit @ e1), scale * (unit @ e2)])


def occupied_area(uv: np.ndarray, cell_m: float) -> float:
    """Area in m^2 of the grid cells of edge ``cell_m`` that hold at least one point."""
    cells = np.floor(uv / cell_m).astype(np.int64)
    cells -= cells.min(axis=0)
    keys = cells[:, 0] * (int(cells[:, 1].max()) + 1) + cells[:, 1]  # np.unique on rows is slow
    if len(keys) and int(keys.max()) < _GRID_CELLS:
        # marked on a grid of the span: forty times faster than sorting the keys for np.unique
        occupied = np.zeros(int(keys.max()) + 1, dtype=bool)
        occupied[keys] = True
        return float(np.count_nonzero(occupied)) * cell_m * cell_m
    return float(len(np.unique(keys))) * cell_m * cell_m


def plane_hull_area(uv: np.ndarray) -> float:
    """Area of the 2-D convex hull (0 for fewer than 3 non-collinear points)."""
    if len(uv) < 3:
        return 0.0
    try:
        return float(ConvexHull(uv).volume)
    except QhullError:
        return 0.0


def axis_span(points: np.ndarray, point: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, float]:
    """Middle of the points' span along the axis (a point on the axis) and the span length."""
    along = (points - point) @ axis
    low, high = float(along.min()), float(along.max())
    return point + axis * (0.5 * (low + high)), high - low
