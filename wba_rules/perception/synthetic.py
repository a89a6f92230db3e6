"""Synthetic scenes with ground truth, for tests and benchmarks.

A scene is what one depth sensor sees. :func:`make_scene` samples the surfaces that face the
sensor (single view) with Gaussian noise, clutter blobs and uniform outliers;
:func:`make_room` ray casts a whole room from a pinhole depth camera, one ray per pixel, so
occlusion is real. Every point carries the label of the ground-truth primitive it was
sampled from (-1 for clutter, outliers and surfaces that are not truths).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Callable

import numpy as np

from wba_rules.errors import ParameterError
from wba_rules.params import as_rng
from wba_rules.perception.fitting import orthonormal_basis

__all__ = ["GroundTruth", "Scene", "PinholeCamera", "KINECT", "NOISE_MODELS", "plane_patch", "cylinder_surface",
           "sphere_surface", "make_scene", "scaled_scene", "make_room", "points_in_camera"]


@dataclass(frozen=True)
class GroundTruth:
    """One true primitive: its type and model (``normal``/``offset``, ``point``/``axis``/``radius``,
    ``center``/``radius``), in metres.

    A plane of :func:`make_room` also has its finite rectangle in the model: ``center`` (3,)
    and ``half_edges`` (2, 3), whose rows are the half edge vectors, so the rectangle is
    ``center + a * half_edges[0] + b * half_edges[1]`` for ``|a|, |b| <= 1``. ``name`` says
    what the truth is ("floor", "box top", "mug", ...); empty for :func:`make_scene`.
    """

    type: str
    model: dict
    name: str = ""


@dataclass(frozen=True, eq=False)
class Scene:
    """Points with their ground truth.

    Attributes
    ----------
    points : (N, 3) float64 array
        Metres, world frame (z up).
    labels : (N,) int array
        Index into ``truths``, -1 for clutter, outliers and surfaces that are not truths.
    truths : tuple of GroundTruth
    sensor : (3,) float64 array
        The sensor position in the world frame.
    world_from_camera : (4, 4) float64 array or None
        Camera-to-world rigid transform (optical frame: x right, y down, z forward), for
        :func:`make_room`; None for scenes that were not seen through a camera.
    pixels : (N,) int64 array or None
        The pixel ``row * width + col`` each point was seen in (:func:`make_room`), else None.
    image_shape : (height, width) or None
    parts : tuple of GroundTruth
        Surfaces that are there but are not truths (:func:`make_room`): the cylinders' ends,
        and the faces hit by too few rays to be a truth. A primitive fitted to one is neither
        a found truth nor an error (see :func:`~wba_rules.perception.evaluation.match_primitives`).
    part_labels : (N,) int array or None
        Index into ``parts`` of each point, -1 for the points of truths (and of clutter and
        outliers); None when the scene has no parts.
    """

    points: np.ndarray
    labels: np.ndarray
    truths: tuple[GroundTruth, ...]
    sensor: np.ndarray
    world_from_camera: np.ndarray | None = None
    pixels: np.ndarray | None = None
    image_shape: tuple[int, int] | None = None
    parts: tuple[GroundTruth, ...] = ()
    part_labels: np.ndarray | None = None


def _facing(points: np.ndarray, normals: np.ndarray, sensor: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", normals, sensor - points) > 0


def plane_patch(rng: np.random.Generator, center, normal, size_m: tuple[float, float], spacing_m: float,
                noise_m: float) -> tuple[np.ndarray, GroundTruth]:
    """A rectangle of ``size_m`` on the plane through ``center`` with unit ``normal``."""
    center, normal = np.asarray(center, float), np.asarray(normal, float) / np.linalg.norm(normal)
    e1, e2 = orthonormal_basis(normal)
    count = max(3, int(size_m[0] * size_m[1] / spacing_m**2))
    uv = rng.uniform(-0.5, 0.5, size=(count, 2)) * size_m
    points = center + uv[:, :1] * e1 + uv[:, 1:] * e2 + rng.normal(0, noise_m, (count, 1)) * normal
    return points, GroundTruth("plane", {"normal": normal, "offset": -float(normal @ center)})


def cylinder_surface(rng: np.random.Generator, base, axis, radius_m: float, length_m: float, spacing_m: float,
                     noise_m: float, sensor) -> tuple[np.ndarray, GroundTruth]:
    """The half of a cylinder's side that faces ``sensor``."""
    base, axis = np.asarray(base, float), np.asarray(axis, float) / np.linalg.norm(axis)
    e1, e2 = orthonormal_basis(axis)
    count = max(5, int(2 * np.pi * radius_m * length_m / spacing_m**2))
    theta = rng.uniform(0, 2 * np.pi, count)
    t = rng.uniform(0, length_m, count)
    radial = np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2
    points = base + t[:, None] * axis + (radius_m + rng.normal(0, noise_m, count))[:, None] * radial
    visible = _facing(points, radial, np.asarray(sensor, float))
    middle = base + axis * length_m / 2
    return points[visible], GroundTruth("cylinder", {"point": middle, "axis": axis, "radius": radius_m,
                                                     "length": length_m})


def sphere_surface(rng: np.random.Generator, center, radius_m: float, spacing_m: float, noise_m: float,
                   sensor) -> tuple[np.ndarray, GroundTruth]:
    """The cap of a sphere that faces ``sensor``."""
    center = np.asarray(center, float)
    count = max(4, int(4 * np.pi * radius_m**2 / spacing_m**2))
    direction = rng.normal(size=(count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    points = center + (radius_m + rng.normal(0, noise_m, count))[:, None] * direction
    visible = _facing(points, direction, np.asarray(sensor, float))
    return points[visible], GroundTruth("sphere", {"center": center, "radius": radius_m})


def make_scene(rng: np.random.Generator | int | None = 0, *, noise_m: float = 0.002, spacing_m: float = 0.005,
               clutter_blobs: int = 4, outlier_fraction: float = 0.01) -> Scene:
    """A room corner seen from a head camera: floor, wall, a table top, two upright
    cylinders (a bin, a bottle), a horizontal rail, and two balls; with clutter and outliers.

    Sizes and poses are jittered by ``rng``; objects do not overlap. The noise (``noise_m``)
    moves each point along its surface's normal, not along the ray to the sensor as a depth
    sensor's does (:func:`make_room`): extract its primitives with ``curved_fit="orthogonal"``,
    the fit whose measurement model that is.
    """
    rng = np.random.default_rng(rng)
    sensor = np.array([0.0, 0.0, 1.4])
    parts: list[np.ndarray] = []
    truths: list[GroundTruth] = []

    def add(sample: tuple[np.ndarray, GroundTruth]) -> None:
        parts.append(sample[0])
        truths.append(sample[1])

    jitter = lambda scale: rng.uniform(-scale, scale)  # noqa: E731
    add(plane_patch(rng, [0, 1.4, 0], [0, 0, 1], (1.8, 1.6), spacing_m, noise_m))                      # floor
    add(plane_patch(rng, [0, 2.25, 0.6], [0, -1, 0], (1.8, 1.1), spacing_m, noise_m))                  # wall
    tilt = np.array([jitter(0.05), jitter(0.05), 1.0])
    add(plane_patch(rng, [-0.45, 1.0, 0.7 + jitter(0.05)], tilt, (0.5, 0.4), spacing_m, noise_m))        # table top
    add(cylinder_surface(rng, [0.45 + jitter(0.05), 1.0, 0.0], [0, 0, 1], rng.uniform(0.10, 0.16),
                         rng.uniform(0.35, 0.5), spacing_m, noise_m, sensor))                          # bin
    add(cylinder_surface(rng, [0.05, 1.7, 0.0], [jitter(0.05), jitter(0.05), 1], rng.uniform(0.03, 0.05),
                         rng.uniform(0.2, 0.3), spacing_m, noise_m, sensor))                           # bottle
    add(cylinder_surface(rng, [-0.7, 2.1, 0.9 + jitter(0.05)], [1, jitter(0.05), 0], rng.uniform(0.02, 0.035),
                         1.2, spacing_m, noise_m, sensor))                                             # rail
    for x, y in ((-0.35, 1.9), (0.5, 1.75)):
        radius = rng.uniform(0.06, 0.12)
        add(sphere_surface(rng, [x + jitter(0.03), y, radius + 0.005], radius, spacing_m, noise_m, sensor))  # ball
    labels = [np.full(len(p), k) for k, p in enumerate(parts)]
    for _ in range(clutter_blobs):
        blob = rng.normal(0, 0.02, size=(200, 3)) + [rng.uniform(-0.8, 0.8), rng.uniform(0.7, 2.0), 0.03]
        parts.append(blob)
        labels.append(np.full(len(blob), -1))
    inliers = sum(len(p) for p in parts)
    outliers = rng.uniform([-0.9, 0.5, 0.0], [0.9, 2.3, 1.3], size=(int(outlier_fraction * inliers), 3))
    parts.append(outliers)
    labels.append(np.full(len(outliers), -1))
    return Scene(np.vstack(parts), np.concatenate(labels), tuple(truths), sensor)


def scaled_scene(rng: np.random.Generator | int | None, points_target: int, **kwargs) -> Scene:
    """A scene from :func:`make_scene` with about ``points_target`` points (the sampling
    density is changed, the geometry is not)."""
    base = make_scene(rng, **kwargs)
    spacing = kwargs.get("spacing_m", 0.005) * np.sqrt(len(base.points) / points_target)
    return make_scene(rng, **{**kwargs, "spacing_m": spacing})


# --------------------------------------------------------------------------- rooms, ray cast


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole depth camera: image size, focal lengths and principal point, in pixels."""

    width: int = 640
    height: int = 480
    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5

    def rays(self) -> np.ndarray:
        """Unit ray directions in the optical frame (x right, y down, z forward), one per pixel in
        row-major order (pixel ``row * width + col``); ``(height * width, 3)``."""
        rows, cols = np.divmod(np.arange(self.height * self.width), self.width)
        directions = np.column_stack([(cols - self.cx) / self.fx, (rows - self.cy) / self.fy,
                                      np.ones(len(rows))])
        return directions / np.linalg.norm(directions, axis=1, keepdims=True)


KINECT = PinholeCamera()  # the 640x480 depth image of a Kinect, with the OpenNI / PCL default intrinsics

NOISE_MODELS = ("constant", "quadratic")

# The room: a 4 x 3 m floor (x in [-2, 2], y in [0, 3]) with walls along its far side
# (y = 3) and its left side (x = -2); the other two sides are open.
_ROOM_HALF_M = np.array([2.0, 1.5])
_WALL_HEIGHT_M = 2.5
_MIN_RANGE_M = 1e-6  # a ray's hits nearer than this to the camera do not count

_Hit = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class _Surface:
    name: str
    hit: _Hit            # (origin (3,), unit directions (P, 3)) -> (P,) range to the hit, inf where missed
    truth: GroundTruth | None  # None for an occluder that is never a truth
    part: GroundTruth | None = None  # an occluder's own shape: a part of an object, not scored


def _in_front(t: np.ndarray, keep: np.ndarray) -> np.ndarray:
    return np.where(keep & (t > _MIN_RANGE_M), t, np.inf)


def _hit_rectangle(origin: np.ndarray, directions: np.ndarray, *, center: np.ndarray,
                   half_edges: np.ndarray) -> np.ndarray:
    normal = np.cross(half_edges[0], half_edges[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((center - origin) @ normal) / (directions @ normal)
        local = (origin - center + t[:, None] * directions) @ half_edges.T / np.sum(half_edges**2, axis=1)
        inside = np.all(np.abs(local) <= 1.0, axis=1)
    return _in_front(t, np.isfinite(t) & inside)


def _hit_disk(origin: np.ndarray, directions: np.ndarray, *, center: np.ndarray, normal: np.ndarray,
              radius: float) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((center - origin) @ normal) / (directions @ normal)
        offset = origin - center + t[:, None] * directions
        inside = np.einsum("ij,ij->i", offset, offset) <= radius**2
    return _in_front(t, np.isfinite(t) & inside)


def _hit_cylinder(origin: np.ndarray, directions: np.ndarray, *, middle: np.ndarray, axis: np.ndarray,
                  radius: float, length: float) -> np.ndarray:
    """Where each ray enters the side of a finite cylinder (the camera is outside every solid)."""
    offset = origin - middle
    along = directions @ axis
    across = directions - along[:, None] * axis
    offset_across = offset - (offset @ axis) * axis
    a = np.einsum("ij,ij->i", across, across)
    half_b = across @ offset_across
    discriminant = half_b**2 - a * (offset_across @ offset_across - radius**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-half_b - np.sqrt(discriminant)) / a
        within = np.abs(offset @ axis + t * along) <= length / 2
    return _in_front(t, (discriminant >= 0) & (a > 1e-12) & within)


def _hit_sphere(origin: np.ndarray, directions: np.ndarray, *, center: np.ndarray, radius: float) -> np.ndarray:
    offset = origin - center
    half_b = directions @ offset
    discriminant = half_b**2 - (offset @ offset - radius**2)
    with np.errstate(invalid="ignore"):
        t = -half_b - np.sqrt(discriminant)
    return _in_front(t, discriminant >= 0)


def _rectangle(name: str, center, half_edges, normal) -> _Surface:
    """A plane truth: the rectangle ``center + a * half_edges[0] + b * half_edges[1]``, ``|a|, |b| <= 1``."""
    center, half_edges, normal = (np.asarray(v, dtype=np.float64) for v in (center, half_edges, normal))
    model = {"normal": normal, "offset": -float(normal @ center), "center": center, "half_edges": half_edges}
    return _Surface(name, partial(_hit_rectangle, center=center, half_edges=half_edges),
                    GroundTruth("plane", model, name))


def _cylinder(name: str, middle, axis, radius: float, length: float, caps: tuple[int, ...]) -> list[_Surface]:
    """A closed cylinder: its side, a truth, and the end caps listed (+1 top, -1 bottom), never truths."""
    middle, axis = np.asarray(middle, dtype=np.float64), np.asarray(axis, dtype=np.float64)
    model = {"point": middle, "axis": axis, "radius": radius, "length": length}
    surfaces = [_Surface(name, partial(_hit_cylinder, middle=middle, axis=axis, radius=radius, length=length),
                         GroundTruth("cylinder", model, name))]
    for end in caps:
        center = middle + end * axis * length / 2
        cap = partial(_hit_disk, center=center, normal=axis, radius=radius)
        disk = GroundTruth("plane", {"normal": axis, "offset": -float(axis @ center), "center": center,
                                     "radius": radius}, f"{name} end {end:+d}")
        surfaces.append(_Surface(f"{name} end {end:+d}", cap, None, disk))
    return surfaces


def _look_at(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera-to-world pose of a level camera (no roll) at ``position`` looking at ``target``; (4, 4)."""
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([right, np.cross(forward, right), forward])
    pose[:3, 3] = position
    return pose


def _room_layout(rng: np.random.Generator) -> tuple[np.ndarray, list[_Surface]]:
    """The camera pose and the surfaces of a jittered room (fixed number of draws from ``rng``)."""
    u = rng.uniform
    camera = np.array([1.1 + u(-0.15, 0.15), 0.2 + u(-0.1, 0.1), 1.5 + u(-0.05, 0.05)])
    target = np.array([-0.4 + u(-0.2, 0.2), 2.1 + u(-0.2, 0.2), 0.3 + u(-0.1, 0.1)])
    z = np.array([0.0, 0.0, 1.0])
    half_x, half_y = _ROOM_HALF_M
    surfaces = [_rectangle("floor", [0, half_y, 0], [[half_x, 0, 0], [0, half_y, 0]], z),
                _rectangle("back wall", [0, 2 * half_y, _WALL_HEIGHT_M / 2],
                           [[half_x, 0, 0], [0, 0, _WALL_HEIGHT_M / 2]], [0, -1, 0]),
                _rectangle("side wall", [-half_x, half_y, _WALL_HEIGHT_M / 2],
                           [[0, half_y, 0], [0, 0, _WALL_HEIGHT_M / 2]], [1, 0, 0])]
    # The box stands on the floor; ex, ey are its horizontal axes.
    size = np.array([u(0.5, 0.7), u(0.35, 0.5), u(0.35, 0.5)])
    yaw = np.radians(u(-15, 15))
    ex, ey = np.array([np.cos(yaw), np.sin(yaw), 0.0]), np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    base = np.array([-0.6 + u(-0.1, 0.1), 2.0 + u(-0.1, 0.1), 0.0])
    half = size / 2
    top = base + size[2] * z
    surfaces.append(_rectangle("box top", top, [half[0] * ex, half[1] * ey], z))
    # each side: its outward normal, its distance from the box's axis, and its horizontal half edge
    for name, normal, depth, across in (("box front", -ey, half[1], half[0] * ex),
                                        ("box back", ey, half[1], half[0] * ex),
                                        ("box right", ex, half[0], half[1] * ey),
                                        ("box left", -ex, half[0], half[1] * ey)):
        surfaces.append(_rectangle(name, base + depth * normal + half[2] * z, [across, half[2] * z], normal))
    # The mug stands on the box top, its bottom on the box; its top disk (rim and contents) is no truth.
    mug_radius, mug_height = u(0.035, 0.05), u(0.08, 0.12)
    slack = half[:2] - mug_radius - 0.05  # the mug stays 5 cm inside the top's edges
    mug_foot = top + u(-slack[0], slack[0]) * ex + u(-slack[1], slack[1]) * ey
    surfaces += _cylinder("mug", mug_foot + mug_height / 2 * z, z, mug_radius, mug_height, (1,))
    # The pipe lies on the floor along the box's front face, touching both.
    pipe_radius, pipe_length = u(0.05, 0.08), u(0.9, 1.3)
    pipe_middle = base + u(0.0, 0.2) * ex - (half[1] + pipe_radius) * ey + pipe_radius * z
    surfaces += _cylinder("pipe", pipe_middle, ex, pipe_radius, pipe_length, (1, -1))
    # The pole stands on the floor; the ball rests on the floor against it.
    pole_radius, pole_height = u(0.03, 0.05), u(1.8, 2.2)
    pole_foot = np.array([0.5 + u(-0.1, 0.1), 2.6 + u(-0.1, 0.1), 0.0])
    surfaces += _cylinder("pole", pole_foot + pole_height / 2 * z, z, pole_radius, pole_height, (1,))
    ball_radius, bearing = u(0.10, 0.15), np.radians(u(-140, -100))
    ball_center = pole_foot + (ball_radius + pole_radius) * np.array([np.cos(bearing), np.sin(bearing), 0.0])
    ball_center[2] = ball_radius
    surfaces.append(_Surface("ball", partial(_hit_sphere, center=ball_center, radius=ball_radius),
                             GroundTruth("sphere", {"center": ball_center, "radius": ball_radius}, "ball")))
    return _look_at(camera, target), surfaces


def _check_room_args(noise_m: float, noise_model: str, reference_range_m: float, max_depth_m: float | None,
                     min_truth_points: int, depth_step_per_m: float) -> None:
    def bad(name: str, expected: str, value) -> ParameterError:
        return ParameterError(f"The {name!r} parameter of make_room must be {expected}. Got {value!r} instead.",
                              source=name)

    if not (np.isfinite(noise_m) and noise_m >= 0):
        raise bad("noise_m", "a finite float >= 0", noise_m)
    if noise_model not in NOISE_MODELS:
        raise bad("noise_model", "one of " + ", ".join(map(repr, NOISE_MODELS)), noise_model)
    if not (np.isfinite(reference_range_m) and reference_range_m > 0):
        raise bad("reference_range_m", "a finite float > 0", reference_range_m)
    if max_depth_m is not None and not (np.isfinite(max_depth_m) and max_depth_m > 0):
        raise bad("max_depth_m", "None or a finite float > 0", max_depth_m)
    if isinstance(min_truth_points, bool) or not isinstance(min_truth_points, (int, np.integer)) \
            or min_truth_points < 1:
        raise bad("min_truth_points", "an int >= 1", min_truth_points)
    if not (np.isfinite(depth_step_per_m) and 0 <= depth_step_per_m < 0.1):
        raise bad("depth_step_per_m", "a finite float in [0, 0.1)", depth_step_per_m)


def make_room(rng: np.random.Generator | int | None = 0, *, noise_m: float = 0.005, noise_model: str = "constant",
              reference_range_m: float = 2.0, max_depth_m: float | None = 4.0, camera: PinholeCamera = KINECT,
              min_truth_points: int = 100, depth_step_per_m: float = 0.0) -> Scene:
    """A room seen by one depth camera, ray cast: one ray per pixel, each to its nearest surface.

    A 4 x 3 m floor (z = 0, x in [-2, 2], y in [0, 3]) with two 2.5 m walls (y = 3 and
    x = -2), a box standing on the floor, a pipe lying on the floor against the box's front
    face, a pole standing on the floor with a ball resting against it, and a mug standing on
    the box. The camera is about 1.5 m above the floor, near the open corner (x = 2, y = 0),
    looks into the room toward the box and is pitched down by 20-30 degrees, with no roll.
    Poses and sizes are jittered by ``rng``. Every surface is analytic (rectangles, finite
    cylinders, a sphere), so occlusion is exact; the hits are computed for all pixels at once.

    Parameters
    ----------
    rng : numpy Generator, int seed >= 0 or None
        The same seed gives the same room, the same camera and the same noise.
    noise_m : float, default 0.005
        Standard deviation of the range noise, in metres (at ``reference_range_m`` for the
        quadratic model). Zero puts every point exactly on its surface.
    noise_model : {"constant", "quadratic"}
        How the noise depends on the range r (distance from the camera along the ray):
        ``"constant"``: sigma(r) = noise_m; ``"quadratic"``: sigma(r) = noise_m * (r /
        reference_range_m) ** 2. The quadratic model is the one Khoshelham and Elberink (2012,
        Sensors 12, 1437) derive and measure for the Kinect: depth from disparity has
        sigma_Z = (m / (f b)) Z**2 sigma_d, growing with the square of the depth Z to about
        4 cm at 5 m. That is sigma(r) = 1.6 mm * (r / 1 m) ** 2, or ``noise_m=0.0064`` at the
        default 2 m reference. Here r (range) stands for their Z (depth): within this
        camera's field of view r is at most 1.26 Z.
    reference_range_m : float, default 2.0
        The range at which the quadratic model's sigma is ``noise_m``.
    max_depth_m : float or None, default 4.0
        Surfaces deeper than this (true depth along the optical axis) give no return: the far
        end of a Kinect's default depth mode (0.8-4 m). None: no limit. From the default
        viewpoint the room's far corner is 4.3-4.6 m away, so a few percent of the pixels,
        on the walls, have no point.
    camera : PinholeCamera, default KINECT
        640x480 pixels, fx = fy = 525, cx = 319.5, cy = 239.5.
    min_truth_points : int, default 100
        A surface hit by fewer rays is not a truth (its points are labelled -1, and it is one
        of the scene's ``parts``): a box face seen edge-on, or one that is hidden, is not
        something an extractor could find.
    depth_step_per_m : float, default 0.0
        Quantise the measured depth as a disparity sensor does: depth is ``1 / (k q)`` for
        integers k (disparity in steps of q), so consecutive depths lie ``q z^2`` apart (the
        Kinect's is about 2.8e-3 per metre: 7 cm at 5 m, Khoshelham and Elberink 2012). Each
        point keeps its pixel's ray and takes the quantised depth (the z of the camera frame)
        of its noisy measurement. 0: no quantisation.

    Returns
    -------
    Scene
        ``points`` in the world frame (z up, floor at z = 0) in pixel order, one per pixel
        that hit a surface within ``max_depth_m`` (about 300k of the 307k); ``labels`` and
        ``truths``; ``sensor`` the camera's position; ``world_from_camera`` its pose (see
        :func:`points_in_camera`); ``pixels`` the pixel of each point; ``image_shape``
        (height, width).

    Notes
    -----
    Truths, in this order when seen (``GroundTruth.name``): the floor, the back and the side
    wall, each box face hit (top, front, back, right, left: each its own plane), the mug,
    the pipe, the pole (cylinders), and the ball (sphere). From the default viewpoint that
    is 10 truths: 3 box faces.

    The cylinders are closed solids: the pipe's two ends, the pole's top and the mug's top
    disk (standing for its rim and contents) are there and occlude, but their points are
    labelled -1 and they are not truths (each is a plane of ``parts``, its disk's ``center``
    and ``radius`` in its model). They are parts of the objects, not primitives the
    scene is about: a pipe is one cylinder to grasp, not a cylinder and two disks, and a
    mug's rim is not a surface to put things on. They are also small: from the default
    viewpoints the pipe's near end gets 150-600 points and the mug's top 50-130, against
    thousands for every truth but the mug (250-500). They are the scene's ``parts``, with
    the faces hit by too few rays: a primitive fitted to one is neither a found truth nor an
    error. Cylinder ends that rest on a surface (the
    pole's and the mug's bottoms) can never be seen and are left out, as is the box's bottom.

    Noise moves each point along its ray (the range is measured, the direction is the
    pixel's), then the depth is quantised when ``depth_step_per_m`` is given. No outliers or
    mixed pixels are simulated.
    """
    _check_room_args(noise_m, noise_model, reference_range_m, max_depth_m, min_truth_points, depth_step_per_m)
    rng = as_rng(rng, "rng")
    world_from_camera, surfaces = _room_layout(rng)
    origin = world_from_camera[:3, 3]
    rays = camera.rays()
    directions = rays @ world_from_camera[:3, :3].T
    ranges = np.stack([surface.hit(origin, directions) for surface in surfaces])
    nearest = np.argmin(ranges, axis=0)
    depth = ranges[nearest, np.arange(len(directions))] * rays[:, 2]
    pixels = np.flatnonzero(depth <= (np.inf if max_depth_m is None else max_depth_m))
    nearest, distance = nearest[pixels], ranges[nearest[pixels], pixels]
    counts = np.bincount(nearest, minlength=len(surfaces))
    truths: list[GroundTruth] = []
    parts: list[GroundTruth] = []
    surface_label, surface_part = np.full(len(surfaces), -1), np.full(len(surfaces), -1)
    for k, surface in enumerate(surfaces):
        if surface.truth is not None and counts[k] >= min_truth_points:
            surface_label[k] = len(truths)
            truths.append(surface.truth)
        elif counts[k] and (surface.truth or surface.part) is not None:
            surface_part[k] = len(parts)
            parts.append(surface.truth or surface.part)
    sigma = noise_m if noise_model == "constant" else noise_m * (distance / reference_range_m) ** 2
    measured = distance + rng.standard_normal(len(distance)) * sigma
    if depth_step_per_m > 0:
        z_per_range = rays[pixels, 2]
        disparity = np.maximum(np.round(1.0 / (measured * z_per_range * depth_step_per_m)), 1.0)
        measured = 1.0 / (disparity * depth_step_per_m) / z_per_range
    points = origin + measured[:, None] * directions[pixels]
    return Scene(points, surface_label[nearest], tuple(truths), origin.copy(), world_from_camera,
                 pixels.astype(np.int64), (camera.height, camera.width), tuple(parts), surface_part[nearest])


def points_in_camera(scene: Scene) -> np.ndarray:
    """The scene's points in its camera's optical frame (x right, y down, z forward); ``(N, 3)``.

    Users bring clouds in the camera's frame: ``cloud_from_array(points_in_camera(scene))``
    with ``world_frame(cloud, pose=scene.world_from_camera)`` is that case, with the pose known.

    Raises
    ------
    ParameterError
        The scene has no camera pose (only :func:`make_room` gives one).
    """
    if scene.world_from_camera is None:
        raise ParameterError("the scene has no camera pose (make_room gives one)", source="scene")
    rotation, position = scene.world_from_camera[:3, :3], scene.world_from_camera[:3, 3]
    return (scene.points - position) @ rotation
