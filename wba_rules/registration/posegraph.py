"""Poses of a whole sequence: odometry edges, loop closures, and Open3D's global optimisation.

Consecutive frames are chained by their registered motion (the odometry edges). Frames further
apart that still overlap are registered too, and each such pair becomes a loop-closure edge,
marked *uncertain* so that the optimiser (Open3D's Levenberg-Marquardt with line processes, after
Choi, Zhou and Koltun, CVPR 2015) may prune it when it disagrees with the rest. The information
matrix of every edge comes from the point correspondences of its two frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wba_rules._open3d import _o3d as open3d
from wba_rules.errors import RegistrationError
from wba_rules.input.sequence import RGBDFrame
from wba_rules.registration.pairs import PairResult, PairSettings, register_pair

__all__ = ["GraphSettings", "SequencePoses", "estimate_poses"]


@dataclass(frozen=True)
class GraphSettings:
    """Which pairs become edges, and how the graph is optimised.

    Attributes
    ----------
    loop_span : int
        Frames up to this many apart are tried as loop closures (1: odometry only).
    correspondence_m : float
        Distance within which points of two frames correspond, for information matrices.
    information_voxel_m : float
        Voxel size of the clouds the information matrices are computed on.
    edge_prune_threshold : float
        Line-process weight below which a loop closure is dropped.
    """

    loop_span: int = 2
    correspondence_m: float = 0.05
    information_voxel_m: float = 0.02
    edge_prune_threshold: float = 0.25
    pairs: PairSettings = field(default_factory=PairSettings)


@dataclass(frozen=True)
class SequencePoses:
    """Each frame's pose (optical frame to the first frame's optical frame), and the pairs behind them."""

    poses: np.ndarray                 # (N, 4, 4)
    pairs: list[PairResult]           # every pair tried, registered or not
    loop_closures: int                # loop-closure edges given to the optimiser


def _information(frames: list[RGBDFrame], pair: PairResult, clouds: dict, settings: GraphSettings) -> np.ndarray:
    o3d = open3d()
    for index in (pair.source, pair.target):
        if index not in clouds:
            points = np.array(frames[index].cloud().points)
            clouds[index] = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points)).voxel_down_sample(
                settings.information_voxel_m)
    return np.asarray(o3d.pipelines.registration.get_information_matrix_from_point_clouds(
        clouds[pair.source], clouds[pair.target], settings.correspondence_m, pair.target_from_source))


def estimate_poses(frames: list[RGBDFrame], settings: GraphSettings | None = None, *, progress=None) -> SequencePoses:
    """Register a sequence: odometry between neighbours, loop closures, global optimisation.

    Parameters
    ----------
    frames : list of RGBDFrame
        At least one frame, all of one size.
    progress : callable, optional
        Called with no argument after each pair (a progress bar's ``advance``).

    Raises
    ------
    RegistrationError
        Two consecutive frames that cannot be registered: the pair is named, with how few of
        its pixels agree, and nothing is merged.
    """
    settings = settings or GraphSettings()
    o3d = open3d()
    registration = o3d.pipelines.registration
    images, features, clouds = {}, {}, {}
    pairs: list[PairResult] = []
    poses = [np.eye(4)]
    velocity = None
    for source in range(1, len(frames)):
        for target in range(source - 1, max(-1, source - 1 - settings.loop_span), -1):
            pair = register_pair(frames, source, target, settings.pairs, images=images, features=features,
                                 velocity=velocity if target == source - 1 else None)
            pairs.append(pair)
            if progress is not None:
                progress()
            if target == source - 1:
                if not pair.registered(settings.pairs):
                    raise RegistrationError(
                        f"frames {target} and {source} cannot be registered: {100 * pair.agreement:.0f}% of the "
                        f"pixels seen by both agree in depth (need {100 * settings.pairs.min_agreement:.0f}%), "
                        f"{100 * pair.overlap:.0f}% overlap, {pair.matches} matched features; the camera moved too "
                        "far, or the scene changed, between them", source=frames[source].source)
                velocity = pair.target_from_source
                poses.append(poses[-1] @ pair.target_from_source)
    if len(frames) < 3:
        return SequencePoses(np.stack(poses), pairs, 0)
    graph = registration.PoseGraph()
    for pose in poses:
        graph.nodes.append(registration.PoseGraphNode(pose))
    loops = 0
    for pair in pairs:
        loop = pair.source - pair.target > 1
        if loop and not pair.registered(settings.pairs):
            continue
        loops += loop
        graph.edges.append(registration.PoseGraphEdge(pair.source, pair.target, pair.target_from_source,
                                                      _information(frames, pair, clouds, settings), uncertain=loop))
    option = registration.GlobalOptimizationOption(max_correspondence_distance=settings.correspondence_m,
                                                   edge_prune_threshold=settings.edge_prune_threshold,
                                                   preference_loop_closure=1.0, reference_node=0)
    registration.global_optimization(graph, registration.GlobalOptimizationLevenbergMarquardt(),
                                     registration.GlobalOptimizationConvergenceCriteria(), option)
    optimised = np.stack([np.asarray(node.pose) for node in graph.nodes])
    return SequencePoses(optimised, pairs, loops)
