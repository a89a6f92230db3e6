"""Sphere and cylinder fits that minimise the range error along each point's ray.

A depth sensor measures range along the pixel's ray: its noise moves a point along the ray,
not along the surface normal. Where a ray meets a curved surface obliquely (toward a
cylinder's silhouette), that noise is mostly tangential, and the orthogonal least-squares
fit, which treats it as normal, shrinks the radius. On the ray-cast rooms of
:func:`~wba_rules.perception.synthetic.make_room`, fitted to all the true points of each
truth, the orthogonal fit's radius is 1-4% small at 5 mm of noise and 3-14% at 10 mm.

These fits minimise instead, for each point, the distance along its ray from the measured
point to the model's near surface: the measurement model of a depth sensor. A ray that
misses the model (beyond its silhouette) is measured to where it passes closest to the
centre (the axis): the root's discriminant is clipped at zero, so the error is continuous
there, and a smaller radius gains nothing from the rays it loses. (Taking a missed ray's
orthogonal distance instead shrank the radius again: a 3.5-3.9 cm pole in 10 mm of noise
came 10-13% small, against 1% this way.)

They start from an orthogonal fit and refine it (numerical derivatives, with a soft-L1 loss
whose scale is twice the start's orthogonal rms, so that the few rays grazing the surface,
whose range errors are largest, do not decide the fit); a refinement that does not converge
to a radius within a factor of two of the start is refused and the start kept. Both are
equivariant like the orthogonal fits: moving the points and the sensor rigidly moves the
fitted model the same way.

On the rooms they remove the radius bias (the pole: 0.1-0.7% small at 5 and 10 mm). On the
bundled stereo table-top scan they make the mug 3.54 cm where the orthogonal fit gives 3.92
and PCL's example 3.96: a real sensor's errors are not only along the ray (a stereo scan's
silhouettes are smeared sideways), and the grazing rays this fit trusts are where they are
worst. So ``curved_fit="auto"`` and the default ``"debiased"`` fit along the rays only the curved
primitives that stand on cells coarser than the voxels, where the noise exceeds half a voxel: on
the rooms in 10 mm of noise the median radius error falls from 2-5% to 0.5-1%, and the table top,
on its voxels, keeps its 3.92 cm mug (on voxels, ``"debiased"`` corrects the orthogonal fit where
the points show range noise: :mod:`wba_rules.perception.fit_bias`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from wba_rules._columns import divided, minus, outer, row_norms
from wba_rules.perception.fitting import CylinderFit, SphereFit, axis_distances, check_points, cylinder_pose

__all__ = ["sphere_along_rays", "cylinder_along_rays", "sphere_ranges", "cylinder_ranges"]

_TOLERANCES = {"xtol": 1e-8, "ftol": 1e-8, "gtol": 1e-8, "max_nfev": 200}
_MAX_RADIUS_CHANGE = 2.0


def _rays(points: np.ndarray, sensor: np.ndarray, minimum: int, what: str):
    """The checked points, their centroid, each point's unit ray from ``sensor`` and measured
    range, and the sensor relative to the centroid; None when a point lies at the sensor (it has
    no ray)."""
    points = check_points(points, minimum, what)
    offset = minus(points, np.asarray(sensor, dtype=np.float64))
    ranges = row_norms(offset)
    if not (ranges > 0).all():
        return None
    origin = points.mean(axis=0)
    return points, origin, divided(offset, ranges), ranges, np.asarray(sensor, dtype=np.float64) - origin


def _near_root(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The smaller root t of a t^2 + b t + c = 0, its discriminant clipped at zero (a ray that
    misses: the t of its closest approach)."""
    return (-b - np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))) / (2.0 * np.maximum(a, 1e-300))


def _sphere_quadratic(center: np.ndarray, radius: float, eye: np.ndarray, rays: np.ndarray):
    w = eye - center
    return np.ones(len(rays)), 2.0 * rays @ w, w @ w - radius * radius


def _cylinder_quadratic(point: np.ndarray, axis: np.ndarray, radius: float, eye: np.ndarray, rays: np.ndarray):
    across = rays - outer(rays @ axis, axis)
    w = eye - point
    w = w - (w @ axis) * axis
    return np.einsum("ij,ij->i", across, across), 2.0 * across @ w, w @ w - radius * radius


def sphere_ranges(center: np.ndarray, radius: float, eye: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """The range along each unit ray from ``eye`` to the sphere's near surface (where a ray misses,
    to its closest approach)."""
    return _near_root(*_sphere_quadratic(center, radius, eye, rays))


def cylinder_ranges(point: np.ndarray, axis: np.ndarray, radius: float, eye: np.ndarray,
                    rays: np.ndarray) -> np.ndarray:
    """As :func:`sphere_ranges`, for the cylinder through ``point`` along unit ``axis``."""
    return _near_root(*_cylinder_quadratic(point, axis, radius, eye, rays))


def _noise_scale(orthogonal: np.ndarray) -> float:
    """The robust loss's scale: twice the start's orthogonal rms. A range error beyond it, at a
    ray that grazes the surface, counts less than its square."""
    return max(2.0 * float(np.sqrt(np.mean(orthogonal**2))), 1e-6)


def _refine(residual, x0: np.ndarray, scale: np.ndarray, orthogonal: np.ndarray) -> np.ndarray | None:
    """The parameters (the radius last) that minimise ``residual`` from ``x0``, or None when the
    solver fails or the radius moves by more than ``_MAX_RADIUS_CHANGE`` times.

    ``scale`` is each parameter's typical size (the solver's ``x_scale``); ``orthogonal`` the
    start's orthogonal residuals, which set the robust loss's scale.
    """
    start = float(x0[-1])
    result = least_squares(residual, x0, x_scale=scale, loss="soft_l1",
                           f_scale=_noise_scale(orthogonal), **_TOLERANCES)
    radius = abs(float(result.x[-1]))
    if not result.success or not np.isfinite(radius) or not start / _MAX_RADIUS_CHANGE <= radius <= \
            start * _MAX_RADIUS_CHANGE:
        return None
    return result.x


def _rms(residuals: np.ndarray) -> float:
    return float(np.sqrt(np.mean(residuals**2)))


def sphere_along_rays(points: np.ndarray, sensor: np.ndarray, start: SphereFit) -> SphereFit:
    """The sphere whose near surface each ray from ``sensor`` meets closest to its point.

    ``start`` is an orthogonal fit of the same points (:func:`~wba_rules.perception.fitting.fit_sphere`);
    it is returned unchanged when the refinement fails. ``rms_m`` is the orthogonal rms of the result.
    """
    prepared = _rays(points, sensor, 4, "sphere fit")
    if prepared is None:
        return start
    points, origin, rays, ranges, eye = prepared

    def residual(x: np.ndarray) -> np.ndarray:
        return ranges - _near_root(*_sphere_quadratic(x[:3], x[3], eye, rays))

    x = _refine(residual, np.append(start.center - origin, start.radius_m), np.full(4, max(start.radius_m, 1e-6)),
                np.linalg.norm(points - start.center, axis=1) - start.radius_m)
    if x is None:
        return start
    center, radius = x[:3] + origin, abs(float(x[3]))
    return SphereFit(center, radius, _rms(np.linalg.norm(points - center, axis=1) - radius))


def cylinder_along_rays(points: np.ndarray, sensor: np.ndarray, start: CylinderFit) -> CylinderFit:
    """The cylinder whose near surface each ray from ``sensor`` meets closest to its point.

    ``start`` is an orthogonal fit of the same points (:func:`~wba_rules.perception.fitting.fit_cylinder`);
    it is returned unchanged when the refinement fails. ``rms_m`` is the orthogonal rms of the result.
    """
    prepared = _rays(points, sensor, 5, "cylinder fit")
    if prepared is None:
        return start
    points, origin, rays, ranges, eye = prepared
    axis0 = start.axis / np.linalg.norm(start.axis)
    model, _, _ = cylinder_pose(axis0, start.point - origin)

    def residual(x: np.ndarray) -> np.ndarray:
        point, axis = model(x)
        return ranges - _near_root(*_cylinder_quadratic(point, axis, x[4], eye, rays))

    size = max(start.radius_m, 1e-6)
    x = _refine(residual, np.array([0.0, 0.0, 0.0, 0.0, start.radius_m]), np.array([0.1, 0.1, size, size, size]),
                axis_distances(points, start.point, axis0) - start.radius_m)
    if x is None:
        return start
    (point, axis), radius = model(x), abs(float(x[4]))
    return CylinderFit(point + origin, axis, radius, _rms(axis_distances(points, point + origin, axis) - radius))
