"""Speed and accuracy of ``wba_rules.extract_primitives`` beside two baselines, in one run.

What is measured (see docs/benchmarks.md for the discussion and the latest figures):

* Real frames: every 640x480 frame of the shared data, the PCDs of the PCL sample data and the
  depth images that ``benchmarks/scans.py`` reads with their documented intrinsics (TUM, NYU,
  SUN, a slambook2 frame; the staircase's 512x424 and the SICK scan are listed as skipped). For
  each, the wall time of our whole extraction (``up="auto"``, ``rng=0``, default parameters;
  loading excluded) and points per second (valid input points / time), beside
  - open3d: iterative ``segment_plane`` (planes only) on the same voxel grid, and
  - CGAL: ``efficient_RANSAC`` for planes, cylinders and spheres on the same voxel grid,
    with normals estimated by open3d.
* Synthetic scenes from ``scaled_scene`` of about 1e4, 1e5 and 1e6 points, with the same
  three methods, and the accuracy of ours and CGAL's against the ground truth.
* A registered scene: slambook2's five dining-room frames (bundled in examples/data) placed by
  the dataset's poses, about 10^6 points; ours and CGAL (once: it takes minutes).

Both baselines get exactly the points our extraction works on: the input in the world
frame averaged on our 5 mm voxel grid (``wba_rules.perception.voxels.voxelize``). Their
times include building that grid (and, for CGAL, the normals), so that all three columns
time a whole job from valid points to shapes. CGAL's shape of a voxel is given to every
input point in it, which makes its inliers comparable with ours (full resolution).

Run it with ``make bench`` (installs the GPL ``cgal`` package, the ``bench`` extra) or
``.venv/bin/python benchmarks/extraction.py [--quick] [--repeat N] [--markdown FILE]``.
The library itself never imports CGAL; only this script does.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import open3d as o3d

import wba_rules
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.input.sequence import read_frames
from wba_rules.perception import fitting
from wba_rules.perception.evaluation import Score, match_primitives
from wba_rules.perception.extraction import STAGES
from wba_rules.perception.synthetic import scaled_scene
from wba_rules.perception.voxels import VoxelGrid, voxelize
from wba_rules.registration import read_trajectory
from scans import SCANS  # benchmarks/scans.py: the shared scans and how each is read

REPO = Path(__file__).resolve().parents[1]
REAL_FRAMES = ("table_scene_mug_stereo_textured.pcd", "milk_cartoon_all_small_clorox.pcd", "office1.pcd",
               "grabber_sequence/*.pcd")
FRAME_SHAPE = (640, 480)
SYNTHETIC_SIZES = (10_000, 100_000, 1_000_000)
REGISTERED = REPO / "examples" / "data" / "slambook2-rgbd"
REGISTERED_INTRINSICS = "518,519,325.5,253.5"  # the dataset's (its README and the pipeline's example)
SYNTHETIC_SEED = 0
SYNTHETIC_NOISE_M = 0.003

PARAMS = wba_rules.ExtractionParams()  # our defaults; both baselines take their tolerances from them
# open3d: segment_plane, inliers removed, repeated while tau_min points remain, up to 50 planes.
O3D_ITERATIONS = 200
O3D_MAX_PLANES = 50
# CGAL's efficient_RANSAC; "probability" is the binding's default.
CGAL_SETTINGS = {"min_points": PARAMS.min_inliers, "epsilon": PARAMS.distance_threshold_m,
                 "cluster_epsilon": PARAMS.cluster_eps_m,
                 "normal_threshold": float(np.cos(np.radians(PARAMS.normal_threshold_deg))),
                 "probability": 0.01, "planes": True, "cylinders": True, "spheres": True}

TIMES_NOTE = ("ours s: the whole extract_primitives call; open3d s: voxel grid + segment_plane loop; "
              "CGAL s: voxel grid + open3d normals + efficient_RANSAC (CGAL RANSAC s: that call alone); "
              "pts/s: valid input points / s")

TARGET_FRAME_S = 1.0
TARGET_CGAL_RATIO = 0.7  # issue 10: at most 0.7x CGAL's time

CGAL: Any = None  # the CGAL modules, imported by load_cgal()


def load_cgal() -> None:
    """Import CGAL's bindings or exit with a one-line hint."""
    global CGAL
    try:
        from CGAL import CGAL_Point_set_3, CGAL_Shape_detection
    except ImportError:
        sys.exit("error: CGAL's Python bindings are missing; run `make bench` (it installs the 'bench' extra).")
    CGAL = argparse.Namespace(Point_set_3=CGAL_Point_set_3.Point_set_3,
                              efficient_RANSAC=CGAL_Shape_detection.efficient_RANSAC)


# --------------------------------------------------------------------------- machine


def machine_lines() -> list[str]:
    cpuinfo = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    model = re.search(r"^model name\s*:\s*(.+)$", cpuinfo, re.M)
    meminfo = Path("/proc/meminfo").read_text() if Path("/proc/meminfo").exists() else ""
    ram = re.search(r"^MemTotal:\s*(\d+) kB", meminfo, re.M)
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()

    def version(dist: str) -> str:
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    open3d_version = version("open3d-cpu") if version("open3d-cpu") != "not installed" else version("open3d")
    coretype = os.environ.get("OPENBLAS_CORETYPE")
    return [
        f"CPU: {model.group(1).strip() if model else platform.processor() or 'unknown'}",
        f"cores: {os.cpu_count()} logical, {usable} usable by this process",
        f"RAM: {int(ram.group(1)) / 2**20:.1f} GiB" if ram else "RAM: unknown",
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {version('scipy')}, "
        f"open3d {open3d_version}, cgal {version('cgal')}, wba_rules {wba_rules.__version__}",
        f"OPENBLAS_CORETYPE: {coretype if coretype else 'not set'}",
        f"wba_rules: {source_revision()}",
        load_line(),
    ]


def source_revision() -> str:
    """The git commit, whether wba_rules/ has uncommitted changes, and a hash of the sources imported."""
    package = Path(wba_rules.__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())

    def git(*args: str) -> str:
        try:
            done = subprocess.run(["git", "-C", str(package), *args], capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return ""
        return done.stdout.strip() if done.returncode == 0 else ""

    commit = git("rev-parse", "--short", "HEAD")
    state = (f"git {commit}" + (", wba_rules/ modified" if git("status", "--porcelain", "--", ".") else "")
             if commit else "not a git checkout")
    return f"{package} ({state}; sources sha256 {digest.hexdigest()[:12]})"


def load_line() -> str:
    return "load average: " + " ".join(f"{v:.2f}" for v in os.getloadavg()) + " (1, 5, 15 min)"


class CpuShare:
    """How the machine's CPU time was spent while the benchmark ran (Linux /proc/stat)."""

    def __init__(self) -> None:
        self.start = self._sample()

    @staticmethod
    def _sample() -> tuple[list[int], float] | None:
        try:
            fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
        except (OSError, ValueError):
            return None
        own = os.times()
        return fields, own.user + own.system + own.children_user + own.children_system

    def summary(self) -> str:
        end = self._sample()
        if self.start is None or end is None:
            return "CPU share: unknown (no /proc/stat)"
        delta = [b - a for a, b in zip(self.start[0], end[0])]
        ticks = os.sysconf("SC_CLK_TCK")
        total = sum(delta[:8]) / ticks  # user nice system idle iowait irq softirq steal
        idle, steal = (delta[3] + delta[4]) / ticks, delta[7] / ticks if len(delta) > 7 else 0.0
        own = end[1] - self.start[1]
        others = max(0.0, total - idle - steal - own)
        return (f"CPU time during the run: this benchmark {own / total:.0%}, other processes {others / total:.0%}, "
                f"hypervisor steal {steal / total:.0%}, idle {idle / total:.0%} (of all cores)")


# --------------------------------------------------------------------------- timing


def timed(run: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Median wall time of ``repeat`` calls, and the last call's result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


# --------------------------------------------------------------------------- shared input of the baselines


@dataclass(frozen=True, eq=False)
class WorkingCloud:
    """The points our extraction works on: world frame, averaged on its voxel grid."""

    grid: VoxelGrid
    normals: np.ndarray       # open3d, toward the sensor; (0, 0, 1) at points with < 3 neighbours
    source_indices: np.ndarray  # input index of each valid point (Cloud.source_indices)
    n_input: int              # points in the input, invalid ones included
    voxel_s: float
    normals_s: float

    @property
    def points(self) -> np.ndarray:
        return self.grid.centers

    def input_labels(self, voxel_labels: np.ndarray) -> np.ndarray:
        """A per-voxel label given to every input point of the voxel (-1 for invalid points)."""
        labels = np.full(self.n_input, -1, dtype=np.int64)
        labels[self.source_indices] = voxel_labels[self.grid.point_voxel]
        return labels


def working_cloud(cloud: wba_rules.Cloud, frame: wba_rules.WorldFrame, repeat: int) -> WorkingCloud:
    world = frame.apply(cloud.points)
    sensor = frame.apply(cloud.sensor_origin_m[None])[0]
    voxel_s, grid = timed(lambda: voxelize(world, PARAMS.voxel_size_m), repeat)
    normals_s, normals = timed(lambda: open3d_normals(grid.centers, sensor), repeat)
    return WorkingCloud(grid, normals, cloud.source_indices, cloud.n_source_points, voxel_s, normals_s)


def open3d_normals(points: np.ndarray, sensor: np.ndarray) -> np.ndarray:
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=PARAMS.normal_radius_m,
                                                              max_nn=PARAMS.normal_max_nn))
    pcd.orient_normals_towards_camera_location(sensor)
    return np.asarray(pcd.normals).copy()


# --------------------------------------------------------------------------- methods


@dataclass(frozen=True, eq=False)
class Detected:
    """What :func:`match_primitives` reads of a primitive, for a baseline's shapes."""

    id: str
    type: str
    inlier_indices: np.ndarray  # sorted int64 input indices
    inlier_count: int
    normal: np.ndarray | None = None
    axis: np.ndarray | None = None
    radius: float | None = None


@dataclass(frozen=True)
class Run:
    seconds: float            # the whole job, input points to shapes
    core_seconds: float       # the detector alone (for a baseline; equal to seconds for ours)
    found: int
    types: str                # e.g. "12p 3c 1s"
    score: Score | None = None
    stages: dict[str, float] | None = None  # ours: the median of each stage (Extraction.timings_s)


def type_counts(types: list[str]) -> str:
    return " ".join(f"{types.count(t)}{t[0]}" for t in ("plane", "cylinder", "sphere") if types.count(t))


def run_ours(cloud: wba_rules.Cloud, frame: wba_rules.WorldFrame | None, repeat: int,
             truth=None) -> tuple[Run, wba_rules.Extraction]:
    timings: list[dict[str, float]] = []

    def run() -> wba_rules.Extraction:
        result = wba_rules.extract_primitives(cloud, params=PARAMS, frame=frame, rng=0)
        timings.append(result.timings_s)
        return result

    seconds, extraction = timed(run, repeat)
    score = match_primitives(extraction.primitives, truth.truths, truth.labels, truth.parts, truth.part_labels) \
        if truth is not None else None
    types = [p.type for p in extraction.primitives]
    stages = {name: statistics.median(t[name] for t in timings) for name in STAGES}
    return Run(seconds, seconds, len(types), type_counts(types), score, stages), extraction


def open3d_planes(points: np.ndarray) -> int:
    """Planes found by repeated ``segment_plane``, removing each plane's inliers."""
    o3d.utility.random.seed(0)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    planes = 0
    while len(pcd.points) >= PARAMS.tau_min and planes < O3D_MAX_PLANES:
        _, inliers = pcd.segment_plane(distance_threshold=PARAMS.distance_threshold_m, ransac_n=3,
                                       num_iterations=O3D_ITERATIONS)
        if len(inliers) < PARAMS.min_inliers:
            break
        planes += 1
        pcd = pcd.select_by_index(inliers, invert=True)
    return planes


def run_open3d(work: WorkingCloud, repeat: int) -> Run:
    seconds, planes = timed(lambda: open3d_planes(work.points), repeat)
    return Run(work.voxel_s + seconds, seconds, planes, type_counts(["plane"] * planes))


def cgal_point_set(points: np.ndarray, normals: np.ndarray):
    """A CGAL Point_set_3 with a normal map, via a binary PLY (the binding has no array input,
    and inserting a million points one call at a time takes seconds)."""
    data = np.ascontiguousarray(np.hstack([points, normals]), dtype="<f8")
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(data)}\n"
              + "".join(f"property double {name}\n" for name in ("x", "y", "z", "nx", "ny", "nz"))
              + "end_header\n")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "points.ply"
        path.write_bytes(header.encode("ascii") + data.tobytes())
        point_set = CGAL.Point_set_3(str(path))
    if point_set.size() != len(points) or not point_set.has_normal_map():
        raise RuntimeError("CGAL did not read the points and normals back")
    return point_set


_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_VECTOR = rf"\(\s*({_FLOAT}),\s*({_FLOAT}),\s*({_FLOAT})\s*\)"


def parse_cgal_shape(info: str) -> tuple[str, dict] | None:
    """Type and parameters from a shape's ``info()`` string, e.g.
    ``Type: cylinder center: (x, y, z) axis: (x, y, z) radius:0.03 #Pts: 123``."""
    kind = re.match(r"Type:\s*(\w+)", info)
    if not kind:
        return None
    vector = lambda m: np.array([float(v) for v in m.groups()[:3]])  # noqa: E731
    if kind.group(1) == "plane" and (m := re.search(_VECTOR, info)):
        return "plane", {"normal": vector(m)}
    axis, radius = re.search(rf"axis:\s*{_VECTOR}", info), re.search(rf"radius:\s*({_FLOAT})", info)
    if kind.group(1) == "cylinder" and axis and radius:
        return "cylinder", {"axis": vector(axis), "radius": float(radius.group(1))}
    if kind.group(1) == "sphere" and radius:
        return "sphere", {"radius": float(radius.group(1))}
    return None


def fitted_shape(points: np.ndarray, normals: np.ndarray) -> tuple[str, dict]:
    """Type by the smallest RMS of our least-squares fits, when CGAL's info string is unreadable.

    A sphere or cylinder wider than our largest accepted radius counts as a plane (it fits a
    flat patch marginally better only through its extra parameters).
    """
    fits = {}
    candidates = (("plane", lambda: fitting.fit_plane(points), np.inf),
                  ("sphere", lambda: fitting.fit_sphere(points), PARAMS.max_sphere_radius_m),
                  ("cylinder", lambda: fitting.fit_cylinder(points, normals), PARAMS.max_cylinder_radius_m))
    for name, fit, widest in candidates:
        try:
            result = fit()
        except (wba_rules.DegenerateGeometryError, ValueError):
            continue
        if getattr(result, "radius_m", 0.0) <= widest:
            fits[name] = result
    name = min(fits, key=lambda k: fits[k].rms_m)
    result = fits[name]
    if name == "plane":
        return name, {"normal": result.normal}
    if name == "sphere":
        return name, {"radius": result.radius_m}
    return name, {"axis": result.axis, "radius": result.radius_m}


def cgal_shapes(work: WorkingCloud, voxel_labels: np.ndarray, infos: list[str]) -> tuple[Detected, ...]:
    """CGAL's shapes as stand-in primitives whose inliers are input-point indices."""
    labels = work.input_labels(voxel_labels)
    shapes = []
    for k, info in enumerate(infos):
        parsed = parse_cgal_shape(info)
        if parsed is None:
            print(f"note: CGAL shape info not understood, type fitted instead: {info!r}", file=sys.stderr)
            members = voxel_labels == k
            parsed = fitted_shape(work.points[members], work.normals[members])
        inliers = np.flatnonzero(labels == k).astype(np.int64)
        shapes.append(Detected(f"C{k:03d}", parsed[0], inliers, len(inliers), **parsed[1]))
    return tuple(shapes)


def cgal_labels(point_set, shape_map) -> np.ndarray:
    """The shape of each point, by the point's index (the order it was given in).

    efficient_RANSAC permutes the point set's iteration order (its octree sorts the index
    range in place), and ``range(map)`` follows that order, so it is put back by ``indices()``.
    """
    count = point_set.size()
    order = np.fromiter(point_set.indices(), dtype=np.int64, count=count)
    labels = np.empty(count, dtype=np.int64)
    labels[order] = np.fromiter(point_set.range(shape_map), dtype=np.int64, count=count)
    return labels


def run_cgal(work: WorkingCloud, repeat: int, truth=None) -> Run:
    point_set = cgal_point_set(work.points, work.normals)
    shape_map = point_set.add_int_map("shape")
    seconds, infos = timed(lambda: list(CGAL.efficient_RANSAC(point_set, shape_map, **CGAL_SETTINGS)), repeat)
    voxel_labels = cgal_labels(point_set, shape_map)
    shapes = cgal_shapes(work, voxel_labels, infos)
    score = match_primitives(shapes, truth.truths, truth.labels, truth.parts, truth.part_labels) \
        if truth is not None else None
    total = work.voxel_s + work.normals_s + seconds
    return Run(total, seconds, len(shapes), type_counts([s.type for s in shapes]), score)


def warm_up() -> None:
    """Pay the one-time costs (open3d's import, first calls) before anything is timed."""
    scene = scaled_scene(1, 5_000, noise_m=SYNTHETIC_NOISE_M)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
    frame = world_frame(cloud, up=[0, 0, 1])
    wba_rules.extract_primitives(cloud, frame=frame, rng=0)
    work = working_cloud(cloud, frame, 1)
    run_open3d(work, 1)
    run_cgal(work, 1)


# --------------------------------------------------------------------------- benchmarks


@dataclass
class Table:
    title: str
    headers: list[str]
    rows: list[list[str]]
    notes: list[str]


@dataclass(frozen=True)
class RealFrame:
    relative: str   # under the data folder
    label: str      # short, for the stages' table
    options: dict   # load_cloud keywords (intrinsics, depth encoding)


def real_frames(quick: bool, root: Path | None = None) -> tuple[Path, list[RealFrame], list[str]]:
    """The data folder (``root``; by default the shared one, else the bundled copy), the frames in it, and a note
    per frame missing there: the PCL PCDs, then the other scans of benchmarks/scans.py (only the first two PCDs
    with ``quick``). Which of them are 640x480 is known once they are read."""
    if root is None:
        shared = REPO.parent / "shared" / "data"
        root = shared if (shared / "pcl").is_dir() else REPO / "examples" / "data"
    frames = [RealFrame(str(p.relative_to(root)), p.name[:24], {})
              for pattern in REAL_FRAMES for p in sorted((root / "pcl").glob(pattern))]
    if quick:
        return root, frames[:2], []
    others = [RealFrame(relative, name, options) for name, (relative, options) in SCANS.items()
              if not relative.startswith("pcl/")]
    missing = [f"missing {frame.relative}" for frame in others if not (root / frame.relative).exists()]
    return root, frames + [f for f in others if (root / f.relative).exists()], missing


def size_label(size: int) -> str:
    return f"{size:.0e}".replace("e+0", "e")  # 1e4


def fmt_rate(points: int, seconds: float) -> str:
    return f"{points / seconds / 1e3:,.0f}k"


def ratio(ours: Run, cgal: Run) -> float:
    return ours.seconds / cgal.seconds


# a frame's name, the time of our stages besides the RANSAC rounds, and 0.7x CGAL's time
Besides = tuple[str, float, float]


def bench_real(quick: bool, repeat: int,
               log: Callable[[str], None]) -> tuple[Table, Table, list[float], list[float], list[Besides]]:
    """The frames' tables, each frame's time and ratio to CGAL's, and per frame (name, the time of our stages
    besides the RANSAC rounds, 0.7x CGAL's time): what is left of the ratio's budget for the rounds."""
    root, frames, missing = real_frames(quick)
    headers = ["frame", "points", "voxels", "ours s", "ours pts/s", "ours found", "open3d s", "open3d planes",
               "CGAL s", "CGAL RANSAC s", "CGAL found", "ours/CGAL"]
    rows, stage_rows, frame_times, ratios, besides = [], [], [], [], []
    notes = [f"frames from {root}" if frames else f"no frames found under {root}", TIMES_NOTE, *missing]
    for frame in frames:
        cloud = wba_rules.load_cloud(root / frame.relative, **frame.options)
        if (cloud.width, cloud.height) != FRAME_SHAPE:
            notes.append(f"skipped {frame.relative}: {cloud.width}x{cloud.height}, not 640x480")
            continue
        log(f"  {frame.relative} ...")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a FrameWarning or a SearchCapWarning is the scan's, not the time's
            ours, extraction = run_ours(cloud, None, repeat)
        work = working_cloud(cloud, extraction.frame, repeat)  # the frame our run estimated
        o3d_run, cgal_run = run_open3d(work, repeat), run_cgal(work, repeat)
        frame_times.append(ours.seconds)
        ratios.append(ratio(ours, cgal_run))
        if extraction.skipped_segments:
            notes.append(f"{frame.relative}: ours skipped {len(extraction.skipped_segments)} segment(s) over tau_max")
        rows.append([frame.relative, f"{len(cloud):,}", f"{extraction.voxels:,}",
                     f"{ours.seconds:.2f}", fmt_rate(len(cloud), ours.seconds), f"{ours.found} ({ours.types})",
                     f"{o3d_run.seconds:.2f}", str(o3d_run.found), f"{cgal_run.seconds:.2f}",
                     f"{cgal_run.core_seconds:.2f}", f"{cgal_run.found} ({cgal_run.types})",
                     f"{ratios[-1]:.2f}"])
        others = sum(ours.stages[name] for name in STAGES if name != "ransac")
        besides.append((frame.label, others, TARGET_CGAL_RATIO * cgal_run.seconds))
        stage_rows.append([frame.label, *(f"{ours.stages[name]:.3f}" for name in STAGES),
                           f"{ours.seconds:.2f}", f"{others:.2f}", f"{cgal_run.core_seconds:.2f}",
                           f"{cgal_run.seconds:.2f}", f"{besides[-1][2]:.2f}"])
    stages = Table("Real 640x480 frames: our stages beside CGAL", ["frame", *(f"{name} s" for name in STAGES),
                                                                   "ours s", "besides ransac s", "CGAL RANSAC s",
                                                                   "CGAL s", f"{TARGET_CGAL_RATIO:g}x CGAL s"],
                   stage_rows, ["each stage's median over the runs (Extraction.timings_s); CGAL runs on our world "
                                "frame and voxels, and estimates no noise, merges nothing and places no grasp points",
                                "besides ransac s: the other stages' medians summed, which the RANSAC rounds cannot "
                                f"make faster; {TARGET_CGAL_RATIO:g}x CGAL s: the time the target allows"])
    return Table("Real 640x480 frames", headers, rows, notes), stages, frame_times, ratios, besides


def registered_scene() -> tuple[wba_rules.Cloud, np.ndarray]:
    """slambook2's five dining-room frames (bundled) placed by the dataset's poses: one cloud of
    about 10^6 points, its sensor the mean camera centre; and the cameras' mean up (their -y), the
    prior the pipeline gives ``--up auto`` (:func:`wba_rules.pipeline.run_pipeline`)."""
    frames = read_frames(REGISTERED / "depth" / "*.pgm", color=REGISTERED / "color" / "*.png",
                         intrinsics=REGISTERED_INTRINSICS, depth_scale=1000)
    poses = read_trajectory(REGISTERED / "pose.txt", frames=len(frames)).poses
    points = np.concatenate([f.cloud().points @ pose[:3, :3].T + pose[:3, 3] for f, pose in zip(frames, poses)])
    cloud = cloud_from_array(points, sensor_origin=poses[:, :3, 3].mean(axis=0), source="slambook2, 5 frames")
    return cloud, -poses[:, :3, 1].mean(axis=0)


def bench_registered(repeat: int, log: Callable[[str], None]) -> tuple[Table, list[str]]:
    """Ours (up estimated, then the extraction) and CGAL, once (it takes minutes), on the registered scene."""
    log("  slambook2's five frames, registered by the dataset's poses ...")
    cloud, prior = registered_scene()
    frame_s, frame = timed(lambda: world_frame(cloud, up="auto", rng=0, up_prior=prior), repeat)
    ours, extraction = run_ours(cloud, frame, repeat)
    work = working_cloud(cloud, extraction.frame, 1)
    log("  ... and CGAL on it, once")
    cgal_run = run_cgal(work, 1)
    seconds = frame_s + ours.seconds
    table = Table("Registered scene", ["scene", "points", "voxels", "ours s", "ours found", "CGAL s",
                                       "CGAL RANSAC s", "CGAL found", "ours/CGAL"],
                  [["slambook2 dining room, 5 frames", f"{len(cloud):,}", f"{extraction.voxels:,}", f"{seconds:.2f}",
                    f"{ours.found} ({ours.types})", f"{cgal_run.seconds:.2f}", f"{cgal_run.core_seconds:.2f}",
                    f"{cgal_run.found} ({cgal_run.types})", f"{seconds / cgal_run.seconds:.2f}"]],
                  [f"frames from {REGISTERED.relative_to(REPO)}, placed by its pose.txt; ours s: up estimated with the "
                   f"cameras' mean up as the prior ({frame_s:.2f} s) and the extract_primitives call, median of "
                   f"{repeat}; CGAL s: one run (voxel grid + open3d normals toward the mean camera centre + "
                   "efficient_RANSAC)"])
    met = "met" if seconds < cgal_run.seconds else "MISSED"
    return table, [f"a registered 10^6-point scene in less time than CGAL: {met} (ours {seconds:.1f} s, CGAL "
                   f"{cgal_run.seconds:.1f} s, {len(cloud):,} points)"]


def bench_synthetic(quick: bool, repeat: int, log: Callable[[str], None]) -> tuple[Table, Table, list[str]]:
    sizes = SYNTHETIC_SIZES[:2] if quick else SYNTHETIC_SIZES
    speed = Table("Synthetic scenes: speed", ["target", "points", "voxels", "ours s", "ours pts/s", "open3d s",
                                              "open3d planes", "CGAL s", "CGAL RANSAC s", "CGAL pts/s",
                                              "ours/CGAL"], [], [TIMES_NOTE])
    accuracy = Table("Synthetic scenes: accuracy against the ground truth",
                     ["target", "method", "found", "type acc", "mean IoU", "max angle deg", "max radius err mm"],
                     [], [])
    verdicts = []
    for size in sizes:
        log(f"  {size_label(size)} points ...")
        scene = scaled_scene(SYNTHETIC_SEED, size, noise_m=SYNTHETIC_NOISE_M)
        cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor)
        frame = world_frame(cloud, up=[0, 0, 1])
        ours, extraction = run_ours(cloud, frame, repeat, scene)
        work = working_cloud(cloud, frame, repeat)
        o3d_run, cgal_run = run_open3d(work, repeat), run_cgal(work, repeat, scene)
        speed.rows.append([size_label(size), f"{len(cloud):,}", f"{extraction.voxels:,}", f"{ours.seconds:.2f}",
                           fmt_rate(len(cloud), ours.seconds), f"{o3d_run.seconds:.2f}", str(o3d_run.found),
                           f"{cgal_run.seconds:.2f}", f"{cgal_run.core_seconds:.2f}",
                           fmt_rate(len(cloud), cgal_run.seconds), f"{ratio(ours, cgal_run):.2f}"])
        for name, run in (("ours", ours), ("CGAL", cgal_run)):
            s = run.score
            accuracy.rows.append([size_label(size), name, f"{run.found} ({run.types})", f"{s.type_accuracy:.3f}",
                                  f"{s.mean_iou:.3f}", worst(s, "angle_error_deg", 1.0, 2),
                                  worst(s, "radius_error_m", 1e3, 1)])
        verdicts.append(f"{size_label(size)} points: " + compare_accuracy(ours.score, cgal_run.score))
    truth_types = type_counts([t.type for t in scene.truths])
    accuracy.notes.append(f"{len(scene.truths)} true primitives per scene ({truth_types}),"
                          f" seed {SYNTHETIC_SEED}, noise {SYNTHETIC_NOISE_M * 1e3:g} mm; angle and radius errors"
                          " are over the truths whose best match has the right type")
    return speed, accuracy, verdicts


def worst(score: Score, key: str, scale: float, digits: int) -> str:
    """The largest error over the truths matched with the right type; n/a when there is none."""
    values = [getattr(m, key) for m in score.matches if getattr(m, key) is not None]
    return f"{max(values) * scale:.{digits}f}" if values else "n/a"


def compare_accuracy(ours: Score, cgal: Score) -> str:
    """Each metric, ours vs CGAL, at the precision the tables print."""
    metrics = (("type accuracy", ours.type_accuracy, cgal.type_accuracy, 3, True, None),
               ("mean IoU", ours.mean_iou, cgal.mean_iou, 3, True, None),
               ("max angle deg", ours.max_angle_error_deg, cgal.max_angle_error_deg, 2, False, "angle_error_deg"),
               ("max radius err mm", ours.max_radius_error_m * 1e3, cgal.max_radius_error_m * 1e3, 1, False,
                "radius_error_m"))
    parts, worse = [], []
    for name, mine, theirs, digits, higher_is_better, key in metrics:
        if key is not None:
            have = [any(getattr(m, key) is not None for m in s.matches) for s in (ours, cgal)]
            if not all(have):
                # An error over no correctly typed match is not zero: there is nothing to compare.
                if any(have):
                    parts.append(f"{name} n/a for {'CGAL' if have[0] else 'ours'} (no match of the right type)")
                continue
        mine, theirs = round(mine, digits), round(theirs, digits)
        if mine == theirs:
            sign = "="
        else:
            sign = "better" if (mine > theirs) == higher_is_better else "worse"
        if sign == "worse":
            worse.append(name)
        parts.append(f"{name} {mine:.{digits}f} vs {theirs:.{digits}f} ({sign})")
    verdict = "equal or better on all" if not worse else "WORSE on " + ", ".join(worse)
    return f"ours {verdict}: " + "; ".join(parts)


# --------------------------------------------------------------------------- output


def text_table(table: Table) -> str:
    widths = [max(len(h), *(len(r[k]) for r in table.rows)) if table.rows else len(h)
              for k, h in enumerate(table.headers)]

    def line(cells: list[str]) -> str:  # first column left-aligned, the numbers right-aligned
        return "  ".join(c.rjust(w) if k else c.ljust(w) for k, (c, w) in enumerate(zip(cells, widths)))

    body = [line(table.headers), line(["-" * w for w in widths])] + [line(r) for r in table.rows]
    return "\n".join([table.title, *body, *(f"  note: {n}" for n in table.notes)])


def markdown_table(table: Table) -> str:
    body = ["| " + " | ".join(table.headers) + " |", "|" + "|".join(["---"] * len(table.headers)) + "|"]
    body += ["| " + " | ".join(r) + " |" for r in table.rows]
    notes = ["", *(f"- {n}" for n in table.notes)] if table.notes else []
    return "\n".join([f"### {table.title}", "", *body, *notes])


def target_lines(frame_times: list[float], ratios: list[float], verdicts: list[str],
                 besides: list[Besides] = ()) -> list[str]:
    lines = []
    if frame_times:
        names = [name for name, _, _ in besides] if len(besides) == len(frame_times) else []
        slowest, typical = max(frame_times), statistics.median(frame_times)
        met = "met" if slowest < TARGET_FRAME_S else "MISSED"
        slow = [f"{name} {t:.2f} s" for name, t in zip(names, frame_times) if t >= TARGET_FRAME_S]
        beyond = [f"{name} {others:.2f} s" for name, others, _ in besides if others >= TARGET_FRAME_S]
        lines.append(f"640x480 frame under {TARGET_FRAME_S:g} s: {met} (median {typical:.2f} s, worst {slowest:.2f} s,"
                     f" {os.cpu_count()} cores" + (f"; over it: {', '.join(slow)}" if slow else "")
                     + (f"; our stages besides the RANSAC rounds alone take {TARGET_FRAME_S:g} s or more on "
                        f"{len(beyond)} frame(s): {', '.join(beyond)}" if beyond else "") + ")")
        met = "met" if max(ratios) <= TARGET_CGAL_RATIO else "MISSED"
        above = [f"{name} {r:.2f}" for name, r in zip(names, ratios) if r > TARGET_CGAL_RATIO]
        over = [f"{name} {others:.2f} s of {budget:.2f}" for name, others, budget in besides if others > budget]
        floor = (f"; our stages besides the RANSAC rounds alone take more than that on {len(over)} frame(s): "
                 + ", ".join(over)) if over else ""
        lines.append(f"at most {TARGET_CGAL_RATIO:g}x CGAL's time: {met} (ours/CGAL median "
                     f"{statistics.median(ratios):.2f}, worst {max(ratios):.2f}"
                     + (f"; above it: {', '.join(above)}" if above else "") + f"{floor})")
    lines += [f"accuracy, {v}" for v in verdicts]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="1e4 and 1e5 synthetic points and two real frames, "
                        "no registered scene")
    parser.add_argument("--repeat", type=int, default=1, metavar="N", help="runs per measurement; the median is "
                        "reported (default 1)")
    parser.add_argument("--markdown", type=Path, metavar="FILE", help="also write the tables as Markdown")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    load_cgal()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    machine = machine_lines()
    print("\n".join(machine), end="\n\n", flush=True)
    started, share = time.perf_counter(), CpuShare()
    warm_up()
    log("real frames")
    real, stages, frame_times, ratios, besides = bench_real(args.quick, args.repeat, log)
    print(text_table(real), end="\n\n", flush=True)
    print(text_table(stages), end="\n\n", flush=True)
    log("synthetic scenes")
    speed, accuracy, verdicts = bench_synthetic(args.quick, args.repeat, log)
    print(text_table(speed), end="\n\n")
    print(text_table(accuracy), end="\n\n", flush=True)
    registered, registered_targets = (None, []) if args.quick else bench_registered(args.repeat, log)
    if registered is not None:
        print(text_table(registered), end="\n\n")
    targets = target_lines(frame_times, ratios, verdicts, besides) + registered_targets
    print("Targets\n" + "\n".join(f"  {t}" for t in targets))
    elapsed = time.perf_counter() - started
    print(f"\nrepeat {args.repeat} (median), total benchmark time {elapsed:.0f} s")
    print(share.summary())
    if args.markdown:
        sections = ["### Machine", "", *(f"- {m}" for m in machine), "",
                    *(markdown_table(t) + "\n" for t in (real, stages, speed, accuracy, registered) if t is not None),
                    "### Targets", "", *(f"- {t}" for t in targets), "",
                    f"`--repeat {args.repeat}{' --quick' if args.quick else ''}`; "
                    f"total benchmark time {elapsed:.0f} s.", "",
                    share.summary() + "."]
        args.markdown.write_text("\n".join(sections) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
