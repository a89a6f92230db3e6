"""Registration: RGB-D frames to one cloud in one fixed frame (the paper's Fig. 2, first stage).

Pairs of frames are registered by Open3D's hybrid RGB-D odometry from feature-matched starts
(:mod:`~wba_rules.registration.pairs`), the poses of the sequence are optimised over a pose graph
with loop closures (:mod:`~wba_rules.registration.posegraph`), and the frames are merged by TSDF
integration or voxel averaging (:mod:`~wba_rules.registration.merge`). Known poses (slambook2's
``pose.txt``, a bag's ``/tf``) can replace the estimate; :mod:`~wba_rules.registration.trajectory`
reads and writes trajectories and measures them (ATE, RPE).
"""

from typing import TYPE_CHECKING

from wba_rules._lazy import lazy_module

if TYPE_CHECKING:
    from wba_rules.registration.merge import MERGE_METHODS, merge_frames
    from wba_rules.registration.pairs import PairResult, PairSettings, register_pair
    from wba_rules.registration.posegraph import GraphSettings, SequencePoses, estimate_poses
    from wba_rules.registration.trajectory import (Trajectory, TrajectoryError, absolute_trajectory_error,
                                                   read_trajectory, relative_pose_error, trajectory_error,
                                                   write_trajectory)

# imported when first used (PEP 562): the command line reads MERGE_METHODS to build its options
_LAZY = {**dict.fromkeys(["MERGE_METHODS", "merge_frames"], "merge"),
         **dict.fromkeys(["PairResult", "PairSettings", "register_pair"], "pairs"),
         **dict.fromkeys(["GraphSettings", "SequencePoses", "estimate_poses"], "posegraph"),
         **dict.fromkeys(["Trajectory", "TrajectoryError", "absolute_trajectory_error", "read_trajectory",
                          "relative_pose_error", "trajectory_error", "write_trajectory"], "trajectory")}

__all__ = ["MERGE_METHODS", "merge_frames", "PairResult", "PairSettings", "register_pair", "GraphSettings",
           "SequencePoses", "estimate_poses", "Trajectory", "TrajectoryError", "absolute_trajectory_error",
           "read_trajectory", "relative_pose_error", "trajectory_error", "write_trajectory"]

__getattr__, __dir__ = lazy_module(globals(), _LAZY)
