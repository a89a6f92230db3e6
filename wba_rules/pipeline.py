"""The paper's Fig. 2 end to end: frames, registration, one cloud, primitives, hypotheses.

:func:`run_pipeline` takes RGB-D frames (from :mod:`wba_rules.input.sequence` or a ROS bag),
registers them (:mod:`wba_rules.registration`) unless their poses are known, merges them into one
cloud, extracts the primitives of Algorithm 1 (:mod:`wba_rules.perception`) and derives the
hypotheses of a ruleset (:mod:`wba_rules.rules`). Each stage is timed; a ``stage`` callback lets a
front end show progress. Nothing here writes to disk except the registered cloud, when a path for it
is given (the primitives refer to its points by index).
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from wba_rules.errors import ParameterError, RegistrationError
from wba_rules.input.cloud import Cloud
from wba_rules.input.sequence import RGBDFrame, check_same_size
from wba_rules.perception.extraction import Extraction
from wba_rules.perception.params import ExtractionParams
from wba_rules.registration import (GraphSettings, PairResult, Trajectory, TrajectoryError, estimate_poses,
                                    merge_frames, trajectory_error)
from wba_rules.registration.merge import MERGE_METHODS

__all__ = ["PipelineSettings", "PipelineResult", "run_pipeline", "write_cloud", "landmarks", "STAGES", "SUMMARY_FORMAT"]

STAGES = ("registration", "merging", "primitives", "hypotheses")
SUMMARY_FORMAT = ("wba-rules/pipeline", 1)

# A stage callback: stage(name, total) is a context manager yielding advance(), called once per step.
StageCallback = Callable[[str, int], "contextlib.AbstractContextManager[Callable[[], None]]"]


@contextlib.contextmanager
def _silent_stage(name: str, total: int) -> Iterator[Callable[[], None]]:
    yield lambda: None


@dataclass(frozen=True)
class PipelineSettings:
    """The pipeline's choices; each stage's own settings are the stage's documented ones.

    Attributes
    ----------
    merge : {"tsdf", "voxel"}
        How registered frames become one cloud (:mod:`wba_rules.registration.merge`).
    voxel_m : float
        The merge voxel; the extraction averages on the same grid unless ``extraction`` says otherwise.
    depth_max_m : float
        Depths merged, at most. A Kinect-class sensor's depth noise grows with the square of the
        range (1.5 mm at 1 m, Khoshelham and Elberink 2012): at 4.5 m it is 3 cm, twice the default
        voxel, and farther surfaces only thicken the nearer ones they overlap.
    graph : GraphSettings
        Pairs, loop closures and the pose-graph optimisation.
    extraction : ExtractionParams, optional
        Algorithm 1's parameters (default: ``ExtractionParams(voxel_size_m=voxel_m)``).
    up : "auto" or (3,) vector
        Up in the fixed frame of the poses; ``auto`` estimates it from the cloud.
    seed : int
        Seed of every random choice (RANSAC of features, up, Algorithm 1).
    """

    merge: str = "tsdf"
    voxel_m: float = 0.015
    depth_max_m: float = 4.5
    graph: GraphSettings = field(default_factory=GraphSettings)
    extraction: ExtractionParams | None = None
    up: object = "auto"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.merge not in MERGE_METHODS:
            raise ParameterError(f"unknown merge method {self.merge!r}: expected one of {', '.join(MERGE_METHODS)}",
                                 source="merge")
        if not (isinstance(self.voxel_m, (int, float)) and 0.001 <= self.voxel_m <= 0.2):
            raise ParameterError(f"voxel must be between 0.001 and 0.2 m, got {self.voxel_m!r}", source="voxel")
        if not (isinstance(self.depth_max_m, (int, float)) and 0.3 <= self.depth_max_m <= 100):
            raise ParameterError(f"depth max must be between 0.3 and 100 m, got {self.depth_max_m!r}",
                                 source="depth-max")
        if not (isinstance(self.graph.loop_span, int) and 1 <= self.graph.loop_span <= 50):
            raise ParameterError(f"loop span must be an integer in [1, 50], got {self.graph.loop_span!r}",
                                 source="loop-span")

    def extraction_params(self) -> ExtractionParams:
        """``extraction``, or Algorithm 1's defaults with the neighbourhoods following the merge voxel.

        The defaults suit one Kinect frame averaged on 5 mm voxels. On a coarser grid a normal
        needs a wider neighbourhood to hold as many points (2.5 voxels: about twenty on a plane),
        and clusters join points two voxels apart.
        """
        if self.extraction is not None:
            return self.extraction
        v = self.voxel_m
        return ExtractionParams(voxel_size_m=v, normal_radius_m=max(0.02, 2.5 * v), segment_eps_m=max(0.02, 2 * v),
                                cluster_eps_m=max(0.02, 2 * v), area_cell_m=max(0.01, v))


@dataclass(frozen=True, eq=False)
class PipelineResult:
    """What each stage produced, and how long it took.

    Attributes
    ----------
    trajectory : Trajectory
        Each frame's pose (optical frame to the fixed frame).
    poses_from : {"estimated", "given"}
    pairs : list of PairResult
        The registered pairs (empty when the poses were given).
    cloud : Cloud
        The merged cloud, in the fixed frame.
    extraction : Extraction
    derivation : Derivation or None
        None without a ruleset.
    timings_s : dict
        Wall time per stage (``STAGES``), seconds.
    trajectory_error : TrajectoryError or None
        Against the reference trajectory, when one was given.
    """

    frames: list[RGBDFrame]
    trajectory: Trajectory
    poses_from: str
    pairs: list[PairResult]
    cloud: Cloud
    extraction: Extraction
    derivation: object
    timings_s: dict[str, float]
    trajectory_error: TrajectoryError | None = None

    def summary(self) -> dict:
        """A JSON-ready summary (``wba pipeline --json``), versioned by ``SUMMARY_FORMAT``."""
        primitives = self.extraction.primitives
        records = self.derivation.records() if self.derivation is not None else []
        return {
            "format": SUMMARY_FORMAT[0], "format_version": SUMMARY_FORMAT[1],
            "frames": [f.source for f in self.frames],
            "poses": self.poses_from,
            "pairs": [{"source": p.source, "target": p.target, "agreement": p.agreement, "overlap": p.overlap,
                       "start": p.start, "matches": p.matches, "loop_closure": p.source - p.target > 1}
                      for p in self.pairs],
            "trajectory_error": self.trajectory_error.as_dict() if self.trajectory_error else None,
            "cloud": {"points": len(self.cloud), "source": self.cloud.source},
            "world_frame": {"method": self.extraction.frame.method, "detail": self.extraction.frame.detail},
            "primitives": {kind: sum(p.type == kind for p in primitives) for kind in ("plane", "cylinder", "sphere")},
            "hypotheses": len(records),
            "affordances": {a: sum(r["affordance"] == a for r in records)
                            for a in sorted({r["affordance"] for r in records})},
            "timings_s": dict(self.timings_s),
        }


def _given_poses(frames: list[RGBDFrame], poses) -> np.ndarray:
    if poses is None:
        poses = [f.pose for f in frames]
        if any(p is None for p in poses):
            return None
    stacked = np.asarray(poses, dtype=np.float64)
    if stacked.shape != (len(frames), 4, 4) or not np.isfinite(stacked).all():
        raise ParameterError(f"expected {len(frames)} finite 4x4 poses, got an array of shape {stacked.shape}",
                             source="poses")
    return stacked


def run_pipeline(frames: list[RGBDFrame], *, ruleset=None, settings: PipelineSettings | None = None,
                 poses: np.ndarray | Trajectory | None = None, reference: Trajectory | np.ndarray | None = None,
                 use_frame_poses: bool = False, cloud_path: str | Path | None = None,
                 stage: StageCallback | None = None) -> PipelineResult:
    """Register, merge, extract and derive.

    Parameters
    ----------
    frames : list of RGBDFrame
        One camera's frames, in order.
    ruleset : Ruleset, optional
        Derive its hypotheses over the primitives.
    poses : (N, 4, 4) array or Trajectory, optional
        Known poses (optical frame to fixed frame): registration is skipped.
    reference : Trajectory or (N, 4, 4) array, optional
        A trajectory to measure the estimated one against (ATE, RPE).
    use_frame_poses : bool
        Use the frames' own poses (a bag's ``/tf``) as known poses.
    cloud_path : path, optional
        Where the merged cloud will be written; it becomes the cloud's ``source``, which the
        primitives' inlier indices refer to. The caller writes it (``write_ply``).
    stage : callable, optional
        ``stage(name, total)``, a context manager yielding a function called once per step.

    Raises
    ------
    ParameterError
        No frames, poses or a reference that are not one per frame.
    RegistrationError
        A pair of consecutive frames that cannot be registered (named).
    """
    from wba_rules.input.frames import world_frame
    from wba_rules.perception import extract_primitives

    settings = settings or PipelineSettings()
    stage = stage or _silent_stage
    check_same_size(frames)
    timings: dict[str, float] = {}
    known = _given_poses(frames, poses.poses if isinstance(poses, Trajectory) else poses) \
        if (poses is not None or use_frame_poses) else None
    if use_frame_poses and known is None:
        raise ParameterError("some frames have no pose: the bag's /tf does not reach their camera frame, or "
                             "it has no /tf", source="poses")
    stamps = np.array([f.timestamp if f.timestamp is not None else float(k) for k, f in enumerate(frames)])
    pairs: list[PairResult] = []
    clock = time.perf_counter()
    if known is None:
        total = sum(min(settings.graph.loop_span, k) for k in range(1, len(frames)))
        with stage("registration", max(total, 1)) as advance:
            estimate = estimate_poses(frames, settings.graph, progress=advance)
        known, pairs, poses_from = estimate.poses, estimate.pairs, "estimated"
    else:
        poses_from = "given"
    timings["registration"] = time.perf_counter() - clock
    trajectory = Trajectory(known, stamps)
    error = None
    if reference is not None:
        error = trajectory_error(trajectory, reference)
    clock = time.perf_counter()
    source = str(cloud_path) if cloud_path is not None else f"registered:{frames[0].source}"
    with stage("merging", 1) as advance:
        cloud = merge_frames(frames, known, method=settings.merge, voxel_m=settings.voxel_m,
                             depth_max_m=settings.depth_max_m, source=source)
        advance()
    if len(cloud) == 0:
        raise RegistrationError("the merged cloud is empty: no frame has depth within the merge range",
                                source=frames[0].source)
    timings["merging"] = time.perf_counter() - clock
    clock = time.perf_counter()
    with stage("primitives", 1) as advance:
        # A roughly level camera has up along its -y axis (REP-103): their mean is up's prior.
        prior = -known[:, :3, 1].mean(axis=0)
        frame = world_frame(cloud, up=settings.up, rng=settings.seed,
                            up_prior=prior if np.linalg.norm(prior) > 0.5 else None)
        extraction = extract_primitives(cloud, settings.extraction_params(), frame=frame, rng=settings.seed)
        advance()
    timings["primitives"] = time.perf_counter() - clock
    derivation = None
    if ruleset is not None:
        from wba_rules.perception.records import PrimitivesDocument
        from wba_rules.rules import derive

        clock = time.perf_counter()
        with stage("hypotheses", 1) as advance:
            derivation = derive(ruleset, PrimitivesDocument.from_extraction(extraction))
            advance()
        timings["hypotheses"] = time.perf_counter() - clock
    return PipelineResult(list(frames), trajectory, poses_from, pairs, cloud, extraction, derivation, timings, error)


def write_cloud(cloud: Cloud, path: str | Path, segment_labels: np.ndarray | None = None) -> None:
    """The merged cloud as a binary PLY (points in metres, colours when the frames had them), with each
    point's ``segment`` (-1: none) when given, so that ``wba report --kb`` can draw the segments again."""
    from wba_rules.input.ply import write_ply

    extra = {"segment": np.asarray(segment_labels, dtype=np.int32)} if segment_labels is not None else None
    write_ply(path, cloud.points, colors=cloud.colors, extra=extra,
              comment="wba-rules registered cloud (fixed frame, metres); segment: -1 for none")


# What a person names in a room, as heights above the floor and areas of level or upright planes:
# a dining or desk top stands 0.6 to 1.0 m high, a seat 0.35 to 0.6 m; a wall is an upright plane
# of a square metre or more seen.
_TABLE_HEIGHT_M, _SEAT_HEIGHT_M = (0.6, 1.0), (0.35, 0.6)
_LEVEL_COS, _UPRIGHT_COS = 0.95, 0.1


def landmarks(extraction: Extraction, derivation=None, *, limit: int = 3) -> list[str]:
    """One line per floor, table top, seat and wall found, with the affordances the ruleset gave it.

    Heights are measured from the floor when one was found (``z = 0``), else from the sensor, and
    then no table or seat is named.
    """
    by_primitive: dict[str, list[tuple[float, str]]] = {}
    for record in derivation.records() if derivation is not None else []:
        by_primitive.setdefault(record["primitive_id"], []).append((record["confidence"], record["affordance"]))

    def tags(p) -> str:
        best = sorted(by_primitive.get(p.id, []), reverse=True)[:3]
        return (": " + ", ".join(f"{a} {c:.2f}" for c, a in best)) if best else ""

    planes = [p for p in extraction.primitives if p.type == "plane"]
    level = [p for p in planes if p.normal[2] >= _LEVEL_COS]
    on_floor = "floor" in extraction.frame.detail
    lines = []
    floors = [p for p in level if abs(p.centroid[2]) < 0.05] if on_floor else []
    if floors:
        floor = max(floors, key=lambda p: p.area)
        lines.append(f"floor: {floor.id}, {floor.area:.1f} m2 of level plane{tags(floor)}")
    if on_floor:
        for name, (low, high), smallest in (("table top", _TABLE_HEIGHT_M, 0.15), ("seat", _SEAT_HEIGHT_M, 0.04)):
            found = sorted((p for p in level if low <= p.centroid[2] <= high and p.area >= smallest),
                           key=lambda p: -p.area)[:limit]
            lines.extend(f"{name}: {p.id}, {p.area:.2f} m2 at {p.centroid[2]:.2f} m{tags(p)}" for p in found)
    walls = sorted((p for p in planes if abs(p.normal[2]) <= _UPRIGHT_COS and p.area >= 1.0),
                   key=lambda p: -p.area)[:limit]
    lines.extend(f"wall: {p.id}, {p.area:.1f} m2 upright{tags(p)}" for p in walls)
    return lines
