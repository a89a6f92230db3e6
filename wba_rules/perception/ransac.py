"""Vectorized RANSAC for planes, cylinders and spheres, using point normals.

Each shape provides three pure numpy functions over a batch of K hypotheses at once:
``hypothesize`` (minimal samples to models), ``residuals`` (distance and normal agreement of
M points to K models, as (K, M) arrays) and ``refit`` (least squares on the inliers). A
hypothesis whose sample is degenerate (collinear points, parallel normals, a radius out of
range) is marked invalid instead of raising. :mod:`wba_rules.perception.search` draws and scores them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from wba_rules._columns import take_rows
from wba_rules.errors import DegenerateGeometryError
from wba_rules.perception.fitting import CylinderFit, PlaneFit, SphereFit, fit_cylinder, fit_plane, fit_sphere
from wba_rules.perception.params import ExtractionParams

__all__ = ["Model", "Shape", "SHAPE_REGISTRY", "residuals_of", "inlier_distance", "inlier_mask", "refit",
           "curved_model", "plane_model"]

_EPS = 1e-12
_MAX_REFIT_POINTS = 4000
# Normals closer than this are treated as parallel: their cross product gives no axis.
_MIN_SINE_NORMALS = np.sin(np.deg2rad(3.0))


@dataclass(frozen=True, eq=False)
class Model:
    """K models of one shape as arrays: plane (normal, offset), cylinder (point, axis,
    radius), sphere (center, radius). ``valid`` flags usable hypotheses."""

    shape: str
    arrays: dict[str, np.ndarray]
    valid: np.ndarray

    def take(self, index: int) -> "Model":
        return Model(self.shape, {k: v[index:index + 1] for k, v in self.arrays.items()}, self.valid[index:index + 1])

    def scalar(self, key: str) -> np.ndarray:
        return self.arrays[key][0]


def _dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def _unit_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norm = np.linalg.norm(v, axis=1)
    return v / np.maximum(norm, _EPS)[:, None], norm


def _plane_hypotheses(p: np.ndarray, n: np.ndarray, params: ExtractionParams, tolerance=None) -> Model:
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    normal, norm = _unit_rows(cross)
    scale = np.linalg.norm(p[:, 1] - p[:, 0], axis=1) * np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
    valid = norm > 1e-3 * np.maximum(scale, _EPS)  # collinear samples span no plane
    return Model("plane", {"normal": normal, "offset": -_dot_rows(normal, p[:, 0])}, valid)


def _closest_between_lines(p1, d1, p2, d2):
    """Parameters s, t of the closest points p1 + s d1 and p2 + t d2 (unit d1, d2)."""
    w = p1 - p2
    b = _dot_rows(d1, d2)
    d = _dot_rows(d1, w)
    e = _dot_rows(d2, w)
    denom = 1.0 - b * b
    safe = np.where(np.abs(denom) < _EPS, np.nan, denom)
    return (b * e - d) / safe, (e - b * d) / safe


def _cylinder_hypotheses(p: np.ndarray, n: np.ndarray, params: ExtractionParams, tolerance=None) -> Model:
    p1, p2, n1, n2 = p[:, 0], p[:, 1], n[:, 0], n[:, 1]
    axis, sine = _unit_rows(np.cross(n1, n2))
    # Both normal lines meet the axis; project the second into the first's cross-section.
    p2_flat = p2 - _dot_rows(p2 - p1, axis)[:, None] * axis
    s, t = _closest_between_lines(p1, n1, p2_flat, n2)
    point = 0.5 * (p1 + s[:, None] * n1 + p2_flat + t[:, None] * n2)
    r1 = np.abs(s)
    r2 = np.abs(t)
    radius = 0.5 * (r1 + r2)
    valid = ((sine > _MIN_SINE_NORMALS) & np.isfinite(radius) & (np.abs(r1 - r2) < 2 * inlier_distance(params, tolerance))
             & (radius >= params.min_cylinder_radius_m) & (radius <= params.max_cylinder_radius_m))
    return Model("cylinder", {"point": np.nan_to_num(point), "axis": axis, "radius": np.nan_to_num(radius)}, valid)


def _sphere_hypotheses_normals(p: np.ndarray, n: np.ndarray, params: ExtractionParams,
                               tolerance=None) -> Model:
    p1, p2, n1, n2 = p[:, 0], p[:, 1], n[:, 0], n[:, 1]
    s, t = _closest_between_lines(p1, n1, p2, n2)
    q1 = p1 + s[:, None] * n1
    q2 = p2 + t[:, None] * n2
    center = 0.5 * (q1 + q2)
    r1 = np.linalg.norm(p1 - center, axis=1)
    r2 = np.linalg.norm(p2 - center, axis=1)
    radius = 0.5 * (r1 + r2)
    gap = np.linalg.norm(q1 - q2, axis=1)
    sine = np.linalg.norm(np.cross(n1, n2), axis=1)
    limit = 2 * inlier_distance(params, tolerance)
    valid = ((sine > _MIN_SINE_NORMALS) & np.isfinite(radius) & (gap < limit) & (np.abs(r1 - r2) < limit)
             & (radius >= params.min_sphere_radius_m) & (radius <= params.max_sphere_radius_m))
    return Model("sphere", {"center": np.nan_to_num(center), "radius": np.nan_to_num(radius)}, valid)


def _sphere_hypotheses_points(p: np.ndarray, n: np.ndarray, params: ExtractionParams,
                              tolerance=None) -> Model:
    # 2 (p_i - p_0) . c = |p_i|^2 - |p_0|^2 for i = 1..3: a 3x3 system per hypothesis.
    a = 2.0 * (p[:, 1:] - p[:, :1])
    b = np.einsum("kij,kij->ki", p[:, 1:], p[:, 1:]) - _dot_rows(p[:, 0], p[:, 0])[:, None]
    det = np.linalg.det(a)
    scale = np.prod(np.linalg.norm(a, axis=2), axis=1)
    ok = np.abs(det) > 1e-6 * np.maximum(scale, _EPS)  # coplanar samples span no sphere
    a_safe = np.where(ok[:, None, None], a, np.eye(3))
    center = np.linalg.solve(a_safe, b[..., None])[..., 0]
    radius = np.linalg.norm(p[:, 0] - center, axis=1)
    valid = ok & (radius >= params.min_sphere_radius_m) & (radius <= params.max_sphere_radius_m)
    return Model("sphere", {"center": center, "radius": radius}, valid)


def residuals_of(model: Model, points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (K, M) in metres and |cos| (K, M) of the angle between each point's normal
    and the model's surface normal at that point (NaN normals give NaN)."""
    a = model.arrays
    # in place throughout: the (K, M) arrays are RANSAC's largest, and allocating each intermediate anew cost a
    # third of a curved model's time; the operations and their order are those of the plain expressions
    if model.shape == "plane":
        distance = np.matmul(a["normal"], points.T)
        distance += a["offset"][:, None]
        cosine = np.matmul(a["normal"], normals.T)
        return np.abs(distance, out=distance), np.abs(cosine, out=cosine)
    xx = _dot_rows(points, points)[None, :]
    nx = _dot_rows(normals, points)[None, :]
    c = a["center"] if model.shape == "sphere" else a["point"]
    # rho: the distance from the centre, or from the axis: |x|^2 - 2 c.x + |c|^2, less (axis.x - axis.c)^2
    rho = np.matmul(c, points.T)
    rho *= 2.0
    np.subtract(xx, rho, out=rho)
    rho += _dot_rows(c, c)[:, None]
    radial = np.matmul(c, normals.T)
    np.subtract(nx, radial, out=radial)
    if model.shape == "cylinder":
        axis = a["axis"]
        along = np.matmul(axis, points.T)
        along -= _dot_rows(c, axis)[:, None]
        rho -= np.square(along)
        tilt = np.matmul(axis, normals.T)
        tilt *= along
        radial -= tilt
    np.sqrt(np.maximum(rho, 0.0, out=rho), out=rho)
    distance = np.subtract(rho, a["radius"][:, None])
    np.abs(radial, out=radial)
    radial /= np.maximum(rho, _EPS, out=rho)
    return np.abs(distance, out=distance), radial


def inlier_distance(params: ExtractionParams, tolerance: np.ndarray | None) -> float | np.ndarray:
    """The inlier distance: per point (or per sample) from the noise model, else the fixed threshold."""
    return params.distance_threshold_m if tolerance is None else tolerance


def inlier_mask(model: Model, points: np.ndarray, normals: np.ndarray, params: ExtractionParams,
                tolerance: np.ndarray | None = None) -> np.ndarray:
    """(K, M) boolean: within the distance threshold (``tolerance``, (M,), per point if given) and the
    normal-angle threshold."""
    distance, cosine = residuals_of(model, points, normals)
    with np.errstate(invalid="ignore"):
        return (distance <= inlier_distance(params, tolerance)) & (cosine >= np.cos(np.deg2rad(params.normal_threshold_deg)))


def plane_model(fit: PlaneFit) -> Model:
    """The one-model ``Model`` of a plane fit."""
    return Model("plane", {"normal": fit.normal[None], "offset": np.array([fit.offset])}, np.array([True]))


def curved_model(fit: SphereFit | CylinderFit) -> Model:
    """The one-model ``Model`` of a sphere or cylinder fit."""
    if isinstance(fit, SphereFit):
        return Model("sphere", {"center": fit.center[None], "radius": np.array([fit.radius_m])}, np.array([True]))
    return Model("cylinder", {"point": fit.point[None], "axis": fit.axis[None], "radius": np.array([fit.radius_m])},
                 np.array([True]))


def _refit(model: Model, points: np.ndarray, normals: np.ndarray) -> Model:
    """Least-squares refit of one model on its inlier points, started from the model."""
    if model.shape == "plane":
        return plane_model(fit_plane(points))
    if model.shape == "sphere":
        return curved_model(fit_sphere(points, init=(model.scalar("center"), float(model.scalar("radius")))))
    return curved_model(fit_cylinder(points, init=(model.scalar("point"), model.scalar("axis"),
                                                   float(model.scalar("radius")))))


def refit(model: Model, points: np.ndarray, normals: np.ndarray, rng: np.random.Generator,
          max_points: int = _MAX_REFIT_POINTS) -> Model | None:
    """Refit on (a random ``max_points`` of) ``points``; None if they are degenerate."""
    if len(points) > max_points:
        keep = rng.choice(len(points), max_points, replace=False)
        points, normals = take_rows(points, keep), take_rows(normals, keep)
    try:
        return _refit(model, points, normals)
    except DegenerateGeometryError:
        return None


@dataclass(frozen=True)
class Shape:
    name: str
    sample_size: int
    hypothesize: Callable[..., Model]  # (points, normals, params, tolerance per sample or None)

    def radius_ok(self, model: Model, params: ExtractionParams) -> bool:
        if self.name == "plane":
            return True
        low, high = ((params.min_cylinder_radius_m, params.max_cylinder_radius_m) if self.name == "cylinder"
                     else (params.min_sphere_radius_m, params.max_sphere_radius_m))
        return bool(low <= model.scalar("radius") <= high)


SHAPE_REGISTRY = {
    "plane": Shape("plane", 3, _plane_hypotheses),
    "cylinder": Shape("cylinder", 2, _cylinder_hypotheses),
    "sphere": Shape("sphere", 2, _sphere_hypotheses_normals),
    "sphere/four_points": Shape("sphere", 4, _sphere_hypotheses_points),
}
