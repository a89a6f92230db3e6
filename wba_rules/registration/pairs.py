"""The motion between two RGB-D frames: candidate starts, Open3D's hybrid RGB-D odometry, and a check.

Open3D's RGB-D odometry (Steinbruecker et al. 2011 for the photometric term, Park et al. 2017
for the hybrid of photometric and geometric terms) converges from a start within a few
centimetres and degrees of the answer. A hand-held sequence like slambook2's moves 35 to 70 cm
and up to 25 degrees between frames, so from the identity it lands in a wrong minimum. Open3D's
own reconstruction system starts such pairs from matched image features; we do the same, with
SIFT keypoints lifted by their depth and a three-point RANSAC (Kabsch), and also try the identity
and the motion of the previous pair (constant velocity).

Each start is refined by the odometry, and the result is judged by what it predicts, not by
the optimiser's cost: the source's pixels moved into the target must land where the target's
depth says there is a surface, within the sensor's noise at that range. The candidate with the
most such pixels wins; too few, and the pair is reported as not registered rather than merged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wba_rules._open3d import _o3d as open3d
from wba_rules.input.depth import Intrinsics
from wba_rules.input.sequence import RGBDFrame

__all__ = ["PairSettings", "PairResult", "register_pair", "depth_agreement", "FrameFeatures", "frame_features"]


@dataclass(frozen=True)
class PairSettings:
    """How two frames are registered.

    Attributes
    ----------
    depth_min_m, depth_max_m : float
        Depths the odometry uses; beyond 6 m a Kinect-class sensor's depth steps exceed 10 cm.
    depth_diff_max_m : float
        Largest depth difference the odometry pairs pixels across.
    min_agreement : float
        Fewest pixels of the source, as a share of those seen by the target, whose depth agrees
        with the target's for the pair to count as registered.
    noise_at_1m_m : float
        Depth noise at 1 m; it grows with the square of the range (Khoshelham and Elberink 2012).
    features : int
        SIFT keypoints per frame.
    ransac_iterations : int
        Three-point hypotheses of the feature start.
    seed : int
        Seed of the RANSAC sampling.
    """

    depth_min_m: float = 0.2
    depth_max_m: float = 6.0
    depth_diff_max_m: float = 0.07
    min_agreement: float = 0.5
    noise_at_1m_m: float = 0.0015
    features: int = 3000
    ransac_iterations: int = 1000
    seed: int = 0


@dataclass(frozen=True)
class PairResult:
    """The motion taking the source frame's points into the target frame's, and how well it holds.

    Attributes
    ----------
    source, target : int
        Frame indices.
    target_from_source : (4, 4) float64 array
    agreement : float
        Share of the source's pixels seen by the target whose depth agrees there.
    overlap : float
        Share of the source's pixels that land inside the target's image with depth.
    start : str
        The start the odometry refined: ``identity``, ``velocity`` or ``features``.
    matches : int
        Feature matches consistent with the feature start (0 without colour).
    information : (6, 6) float64 array
        The odometry's information matrix, for the pose graph.
    """

    source: int
    target: int
    target_from_source: np.ndarray
    agreement: float
    overlap: float
    start: str
    matches: int
    information: np.ndarray

    def registered(self, settings: PairSettings) -> bool:
        return self.agreement >= settings.min_agreement and self.overlap > 0.05


@dataclass(frozen=True)
class FrameFeatures:
    """A frame's SIFT keypoints with depth: their optical-frame points and descriptors."""

    points: np.ndarray       # (K, 3)
    descriptors: np.ndarray  # (K, 128) float32


def _cv2():
    import cv2

    return cv2


def frame_features(frame: RGBDFrame, settings: PairSettings) -> FrameFeatures | None:
    """SIFT keypoints of the frame's colour image that have depth, or None without colour."""
    if frame.color is None:
        return None
    cv2 = _cv2()
    grey = cv2.cvtColor(frame.color, cv2.COLOR_RGB2GRAY)
    # A low contrast threshold: indoor frames are dim, and keypoints without depth are dropped anyway.
    keypoints, descriptors = cv2.SIFT_create(nfeatures=settings.features, contrastThreshold=0.02).detectAndCompute(
        grey, None)
    if descriptors is None or not keypoints:
        return FrameFeatures(np.empty((0, 3)), np.empty((0, 128), np.float32))
    uv = np.array([k.pt for k in keypoints])
    height, width = frame.shape
    u = np.clip(np.round(uv[:, 0]).astype(int), 0, width - 1)
    v = np.clip(np.round(uv[:, 1]).astype(int), 0, height - 1)
    z = frame.depth_m[v, u]
    with np.errstate(invalid="ignore"):
        keep = np.isfinite(z) & (z > settings.depth_min_m) & (z < settings.depth_max_m)
    k = frame.intrinsics
    points = np.stack([(uv[keep, 0] - k.cx) * z[keep] / k.fx, (uv[keep, 1] - k.cy) * z[keep] / k.fy, z[keep]], axis=1)
    return FrameFeatures(points, descriptors[keep])


def kabsch(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The rigid motion (4x4) best taking ``source`` points onto ``target`` points (batched over leading axes)."""
    mean_s, mean_t = source.mean(axis=-2, keepdims=True), target.mean(axis=-2, keepdims=True)
    covariance = np.swapaxes(source - mean_s, -1, -2) @ (target - mean_t)
    u, _, vt = np.linalg.svd(covariance)
    d = np.sign(np.linalg.det(np.swapaxes(vt, -1, -2) @ np.swapaxes(u, -1, -2)))
    fix = np.ones(u.shape[:-2] + (3,))
    fix[..., 2] = np.where(d == 0, 1.0, d)
    rotation = np.swapaxes(vt, -1, -2) @ (fix[..., :, None] * np.swapaxes(u, -1, -2))
    transform = np.zeros(u.shape[:-2] + (4, 4))
    transform[..., :3, :3] = rotation
    transform[..., :3, 3] = mean_t[..., 0, :] - (rotation @ mean_s[..., 0, :, None])[..., 0]
    transform[..., 3, 3] = 1.0
    return transform


def feature_start(source: FrameFeatures, target: FrameFeatures, settings: PairSettings
                  ) -> tuple[np.ndarray | None, int]:
    """A start from matched keypoints: ratio-tested matches, three-point RANSAC, refit on the inliers."""
    if len(source.points) < 3 or len(target.points) < 3:
        return None, 0
    cv2 = _cv2()
    pairs = cv2.BFMatcher(cv2.NORM_L2).knnMatch(source.descriptors, target.descriptors, k=2)
    # Lowe's ratio test keeps matches clearly better than the second best.
    good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < 0.8 * p[1].distance]
    if len(good) < 3:
        return None, 0
    a = source.points[[m.queryIdx for m in good]]
    b = target.points[[m.trainIdx for m in good]]
    rng = np.random.default_rng(settings.seed)
    samples = np.stack([rng.choice(len(a), 3, replace=False) for _ in range(settings.ransac_iterations)])
    motions = kabsch(a[samples], b[samples])
    moved = np.einsum("hij,nj->hni", motions[:, :3, :3], a) + motions[:, None, :3, 3]
    # Keypoint depth is noisier than the surface: 5 cm at the median range of a room.
    inliers = np.linalg.norm(moved - b, axis=2) < 0.05
    best = int(np.argmax(inliers.sum(axis=1)))
    chosen = inliers[best]
    if chosen.sum() < 4:
        return None, int(chosen.sum())
    return kabsch(a[chosen], b[chosen]), int(chosen.sum())


def depth_agreement(source: RGBDFrame, target: RGBDFrame, target_from_source: np.ndarray, settings: PairSettings,
                    stride: int = 4) -> tuple[float, float]:
    """(agreement, overlap): how many source pixels moved into the target land on the target's surface.

    A pixel agrees when its predicted depth is within three times the noise at that range (and
    at least 2 cm) of the target's measured depth there and, when both frames have colour, its
    intensity matches the target's within ``_INTENSITY_TOLERANCE`` after the two images' median
    difference (an exposure change) is taken out. Depth alone is fooled by look-alike geometry:
    one corner of a room fits another. Every ``stride``-th pixel is used.
    """
    depth = source.depth_m[::stride, ::stride]
    v, u = np.nonzero(np.isfinite(depth) & (depth > settings.depth_min_m) & (depth < settings.depth_max_m))
    if not len(v):
        return 0.0, 0.0
    z = depth[v, u]
    k = source.intrinsics
    points = np.stack([(u * stride - k.cx) * z / k.fx, (v * stride - k.cy) * z / k.fy, z], axis=1)
    moved = points @ target_from_source[:3, :3].T + target_from_source[:3, 3]
    t = target.intrinsics
    height, width = target.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        pu = np.round(moved[:, 0] * t.fx / moved[:, 2] + t.cx)
        pv = np.round(moved[:, 1] * t.fy / moved[:, 2] + t.cy)
    inside = (moved[:, 2] > 0) & (pu >= 0) & (pu < width) & (pv >= 0) & (pv < height)
    rows, cols = pv[inside].astype(int), pu[inside].astype(int)
    measured = np.full(len(moved), np.nan)
    measured[inside] = target.depth_m[rows, cols]
    seen = inside & np.isfinite(measured)
    if not seen.any():
        return 0.0, 0.0
    tolerance = np.maximum(0.02, 3.0 * settings.noise_at_1m_m * moved[seen, 2] ** 2)
    agree = np.abs(measured[seen] - moved[seen, 2]) < tolerance
    if source.color is not None and target.color is not None and agree.any():
        here = _intensity(source.color[::stride, ::stride][v, u])
        there = np.full(len(moved), np.nan)
        there[inside] = _intensity(target.color[rows, cols])
        difference = there[seen] - here[seen]
        difference -= np.median(difference[agree])
        agree &= np.abs(difference) < _INTENSITY_TOLERANCE
    return float(agree.mean()), float(seen.sum() / len(moved))


# Intensity in [0, 1]; a pixel and its match differ by sensor noise and shading, well under this.
_INTENSITY_TOLERANCE = 0.1


def _intensity(rgb: np.ndarray) -> np.ndarray:
    return rgb.astype(np.float64) @ np.array([0.299, 0.587, 0.114]) / 255.0


def to_open3d_rgbd(frame: RGBDFrame):
    """The frame as an Open3D RGBDImage (intensity from the colour, or flat grey without)."""
    o3d = open3d()
    depth = np.nan_to_num(frame.depth_m, nan=0.0).astype(np.float32)
    color = frame.color if frame.color is not None else np.full(frame.shape + (3,), 128, np.uint8)
    return o3d.geometry.RGBDImage.create_from_color_and_depth(
        o3d.geometry.Image(np.ascontiguousarray(color)), o3d.geometry.Image(depth), depth_scale=1.0,
        depth_trunc=1e6, convert_rgb_to_intensity=True)


def pinhole(intrinsics: Intrinsics, shape: tuple[int, int]):
    o3d = open3d()
    return o3d.camera.PinholeCameraIntrinsic(shape[1], shape[0], intrinsics.fx, intrinsics.fy, intrinsics.cx,
                                             intrinsics.cy)


def register_pair(frames: list[RGBDFrame], source: int, target: int, settings: PairSettings, *,
                  images: dict | None = None, features: dict | None = None,
                  velocity: np.ndarray | None = None) -> PairResult:
    """Register frame ``source`` to frame ``target``: the best of the refined starts, with its agreement.

    ``images`` and ``features`` cache each frame's Open3D image and keypoints across pairs.
    """
    o3d = open3d()
    images = {} if images is None else images
    features = {} if features is None else features
    for index in (source, target):
        if index not in images:
            images[index] = to_open3d_rgbd(frames[index])
        if index not in features:
            features[index] = frame_features(frames[index], settings)
    starts = {"identity": np.eye(4)}
    if velocity is not None:
        starts["velocity"] = velocity
    matches = 0
    if features[source] is not None and features[target] is not None:
        start, matches = feature_start(features[source], features[target], settings)
        if start is not None:
            starts["features"] = start
    option = o3d.pipelines.odometry.OdometryOption(depth_diff_max=settings.depth_diff_max_m,
                                                   depth_min=settings.depth_min_m, depth_max=settings.depth_max_m)
    # Without colour the intensity is flat grey: the photometric term has no gradient and the
    # geometric term alone moves the frame.
    jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()
    camera = pinhole(frames[source].intrinsics, frames[source].shape)

    def judged(label, transform, information):
        agreement, overlap = depth_agreement(frames[source], frames[target], transform, settings)
        return agreement * overlap, PairResult(source, target, transform, agreement, overlap, label, matches,
                                               information)

    # The odometry is most of the cost: refine the start that already agrees best, and the others
    # only when that one does not end registered.
    ranked = sorted((judged(name, start, np.eye(6)) for name, start in starts.items()), key=lambda c: -c[0])
    best = ranked[0]
    for _, start in ranked:
        ok, motion, information = o3d.pipelines.odometry.compute_rgbd_odometry(
            images[source], images[target], camera, start.target_from_source, jacobian, option)
        if ok:
            refined = judged(start.start, np.asarray(motion), np.asarray(information))
            if refined[0] > best[0]:
                best = refined
        if best[1].registered(settings):
            break
    return best[1]
