"""One cloud from registered frames: TSDF integration or voxel averaging.

* ``tsdf``: Open3D's ``ScalableTSDFVolume`` (Curless and Levoy 1996, on a hashed voxel grid)
  integrates each frame's depth as a truncated signed distance and gives back the points of its
  zero crossing. Overlapping views are averaged along the rays, so the depth noise of one frame
  shrinks where several see the same surface, and a surface seen twice is one layer thick.
* ``voxel``: each frame's points moved into the fixed frame, pooled, and averaged per voxel
  (position and colour). Cheaper, but two views of a surface that disagree by the registration
  error leave a layer that thick.

``docs/benchmarks.md`` compares the two on slambook2 (plane thickness and time); the default is
the better one.
"""

from __future__ import annotations

import numpy as np

from wba_rules._open3d import _o3d as open3d
from wba_rules.errors import ParameterError
from wba_rules.input.cloud import Cloud
from wba_rules.input.sequence import RGBDFrame

__all__ = ["MERGE_METHODS", "merge_frames"]

MERGE_METHODS = ("tsdf", "voxel")


def merge_frames(frames: list[RGBDFrame], poses: np.ndarray, *, method: str = "tsdf", voxel_m: float = 0.01,
                 depth_max_m: float = 6.0, source: str = "registered") -> Cloud:
    """The frames' surfaces as one cloud in the fixed frame of ``poses``.

    Parameters
    ----------
    poses : (N, 4, 4) array
        Optical frame to fixed frame, one per frame.
    method : {"tsdf", "voxel"}
    voxel_m : float
        TSDF voxel (truncation four voxels), or averaging voxel.
    depth_max_m : float
        Depths beyond this are left out (a Kinect-class sensor's error grows with the square of range).
    source : str
        What the cloud's ``source`` says (the file it is written to, for instance).

    Returns
    -------
    Cloud
        Unorganized; ``sensor_origin_m`` is the mean of the camera centres.
    """
    if method not in MERGE_METHODS:
        raise ParameterError(f"unknown merge method {method!r}: expected one of {', '.join(MERGE_METHODS)}",
                             source="merge")
    if not (np.isfinite(voxel_m) and 0.001 <= voxel_m <= 0.2):
        raise ParameterError(f"voxel must be between 0.001 and 0.2 m, got {voxel_m!r}", source="merge")
    poses = np.asarray(poses, dtype=np.float64)
    if len(poses) != len(frames):
        raise ParameterError(f"{len(poses)} poses for {len(frames)} frames", source="merge")
    points, colors = (_tsdf if method == "tsdf" else _voxel_average)(frames, poses, voxel_m, depth_max_m)
    # Open3D's hash maps give the points back in an order that changes from run to run (threads):
    # sorted, the same frames give the same cloud, and the same seed the same primitives.
    order = np.lexsort(points.T[::-1])
    points, colors = points[order], colors[order]
    has_color = all(f.color is not None for f in frames)
    return Cloud(points=points, colors=colors if has_color else None,
                 source_indices=np.arange(len(points), dtype=np.int64), source=source,
                 n_source_points=len(points), sensor_origin_m=poses[:, :3, 3].mean(axis=0), input_units="m")


def _tsdf(frames, poses, voxel_m, depth_max_m):
    # The tensor VoxelBlockGrid: the legacy ScalableTSDFVolume of Open3D 0.20's CPU wheel integrates nothing.
    o3d = open3d()
    f32, f64 = o3d.core.float32, o3d.core.float64
    grid = o3d.t.geometry.VoxelBlockGrid(attr_names=("tsdf", "weight", "color"), attr_dtypes=(f32, f32, f32),
                                         attr_channels=((1), (1), (3)), voxel_size=voxel_m, block_resolution=8,
                                         block_count=40_000, device=o3d.core.Device("CPU:0"))
    for frame, pose in zip(frames, poses):
        k = frame.intrinsics
        camera = o3d.core.Tensor(np.array([[k.fx, 0, k.cx], [0, k.fy, k.cy], [0, 0, 1]]), f64)
        extrinsic = o3d.core.Tensor(np.linalg.inv(pose), f64)
        depth = o3d.t.geometry.Image(o3d.core.Tensor(np.nan_to_num(frame.depth_m, nan=0.0).astype(np.float32)))
        rgb = frame.color if frame.color is not None else np.full(frame.shape + (3,), 128, np.uint8)
        color = o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(rgb, dtype=np.float32) / 255.0))
        blocks = grid.compute_unique_block_coordinates(depth, camera, extrinsic, 1.0, depth_max_m,
                                                       trunc_voxel_multiplier=4.0)
        grid.integrate(blocks, depth, color, camera, extrinsic, 1.0, depth_max_m, trunc_voxel_multiplier=4.0)
    # A surface seen by one frame has weight 1: keep it (the default of 3 needs three views).
    cloud = grid.extract_point_cloud(weight_threshold=0.5)
    points = cloud.point.positions.numpy().astype(np.float64)
    colors = np.clip(cloud.point.colors.numpy().astype(np.float64), 0.0, 1.0) if "colors" in cloud.point \
        else np.zeros_like(points)
    return points, colors


def _voxel_average(frames, poses, voxel_m, depth_max_m):
    o3d = open3d()
    pooled = o3d.geometry.PointCloud()
    for frame, pose in zip(frames, poses):
        cloud = frame.cloud()
        near = cloud.points[:, 2] <= depth_max_m
        part = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points[near] @ pose[:3, :3].T + pose[:3, 3]))
        if cloud.colors is not None:
            part.colors = o3d.utility.Vector3dVector(np.array(cloud.colors[near]))
        pooled += part
    merged = pooled.voxel_down_sample(voxel_m)
    return np.asarray(merged.points, dtype=np.float64), np.asarray(merged.colors, dtype=np.float64)
