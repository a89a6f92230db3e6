"""Least-squares fits of planes, spheres and cylinders to points, in metres.

Spheres and cylinders are fitted (Levenberg-Marquardt, analytic Jacobians) by minimising the geometric (orthogonal) distance, not an
algebraic one: algebraic fits are biased toward small radii on the partial, single-view
caps a depth sensor sees. The algebraic solution only serves as the starting point.
Every fit is equivariant: moving the points rigidly moves the fitted model the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import leastsq

from wba_rules._columns import divided, minus, outer, row_norms, scaled
from wba_rules.errors import DegenerateGeometryError

__all__ = ["PlaneFit", "SphereFit", "CylinderFit", "fit_plane", "fit_sphere", "fit_cylinder",
           "orthonormal_basis", "check_points"]

_RANK_TOLERANCE = 1e-9
# Relative tolerances; a fit that has not converged in maxfev evaluations is near-degenerate
# (a cylinder turning into a plane) and is judged by the caller on its radius and inliers.
_TOLERANCES = {"xtol": 1e-8, "ftol": 1e-8, "gtol": 1e-8, "maxfev": 60}


@dataclass(frozen=True)
class PlaneFit:
    normal: np.ndarray  # (3,) unit
    offset: float       # n . x + offset = 0
    rms_m: float


@dataclass(frozen=True)
class SphereFit:
    center: np.ndarray  # (3,)
    radius_m: float
    rms_m: float


@dataclass(frozen=True)
class CylinderFit:
    point: np.ndarray  # (3,) on the axis
    axis: np.ndarray   # (3,) unit
    radius_m: float
    rms_m: float


def check_points(points: np.ndarray, minimum: int, what: str) -> np.ndarray:
    """``points`` as a finite ``(N, 3)`` float64 array with at least ``minimum`` rows."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise DegenerateGeometryError(f"expected points of shape (N, 3), got {points.shape}", source=what)
    if len(points) < minimum:
        raise DegenerateGeometryError(f"needs at least {minimum} points, got {len(points)}", source=what)
    if not np.isfinite(points).all():
        raise DegenerateGeometryError("points contain NaN or infinity", source=what)
    return points


def _levenberg_marquardt(residual, jacobian, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MINPACK's lmder from ``start``, scaled by the Jacobian's columns: the solution and its residuals.

    ``scipy.optimize.least_squares(method="lm", x_scale="jac")`` runs the same routine with the same
    arguments, through wrappers that cost more than the fit on a few hundred points (a round refits
    a cylinder in 1-2 ms)."""
    x, _, info, _, _ = leastsq(residual, start, Dfun=jacobian, full_output=True, **_TOLERANCES)
    return x, info["fvec"]


def _spread(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    centroid = points.mean(axis=0)
    _, singular, vt = np.linalg.svd(points - centroid, full_matrices=False)
    return centroid, singular, vt


def _require_surface(singular: np.ndarray, what: str) -> None:
    if singular[0] < 1e-12:
        raise DegenerateGeometryError("all points coincide", source=what)
    if singular[1] < _RANK_TOLERANCE * singular[0] * 1e3:
        raise DegenerateGeometryError("all points lie on one line", source=what)


def orthonormal_basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``direction`` to a right-handed orthonormal basis."""
    x, y, z = (float(v) for v in direction)
    # Cross with the coordinate axis least aligned with the direction (np.cross is slow on 3-vectors).
    if abs(x) <= abs(y) and abs(x) <= abs(z):
        e1 = np.array([0.0, z, -y])
    elif abs(y) <= abs(z):
        e1 = np.array([-z, 0.0, x])
    else:
        e1 = np.array([y, -x, 0.0])
    e1 /= np.linalg.norm(e1)
    a, b, c = e1
    return e1, np.array([y * c - z * b, z * a - x * c, x * b - y * a])


def fit_plane(points: np.ndarray) -> PlaneFit:
    """Total least squares plane (PCA); the normal's sign is arbitrary here."""
    points = check_points(points, 3, "plane fit")
    centroid, singular, vt = _spread(points)
    _require_surface(singular, "plane fit")
    normal = vt[2]
    offset = -float(normal @ centroid)
    rms = float(np.sqrt(np.mean((points @ normal + offset) ** 2)))
    return PlaneFit(normal, offset, rms)


def _sphere_algebraic(points: np.ndarray) -> tuple[np.ndarray, float]:
    design = np.column_stack([2.0 * points, np.ones(len(points))])
    target = np.einsum("ij,ij->i", points, points)
    solution, _, rank, _ = np.linalg.lstsq(design, target, rcond=None)
    center = solution[:3]
    radius_sq = solution[3] + center @ center
    if rank < 4 or radius_sq <= 0:
        raise DegenerateGeometryError("points do not span a sphere (coplanar or collinear)", source="sphere fit")
    return center, float(np.sqrt(radius_sq))


def fit_sphere(points: np.ndarray, init: tuple[np.ndarray, float] | None = None) -> SphereFit:
    """Geometric least-squares sphere; ``init`` is an optional (center, radius) start."""
    points = check_points(points, 4, "sphere fit")
    centroid, singular, _ = _spread(points)
    _require_surface(singular, "sphere fit")
    center0, radius0 = (np.asarray(init[0], dtype=np.float64), float(init[1])) if init else _sphere_algebraic(points)
    local = points - centroid  # solve near the origin for conditioning

    def residual(x: np.ndarray) -> np.ndarray:
        return np.linalg.norm(local - x[:3], axis=1) - x[3]

    def jacobian(x: np.ndarray) -> np.ndarray:
        diff = local - x[:3]
        dist = np.maximum(np.linalg.norm(diff, axis=1, keepdims=True), 1e-15)
        return np.column_stack([-diff / dist, -np.ones(len(local))])

    start = np.append(center0 - centroid, radius0)
    x, fun = _levenberg_marquardt(residual, jacobian, start)
    rms = float(np.sqrt(np.mean(fun**2)))
    # At the optimum the radius is the mean distance to the center, so it is positive.
    return SphereFit(x[:3] + centroid, abs(float(x[3])), rms)


def _circle_algebraic(uv: np.ndarray) -> tuple[np.ndarray, float]:
    design = np.column_stack([2.0 * uv, np.ones(len(uv))])
    target = np.einsum("ij,ij->i", uv, uv)
    solution, _, rank, _ = np.linalg.lstsq(design, target, rcond=None)
    radius_sq = solution[2] + solution[:2] @ solution[:2]
    if rank < 3 or radius_sq <= 0:
        raise DegenerateGeometryError("points do not span a cylinder", source="cylinder fit")
    return solution[:2], float(np.sqrt(radius_sq))


def axis_distances(points: np.ndarray, point: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Each point's distance from the line through ``point`` along unit ``axis``; ``(N,)``."""
    diff = minus(points, point)
    along = diff @ axis
    return np.sqrt(np.maximum(np.einsum("ij,ij->i", diff, diff) - along**2, 0.0))


def cylinder_pose(axis0: np.ndarray, point0: np.ndarray):
    """The (point, unit axis) that four parameters x[0:4] make of a start: the axis tilted by x[0]
    and x[1] along e1 and e2, the point moved by x[2] and x[3] across it. Neither a shift along
    the axis nor a turn about it changes a cylinder, so these four are all it has besides its
    radius. Returns that function of x, and e1, e2."""
    e1, e2 = orthonormal_basis(axis0)
    point0 = point0 - (point0 @ axis0) * axis0

    def model(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        axis = axis0 + x[0] * e1 + x[1] * e2
        return point0 + x[2] * e1 + x[3] * e2, axis / np.linalg.norm(axis)

    return model, e1, e2


def fit_cylinder(points: np.ndarray, normals: np.ndarray | None = None,
                 init: tuple[np.ndarray, np.ndarray, float] | None = None) -> CylinderFit:
    """Geometric least-squares cylinder.

    Parameters
    ----------
    points : (N, 3) array
    normals : (N, 3) array, optional
        Surface normals; the start axis is then the direction they are all perpendicular to,
        which works on a partial view where the points' own spread does not show the axis.
    init : (point, axis, radius), optional
        A start, e.g. a RANSAC hypothesis; takes precedence over ``normals``.
    """
    points = check_points(points, 5, "cylinder fit")
    centroid, singular, vt = _spread(points)
    _require_surface(singular, "cylinder fit")
    local = points - centroid
    if init is not None:
        axis0 = np.asarray(init[1], dtype=np.float64)
        axis0 = axis0 / np.linalg.norm(axis0)
        point0 = np.asarray(init[0], dtype=np.float64) - centroid
        radius0 = float(init[2])
    else:
        if normals is not None:
            normals = np.asarray(normals, dtype=np.float64)
            good = np.isfinite(normals).all(axis=1)
            _, _, nvt = np.linalg.svd(normals[good], full_matrices=False)
            axis0 = nvt[2]
        else:
            axis0 = vt[0]
        e1, e2 = orthonormal_basis(axis0)
        center_uv, radius0 = _circle_algebraic(np.column_stack([local @ e1, local @ e2]))
        point0 = center_uv[0] * e1 + center_uv[1] * e2
    model, e1, e2 = cylinder_pose(axis0, point0)

    def residual(x: np.ndarray) -> np.ndarray:
        point, axis = model(x)
        return axis_distances(local, point, axis) - x[4]

    def jacobian(x: np.ndarray) -> np.ndarray:
        point, axis = model(x)
        raw = axis0 + x[0] * e1 + x[1] * e2
        raw_norm = np.linalg.norm(raw)
        diff = minus(local, point)
        along = diff @ axis
        radial = diff - outer(along, axis)
        rho = np.maximum(row_norms(radial), 1e-15)
        unit = divided(radial, rho)
        # d rho / d axis = -along * unit (projected on the unit sphere's tangent).
        daxis = -scaled(unit, along)
        tangent = np.eye(3) - np.outer(axis, axis)
        columns = [daxis @ (tangent @ e) / raw_norm for e in (e1, e2)]
        columns += [-(unit @ e) for e in (e1, e2)]
        columns.append(-np.ones(len(local)))
        return np.column_stack(columns)

    x, fun = _levenberg_marquardt(residual, jacobian, np.array([0.0, 0.0, 0.0, 0.0, radius0]))
    point, axis = model(x)
    rms = float(np.sqrt(np.mean(fun**2)))
    # At the optimum the radius is the mean distance to the axis, so it is positive.
    return CylinderFit(point + centroid, axis, abs(float(x[4])), rms)
