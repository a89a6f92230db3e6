"""Camera trajectories: the TUM format, slambook2's pose list, and the TUM benchmark's ATE and RPE.

A trajectory is one 4x4 pose per frame, each taking points of the camera's optical frame into
the sequence's fixed frame (REP-103/105). The TUM RGB-D format writes a pose as
``timestamp tx ty tz qx qy qz qw``; slambook2's ``pose.txt`` is the same without the timestamp.

The error measures are those of the TUM benchmark tools (Sturm et al., IROS 2012):

* ATE, the absolute trajectory error: the estimated camera positions are aligned to the
  reference by the rigid motion that minimises their squared distances (Horn's closed form,
  through the SVD as Umeyama gives it, without scale), and the RMSE of what remains.
* RPE, the relative pose error over a step of ``delta`` frames: for each i, the error of the
  estimated motion from frame i to i + delta against the reference's,
  ``E_i = (Q_i^-1 Q_{i+delta})^-1 (P_i^-1 P_{i+delta})``; its translational RMSE and its
  rotational RMSE in degrees. RPE needs no alignment: it measures drift per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from wba_rules.errors import ParameterError

__all__ = ["Trajectory", "read_trajectory", "write_trajectory", "pose_from_tum", "pose_to_tum", "align_rigid",
           "absolute_trajectory_error", "relative_pose_error", "trajectory_error", "TrajectoryError"]

_RIGID_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Trajectory:
    """Poses (optical frame to fixed frame), one per frame, with their timestamps (seconds)."""

    poses: np.ndarray       # (N, 4, 4)
    timestamps: np.ndarray  # (N,)

    def __len__(self) -> int:
        return len(self.poses)

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) camera centres in the fixed frame."""
        return self.poses[:, :3, 3]


@dataclass(frozen=True)
class TrajectoryError:
    """ATE and RPE of an estimate against a reference (metres and degrees)."""

    ate_rmse_m: float
    ate_max_m: float
    rpe_translation_rmse_m: float
    rpe_rotation_rmse_deg: float
    frames: int

    def as_dict(self) -> dict:
        return {"ate_rmse_m": self.ate_rmse_m, "ate_max_m": self.ate_max_m,
                "rpe_translation_rmse_m": self.rpe_translation_rmse_m,
                "rpe_rotation_rmse_deg": self.rpe_rotation_rmse_deg, "frames": self.frames}


def pose_from_tum(values: Sequence[float], source: str = "pose") -> np.ndarray:
    """A 4x4 pose from ``tx ty tz qx qy qz qw`` (the quaternion scalar-last, normalised here)."""
    t, q = np.asarray(values[:3], dtype=np.float64), np.asarray(values[3:7], dtype=np.float64)
    norm = float(np.linalg.norm(q))
    if not (np.isfinite(t).all() and np.isfinite(q).all()) or abs(norm - 1.0) > 1e-2:
        raise ParameterError(f"expected tx ty tz qx qy qz qw with a unit quaternion, got {list(values)}",
                             source=source)
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(q / norm).as_matrix()
    pose[:3, 3] = t
    return pose


def pose_to_tum(pose: np.ndarray) -> list[float]:
    """``[tx, ty, tz, qx, qy, qz, qw]`` of a 4x4 pose (qw >= 0)."""
    q = Rotation.from_matrix(pose[:3, :3]).as_quat()
    if q[3] < 0:
        q = -q
    return [*map(float, pose[:3, 3]), *map(float, q)]


def read_trajectory(path: str | Path, frames: int | None = None) -> Trajectory:
    """Read a TUM trajectory (8 numbers a line) or a slambook2 ``pose.txt`` (7 numbers a line).

    Lines starting with ``#`` and blank lines are skipped. Without timestamps, frame k gets k.

    Raises
    ------
    ParameterError
        A missing file, a line that is not 7 or 8 numbers (named by its line number), a quaternion
        that is not of unit length, mixed line lengths, or not ``frames`` poses when that is given.
    """
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParameterError("no such trajectory file", source=source) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"cannot read the trajectory: {exc}", source=source) from None
    rows, widths = [], set()
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        try:
            values = [float(v) for v in line.replace(",", " ").split()]
        except ValueError:
            raise ParameterError(f"line {number}: expected numbers, got {line[:60]!r}", source=source) from None
        if len(values) not in (7, 8):
            raise ParameterError(f"line {number}: expected 'timestamp tx ty tz qx qy qz qw' (TUM) or 'tx ty tz qx "
                                 f"qy qz qw', got {len(values)} numbers", source=source)
        widths.add(len(values))
        rows.append((number, values))
    if not rows:
        raise ParameterError("no pose in the file", source=source)
    if len(widths) > 1:
        raise ParameterError("lines of 7 and of 8 numbers mixed: one format per file", source=source)
    stamped = widths == {8}
    poses = np.stack([pose_from_tum(v[1:] if stamped else v, f"{source}:{n}") for n, v in rows])
    stamps = np.array([v[0] for _, v in rows]) if stamped else np.arange(len(rows), dtype=np.float64)
    if frames is not None and len(poses) != frames:
        raise ParameterError(f"{len(poses)} poses for {frames} frames: give one per frame", source=source)
    return Trajectory(poses, stamps)


def write_trajectory(trajectory: Trajectory, path: str | Path) -> None:
    """Write ``timestamp tx ty tz qx qy qz qw`` lines (the TUM format), atomically."""
    from wba_rules.files import write_text_safely

    lines = ["# timestamp tx ty tz qx qy qz qw (optical frame to fixed frame)"]
    for stamp, pose in zip(trajectory.timestamps, trajectory.poses):
        # Stamps are seconds since 1970 (TUM's are 1.3e9): microseconds need fixed point, not 9 digits.
        lines.append(f"{float(stamp):.6f} " + " ".join(f"{v:.9g}" for v in pose_to_tum(pose)))
    write_text_safely(path, "\n".join(lines) + "\n")


def align_rigid(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The rotation and translation (4x4) minimising sum ||R source_i + t - target_i||^2 (Umeyama, no scale)."""
    source, target = np.asarray(source, dtype=np.float64), np.asarray(target, dtype=np.float64)
    mean_s, mean_t = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((target - mean_t).T @ (source - mean_s))
    flip = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt)) or 1.0])
    transform = np.eye(4)
    transform[:3, :3] = u @ flip @ vt
    transform[:3, 3] = mean_t - transform[:3, :3] @ mean_s
    return transform


def _angle_deg(rotation: np.ndarray) -> np.ndarray:
    cos = (np.trace(rotation, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def absolute_trajectory_error(estimate: Trajectory | np.ndarray, reference: Trajectory | np.ndarray
                              ) -> tuple[float, float, np.ndarray]:
    """ATE: (RMSE, max, the aligning transform) of the camera positions after rigid alignment.

    Frames are matched by index (both trajectories have one pose per frame of one sequence).
    """
    est, ref = _poses(estimate), _poses(reference)
    _check_lengths(est, ref)
    if len(est) < 3:
        # Fewer than three positions leave the alignment's rotation free: align by the first pose.
        alignment = ref[0] @ np.linalg.inv(est[0])
    else:
        alignment = align_rigid(est[:, :3, 3], ref[:, :3, 3])
    aligned = est[:, :3, 3] @ alignment[:3, :3].T + alignment[:3, 3]
    residual = np.linalg.norm(aligned - ref[:, :3, 3], axis=1)
    return float(np.sqrt(np.mean(residual ** 2))), float(residual.max()), alignment


def relative_pose_error(estimate: Trajectory | np.ndarray, reference: Trajectory | np.ndarray, delta: int = 1
                        ) -> tuple[float, float]:
    """RPE over ``delta`` frames: (translational RMSE in metres, rotational RMSE in degrees)."""
    est, ref = _poses(estimate), _poses(reference)
    _check_lengths(est, ref)
    if not 1 <= delta < len(est):
        raise ParameterError(f"delta must be in [1, {len(est) - 1}], got {delta}", source="rpe")
    motion_est = np.linalg.inv(est[:-delta]) @ est[delta:]
    motion_ref = np.linalg.inv(ref[:-delta]) @ ref[delta:]
    error = np.linalg.inv(motion_ref) @ motion_est
    translation = np.linalg.norm(error[:, :3, 3], axis=1)
    return float(np.sqrt(np.mean(translation ** 2))), float(np.sqrt(np.mean(_angle_deg(error[:, :3, :3]) ** 2)))


def trajectory_error(estimate: Trajectory | np.ndarray, reference: Trajectory | np.ndarray) -> TrajectoryError:
    """ATE and RPE (delta 1) together."""
    rmse, worst, _ = absolute_trajectory_error(estimate, reference)
    rpe_t, rpe_r = relative_pose_error(estimate, reference) if len(_poses(estimate)) > 1 else (0.0, 0.0)
    return TrajectoryError(rmse, worst, rpe_t, rpe_r, len(_poses(estimate)))


def _poses(value: Trajectory | np.ndarray) -> np.ndarray:
    poses = value.poses if isinstance(value, Trajectory) else np.asarray(value, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ParameterError(f"expected (N, 4, 4) poses, got {poses.shape}", source="trajectory")
    return poses


def _check_lengths(est: np.ndarray, ref: np.ndarray) -> None:
    if len(est) != len(ref) or not len(est):
        raise ParameterError(f"{len(est)} estimated poses against {len(ref)} reference poses: one per frame each",
                             source="trajectory")
