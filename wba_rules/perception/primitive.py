"""The primitive record the rules consume."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = ["Primitive", "GraspPoint", "PRIMITIVE_TYPES", "MODEL_KEYS"]

PRIMITIVE_TYPES = ("plane", "cylinder", "sphere")

# The model parameters each type carries (all others are None for it).
MODEL_KEYS = {
    "plane": ("normal", "offset"),
    "cylinder": ("point", "axis", "radius", "length"),
    "sphere": ("center", "radius"),
}

Vector = tuple[float, float, float]


@dataclass(frozen=True)
class GraspPoint:
    """One grasp-point hypothesis of a primitive (the seed paper's Eq. 5), in the world frame.

    Attributes
    ----------
    position : vector
        A point of the primitive's boundary, in metres (:mod:`wba_rules.perception.grasp`
        says which boundary, per shape).
    approach : vector
        Unit direction a hand moves along to reach ``position``, pointing into the primitive.
    """

    position: Vector
    approach: Vector


@dataclass(frozen=True, eq=False)
class Primitive:
    """One plane, cylinder or sphere found in a scene, in the world frame (z up).

    Lengths are in metres, areas in square metres, and vectors are ``(x, y, z)`` tuples.

    Attributes
    ----------
    id : str
        Unique within one extraction (``"P000"``, ``"P001"``, ... in discovery order).
    type : {"plane", "cylinder", "sphere"}
    normal, offset : plane only
        Unit normal pointing to the side the sensor is on, and ``offset`` with
        ``normal . x + offset = 0`` for points x on the plane.
    point, axis, radius, length : cylinder only
        ``point`` is the middle of the inliers' span on the axis, ``axis`` a unit direction
        (z component >= 0), ``length`` the span ||d|| of the inliers along it, so the
        cylinder runs from ``point - axis * length / 2`` to ``point + axis * length / 2``.
    center, radius : sphere only
    area : float
        The inliers' footprint on the surface: cells of ``area_cell_m`` occupied on the
        surface unrolled to a plane (plane coordinates; arc length and height for a
        cylinder; Lambert's equal-area projection for a sphere), times the cell area.
    centroid : vector
        Mean of the inliers.
    extent, extent_axes : 3 lengths and 3 unit vectors
        Oriented bounding box of the inliers: lengths along their principal axes, longest first.
    inlier_count, inlier_indices : int, (inlier_count,) int64 array
        The inlier points, as indices into the input file's point order (pixel ``row * W +
        col`` for organized clouds), full resolution.
    rms : float
        Root mean square of the inliers' distance to the fitted surface.
    expected_rms : float
        The rms the sensor's noise alone would give these inliers at their range: the root
        mean square of the noise model's sigma over them, depth quantisation included
        (:mod:`wba_rules.perception.noise`); 0 when no noise model was used (``noise =
        "none"``). An ``rms`` well below it is a fit to the sensor's resolution (a slab of
        one depth step), not a perfect surface.
    coverage : float in [0, 1]
        Observed area over the area of the fitted surface's span: the convex hull of the
        inliers for a plane, ``2 pi r length`` for a cylinder, ``4 pi r^2`` for a sphere.
    segment : int
        The segment the primitive was extracted from.
    grasp_points : tuple of GraspPoint
        Grasp-point hypotheses on the primitive's boundary, computed from its inliers during
        extraction (:func:`wba_rules.perception.grasp.grasp_points`); empty when none were
        computed (a file of format version 1 or 2).
    """

    id: str
    type: str
    area: float
    centroid: Vector
    extent: Vector
    extent_axes: tuple[Vector, Vector, Vector]
    inlier_count: int
    inlier_indices: np.ndarray
    rms: float
    coverage: float
    segment: int
    expected_rms: float = 0.0
    normal: Vector | None = None
    offset: float | None = None
    point: Vector | None = None
    axis: Vector | None = None
    center: Vector | None = None
    radius: float | None = None
    length: float | None = None
    grasp_points: tuple[GraspPoint, ...] = ()

    def __post_init__(self) -> None:
        if self.type not in PRIMITIVE_TYPES:
            raise ValueError(f"unknown primitive type {self.type!r}")
        self.inlier_indices.setflags(write=False)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Primitive):
            return NotImplemented
        for f in fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            same = np.array_equal(mine, theirs) if f.name == "inlier_indices" else mine == theirs
            if not same:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]
