"""RGB-D frames of a textured box room, rendered in closed form: ground truth for registration tests.

The room is the inside of an axis-aligned box (world frame, z up) with a block standing on its
floor. Every surface is tiled with squares of random colour (SIFT finds their corners), and each
pixel's depth is the exact distance along the optical axis to the first surface its ray meets.
Nothing here uses the code under test: poses are chosen, not estimated.
"""

from __future__ import annotations

import numpy as np

from wba_rules.input.depth import Intrinsics
from wba_rules.input.sequence import RGBDFrame

INTRINSICS = Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
ROOM = (np.array([-2.5, -2.0, 0.0]), np.array([2.5, 2.0, 2.6]))
BLOCK = (np.array([-0.4, 0.6, 0.0]), np.array([0.4, 1.2, 0.75]))
_TILE_M = 0.12


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """The optical-to-world pose of a camera at ``eye`` looking at ``target`` (x right, y down, z forward)."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([right, down, forward])
    pose[:3, 3] = eye
    return pose


def _colour(face: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    i, j = np.floor(a / _TILE_M).astype(np.int64), np.floor(b / _TILE_M).astype(np.int64)
    key = (i * 73856093) ^ (j * 19349663) ^ (face.astype(np.int64) * 83492791)
    return np.stack([(key >> shift) % 200 + 40 for shift in (3, 11, 19)], axis=-1).astype(np.uint8)


def _box_entry(origin, directions, low, high):
    """Distance to the first entry into a closed box from outside (inf where missed), and the face axis."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (low - origin) / directions
        t2 = (high - origin) / directions
    near = np.minimum(t1, t2)
    far = np.maximum(t1, t2)
    t_near = np.nanmax(near, axis=1)
    t_far = np.nanmin(far, axis=1)
    hit = (t_near <= t_far) & (t_near > 0)
    return np.where(hit, t_near, np.inf), np.nanargmax(near, axis=1)


def render(pose: np.ndarray, *, noise_at_1m_m: float = 0.0, rng: np.random.Generator | None = None,
           intrinsics: Intrinsics = INTRINSICS, source: str = "room") -> RGBDFrame:
    """The frame a camera at ``pose`` (optical to world) sees, depth noise ``noise_at_1m_m * z^2``."""
    height, width = intrinsics.height, intrinsics.width
    v, u = np.indices((height, width), dtype=np.float64)
    rays = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy,
                     np.ones_like(u)], axis=-1).reshape(-1, 3)
    directions = rays @ pose[:3, :3].T  # optical z = 1: the ray parameter is the depth
    origin = pose[:3, 3]
    low, high = ROOM
    with np.errstate(divide="ignore", invalid="ignore"):
        exits = np.where(directions > 0, (high - origin) / directions, (low - origin) / directions)
    exits[~np.isfinite(exits) | (exits <= 0)] = np.inf
    t_room = exits.min(axis=1)
    face_room = exits.argmin(axis=1)
    t_block, face_block = _box_entry(origin, directions, *BLOCK)
    on_block = t_block < t_room
    t = np.where(on_block, t_block, t_room)
    face = np.where(on_block, face_block + 3, face_room)
    points = origin + t[:, None] * directions
    axis = face % 3
    other = np.stack([points[np.arange(len(points)), (axis + 1) % 3], points[np.arange(len(points)), (axis + 2) % 3]])
    colour = _colour(face, other[0], other[1])
    depth = t.reshape(height, width)
    if noise_at_1m_m:
        rng = rng or np.random.default_rng(0)
        depth = depth + rng.normal(0.0, 1.0, depth.shape) * noise_at_1m_m * depth ** 2
    return RGBDFrame(depth, intrinsics, source, colour.reshape(height, width, 3), None, pose)


def walk(steps: int = 4, *, step_m: float = 0.25, yaw_deg: float = 8.0, noise_at_1m_m: float = 0.0,
         seed: int = 0, target=None) -> list[RGBDFrame]:
    """A camera 1.4 m high walking along the room and turning, frame by frame (or looking at ``target``)."""
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(steps):
        yaw = np.deg2rad(-30.0 + yaw_deg * k)
        eye = np.array([-1.6 + step_m * k, -1.2 + 0.4 * step_m * k, 1.4])
        looked_at = eye + np.array([np.cos(yaw) + 0.6, np.sin(yaw) + 0.9, -0.6]) if target is None else target
        frame = render(look_at(eye, looked_at), noise_at_1m_m=noise_at_1m_m, rng=rng, source=f"room/{k}")
        frames.append(RGBDFrame(frame.depth_m, frame.intrinsics, frame.source, frame.color, float(k), frame.pose))
    return frames
