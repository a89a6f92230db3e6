"""How noisy the points are at each range, and the fit thresholds that follow from it.

A depth sensor's error grows with range: for a Kinect-class (structured light or stereo
disparity) sensor the depth is inversely proportional to the disparity, so a fixed disparity
error gives a depth error that grows with the square of the range (Khoshelham and Elberink
2012, "Accuracy and resolution of Kinect depth data for indoor mapping applications": about
4 cm at 5 m). The model here is

    sigma(r) = sqrt(sigma0^2 + (k r^2)^2)

for the points after voxel averaging, with ``sigma0`` the range-independent part (a
time-of-flight or laser scanner, or a synthetic cloud with constant noise) and ``k`` the
quadratic coefficient. It is given (``--noise METRES``: sigma0 alone; ``--noise kinect``:
k = 1.6e-3 / m, the figure above), or estimated from the cloud (``--noise auto``): the spread
of the points about a plane fitted to a 5 cm patch, the lower quartile of each range band, fitted by
least squares weighted by the inverse of the fitted variance (:func:`_fit_bands`).

A disparity sensor also quantises depth: its depths take discrete values whose step grows
with the square of the depth, step(z) = q z^2 (Khoshelham and Elberink: about 7 cm at 5 m).
A plane seen at such a range is a stack of parallel slabs one step apart, each flat to the
millimetre. ``auto`` finds the step in the input's depths (z of a camera-frame cloud): few
distinct values, whose gaps divided by z^2 agree; ``kinect`` takes q = 2.8e-3 / m. When
the depths show such steps, :func:`dequantise` spreads each one uniformly over its step
before anything is fitted, so that normals follow the surface, not the slab of one step.

From sigma at a point's range follow, point by point:

* the inlier distance: 3 sigma (a Gaussian's 99.7%), and at least 1.5 depth steps, so that
  a plane on one slab reaches the next ones and the slabs of a surface are one surface;
  never below ``distance_threshold_m``;
* the normal radius: the tilt error of a PCA normal over a patch of radius R grows as
  sigma / R^2 at a given point density, so R grows as sqrt(sigma), from ``normal_radius_m``
  at :data:`REFERENCE_SIGMA_M`, the noise the default parameters suit. The neighbour count
  grows with the patch's area and with the depth of the slab the noise spreads the voxels
  over. Quantisation counts as noise of step / sqrt(12) (a uniform error over one step), and
  step / sqrt(6) once :func:`dequantise` has added its own uniform draw over the step.

The spread across a surface is not the noise along the rays: a surface seen at an angle phi
from head-on shows the ray noise times cos phi, and the lower quartile falls on the surfaces
seen most obliquely. ``auto`` also measures the ratio of the two (``ray_factor``, from the
patches seen within 60 degrees of head-on, each divided by its cosine), which
:meth:`NoiseModel.along_rays` applies where a fit simulates the sensor's noise
(:mod:`wba_rules.perception.fit_bias`); the thresholds stay on sigma.

With ``noise = "none"`` sigma is 0 and every threshold is the fixed parameter, as before a
noise model existed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from wba_rules._columns import minus, row_norms, take_rows
from wba_rules._open3d import RadiusIndex
from wba_rules.input.quantisation import depth_step
from wba_rules.perception.params import ExtractionParams

__all__ = ["NoiseModel", "KINECT_QUADRATIC_PER_M", "KINECT_STEP_PER_M", "REFERENCE_SIGMA_M", "noise_model",
           "estimate_noise", "depth_step", "dequantise", "Tolerances", "tolerances"]

# Khoshelham and Elberink 2012: the random depth error reaches about 4 cm at 5 m, the depth
# resolution about 7 cm.
KINECT_QUADRATIC_PER_M = 0.04 / 5.0**2
KINECT_STEP_PER_M = 0.07 / 5.0**2
# The noise the default thresholds suit (a Kinect-class frame at 1 to 1.5 m).
REFERENCE_SIGMA_M = 0.0025
# A Gaussian's 99.7% lie within 3 sigma.
_INLIER_SIGMAS = 3.0
# A plane on one slab of a quantised surface reaches the slabs on either side (one step away)
# only if the inlier distance is clearly more than a step; refitted, it then lies across them.
_INLIER_STEPS = 1.5
# The patch the spread is measured on: wide against a few cm of noise, narrow against a room's surfaces.
_PATCH_M = 0.05
_MAX_PATCH_M = 0.5
_PATCHES = 1200
_MIN_PATCH_POINTS = 20
_RANGE_BANDS = 8
_BAND_QUANTILE = 0.25  # the lower quartile of a band's patch spreads: its flat patches'
_MAX_NEIGHBOURS = 200
# A wide patch's ball is searched among a fraction of the points that leaves it at least this many, down to 1/64.
_THINNED_MIN = 2 * _MAX_NEIGHBOURS
_THINNED_LEVELS = 3
_CELLS_PER_RADIUS = 2.5
# The patches that measure the noise along the rays: seen within 60 degrees of head-on, at least this
# many in a range band; and the factor is at most 2 (a patch seen at 60 degrees shows half of it).
_HEAD_ON_COS = 0.5
_MIN_HEAD_ON = 10
_MAX_RAY_FACTOR = 2.0
# The band fit's reweighting: at most this many steps, until sigma0^2 and k^2 r^4 move by less than this share of
# the largest fitted variance; no band's weight counts a variance below _FIT_FLOOR times the largest.
_FIT_STEPS = 50
_FIT_SETTLED = 1e-9
_FIT_FLOOR = 1e-3


@dataclass(frozen=True)
class NoiseModel:
    """sigma(r) = sqrt(sigma0_m^2 + (quadratic_per_m r^2)^2) of the voxel points at range r from the
    sensor, and the depth step step(r) = step_per_m r^2 (0: depths are not quantised).

    ``source`` says where it came from: ``none``, ``fixed`` (given in metres), ``kinect``
    (the published model) or ``auto`` (estimated from the cloud). ``ray_factor`` is the noise
    along the rays over sigma: ``auto`` measures the spread across surfaces, and a surface seen
    obliquely shows less of its noise along the rays than one seen head-on (1 when the model
    is the noise along the rays already).
    """

    sigma0_m: float
    quadratic_per_m: float
    source: str
    step_per_m: float = 0.0
    dithered: bool = False
    ray_factor: float = 1.0

    def sigma(self, range_m: np.ndarray) -> np.ndarray:
        return np.sqrt(self.sigma0_m**2 + (self.quadratic_per_m * np.asarray(range_m, dtype=np.float64) ** 2) ** 2)

    def step(self, range_m: np.ndarray) -> np.ndarray:
        return self.step_per_m * np.asarray(range_m, dtype=np.float64) ** 2

    def quantisation_variance(self, range_m: np.ndarray) -> np.ndarray:
        """The variance the depth steps add at ``range_m``: step^2 / 12 (a uniform error over one
        step), twice that once :func:`dequantise` has added its own uniform draw over the step."""
        return _quantisation_variance(self.step_per_m, self.dithered, range_m)

    def along_rays(self, range_m: np.ndarray) -> np.ndarray:
        """The noise along the rays at ``range_m``: sigma times ``ray_factor``, and the depth steps' share."""
        return np.sqrt((self.ray_factor * self.sigma(range_m)) ** 2 + self.quantisation_variance(range_m))

    def as_parameters(self) -> dict[str, float | str | bool]:
        """The values used, as the output's parameters record them."""
        return {"noise_sigma0_m": self.sigma0_m, "noise_quadratic_per_m": self.quadratic_per_m,
                "noise_step_per_m": self.step_per_m, "noise_source": self.source, "noise_dithered": self.dithered,
                "noise_ray_factor": self.ray_factor}


def _quantisation_variance(step_per_m: float, dithered: bool, range_m: np.ndarray) -> np.ndarray:
    step = step_per_m * np.asarray(range_m, dtype=np.float64) ** 2
    return step**2 / 12.0 * (2.0 if dithered else 1.0)


def noise_model(spec: str | float, points: np.ndarray, sensor: np.ndarray,
                depths: np.ndarray | None = None, *, step_per_m: float | None = None,
                dithered: bool = False) -> NoiseModel:
    """The model ``ExtractionParams.noise`` names: none, auto, kinect, or sigma in metres.

    ``depths`` are the input's depths (z of a camera-frame cloud), where ``auto`` looks for
    quantisation, unless ``step_per_m`` gives what :func:`depth_step` found in them;
    ``points`` (voxel points) and ``sensor`` are where it measures the noise; ``dithered``
    says :func:`dequantise` has spread ``points`` over their steps.
    """
    if spec == "none":
        return NoiseModel(0.0, 0.0, "none")
    if spec == "kinect":
        return NoiseModel(0.0, KINECT_QUADRATIC_PER_M, "kinect", KINECT_STEP_PER_M, dithered)
    if spec == "auto":
        step = step_per_m if step_per_m is not None else depth_step(depths) if depths is not None else 0.0
        return replace(estimate_noise(points, sensor, step_per_m=step, dithered=dithered), step_per_m=step,
                       dithered=dithered)
    return NoiseModel(float(spec), 0.0, "fixed")


def dequantise(points: np.ndarray, sensor: np.ndarray, depths: np.ndarray, step_per_m: float,
               rng: np.random.Generator) -> np.ndarray:
    """``points`` with each depth moved along its ray by a uniform draw within half a depth step.

    A quantised depth d stands for any depth within half a step of it. Seen obliquely, a
    surface's points then lie on slabs of constant depth, and a normal fitted over a patch of
    one slab is the slab's, not the surface's: the surface's own points fail its normal test.
    Spread uniformly over the step (a dither), the points scatter about the surface: the
    quantisation's error and the draw's, each uniform over one step, step / sqrt(6) together
    on a surface seen obliquely (:meth:`NoiseModel.quantisation_variance` with ``dithered``),
    and a normal over the radius that noise asks for is the surface's. ``depths`` are the
    points' depths from ``sensor`` along the optical axis (the input's z of a camera-frame cloud).
    """
    depths = np.asarray(depths, dtype=np.float64)
    offset = (rng.random(len(depths)) - 0.5) * step_per_m * depths**2
    scale = (depths + offset) / depths
    points = np.asarray(points, dtype=np.float64)
    moved = np.empty_like(points)
    for k in range(3):  # by columns: the expression sensor + (points - sensor) * scale[:, None], faster
        np.add(sensor[k], (points[:, k] - sensor[k]) * scale, out=moved[:, k])
    return moved


class _Thinned:
    """Balls of the points, searched among all of them or among a random fraction (1/4, 1/16, ...).

    A patch ten spreads wide on a noisy far wall holds thousands of points, of which
    ``_MAX_NEIGHBOURS`` are used: its ball is searched among a random quarter of the points, or
    a sixteenth, as long as that still holds ``_THINNED_MIN`` of them at the density the
    first, narrow patch there measured. A random fraction of a ball is a random sample of it.
    """

    def __init__(self, points: np.ndarray, rng: np.random.Generator) -> None:
        self.points = points
        self.order = rng.permutation(len(points))
        self._indexes: dict[int, tuple[RadiusIndex, np.ndarray]] = {}

    def _index(self, level: int) -> tuple[RadiusIndex, np.ndarray]:
        if level not in self._indexes:
            subset = np.arange(len(self.points)) if level == 0 else np.sort(self.order[:len(self.points) >> 2 * level])
            self._indexes[level] = RadiusIndex(self.points if level == 0 else take_rows(self.points, subset)), subset
        return self._indexes[level]

    def balls(self, queries: np.ndarray, radius_m: np.ndarray,
              expected: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The points within ``radius_m`` of each of ``queries`` (indices into the points), from the fraction
        that ``expected`` (about how many points each ball holds) allows; all of them without it. The balls
        lie in one flat array of indices, each in increasing index order: each query's ball starts at its start
        and has its length."""
        level = np.zeros(len(queries), dtype=np.int64) if expected is None else \
            np.clip(np.floor(np.log(np.maximum(expected, 1.0) / _THINNED_MIN) / np.log(4.0)), 0, _THINNED_LEVELS)
        flats: list[np.ndarray] = []
        starts = np.zeros(len(queries), dtype=np.int64)
        lengths = np.zeros(len(queries), dtype=np.int64)
        offset = 0
        for value in np.unique(level).astype(int):
            rows = np.flatnonzero(level == value)
            index, subset = self._index(value)
            found, lengths[rows] = index.balls(take_rows(self.points, queries[rows]), radius_m[rows])
            starts[rows] = offset + np.cumsum(lengths[rows]) - lengths[rows]
            offset += len(found)
            flats.append(found if value == 0 else subset[found])  # level 0's subset is every point
        return np.concatenate([np.zeros(0, dtype=np.int64), *flats]), starts, lengths


def _spreads(points: np.ndarray, balls: np.ndarray, starts: np.ndarray, lengths: np.ndarray,
             rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The spread about its least-squares plane of each ball's patch (NaN with too few points), and that
    plane's unit normal; the balls as :meth:`_Thinned.balls` gives them.

    Up to ``_MAX_NEIGHBOURS`` points of a ball are used, not the nearest ones, whose ball would
    shrink into the slab of a noisy surface and see less than its depth: an evenly strided
    sample of the ball from a random start, which the search's spatial order spreads over it.
    """
    slots = np.arange(_MAX_NEIGHBOURS)
    found = slots[None, :] < np.minimum(lengths, _MAX_NEIGHBOURS)[:, None]
    stride = np.maximum(lengths, _MAX_NEIGHBOURS) / _MAX_NEIGHBOURS
    at = np.floor((slots[None, :] + rng.random((len(lengths), 1))) * stride[:, None]).astype(np.int64)
    at = np.where(lengths[:, None] > _MAX_NEIGHBOURS, at, slots[None, :])
    chosen = np.where(found, balls[np.minimum(starts[:, None] + at, max(len(balls) - 1, 0))] if len(balls) else 0, 0)
    weight = found.astype(np.float64)
    count = np.maximum(weight.sum(axis=1), 1.0)
    patch = np.take(points, chosen, axis=0)
    mean = np.einsum("kn,kni->ki", weight, patch) / count[:, None]
    # in place: a fresh array of this size costs more to allocate than to compute
    centred = np.multiply(np.subtract(patch, mean[:, None], out=patch), weight[..., None], out=patch)
    # a batched matrix product: five times faster than the same sum as an einsum
    covariance = np.matmul(centred.transpose(0, 2, 1), centred) / count[:, None, None]
    spread = np.sqrt(np.maximum(np.linalg.eigvalsh(covariance)[:, 0], 0.0))
    # the normals from their own call: eigh's eigenvalues can differ from eigvalsh's in the last bit
    normal = np.linalg.eigh(covariance)[1][:, :, 0]
    return np.where(found.sum(axis=1) >= _MIN_PATCH_POINTS, spread, np.nan), normal


def estimate_noise(points: np.ndarray, sensor: np.ndarray, rng: np.random.Generator | None = None, *,
                   step_per_m: float = 0.0, dithered: bool = False) -> NoiseModel:
    """sigma0 and k fitted to the spread of ``points`` about local planes, band by range band.

    The spread of a patch is the root of the smallest eigenvalue of its covariance. A patch
    must be wide against the noise (else its plane tilts into the noise): one whose spread is
    more than a tenth of its radius is measured again ten spreads wide. Edges and curved
    parts spread more than the noise does; the lower quartile of a band is that of its flat
    patches as long as a quarter of a scene is locally flat (floors, walls, table tops): a
    cluttered basement's median patch is not flat (its median spread at 3.4 m was 2.6 times its
    lower quartile), while on clean surfaces the quartile is within a few percent of the
    median. With a depth step q r^2, a patch's spread is that of the noise and of the
    quantisation (step^2 / 12 in variance, twice that when ``dithered``); the latter is taken out.
    """
    rng = rng or np.random.default_rng(0)
    queries = rng.choice(len(points), min(_PATCHES, len(points)), replace=False)
    search = _Thinned(points, rng)
    radius = np.full(len(queries), _PATCH_M)
    balls, starts, lengths = search.balls(queries, radius)
    density = lengths / _PATCH_M**2  # points per m^2 of patch
    spread, normal = _spreads(points, balls, starts, lengths, rng)
    for _ in range(2):
        wide = np.flatnonzero(spread > radius / 10)
        if not len(wide):
            break
        radius[wide] = np.minimum(10 * spread[wide], _MAX_PATCH_M)
        spread[wide], normal[wide] = _spreads(points, *search.balls(queries[wide], radius[wide],
                                                                    density[wide] * radius[wide] ** 2), rng)
    measured = np.isfinite(spread)
    if measured.sum() < _RANGE_BANDS:
        return NoiseModel(0.0, 0.0, "auto")
    spread, queries, normal = spread[measured], queries[measured], normal[measured]
    rays = take_rows(points, queries) - sensor
    ranges = np.linalg.norm(rays, axis=1)
    facing = np.abs(np.einsum("ij,ij->i", normal, rays)) / np.maximum(ranges, 1e-12)
    edges = np.quantile(ranges, np.linspace(0.0, 1.0, _RANGE_BANDS + 1))
    band = np.clip(np.searchsorted(edges, ranges, side="right") - 1, 0, _RANGE_BANDS - 1)
    r = np.array([np.median(ranges[band == b]) for b in range(_RANGE_BANDS) if (band == b).any()])
    s = np.array([np.quantile(spread[band == b], _BAND_QUANTILE) for b in range(_RANGE_BANDS) if (band == b).any()])
    factor = _ray_factor(spread, facing, band, step_per_m, dithered, ranges)
    sigma0, quadratic = _fit_bands(r, np.maximum(s**2 - _quantisation_variance(step_per_m, dithered, r), 0.0))
    return NoiseModel(sigma0, quadratic, "auto", ray_factor=factor)


def _fit_bands(r: np.ndarray, variance: np.ndarray) -> tuple[float, float]:
    """sigma0 and k of sigma^2 = sigma0^2 + k^2 r^4 fitted to the bands' ``variance`` at ranges ``r``.

    Both terms non-negative, each band's squared residual divided by the variance the fit gives there
    (Pearson's chi-square), refitted until the weights settle. Unweighted, the far bands' variance, a hundred
    times the near ones' across a room, decides sigma0 alone: on slambook2's five registered frames it was 7 to
    12 mm as the voxel grid turned by tenths of a degree (0 with the up of an earlier version), against 3.5 mm
    measured at 1.5 m; weighted, 3.6-4.6 mm. Residuals relative to the variance itself (divided by its square)
    weigh the near bands most: on stair-perception 0000, whose bands over 0.9-1.3 m are not monotone in range,
    k then went from 1.4e-3 to 2.4e-3 with the seed. A band whose variance is all depth steps (0 once they are
    taken out) counts with the weight the fit gives it, not an infinite one.
    """
    from scipy.optimize import nnls

    design = np.column_stack([np.ones_like(r), r**4])
    (a, b), _ = nnls(design, variance)
    for _ in range(_FIT_STEPS):
        model = a + b * r**4
        if not model.max() > 0:
            break
        weight = 1.0 / np.sqrt(np.maximum(model, _FIT_FLOOR * model.max()))
        (a_next, b_next), _ = nnls(design * weight[:, None], variance * weight)
        moved = max(abs(a_next - a), abs(b_next - b) * r.max() ** 4)
        a, b = a_next, b_next
        if moved <= _FIT_SETTLED * model.max():
            break
    return float(np.sqrt(a)), float(np.sqrt(b))


def _ray_factor(spread: np.ndarray, facing: np.ndarray, band: np.ndarray, step_per_m: float, dithered: bool,
                ranges: np.ndarray) -> float:
    """The noise along the rays over the noise across the surfaces, as the patches measure them.

    A depth sensor's noise is along its rays, so a patch whose normal makes an angle phi with
    its ray spreads by sigma cos phi across its plane: the band's lower quartile, which sigma
    is fitted to, falls on the patches seen most obliquely (a floor toward the horizon). Divided
    by cos phi, the patches seen within 60 degrees of head-on measure the noise along the rays;
    the factor is the median over the bands of the ratio of the two lower quartiles, between 1
    and 2. The depth steps' share is taken out of both first.
    """
    quantisation = _quantisation_variance(step_per_m, dithered, ranges)
    across = np.sqrt(np.maximum(spread**2 - quantisation, 0.0))
    along = across / np.maximum(facing, 1e-12)
    ratios = []
    for b in np.unique(band):
        head_on = (band == b) & (facing >= _HEAD_ON_COS)
        if head_on.sum() < _MIN_HEAD_ON:
            continue
        base = float(np.quantile(across[band == b], _BAND_QUANTILE))
        if base > 0:
            ratios.append(float(np.quantile(along[head_on], _BAND_QUANTILE)) / base)
    return float(np.clip(np.median(ratios), 1.0, _MAX_RAY_FACTOR)) if ratios else 1.0


@dataclass(frozen=True, eq=False)
class Tolerances:
    """Per voxel point: sigma, the inlier distance, and the normal radius and neighbour count."""

    sigma_m: np.ndarray
    distance_m: np.ndarray
    normal_radius_m: np.ndarray
    normal_max_nn: np.ndarray


def tolerances(model: NoiseModel, points: np.ndarray, sensor: np.ndarray, params: ExtractionParams,
               level: np.ndarray | None = None) -> Tolerances:
    """The thresholds at ``points``; ``level`` gives their cells' size (:mod:`wba_rules.perception.cells`:
    ``2 ** level`` voxels wide and, above level 0, deep enough to hold a surface's slab), 0 (voxels) by default."""
    ranges = row_norms(minus(points, sensor))
    step = model.step(ranges)
    distance = np.maximum(params.distance_threshold_m, np.maximum(_INLIER_SIGMAS * model.sigma(ranges),
                                                                  _INLIER_STEPS * step))
    sigma = np.sqrt(model.sigma(ranges) ** 2 + model.quantisation_variance(ranges))
    growth = np.sqrt(np.maximum(1.0, sigma / REFERENCE_SIGMA_M))
    level = np.zeros(len(points), dtype=np.int64) if level is None else np.asarray(level)
    edge = params.voxel_size_m * 2.0**level
    # at least a ring of cells around a point, however coarse they are
    radius = np.maximum(params.normal_radius_m * growth, _CELLS_PER_RADIUS * edge)
    # the voxels of a noisy surface fill a slab about 4 sigma deep, voxel_size_m per layer; coarser cells, one layer
    layers = np.where(level > 0, 1.0, np.maximum(1.0, 4.0 * sigma / params.voxel_size_m))
    max_nn = np.minimum(np.round(params.normal_max_nn * growth**2 * layers), 1000).astype(np.int64)
    return Tolerances(sigma, distance, radius, max_nn)
