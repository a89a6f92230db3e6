"""Algorithm 1 of the seed paper: decompose each segment into planes, cylinders and spheres.

For each segment, RANSAC fits a plane, a cylinder and a sphere to the points O not yet
explained; the model with the most inliers wins, its inliers are split by euclidean
clustering into separate primitives, and they are removed from O. This repeats while
tau_min < |O| < tau_max and a model is found. Each primitive then gets its grasp points
(Eq. 5, :mod:`wba_rules.perception.grasp`) from its working (voxel) inliers, seen from the
sensor.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from wba_rules._columns import minus, take_rows
from wba_rules.params import as_rng
from wba_rules.errors import CloudError, DegenerateGeometryError, SearchCapWarning
from wba_rules.input.cloud import Cloud
from wba_rules.input.frames import WorldFrame, world_frame
from wba_rules.perception.capped import capped_cylinder, truncated_cost
from wba_rules.perception.cells import Cells
from wba_rules.perception.claiming import claim_cosine, claim_free_points
from wba_rules.perception.clustering import euclidean_clusters
from wba_rules.perception.contact import fitted_members
from wba_rules.perception.fit_bias import debiased_cylinder, debiased_sphere
from wba_rules.perception.fitting import CylinderFit, SphereFit, check_points, fit_plane, fit_sphere
from wba_rules.perception.floor import find_floor, plane_height, translated
from wba_rules.perception.grasp import grasp_points
from wba_rules.perception.linking import linking
from wba_rules.perception.merging import Piece, absorb_edges, merge_pieces
from wba_rules.perception.measures import (axis_span, canonical_axis, occupied_area, oriented_extent,
                                           plane_hull_area, surface_coordinates)
from wba_rules.perception.noise import NoiseModel
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.primitive import Primitive
from wba_rules.perception.range_fitting import cylinder_along_rays, sphere_along_rays
from wba_rules.perception.ransac import (SHAPE_REGISTRY, Model, curved_model, inlier_mask, plane_model, refit,
                                        residuals_of)
from wba_rules.perception.sampling import CellIndex
from wba_rules.perception.segmentation import segment_labels, working_cloud
from wba_rules.perception.search import ShapeSearch, side_by_side

__all__ = ["Extraction", "SkippedSegment", "STAGES", "extract_primitives"]

# the stages of an extraction, in order, as Extraction.timings_s names them
STAGES = ("frame", "noise", "cells", "normals", "segments", "ransac", "merge", "grasp")

# The seed of the refit without the points a curved primitive shares with a plane (see _final_model).
_FIT_ON_SEED = 20141230
# Ties in inlier count go to the model with fewer parameters.
_SHAPE_PREFERENCE = ("plane", "sphere", "cylinder")
# The refit inside a round only steers the inlier set; the primitive's own fit uses more points.
_LOCAL_REFIT_POINTS = 1500
_LOCAL_STEPS = 5
# Curved inliers that all lie this close to one plane (a fraction of the distance threshold,
# for this quantile of them), and that the plane fits about as well as the curved model (its
# rms at most this ratio of the model's), are taken to be a plane.
_FLAT_QUANTILE = 0.95
_FLAT_FRACTION = 1.0
_FLAT_RMS_RATIO = 1.1
# Normals that spread less than this fraction of the normal threshold (by their mean
# resultant) do not bend: the surface under them is flat whatever the points say.
_BEND_FRACTION = 0.5
# Curved inliers this close to one plane (a fraction of the distance threshold, 3 sigma: so
# within the noise) show no curvature at all: a curved fit to them is decided by normals alone.
_SLAB_FRACTION = 1.0 / 3.0
_EXACT_M = 1e-9  # fits of exact points differ by rounding alone
# A curved winner with at least this share of its inliers on one plane (a candidate of the plane search or one
# through its own points) is that plane and a fringe, unless its radius is under this many inlier distances (a
# thin pole in heavy noise). A plane within the normal threshold of a cylinder's or sphere's points holds a strip
# or a cap of them: under half of a pipe's half-turn.
_PLANE_SHARE = 0.5
_SHARE_RADIUS = 5.0
_RAY_FIT_POINTS = 2000  # the fit along rays has numerical derivatives: a sample is enough for a radius
# A fit along the rays that leaves the points farther from its surface than this ratio of the
# orthogonal fit's rms has not found their surface (a refinement gone astray): the orthogonal fit stays.
_RAY_RMS_RATIO = 1.25
# A sphere winner whose inliers a capped cylinder leaves closer by this ratio of the sphere's truncated cost is
# that cylinder (wba_rules.perception.capped), searched with its own stream (where it is refused, the
# extraction's stream is as it would have been).
_CAPPED_COST_RATIO = 0.9
_CAPPED_SEED = 19760000
_CAPPED_SIDE_SHARE = 0.5
_CAPPED_RADIUS = 10.0  # inlier distances
# Planes through a curved winner's own inliers, asked beside the plane search's candidates (_plane_under), from
# their own stream: where none is taken, the extraction's stream is as it would have been.
_INSIDE_HYPOTHESES = 100
_INSIDE_SEED = 20140623


@dataclass(frozen=True)
class SkippedSegment:
    segment: int
    points: int
    reason: str


@dataclass(frozen=True, eq=False)
class Extraction:
    """The result of :func:`extract_primitives`.

    Attributes
    ----------
    primitives : tuple of Primitive
    frame : WorldFrame
        The input-to-world transform used.
    cloud : Cloud
        The input (its frame, not the world's).
    params : ExtractionParams
    seed : int or None
        The seed given, when an int was given.
    sensor_position : (3,) float64 array
        The sensor in the world frame.
    voxels : int
        The working points Algorithm 1 decomposed: the cells' (voxels where the noise is below
        them, :mod:`wba_rules.perception.cells`).
    skipped_segments : tuple of SkippedSegment
        Segments Algorithm 1 did not decompose (more than tau_max points).
    timings_s : dict
        Wall time of each stage of :data:`STAGES`, in seconds: ``frame`` the world frame (``--up
        auto``), ``noise`` the voxel grid and the noise estimate, ``cells`` the cells over the voxels,
        ``normals``, ``segments``, ``ransac`` Algorithm 1's rounds, ``merge`` the merged fragments,
        claimed points and records, ``grasp`` the grasp points (Eq. 5).
    hypotheses : dict
        RANSAC hypotheses drawn, per shape, over all segments.
    capped_rounds : int
        Rounds of a shape's search that ``max_hypotheses`` stopped before the stopping rule held
        (a :class:`~wba_rules.errors.SearchCapWarning` says so).
    noise : NoiseModel
        The depth noise the thresholds followed (:mod:`wba_rules.perception.noise`).
    segment_labels : (N,) int array, or None
        The segment Algorithm 1 decomposed each point of ``cloud`` in (-1: none), for pictures.
    """

    primitives: tuple[Primitive, ...]
    frame: WorldFrame
    cloud: Cloud
    params: ExtractionParams
    seed: int | None
    sensor_position: np.ndarray
    voxels: int
    skipped_segments: tuple[SkippedSegment, ...] = ()
    timings_s: dict[str, float] = field(default_factory=dict)
    hypotheses: dict[str, int] = field(default_factory=dict)
    capped_rounds: int = 0
    noise: NoiseModel = NoiseModel(0.0, 0.0, "none")
    segment_labels: np.ndarray | None = None


def _check_not_degenerate(points: np.ndarray, source: str) -> None:
    try:
        check_points(points, 3, source)
        # the singular values of the centred points, from their 3 x 3 scatter: the SVD of a whole cloud took
        # 15 ms, and the tests below are far coarser than the scatter's rounding (1e-8 of the largest)
        centred = minus(points, np.array([points[:, k].mean() for k in range(3)]))
        spread = np.sqrt(np.maximum(np.linalg.eigvalsh(centred.T @ centred)[::-1], 0.0))
    except DegenerateGeometryError as exc:
        raise DegenerateGeometryError(exc.message, source=source) from None
    if spread[0] < 1e-9:
        raise DegenerateGeometryError("all points coincide: no surface can be fitted", source=source)
    if spread[1] < 1e-6 * spread[0]:
        raise DegenerateGeometryError("all points lie on one line: no surface can be fitted", source=source)


def _refitted(model: Model, members: np.ndarray, points: np.ndarray, normals: np.ndarray, params: ExtractionParams,
              rng: np.random.Generator) -> Model:
    """The model refitted to ``members``, or as it was when that fails or leaves the radius bounds."""
    fitted = refit(model, take_rows(points, members), take_rows(normals, members), rng)
    return fitted if fitted is not None and SHAPE_REGISTRY[model.shape].radius_ok(fitted, params) else model


def _final_model(model: Model, members: np.ndarray, fit_on: np.ndarray, points: np.ndarray, normals: np.ndarray,
                 sensor: np.ndarray, cells: Cells, params: ExtractionParams, rng: np.random.Generator,
                 sigma: np.ndarray | None, distance: np.ndarray) -> Model:
    """The model refitted to ``members`` (a primitive's inliers): along the rays where :func:`_along_the_rays`
    says, else orthogonally. Where ``sigma`` gives the noise along the rays, a cylinder's or sphere's orthogonal
    fit is then made to ``fit_on`` (the members less those it shares with a plane it touches) less its bias
    under that noise, where the points show it (:mod:`wba_rules.perception.fit_bias`; the inliers within
    ``distance``); where it is not corrected, the fit to all the members is kept."""
    shape = SHAPE_REGISTRY[model.shape]
    fitted = _refitted(model, members, points, normals, params, rng)
    if fitted is model or fitted.shape == "plane":
        return fitted
    if _along_the_rays(params, take_rows(cells.level, members)):
        start, on = fitted, members
        refined = _along_rays(fitted, take_rows(points, members), sensor, rng)
    elif sigma is not None:
        on = fit_on
        # its own stream: where the correction is refused, the extraction's stream is as it would have been
        start = fitted if len(fit_on) == len(members) else \
            _refitted(model, fit_on, points, normals, params, np.random.default_rng(_FIT_ON_SEED))
        refined = _debiased(start, take_rows(points, fit_on), sensor, take_rows(sigma, fit_on),
                            take_rows(distance, fit_on))
        if refined is start:
            return fitted  # not corrected: the fit to all the members
    else:
        return fitted
    # a refinement that leaves the radius bounds, or the points farther from its surface than the
    # orthogonal fit by more than _RAY_RMS_RATIO, has not found their surface
    if shape.radius_ok(refined, params) and \
            _rms(refined, take_rows(points, on)) <= _RAY_RMS_RATIO * _rms(start, take_rows(points, on)) + _EXACT_M:
        return refined
    return fitted


def _build_primitive(model: Model, members: np.ndarray, points: np.ndarray, normals: np.ndarray,
                     sensor: np.ndarray, cells: Cells, cloud: Cloud, segment: int, params: ExtractionParams,
                     sigma: np.ndarray) -> Primitive:
    member_points = take_rows(points, members)
    arrays = {k: v[0] for k, v in model.arrays.items()}
    distance, _ = residuals_of(model, member_points, take_rows(normals, members))
    rms = float(np.sqrt(np.mean(distance[0] ** 2)))
    expected_rms = float(np.sqrt(np.mean(take_rows(sigma, members) ** 2)))
    centroid = member_points.mean(axis=0)
    lengths, axes = oriented_extent(member_points)
    # the area is counted on the voxels, not on the cells: a cell can be wider than the area grid's
    uv = surface_coordinates(model.shape, cells.voxels.centers[cells.voxels_of(members)], arrays)
    area = occupied_area(uv, params.area_cell_m)
    record: dict = {}
    if model.shape == "plane":
        normal, offset = arrays["normal"], float(arrays["offset"])
        if normal @ (sensor - centroid) < 0:
            normal, offset = -normal, -offset
        record = {"normal": tuple(normal.tolist()), "offset": offset}
        span_area = plane_hull_area(uv)
    elif model.shape == "cylinder":
        axis = canonical_axis(arrays["axis"] / np.linalg.norm(arrays["axis"]))
        middle, length = axis_span(member_points, arrays["point"], axis)
        radius = float(arrays["radius"])
        record = {"point": tuple(middle.tolist()), "axis": tuple(axis.tolist()), "radius": radius, "length": length}
        span_area = 2.0 * np.pi * radius * length
    else:
        radius = float(arrays["radius"])
        record = {"center": tuple(arrays["center"].tolist()), "radius": radius}
        span_area = 4.0 * np.pi * radius**2
    coverage = float(min(1.0, area / span_area)) if span_area > 0 else 0.0
    source_indices = cloud.source_indices[cells.grid.points_of(members)]
    return Primitive(id="", type=model.shape, area=area, centroid=tuple(centroid.tolist()),
                     extent=tuple(lengths.tolist()), extent_axes=tuple(tuple(a) for a in axes.tolist()),
                     inlier_count=int(len(source_indices)), inlier_indices=source_indices, rms=rms,
                     coverage=coverage, segment=segment, expected_rms=expected_rms, **record)


def _rms(model: Model, points: np.ndarray) -> float:
    """The rms distance of ``points`` from ``model``'s surface."""
    return float(np.sqrt(np.mean(residuals_of(model, points, np.zeros_like(points))[0][0] ** 2)))


def _along_the_rays(params: ExtractionParams, level: np.ndarray) -> bool:
    """Whether a curved primitive whose working points are cells of these levels is fitted along the rays.

    ``auto``: where the noise made most of them cells coarser than the voxels. There the noise
    along each ray is larger than half a voxel and, seen obliquely toward a cylinder's silhouette,
    mostly tangential, which the orthogonal fit takes for a smaller radius (on the 10 mm rooms the
    orthogonal fit's median radius error is 2-5%, the fit along the rays' 0.5-1%). Where the voxels
    are the working points, the noise is a few millimetres, the orthogonal fit's bias is below 2%,
    and a stereo scan's silhouettes, smeared sideways, are where the fit along the rays is worst
    (the bundled table top's mug: 3.92 cm orthogonally, 3.54 cm along the rays, 3.96 cm in PCL's
    example).
    """
    if params.curved_fit in ("auto", "debiased"):
        return bool(np.median(level) > 0) if len(level) else False
    return params.curved_fit == "rays"


def _curved_fit(model: Model) -> SphereFit | CylinderFit:
    """A sphere or cylinder model as the fitting modules take it (rms unknown: 0)."""
    if model.shape == "sphere":
        return SphereFit(model.scalar("center"), float(model.scalar("radius")), 0.0)
    return CylinderFit(model.scalar("point"), model.scalar("axis"), float(model.scalar("radius")), 0.0)


def _along_rays(model: Model, points: np.ndarray, sensor: np.ndarray, rng: np.random.Generator) -> Model:
    """A cylinder or sphere refitted to (a random ``_RAY_FIT_POINTS`` of) ``points`` by their range
    errors along the rays from ``sensor`` (:mod:`wba_rules.perception.range_fitting`)."""
    if len(points) > _RAY_FIT_POINTS:
        points = points[rng.choice(len(points), _RAY_FIT_POINTS, replace=False)]
    along = sphere_along_rays if model.shape == "sphere" else cylinder_along_rays
    try:
        return curved_model(along(points, sensor, _curved_fit(model)))
    except DegenerateGeometryError:
        return model


def _debiased(model: Model, points: np.ndarray, sensor: np.ndarray, sigma: np.ndarray,
              distance: np.ndarray) -> Model:
    """An orthogonal cylinder or sphere fit of ``points`` less its bias under range noise of ``sigma``, the
    points within ``distance`` of it, where the points show range noise (:mod:`wba_rules.perception.fit_bias`);
    ``model`` itself when it is not corrected."""
    if not (sigma > 0).any():
        return model
    debiased = debiased_sphere if model.shape == "sphere" else debiased_cylinder
    start = _curved_fit(model)
    corrected = debiased(start, points, sensor, sigma, distance)
    return model if corrected is start else curved_model(corrected)


def _flat_plane(points: np.ndarray, rng: np.random.Generator) -> tuple[Model, float] | None:
    """The least-squares plane through ``points`` and how far from it they lie (the
    ``_FLAT_QUANTILE`` of their distances), or None when no plane is defined."""
    if len(points) > _LOCAL_REFIT_POINTS:
        points = points[rng.choice(len(points), _LOCAL_REFIT_POINTS, replace=False)]
    try:
        plane = fit_plane(points)
    except DegenerateGeometryError:
        return None
    deviation = float(np.quantile(np.abs(points @ plane.normal + plane.offset), _FLAT_QUANTILE))
    return plane_model(plane), deviation


def _fits_as_well(plane: Model, curved: Model, points: np.ndarray, normals: np.ndarray, params: ExtractionParams,
                  rng: np.random.Generator, sigma: np.ndarray | None = None) -> bool:
    """The plane explains ``points`` as well as the curved model: it leaves them no more than the
    noise (``sigma``, each point's: see :func:`_voxel_sigma`) and no more than the curved model as
    given does, its normals do not bend, or the plane's rms is at most ``_FLAT_RMS_RATIO`` times the
    curved model's, refitted to them by distance alone.

    A carpeted riser with a rounded nosing is within 1.5 mm rms of its plane at 2.2 mm of noise,
    but its normals bend by 19 degrees round the nosing and, refitted, a 10.5 cm cylinder fits it
    to 1.0 mm: a bend the sensor cannot show is no reason for the curved model. The round's own
    model, a cylinder of 4.6 cm, leaves those points 3.6 mm; a narrow strip of a 4 cm pole, 87
    points in 2.8 mm of noise, lies within the noise of its plane too, but closer to the pole's
    cylinder (2.3 mm), and stays that cylinder's.

    A thin rail seen through noise as large as its radius lies within the distance threshold
    of a plane, but the plane leaves it more than the noise (rms 6.6 mm against the cylinder's
    4.6 mm, for a 2 cm rail at 5 mm noise), and its normals, though estimated over more than
    its radius and so flatter than it, still turn about its axis (a median 20-25 degrees from
    the plane's). A large radius fitted to a flat face leaves the same rms as the plane. The
    edge between two depth steps of a flat floor is fitted closer by a thin cylinder than by
    one plane, but the floor's normals there are all alike.
    """
    if sigma is not None and len(points) and \
            _rms(plane, points) <= min(float(np.sqrt(np.mean(sigma**2))), _rms(curved, points)):
        return True
    resultant = float(np.linalg.norm(normals.mean(axis=0))) if len(normals) else 1.0
    if np.degrees(np.arccos(min(resultant, 1.0))) < params.normal_threshold_deg * _BEND_FRACTION:
        return True
    if len(points) > _LOCAL_REFIT_POINTS:
        points = points[rng.choice(len(points), _LOCAL_REFIT_POINTS, replace=False)]
    no_normals = np.zeros_like(points)
    curved = refit(curved, points, no_normals, rng) or curved
    return _rms(plane, points) <= _FLAT_RMS_RATIO * _rms(curved, points) + _EXACT_M


def sagitta(model: Model, points: np.ndarray) -> float:
    """How far a curved model's surface bends away from its chord over ``points``: R (1 - cos a),
    with a the angle (this quantile of them) between a point's direction from the centre (the
    axis, for a cylinder: across it) and the points' mean direction. R when they span a half-turn."""
    radius = float(model.scalar("radius"))
    if model.shape == "sphere":
        offsets = points - model.scalar("center")
    else:
        axis = model.scalar("axis") / np.linalg.norm(model.scalar("axis"))
        offsets = points - model.scalar("point")
        offsets = offsets - np.outer(offsets @ axis, axis)
    directions = offsets / np.maximum(np.linalg.norm(offsets, axis=1, keepdims=True), 1e-12)
    mean = directions.mean(axis=0)
    if np.linalg.norm(mean) < 1e-9:
        return radius
    cosine = np.clip(directions @ (mean / np.linalg.norm(mean)), -1.0, 1.0)
    return radius * (1.0 - max(float(np.quantile(cosine, 1.0 - _FLAT_QUANTILE)), 0.0))


def _voxel_sigma(sigma: np.ndarray, level: np.ndarray) -> np.ndarray:
    """``sigma`` where the working points are voxels, whose spread the noise model measured; 0 on coarser cells.

    A cell's point averages the voxels of the surface it holds, and spreads less than sigma:
    at 10 mm of noise, growing with the range and quantised, a 3.5 cm pole's cells lay within
    sigma of a plane. With 0 there, :func:`_fits_as_well` never takes a plane for leaving cells
    no more than the noise; its other two tests apply as before.
    """
    return np.where(np.asarray(level) == 0, sigma, 0.0)


def _flat_or(model: Model, points: np.ndarray, normals: np.ndarray, distance: np.ndarray, params: ExtractionParams,
             rng: np.random.Generator, sigma: np.ndarray | None = None) -> Model:
    """``model``, or the plane through ``points`` when the model is curved and the plane explains them as well
    (:func:`_fits_as_well`, ``sigma`` the points' noise).

    A round's curved winner is tested for flatness over all its inliers, but its inliers fall apart
    into clusters: a cylinder tangent to a pipe's end disc reaches the disc's middle and a few points of
    the rim and the floor beyond it, which make the whole look curved; the disc's own cluster is flat.
    """
    if model.shape == "plane" or "plane" not in params.shape_list:
        return model
    flat = _flat_plane(points, rng)
    if flat is not None and flat[1] <= float(np.median(distance)) * _FLAT_FRACTION \
            and _fits_as_well(flat[0], model, points, normals, params, rng, sigma):
        return flat[0]
    return model


def _round_pieces(model: Model, inliers: np.ndarray, points: np.ndarray, normals: np.ndarray, distance: np.ndarray,
                 sigma: np.ndarray, level: np.ndarray, params: ExtractionParams, rng: np.random.Generator,
                 segment: int = -1) -> list[Piece]:
    """The pieces a round's ``model`` leaves: its ``inliers`` (indices into the working ``points``) cut into
    euclidean clusters, each of at least ``min_inliers`` with its own model; ``distance``, ``sigma`` and
    ``level`` are the working points' inlier distances, noise and cell levels.

    A curved model is kept, or becomes the plane of a flat cluster (:func:`_flat_or`), if the cluster shows its
    shape. A plane is refitted to each cluster, on all its points, when the inliers fall apart: fitted to all of
    them, it can lean between two parallel surfaces. On a staircase a round's plane leaned 5.6 degrees between a
    tread and a strip of the floor 10 cm below it, within 10 mm of both; each cluster keeping that plane, the
    merge took the tread and the floor's strip for one surface. Refitted, each is level at its own height.
    """
    clusters = euclidean_clusters(take_rows(points, inliers), params.cluster_eps_m, take_rows(level, inliers))
    pieces = []
    for cluster in range(int(clusters.max(initial=-1)) + 1):
        members = inliers[clusters == cluster]
        if len(members) < params.min_inliers:
            continue
        own_points, own_normals = take_rows(points, members), take_rows(normals, members)
        if model.shape == "plane" and len(members) < len(inliers):
            own = refit(model, own_points, own_normals, rng, max_points=len(members)) or model
        else:
            own = _flat_or(model, own_points, own_normals, take_rows(distance, members), params, rng,
                           take_rows(sigma, members))
        if _shows_its_shape(own, own_points, take_rows(distance, members)):
            pieces.append(Piece(own, members, segment))
    return pieces


def _shows_its_shape(model: Model, points: np.ndarray, distance: np.ndarray) -> bool:
    """A plane always; a cylinder or sphere when it bends by more than the noise over ``points``."""
    return model.shape == "plane" or sagitta(model, points) >= float(np.median(distance)) * _SLAB_FRACTION


def best_shape(inlier_counts: dict[str, int]) -> str:
    """The shape with the most inliers; a tie goes to the model with fewer parameters (plane, sphere, cylinder)."""
    return max(inlier_counts, key=lambda name: (inlier_counts[name], -_SHAPE_PREFERENCE.index(name)))


def _one_round(alive: np.ndarray, searches: dict[str, ShapeSearch], points: np.ndarray, normals: np.ndarray,
               tolerance: np.ndarray, params: ExtractionParams, rng: np.random.Generator,
               sigma: np.ndarray | None = None,
               sensor: np.ndarray | None = None) -> tuple[Model | None, np.ndarray] | None:
    """Best-of-three on the live points of a segment: the shape whose best hypothesis has the most inliers, refitted.

    ``points``, ``normals`` and ``tolerance`` are the segment's; ``alive`` marks the points no
    earlier round took; ``sigma`` is their noise (what a plane may leave a curved winner's inliers and still
    be their shape); ``sensor`` is where they were seen from (a sphere winner gives way to a capped cylinder
    only if the sensor sees its side: :func:`_capped_or`). Returns the model and the mask of its inliers among
    the live points.
    The model is None when the winner is curved but its inliers show no curvature: they lie on one plane within
    the noise (a third of the distance threshold), while that plane is refused by the normal
    test. On a quantised depth image that is one depth step's slab across a surface seen
    obliquely: the points lie on the slab, the normals, estimated across several slabs,
    follow the surface, and only the normals decide which curved model fits. No shape can be
    told from such points, so they are set aside rather than given a sphere or a cylinder of
    any radius. A curved winner most of whose inliers one of the plane search's candidates holds
    is that plane (:func:`_plane_under`).
    """
    pts, nrm, tol = take_rows(points, alive), take_rows(normals, alive), take_rows(tolerance, alive)
    found = {}
    for name, search in searches.items():
        result = search.best(alive, rng)
        if result is not None:
            found[name] = result
    if not found:
        return None
    winner = best_shape({name: result[1] for name, result in found.items()})
    model = found[winner][0]
    mask = inlier_mask(model, pts, nrm, params, tol)[0]
    if mask.sum() < params.min_inliers:
        return None
    model, mask = _optimised(model, mask, pts, nrm, tol, params, rng)
    plane = _plane_under(model, mask, searches, pts, nrm, tol, params)
    if plane is not None:
        return _optimised(plane, inlier_mask(plane, pts, nrm, params, tol)[0], pts, nrm, tol, params, rng)
    model, mask = _capped_or(model, mask, pts, nrm, tol, params, sensor)
    if model.shape != "plane":
        # A cylinder or sphere of large radius seen over a small patch (a stair riser, a box
        # face) explains the points as well as a plane; the simpler model is the truer one.
        # Not so a thin rail in noise as large as its radius: flat within the threshold, but
        # the plane leaves more than the noise.
        limit = float(np.median(take_rows(tol, mask)))
        flat = _flat_plane(take_rows(pts, mask), rng)
        if flat is not None and flat[1] <= limit * _FLAT_FRACTION:
            plane_mask = inlier_mask(flat[0], pts, nrm, params, tol)[0] \
                if "plane" in params.shape_list and _fits_as_well(
                    flat[0], model, take_rows(pts, mask), take_rows(nrm, mask), params, rng,
                    None if sigma is None else take_rows(take_rows(sigma, alive), mask)) \
                else None
            if plane_mask is not None and plane_mask.sum() >= params.min_inliers:
                return flat[0], plane_mask
            if flat[1] <= limit * _SLAB_FRACTION:
                return None, mask  # on one plane within the noise, yet refused by it: a slab
        if not _shows_its_shape(model, take_rows(pts, mask), take_rows(tol, mask)):
            return None, mask  # it bends less than the noise over the points: any radius would do
    return model, mask


def _plane_under(model: Model, mask: np.ndarray, searches: dict[str, ShapeSearch], points: np.ndarray,
                 normals: np.ndarray, tolerance: np.ndarray, params: ExtractionParams) -> Model | None:
    """The plane that holds ``_PLANE_SHARE`` of a curved winner's inliers, if one does: one of the plane
    search's candidates, or one through the winner's own inliers (:func:`_plane_inside`).

    A cylinder bent around the edge of a stair's riser takes the riser and strips of its nosing
    and tread: more points than the riser's plane, most of them the plane's. The plane search
    keeps its best candidates; the one on most of the winner's inliers is asked. It need not have drawn
    the riser's plane by then (a riser 4,072 working points wide on stair-perception frame 0001 with seed 3,
    whose best candidate held 7% of them), so the planes through the winner's own inliers are asked too.
    Not for a winner whose radius is under ``_SHARE_RADIUS`` inlier distances: a thin pole in noise as large
    as its radius lies mostly within a plane's distance too, but is the pole.
    """
    if model.shape == "plane" or "plane" not in searches or \
            float(model.scalar("radius")) < _SHARE_RADIUS * float(np.median(take_rows(tolerance, mask))):
        return None
    pool = searches["plane"].pool
    best, held = None, 0
    if pool is not None and len(pool.valid):
        counts = inlier_mask(pool, take_rows(points, mask), take_rows(normals, mask), params,
                             take_rows(tolerance, mask)).sum(axis=1)
        best, held = pool.take(int(np.argmax(counts))), int(counts.max())
    inside = _plane_inside(mask, points, normals, tolerance, params)
    if inside is not None and inside[1] > held:
        best, held = inside
    if best is None or held < _PLANE_SHARE * mask.sum() or held < params.min_inliers:
        return None
    return best


def _plane_inside(mask: np.ndarray, points: np.ndarray, normals: np.ndarray, tolerance: np.ndarray,
                  params: ExtractionParams) -> tuple[Model, int] | None:
    """The plane through one of the ``mask`` points, along its normal, that holds most of them, refitted to those
    it holds (by total least squares), and how many it then holds; None when none holds three."""
    rng = np.random.default_rng(_INSIDE_SEED)
    inliers = np.flatnonzero(mask)
    seeds = rng.choice(inliers, min(_INSIDE_HYPOTHESES, len(inliers)), replace=False)
    normal = take_rows(normals, seeds)
    normal = normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    planes = Model("plane", {"normal": normal, "offset": -np.einsum("ij,ij->i", normal, take_rows(points, seeds))},
                   np.isfinite(normal).all(axis=1))
    on_points, on_normals, on_tolerance = take_rows(points, inliers), take_rows(normals, inliers), tolerance[inliers]
    held = inlier_mask(planes, on_points, on_normals, params, on_tolerance)
    on = inliers[held[int(np.argmax(held.sum(axis=1)))]]
    # on all of them: no random subset
    plane = refit(planes, take_rows(points, on), take_rows(normals, on), rng, max_points=len(on)) if len(on) >= 3 \
        else None
    if plane is None:
        return None
    return plane, int(inlier_mask(plane, on_points, on_normals, params, on_tolerance)[0].sum())


def _capped_or(model: Model, mask: np.ndarray, points: np.ndarray, normals: np.ndarray, tolerance: np.ndarray,
               params: ExtractionParams, sensor: np.ndarray | None = None) -> tuple[Model, np.ndarray]:
    """A sphere winner, or the side of the capped cylinder that explains its inliers closer by distance
    (:mod:`wba_rules.perception.capped`: a truncated cost at most ``_CAPPED_COST_RATIO`` of that of the sphere
    fitted to the same inliers; the round's sphere comes from a sample, and a poor one lost to pairs on balls).

    Only for a sphere whose radius is under ``_CAPPED_RADIUS`` inlier distances: in noise that large against
    the radius the normals cannot tell the two apart, and a larger sphere won with its normals (a 49 cm
    sphere of 81 points in the clutter of stair-perception frame 0001 became a 49 cm cylinder of 243). The
    rooms' 4-5 cm mugs are spheres of 5-7 cm in inlier distances of 1-2 cm.

    The side's points are the sphere's inliers it explains, and the live points within the inlier distance
    of it, between the two ends its own inliers reach along the axis, whose normals are within
    twice the normal threshold of it (:func:`claim_cosine`, as :func:`claim_free_points` asks of free
    points). At the threshold itself the normals that could not tell the sphere from the cylinder would
    drop half the side (at 10 mm of noise, 53 of 99 cells of a mug pass it), and the side would fall under
    ``min_inliers``; without any normal test the side of a 45 cm pair on the TUM frame took 5,864 points.
    The disc of the cap stays alive for the rounds that follow: a mug's top is no cylinder.
    """
    if model.shape != "sphere" or "cylinder" not in params.shape_list or \
            float(model.scalar("radius")) >= _CAPPED_RADIUS * float(np.median(take_rows(tolerance, mask))):
        return model, mask
    inliers = np.flatnonzero(mask)
    capped = capped_cylinder(take_rows(points, inliers), tolerance[inliers], np.random.default_rng(_CAPPED_SEED),
                             sensor=sensor)
    if capped is None:
        return model, mask
    # against the sphere fitted to the same points, as the pair is: a round's sphere comes from a sample
    try:
        sphere = fit_sphere(take_rows(points, inliers), init=(model.scalar("center"), float(model.scalar("radius"))))
    except DegenerateGeometryError:
        return model, mask
    sphere_distance = residuals_of(curved_model(sphere), take_rows(points, inliers), np.zeros((len(inliers), 3)))[0][0]
    if capped.cost > _CAPPED_COST_RATIO * truncated_cost(sphere_distance, take_rows(tolerance, inliers)):
        return model, mask
    cylinder = curved_model(CylinderFit(capped.point, capped.axis, capped.radius_m, 0.0))
    if not SHAPE_REGISTRY["cylinder"].radius_ok(cylinder, params) or capped.side.mean() < _CAPPED_SIDE_SHARE:
        return model, mask
    along = (points - capped.point) @ capped.axis
    ends = along[inliers[capped.side]]
    distance, cosine = (r[0] for r in residuals_of(cylinder, points, normals))
    side = (distance <= tolerance) & (along >= ends.min() - tolerance) & (along <= ends.max() + tolerance) & \
        (cosine >= claim_cosine(params))
    side[inliers[capped.side]] = True
    if side.sum() < params.min_inliers:
        return model, mask
    return cylinder, side


def _optimised(model: Model, mask: np.ndarray, points: np.ndarray, normals: np.ndarray, tolerance: np.ndarray,
               params: ExtractionParams, rng: np.random.Generator) -> tuple[Model, np.ndarray]:
    """Local optimisation: refit on the inliers while that explains more of them (a hypothesis
    from a small neighbourhood reaches only part of a noisy surface)."""
    for _ in range(_LOCAL_STEPS):
        fitted = refit(model, take_rows(points, mask), take_rows(normals, mask), rng, max_points=_LOCAL_REFIT_POINTS)
        if fitted is None or not SHAPE_REGISTRY[model.shape].radius_ok(fitted, params):
            break
        refitted_mask = inlier_mask(fitted, points, normals, params, tolerance)[0]
        if refitted_mask.sum() < mask.sum():
            break
        grew = refitted_mask.sum() > mask.sum() * 1.01
        model, mask = fitted, refitted_mask
        if not grew:
            break
    return model, mask


def _searches(points: np.ndarray, normals: np.ndarray, tolerance: np.ndarray,
              params: ExtractionParams) -> dict[str, ShapeSearch]:
    """One search per shape over a segment, sharing one cell index and one array of its points' rows."""
    index = CellIndex.build(points, params.sample_radius_m, params.sample_levels)
    rows = side_by_side(points, normals, tolerance)
    searches = {}
    for name in params.shape_list:
        key = "sphere/four_points" if name == "sphere" and params.sphere_sampler == "four_points" else name
        searches[name] = ShapeSearch(SHAPE_REGISTRY[key], points, normals, index, params, tolerance, rows)
    return searches


def extract_primitives(cloud: Cloud, params: ExtractionParams | None = None, *, frame: WorldFrame | None = None,
                       rng: np.random.Generator | int | None = None) -> Extraction:
    """Planes, cylinders and spheres of a cloud, in a z-up world frame.

    Parameters
    ----------
    cloud : Cloud
        From :func:`wba_rules.input.load_cloud` (metres).
    params : ExtractionParams, optional
        Defaults suit a Kinect-class frame.
    frame : WorldFrame, optional
        Input-to-world transform; by default up is estimated from the dominant plane.
    rng : numpy Generator, int or None
        The same cloud, parameters and int seed give the same primitives.

    Raises
    ------
    CloudError
        Fewer valid points than ``params.tau_min``.
    DegenerateGeometryError
        All points coincide or lie on one line.
    """
    params = params or ExtractionParams()
    seed = int(rng) if isinstance(rng, (int, np.integer)) else None
    rng = as_rng(rng)
    if len(cloud) < params.tau_min:
        raise CloudError(f"only {len(cloud)} valid points, fewer than tau_min = {params.tau_min}", source=cloud.source)
    _check_not_degenerate(cloud.points, cloud.source)
    clock = {"start": time.perf_counter()}
    # an int seed gives the frame its own stream, as `wba extract --seed` does, so that the
    # library and the command line find the same primitives
    frame = frame or world_frame(cloud, up="auto", rng=seed if seed is not None else rng)
    clock["frame"] = time.perf_counter()
    world = frame.apply(cloud.points)
    sensor = frame.apply(cloud.sensor_origin_m[None])[0]
    work = working_cloud(world, sensor, params, depths=cloud.points[:, 2], depth_step_per_m=cloud.depth_step,
                         clock=clock)
    grid, points, normals, noise, tol, level = work.grid, work.points, work.normals, work.noise, work.tolerances, \
        work.level
    # the clustering distances as far as the sampling asks: the values used are the result's parameters
    params, links = linking(params, work, cloud)
    labels = segment_labels(work, params, links.segment)
    clock["segments"] = time.perf_counter()
    primitives: list[Primitive] = []
    skipped: list[SkippedSegment] = []
    pieces: list[Piece] = []
    hypotheses: dict[str, int] = {}
    capped = 0
    voxel_sigma = _voxel_sigma(tol.sigma_m, level)
    # each segment's points from one sort, not one pass over the cloud per segment (LCCP gives thousands)
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(int(labels.max(initial=-1)) + 2))
    for segment in range(int(labels.max(initial=-1)) + 1):  # largest first
        in_segment = order[bounds[segment]:bounds[segment + 1]]
        if len(in_segment) <= params.tau_min:
            continue  # too small to decompose: no round would run
        alive = np.ones(len(in_segment), dtype=bool)
        own = take_rows(points, in_segment), take_rows(normals, in_segment), take_rows(tol.distance_m, in_segment)
        searches = _searches(*own, params) if params.tau_min < len(in_segment) < params.tau_max else {}
        rounds = 0
        while params.tau_min < alive.sum() < params.tau_max and rounds < params.max_rounds:
            rounds += 1
            result = _one_round(alive, searches, *own, params, rng, take_rows(voxel_sigma, in_segment), sensor)
            if result is None:
                break
            model, mask = result
            live = np.flatnonzero(alive)
            if model is None:
                alive[live[mask]] = False
                continue
            pieces += _round_pieces(model, in_segment[live[mask]], points, normals, tol.distance_m, voxel_sigma,
                                   links.cluster, params, rng, int(segment))
            alive[live[mask]] = False
        for name, search in searches.items():
            hypotheses[name] = hypotheses.get(name, 0) + search.draws.total
            capped += search.capped_rounds
        left = int(alive.sum())
        if left >= params.tau_max:
            skipped.append(SkippedSegment(int(segment), left,
                                          f"{left} points left, not fewer than tau_max = {params.tau_max}"))
    clock["ransac"] = time.perf_counter()
    # the noise along each ray, for the debiased fits only
    ray_sigma = noise.along_rays(np.linalg.norm(points - sensor, axis=1)) if params.curved_fit == "debiased" \
        else None
    merged = []
    for group in merge_pieces(pieces, points, normals, params, rng, sensor, tol.distance_m, work.cells):
        largest = pieces[max(group, key=lambda k: len(pieces[k].members))]
        members = np.sort(np.concatenate([pieces[k].members for k in group]))
        # refitted to the whole group before the edge strips are tested against it: a round's model
        # comes from a sample of what the round found, and a face's piece can lean by 15 degrees
        merged.append(Piece(_refitted(largest.model, members, points, normals, params, rng), members,
                            largest.segment))
    kept = absorb_edges(merged, points, params, tol.distance_m, level)
    # the debiased fits model range noise alone: a curved model is fitted there without the points it shares
    # with a plane it touches (wba_rules.perception.contact), which are no range noise; those are looked for only
    # in the curved models fitted orthogonally, since the ones fitted along the rays are never corrected
    fitted_to = fitted_members(kept, points, params, tol.distance_m, level,
                               [not _along_the_rays(params, take_rows(level, piece.members)) for piece in kept]) \
        if ray_sigma is not None else [piece.members for piece in kept]
    final = [replace(piece, model=_final_model(piece.model, piece.members, fit_on, points, normals, sensor,
                                               work.cells, params, rng, ray_sigma, tol.distance_m))
             for piece, fit_on in zip(kept, fitted_to)]
    final = claim_free_points(final, points, normals, params, tol.distance_m, level)
    for piece in final:
        primitives.append(_build_primitive(piece.model, piece.members, points, normals, sensor, work.cells, cloud,
                                           piece.segment, params, tol.sigma_m))
    clock["merge"] = time.perf_counter()
    # Eq. 5 on the working points, seen from the sensor; before the floor shift, which moves them with the rest
    primitives = [replace(p, grasp_points=grasp_points(p, take_rows(points, piece.members), sensor))
                  for p, piece in zip(primitives, final)]
    clock["grasp"] = time.perf_counter()
    if capped:
        warnings.warn(SearchCapWarning(
            f"{cloud.source}: {capped} RANSAC round(s) stopped at max_hypotheses = {params.max_hypotheses} before a "
            f"shape of min_inliers = {params.min_inliers} points could be ruled out at search_confidence "
            f"{params.search_confidence}; raise max_hypotheses to search further"), stacklevel=2)
    if params.origin == "floor" or (params.origin == "auto" and frame.method != "pose"):
        floor = find_floor(primitives, points, tol.distance_m)
        if floor is not None:
            height = plane_height(floor)
            shift = np.array([0.0, 0.0, -height])
            primitives = [translated(p, shift) for p in primitives]
            frame = frame.translated(shift, f"z = 0 at the floor, {-height:.3f} m below the sensor")
            sensor = sensor + shift
    named = tuple(replace(p, id=f"P{k:03d}") for k, p in enumerate(primitives))
    stages = ["start", *STAGES]
    timings = {b: clock[b] - clock[a] for a, b in zip(stages, stages[1:])}
    return Extraction(named, frame, cloud, params, seed, sensor, len(points), tuple(skipped), timings, hypotheses,
                      capped, noise, labels[grid.point_voxel])

