"""The orthogonal fit's radius bias under a depth sensor's range noise, measured and taken out.

A depth sensor's noise moves each point along its ray. Toward a cylinder's or sphere's
silhouette the rays meet the surface obliquely, and there the orthogonal least-squares fit
(:mod:`wba_rules.perception.fitting`) takes the noise for a smaller, nearer surface: on the
ray-cast rooms of :func:`~wba_rules.perception.synthetic.make_room`, fitted to all the true
points of each truth, a 3.4-3.9 cm pole comes 4-5% small at 5 mm of noise and 13-16% small at
10 mm. The bias grows with sigma^2 / radius: it matters for small radii in heavy noise.

The fit along the rays (:mod:`wba_rules.perception.range_fitting`) has no such bias, but it
trusts the grazing rays, which a real sensor gets worst (a Kinect fattens the foreground at
depth edges, a stereo scan smears its silhouettes sideways). The correction here keeps the
orthogonal fit, which those rays hardly move, and removes the part of its error that range
noise explains: a parametric bootstrap (Efron and Tibshirani 1993, ch. 10).

* The data's rays are turned about the sensor so that they cover the model as they covered
  the data: their angles from the centre line scaled to the model's silhouette, on each
  side that reaches a silhouette (a side cut short by an occlusion stays as it is). The bias
  comes mostly from the rays near the silhouette, so where they lie matters: the data's own
  rays, beyond the silhouette of a fit that came small, would miss it.
* Each ray is cast to the model's near surface and its range gets a draw of Gaussian noise
  of the sigma given, the noise along the rays
  (:meth:`~wba_rules.perception.noise.NoiseModel.along_rays`).
  Points farther from the model than the inlier distance are dropped, as the inlier test
  dropped the data's.
* The simulated points are fitted orthogonally. How far that fit lies from the model is the
  bias, subtracted from the fit of the data. Where the simulated points lie farther from
  their fit than the data from theirs (by the median distance, beyond a tenth), the noise given is more than
  these points have (a noise estimate inflated elsewhere in the scan), and the next round's
  noise is scaled down to match; never up, since what else spreads the data (a shape not
  quite a cylinder, a neighbour's points) is no range noise.
* The bias is that of the corrected model, not of the biased fit: a second round simulates
  from the first correction (the iterated bootstrap; on the rooms' poles at 10 mm one round
  overshoots by 1-3%, a third changes nothing).
* Each round draws the noise once and fits both it and its negation (antithetic variates):
  the fits' first-order response to the draw cancels, and what is left is the bias, even
  from a few hundred points.

The correction is made only where the points show range noise. Range noise of sigma along a
ray that meets the surface at an angle phi from its normal moves the point sigma cos phi off
the surface, so their squared distances grow with cos^2 phi: least squares of each point's
squared distance as a + b cos^2 phi must give a b that is significant (``_SIGNIFICANCE``
standard errors) and explains at least ``_MIN_RANGE_SHARE`` of the points' mean squared
distance. On the ray-cast rooms it explains 0.5-1.0 of it; on the real Kinect and stereo
frames the distances hardly grow toward the centre line (or shrink: a stereo scan is worst at
its silhouettes), and the share is mostly below 0.35 or b is not significant. There the
residuals are something else than independent range noise, and the orthogonal fit is kept.

That test does not tell range noise from a mix of it and noise across the surface (10 mm along
the rays and 3-4 mm across give a share of 0.53-0.65), and there the simulation overstates the
bias by far (corrections 18-27% of the radius too large). Range noise keeps each point on its
ray, so the data's outermost ray is the surface's silhouette: the bias comes out about the same
(within ``_EDGE_AGREEMENT``) when the data's ``_EDGE_QUANTILE`` is put on the silhouette instead
and the rays beyond it are dropped. Noise across the surface moves points off their rays and
blurs that edge; the bias, which the rays near the silhouette make, then hangs on where the
simulation puts it (on the mixed pole, 24-29% from the outermost ray, 12% from the 98th
percentile), and the correction is refused.

A correction larger than that noise could cause (``_MAX_BIAS`` sigma^2 / radius) is refused
and the orthogonal fit kept: there the residuals are not range noise (a shape that is not
quite a cylinder, a strip too narrow to fix a radius). The axis
direction is kept: noise along the rays moves a fit's centre and radius, not its axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from wba_rules.errors import DegenerateGeometryError
from wba_rules.perception.fitting import CylinderFit, SphereFit, axis_distances, fit_cylinder, fit_sphere
from wba_rules.perception.range_fitting import cylinder_ranges, sphere_ranges

__all__ = ["debiased_sphere", "debiased_cylinder", "range_noise_share"]

_ROUNDS = 2
_MIN_POINTS = 20
# A noise of sigma along the rays biases the radius by about 2 to 3 sigma^2 / radius (2-2.6 on the rooms'
# poles): a bias beyond this many sigma^2 / radius is no range noise.
_MAX_BIAS = 4.0
# The bias is a mean over the points: a sample of them measures it as well as all.
_MAX_POINTS = 1000
# A side of the data reaches the silhouette when its rays come within this fraction of the fitted surface's
# silhouette angle (a fit that came small is passed by them); short of that, the side ends at something else.
_SILHOUETTE_REACH = 0.9
# The simulated points may lie this much farther from their fit than the data from theirs before the noise
# is scaled down: the median distance of a thousand points scatters by a few percent, and the turned rays
# meet the surface at other angles than the data's.
_SPREAD_SLACK = 1.1
# The silhouette of range noise alone is sharp: the bias comes out about the same when the data's 98th
# percentile is put on it (the outer 2% dropped) as when its outermost ray is. Noise across the surface blurs
# the edge, and a bias that then differs by more than this share (and this fraction of the radius) is refused.
_EDGE_QUANTILE = 0.98
_EDGE_AGREEMENT = 0.25
_EDGE_FLOOR = 0.002
# The least-squares b of the squared distances' a + b cos^2 phi must be this many standard errors above 0, and
# b mean(cos^2 phi) this share of their mean, for the points to show range noise.
_SIGNIFICANCE = 3.0
_MIN_RANGE_SHARE = 0.4
# The noise is drawn from its own stream, so that correcting a fit leaves the extraction's stream as it was.
_SEED = 20140623


@dataclass(frozen=True)
class _Surface:
    """A sphere or cylinder as the loop sees it: its centre (a point of the axis), radius and the rest."""

    center: np.ndarray
    radius: float
    axis: np.ndarray | None = None


@dataclass(frozen=True)
class _Shape:
    turn: Callable[[np.ndarray, np.ndarray, _Surface, float, float], np.ndarray | None]
    ranges: Callable[[_Surface, np.ndarray, np.ndarray], np.ndarray]
    fit: Callable[[np.ndarray, _Surface], _Surface]
    distances: Callable[[_Surface, np.ndarray], np.ndarray]
    silhouette: Callable[[_Surface, np.ndarray], float | None]


def _stretch(angles: np.ndarray, silhouette: float, reach: float, quantile: float = 1.0) -> np.ndarray:
    """Non-negative angles from a surface's centre line, scaled so that their ``quantile`` lies on ``silhouette``
    when the outermost reaches ``reach`` (else as they are); those then beyond it are NaN."""
    extent = float(np.max(angles, initial=0.0))
    if extent <= 0.0 or extent < _SILHOUETTE_REACH * reach:
        return angles
    if quantile >= 1.0:
        return angles * (silhouette / extent)
    scaled = angles * (silhouette / float(np.quantile(angles, quantile)))
    return np.where(scaled <= silhouette, scaled, np.nan)


def _sphere_silhouette(surface: _Surface, sensor: np.ndarray) -> float | None:
    distance = float(np.linalg.norm(surface.center - sensor))
    return float(np.arcsin(surface.radius / distance)) if distance > surface.radius else None


def _cylinder_silhouette(surface: _Surface, sensor: np.ndarray) -> float | None:
    towards = surface.center - sensor
    distance = float(np.linalg.norm(towards - (towards @ surface.axis) * surface.axis))
    return float(np.arcsin(surface.radius / distance)) if distance > surface.radius else None


def _sphere_rays(rays: np.ndarray, sensor: np.ndarray, surface: _Surface, reach: float,
                 quantile: float = 1.0) -> np.ndarray | None:
    """The rays turned about the sensor, each in the plane of itself and the centre's direction."""
    silhouette = _sphere_silhouette(surface, sensor)
    if silhouette is None:
        return None
    towards = (surface.center - sensor) / np.linalg.norm(surface.center - sensor)
    cos = np.clip(rays @ towards, -1.0, 1.0)
    scaled = _stretch(np.arccos(cos), silhouette, reach, quantile)
    across = rays - cos[:, None] * towards
    norm = np.linalg.norm(across, axis=1, keepdims=True)
    across = np.divide(across, norm, out=np.zeros_like(across), where=norm > 1e-15)
    return np.cos(scaled)[:, None] * towards + np.sin(scaled)[:, None] * across


def _cylinder_rays(rays: np.ndarray, sensor: np.ndarray, surface: _Surface, reach: float,
                   quantile: float = 1.0) -> np.ndarray | None:
    """The rays turned about the axis direction, the angles on either side of the axis scaled apart."""
    silhouette = _cylinder_silhouette(surface, sensor)
    if silhouette is None:
        return None
    axis = surface.axis
    towards = surface.center - sensor
    towards = towards - (towards @ axis) * axis
    towards = towards / np.linalg.norm(towards)
    across = rays - np.outer(rays @ axis, axis)
    angle = np.arctan2(np.cross(towards, across) @ axis, across @ towards)
    scaled = angle.copy()
    for side in (1.0, -1.0):
        on = side * angle > 0
        scaled[on] = side * _stretch(side * angle[on], silhouette, reach, quantile)
    turn = scaled - angle
    cos, sin = np.cos(turn)[:, None], np.sin(turn)[:, None]
    along = (rays @ axis)[:, None]
    return rays * cos + np.cross(axis, rays) * sin + axis * along * (1.0 - cos)  # Rodrigues


def _fit_sphere(points: np.ndarray, start: _Surface) -> _Surface:
    fit = fit_sphere(points, init=(start.center, start.radius))
    return _Surface(fit.center, fit.radius_m)


def _fit_cylinder(points: np.ndarray, start: _Surface) -> _Surface:
    fit = fit_cylinder(points, init=(start.center, start.axis, start.radius))
    direction = fit.axis / np.linalg.norm(fit.axis)
    along = float(direction @ start.axis)
    # where the fitted axis crosses the plane through the start's point across its axis
    point = fit.point if abs(along) < 1e-9 else \
        fit.point + ((start.center - fit.point) @ start.axis) / along * direction
    return _Surface(point, fit.radius_m, start.axis)


_SPHERE = _Shape(_sphere_rays, lambda s, sensor, rays: sphere_ranges(s.center, s.radius, sensor, rays), _fit_sphere,
                 lambda s, p: np.abs(np.linalg.norm(p - s.center, axis=1) - s.radius), _sphere_silhouette)
_CYLINDER = _Shape(_cylinder_rays,
                   lambda s, sensor, rays: cylinder_ranges(s.center, s.axis, s.radius, sensor, rays),
                   _fit_cylinder, lambda s, p: np.abs(axis_distances(p, s.center, s.axis) - s.radius),
                   _cylinder_silhouette)


def range_noise_share(fit: SphereFit | CylinderFit, points: np.ndarray, sensor: np.ndarray) -> float:
    """The share of ``points``' mean squared distance from ``fit``'s surface that range noise along the rays
    from ``sensor`` explains: from the least-squares fit of each squared distance as a + b cos^2 phi (phi
    between the point's ray and the surface's normal there), b mean(cos^2 phi) over their mean; 0 when b is
    not ``_SIGNIFICANCE`` standard errors above zero."""
    return _share(_surface_of(fit), np.asarray(points, dtype=np.float64), np.asarray(sensor, dtype=np.float64))


def _surface_of(fit: SphereFit | CylinderFit) -> _Surface:
    if isinstance(fit, SphereFit):
        return _Surface(np.asarray(fit.center, dtype=np.float64), float(fit.radius_m))
    axis = np.asarray(fit.axis, dtype=np.float64)
    return _Surface(np.asarray(fit.point, dtype=np.float64), float(fit.radius_m), axis / np.linalg.norm(axis))


def _share(surface: _Surface, points: np.ndarray, sensor: np.ndarray) -> float:
    radial = points - surface.center
    if surface.axis is not None:
        radial = radial - np.outer(radial @ surface.axis, surface.axis)
    rho = np.maximum(np.linalg.norm(radial, axis=1), 1e-15)
    rays = points - sensor
    cos2 = (np.einsum("ij,ij->i", radial, rays) / (rho * np.linalg.norm(rays, axis=1))) ** 2
    squared = (rho - surface.radius) ** 2
    design = np.column_stack([np.ones_like(cos2), cos2])
    normal = design.T @ design
    if len(points) < 3 or np.linalg.cond(normal) > 1e12 or not squared.any():
        return 0.0
    coefficients = np.linalg.solve(normal, design.T @ squared)
    left = squared - design @ coefficients
    spread = float(left @ left) / (len(points) - 2)
    b = float(coefficients[1])
    if b <= _SIGNIFICANCE * np.sqrt(spread * np.linalg.inv(normal)[1, 1]):
        return 0.0
    return b * float(cos2.mean()) / float(squared.mean())


def _corrected(shape: _Shape, fitted: _Surface, points: np.ndarray, sensor: np.ndarray, sigma, distance,
               shown: bool) -> _Surface | None:
    """The iterated bootstrap of the module's docstring; None when it cannot be run or is refused (with
    ``shown``, also when the points do not show range noise)."""
    points = np.asarray(points, dtype=np.float64)
    sensor = np.asarray(sensor, dtype=np.float64)
    sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (len(points),))
    distance = np.broadcast_to(np.asarray(np.inf if distance is None else distance, dtype=np.float64),
                               (len(points),))
    rng = np.random.default_rng(_SEED)
    if len(points) > _MAX_POINTS:
        keep = np.sort(rng.choice(len(points), _MAX_POINTS, replace=False))
        points, sigma, distance = points[keep], sigma[keep], distance[keep]
    offset = points - sensor
    lengths = np.linalg.norm(offset, axis=1)
    if len(points) < _MIN_POINTS or not (lengths > 0).all() or not np.isfinite(sigma).all() or \
            not (sigma > 0).any() or fitted.radius <= 0:
        return None
    if shown and _share(fitted, points, sensor) < _MIN_RANGE_SHARE:
        return None  # the points' distances do not grow toward the centre line as range noise makes them
    rays = offset / lengths[:, None]
    draw = sigma * rng.standard_normal(len(points))
    limit = _MAX_BIAS * float(np.mean(sigma**2)) / fitted.radius
    spread = float(np.median(shape.distances(fitted, points)))
    reach = shape.silhouette(fitted, sensor)
    if reach is None:
        return None
    model, scale = fitted, 1.0
    for round_ in range(_ROUNDS):
        simulated = _simulated_bias(shape, model, rays, sensor, reach, scale * draw, distance)
        if simulated is None:
            return None
        grow, shift, spreads = simulated
        if abs(grow) > limit:
            return None
        if round_ == 0:
            inner = _simulated_bias(shape, model, rays, sensor, reach, scale * draw, distance, _EDGE_QUANTILE)
            if inner is None or abs(inner[0] - grow) > _EDGE_AGREEMENT * abs(grow) + _EDGE_FLOOR * model.radius:
                return None  # the bias hangs on where the silhouette is put: a blurred edge, no range noise's
        model = _Surface(fitted.center - shift, fitted.radius - grow, fitted.axis)
        if spreads > 0:
            scale = min(scale, scale * _SPREAD_SLACK * spread / spreads)
    return model


def _simulated_bias(shape: _Shape, model: _Surface, rays: np.ndarray, sensor: np.ndarray, reach: float,
                    draw: np.ndarray, distance: np.ndarray, quantile: float = 1.0
                    ) -> tuple[float, np.ndarray, float] | None:
    """How much the orthogonal fit of ``model`` seen along the turned ``rays`` with range errors ``draw`` (and
    their negation) grows its radius and moves its centre, and the simulated points' median distance from
    their fits; None when too few of them are left or the fit fails."""
    turned = shape.turn(rays, sensor, model, reach, quantile)
    if turned is None:
        return None
    ranges = shape.ranges(model, sensor, turned)
    fits, spreads = [], []
    for sign in (1.0, -1.0):
        simulated = sensor + (ranges + sign * draw)[:, None] * turned
        kept = shape.distances(model, simulated) <= distance
        if kept.sum() < _MIN_POINTS:
            return None
        try:
            fits.append(shape.fit(simulated[kept], model))
        except DegenerateGeometryError:
            return None
        spreads.append(float(np.median(shape.distances(fits[-1], simulated[kept]))))
    grow = float(np.mean([f.radius for f in fits])) - model.radius
    return grow, np.mean([f.center for f in fits], axis=0) - model.center, float(np.mean(spreads))


def debiased_sphere(fit: SphereFit, points: np.ndarray, sensor: np.ndarray, sigma: np.ndarray | float,
                    distance: np.ndarray | float | None = None, *, shown: bool = True) -> SphereFit:
    """``fit`` (orthogonal, of ``points``) less the bias that range noise along the rays from ``sensor`` gives
    such a fit. ``sigma`` (per point, or one) is the noise along the rays, ``distance`` the inlier distance the
    points were chosen by (none: all). ``fit`` itself comes back when the bias cannot be measured or is refused,
    and, with ``shown`` (the default), when the points do not show range noise (:func:`range_noise_share`)."""
    model = _corrected(_SPHERE, _surface_of(fit), points, sensor, sigma, distance, shown)
    if model is None:
        return fit
    data = np.asarray(points, dtype=np.float64)
    return SphereFit(model.center, model.radius, float(np.sqrt(np.mean(_SPHERE.distances(model, data) ** 2))))


def debiased_cylinder(fit: CylinderFit, points: np.ndarray, sensor: np.ndarray, sigma: np.ndarray | float,
                      distance: np.ndarray | float | None = None, *, shown: bool = True) -> CylinderFit:
    """As :func:`debiased_sphere`, for a cylinder: its axis moved across itself and its radius."""
    surface = _surface_of(fit)
    model = _corrected(_CYLINDER, surface, points, sensor, sigma, distance, shown)
    if model is None:
        return fit
    data = np.asarray(points, dtype=np.float64)
    return CylinderFit(model.center, surface.axis, model.radius,
                       float(np.sqrt(np.mean(_CYLINDER.distances(model, data) ** 2))))
