"""LCCP segmentation (``wba_rules.perception.lccp``) beside PCL's, on real scans, in one run.

What is measured, per scene:

* ours: the wall time of ``lccp(points, params=..., sensor=...)`` from valid points in metres to a
  label per point (voxel grid, normals, supervoxels, convexity, grouping, small-segment merge);
* PCL: ``pcl::SupervoxelClustering`` + ``pcl::LCCPSegmentation`` (``benchmarks/pcl_lccp``, built
  with ``make`` into ``build/pcl_lccp``) on the same points and parameters, timed by the program
  from the points in memory to a label per point (reading and writing files excluded);
* the number of segments and supervoxels of each, the share of points each labels, and the
  adjusted Rand index (ARI) of the two labelings over the points both label.

Scenes: every PCD in ``examples/data`` and the scans in ``../shared/data`` (PCL grabber frames,
the second staircase, the slambook2 and TUM / SUN / NYU depth images turned into camera-frame
clouds with their intrinsics). Every cloud has its sensor at the origin, where PCL turns its
normals (the staircases are rotated about it, the rest are in the camera frame).

Parameters: PCL's example defaults (7.5 mm voxels, 3 cm seeds) with the sanity criterion on and
segments of up to 3 supervoxels merged, except that a scene whose points are sparser than the
default voxel edge / 4 gets both scaled to its median point spacing
(``LCCPParams.scaled_to_spacing``): 7.5 mm voxels on points 8 mm apart leave most voxels alone,
without a normal.

Run ``.venv/bin/python benchmarks/segmentation.py [--quick] [--repeat N] [--markdown FILE]``.
PCL needs ``apt-get install libpcl-dev g++ pkg-config``; without it the PCL columns say n/a and
one line says why.
"""

from __future__ import annotations

import argparse
import hashlib
import shutil
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from extraction import CpuShare, Table, machine_lines, markdown_table, text_table, timed  # noqa: E402  (same folder)

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from wba_rules.input import load_cloud  # noqa: E402
from wba_rules.perception.lccp import LCCPParams, adjusted_rand_index, lccp, median_spacing  # noqa: E402

BUILD = REPO / "build" / "pcl_lccp"
PROGRAM = BUILD / "pcl_lccp"
SOURCE = REPO / "benchmarks" / "pcl_lccp"
SHARED = REPO.parent / "shared" / "data"
EXAMPLES = REPO / "examples" / "data"

# PCL's example defaults, with the sanity criterion on and small segments merged (ours too).
PARAMS = LCCPParams()
VOXELS_PER_SPACING = 4.0
# Depth images: pixels without depth are 0; beyond this range a Kinect-class sensor is noise.
MAX_DEPTH_M = 8.0
TARGET_FRAME_S = 1.0
QUICK = ("table_scene_mug_stereo_textured", "office1", "grabber", "TUM")


@dataclass(frozen=True)
class Intrinsics:
    fx: float
    fy: float
    cx: float
    cy: float


SLAMBOOK = Intrinsics(518.0, 519.0, 325.5, 253.5)  # /work/shared/data/README.md
# TUM's stated intrinsics; SUN's and NYU's are not in the data, and Open3D's examples read these
# frames with the same PrimeSense default.
PRIMESENSE = Intrinsics(525.0, 525.0, 319.5, 239.5)


@dataclass(frozen=True, eq=False)
class Scene:
    name: str
    points: np.ndarray  # (N, 3) metres, camera frame
    width: int | None   # pixels, for organized scans
    source: str


# --------------------------------------------------------------------------- scenes


def read_pgm16(path: Path, little_endian: bool = False) -> np.ndarray:
    """A 16-bit binary PGM (P5, maxval > 255) as uint16 (height, width)."""
    data = path.read_bytes()
    fields, position = [], 0
    while len(fields) < 4:  # magic, width, height, maxval, with comments allowed between
        while data[position:position + 1].isspace():
            position += 1
        if data[position:position + 1] == b"#":
            position = data.index(b"\n", position) + 1
            continue
        end = position
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[position:end].decode("ascii"))
        position = end
    if fields[0] != "P5" or int(fields[3]) <= 255:
        raise ValueError(f"{path}: not a 16-bit binary PGM")
    width, height = int(fields[1]), int(fields[2])
    pixels = np.frombuffer(data, dtype="<u2" if little_endian else ">u2", count=width * height, offset=position + 1)
    return pixels.reshape(height, width).astype(np.uint16)


def read_png16(path: Path) -> np.ndarray:
    import open3d as o3d

    return np.asarray(o3d.io.read_image(str(path))).astype(np.uint16)


def slambook_depth(path: Path) -> np.ndarray:
    return read_pgm16(path) / 1000.0


def tum_depth(path: Path) -> np.ndarray:
    return read_png16(path) / 5000.0


def sun_depth(path: Path) -> np.ndarray:
    """SUN RGB-D stores millimetres rotated by 3 bits within 16."""
    raw = read_png16(path).astype(np.uint32)
    return ((raw >> 3 | raw << 13) & 0xFFFF) / 1000.0


def nyu_depth(path: Path) -> np.ndarray:
    """Raw Kinect disparity in a PGM whose bytes are little-endian; 2047 (and anything past 1084,
    beyond 40 m) is no depth."""
    disparity = read_pgm16(path, little_endian=True).astype(np.float64)
    with np.errstate(divide="ignore"):
        return np.where(disparity < 1084, 351.3 / (1092.5 - disparity), 0.0)


def depth_points(depth_m: np.ndarray, camera: Intrinsics) -> np.ndarray:
    """Camera-frame points of the pixels with a depth in (0, MAX_DEPTH_M], in pixel order."""
    rows, cols = np.divmod(np.arange(depth_m.size), depth_m.shape[1])
    z = depth_m.ravel().astype(np.float64)
    keep = np.isfinite(z) & (z > 0) & (z <= MAX_DEPTH_M)
    z, rows, cols = z[keep], rows[keep], cols[keep]
    return np.column_stack([(cols - camera.cx) * z / camera.fx, (rows - camera.cy) * z / camera.fy, z])


def pcd_scenes() -> list[tuple[str, Path, str]]:
    """(name, path, units) of every PCD, bundled ones first, the same file once."""
    found = []
    for root in (EXAMPLES, SHARED):
        for path in sorted(root.rglob("*.pcd")):
            units = "mm" if "sick-tof" in path.parts else "m"
            found.append((path.stem if root == EXAMPLES else f"{path.stem} (shared)", path, units))
    seen, unique = set(), []
    for name, path, units in found:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if digest not in seen:
            seen.add(digest)
            unique.append((name.replace(" (shared)", "").replace("frame_20121214T", "grabber "), path, units))
    return unique


def load_scenes(quick: bool, log) -> tuple[list[Scene], list[str]]:
    scenes, notes = [], []
    for name, path, units in pcd_scenes():
        cloud = load_cloud(path, units=units)
        scenes.append(Scene(name, np.asarray(cloud.points), cloud.width, str(path.relative_to(REPO.parent))))
    depth_images = [(f"slambook2 {k}", SHARED / "slambook2-rgbd" / "depth" / f"{k}.pgm", slambook_depth, SLAMBOOK)
                    for k in range(1, 6)]
    depth_images += [("TUM", SHARED / "tum-nyu-sun" / "TUM_depth.png", tum_depth, PRIMESENSE),
                     ("SUN", SHARED / "tum-nyu-sun" / "SUN_depth.png", sun_depth, PRIMESENSE),
                     ("NYU", SHARED / "tum-nyu-sun" / "NYU_depth.pgm", nyu_depth, PRIMESENSE)]
    for name, path, decode, camera in depth_images:
        if not path.is_file():
            notes.append(f"missing {path}")
            continue
        depth = decode(path)
        scenes.append(Scene(name, depth_points(depth, camera), depth.shape[1], str(path.relative_to(REPO.parent))))
    if quick:
        scenes = [s for s in scenes if any(s.name.startswith(q) for q in QUICK)]
        scenes = [s for k, s in enumerate(scenes) if not s.name.startswith("grabber")
                  or k == min(j for j, t in enumerate(scenes) if t.name.startswith("grabber"))]
    log(f"{len(scenes)} scenes")
    return scenes, notes


def scene_params(points: np.ndarray) -> tuple[LCCPParams, float]:
    spacing = median_spacing(points)
    if VOXELS_PER_SPACING * spacing > PARAMS.voxel_m:
        return PARAMS.scaled_to_spacing(spacing, VOXELS_PER_SPACING), spacing
    return PARAMS, spacing


# --------------------------------------------------------------------------- PCL


def build_pcl() -> str | None:
    """Build the PCL program into build/pcl_lccp; None when it is ready, else why it is not."""
    missing = [tool for tool in ("make", "g++", "pkg-config") if shutil.which(tool) is None]
    if missing:
        return f"{', '.join(missing)} not found (apt-get install libpcl-dev g++ pkg-config)"
    probe = subprocess.run(["pkg-config", "--exists", "pcl_segmentation", "pcl_io"], capture_output=True)
    if probe.returncode != 0:
        return "PCL's pkg-config files (pcl_segmentation, pcl_io) not found (apt-get install libpcl-dev)"
    done = subprocess.run(["make", "-s", "-C", str(SOURCE), f"BUILD={BUILD}"], capture_output=True, text=True)
    if done.returncode != 0 or not PROGRAM.is_file():
        last = (done.stderr or done.stdout).strip().splitlines()
        return "building benchmarks/pcl_lccp failed: " + (last[-1] if last else f"make exited {done.returncode}")
    return None


def pcl_version() -> str:
    done = subprocess.run(["pkg-config", "--modversion", "pcl_segmentation"], capture_output=True, text=True)
    return done.stdout.strip() if done.returncode == 0 else "unknown"


def write_pcd(path: Path, points: np.ndarray) -> None:
    """An unorganized binary PCD of float32 x y z, sensor at the origin."""
    header = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
              f"WIDTH {len(points)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(points)}\nDATA binary\n")
    path.write_bytes(header.encode("ascii") + np.ascontiguousarray(points, dtype="<f4").tobytes())


def pcl_arguments(params: LCCPParams) -> list[str]:
    args = ["--voxel", repr(params.voxel_m), "--seed", repr(params.seed_m), "--color", repr(params.color_importance),
            "--spatial", repr(params.spatial_importance), "--normal", repr(params.normal_importance),
            "--concavity", repr(params.concavity_tolerance_deg), "--smoothness", repr(params.smoothness_threshold),
            "--k", str(params.k_factor), "--min-size", str(params.min_segment_size)]
    if params.sanity_criterion:
        args.append("--sanity")
    if not params.smoothness_check:
        args.append("--no-smoothness")
    return args


@dataclass(frozen=True)
class PclRun:
    seconds: float
    labels: np.ndarray
    supervoxels: int


def run_pcl(scene: Scene, params: LCCPParams, repeat: int) -> PclRun:
    slug = "".join(c if c.isalnum() else "_" for c in scene.name)
    (BUILD / "scenes").mkdir(parents=True, exist_ok=True)
    cloud_path, labels_path = BUILD / "scenes" / f"{slug}.pcd", BUILD / "scenes" / f"{slug}.labels.txt"
    write_pcd(cloud_path, scene.points)
    times, info = [], {}
    for _ in range(repeat):
        done = subprocess.run([str(PROGRAM), str(cloud_path), str(labels_path), *pcl_arguments(params)],
                              capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            raise RuntimeError((done.stderr or done.stdout).strip().splitlines()[-1:] or f"exit {done.returncode}")
        info = dict(line.split(None, 1) for line in done.stdout.splitlines() if line.strip())
        times.append(float(info["total_s"]))
    cloud_path.unlink()  # a few MB per scene; the labels stay for a look at them
    labels = np.loadtxt(labels_path, dtype=np.int64, ndmin=1)
    if len(labels) != len(scene.points):
        raise RuntimeError(f"{len(labels)} labels for {len(scene.points)} points")
    return PclRun(statistics.median(times), labels, int(info["supervoxels"]))


# --------------------------------------------------------------------------- run


def segments(labels: np.ndarray) -> int:
    return len(np.unique(labels[labels >= 0]))


def warm_up() -> None:
    """Pay one-time costs (imports, first calls) before anything is timed."""
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.5, 0.5, (20_000, 2))
    lccp(np.column_stack([xy, np.full(len(xy), 1.0)]))


def bench(scenes: list[Scene], repeat: int, pcl_problem: str | None, log) -> tuple[Table, list[float], list[float]]:
    headers = ["scene", "points", "voxel/seed mm", "ours s", "PCL s", "ours/PCL", "ours seg", "PCL seg", "ours sv",
               "PCL sv", "ours lab%", "PCL lab%", "ARI"]
    rows, notes, frame_times, aris = [], [], [], []
    for scene in scenes:
        log(f"  {scene.name} ...")
        params, spacing = scene_params(scene.points)
        seconds, result = timed(lambda: lccp(scene.points, params=params, sensor=np.zeros(3)), repeat)
        ours = result.labels
        if len(scene.points) >= 200_000:
            frame_times.append(seconds)
        cells = [scene.name, f"{len(scene.points):,}", f"{params.voxel_m * 1e3:.1f}/{params.seed_m * 1e3:.0f}",
                 f"{seconds:.3f}"]
        pcl_cells = ["n/a"] * 8
        if pcl_problem is None:
            try:
                pcl = run_pcl(scene, params, repeat)
            except (RuntimeError, subprocess.SubprocessError, OSError, ValueError) as exc:
                notes.append(f"{scene.name}: PCL failed: {exc}")
            else:
                both = (ours >= 0) & (pcl.labels >= 0)
                ari = adjusted_rand_index(ours[both], pcl.labels[both])
                aris.append(ari)
                pcl_cells = [f"{pcl.seconds:.3f}", f"{seconds / pcl.seconds:.2f}", str(segments(ours)),
                             str(segments(pcl.labels)), str(len(result.supervoxels)), str(pcl.supervoxels),
                             f"{100 * np.mean(ours >= 0):.1f}", f"{100 * np.mean(pcl.labels >= 0):.1f}", f"{ari:.3f}"]
        if pcl_cells[0] == "n/a":
            pcl_cells = ["n/a", "n/a", str(segments(ours)), "n/a", str(len(result.supervoxels)), "n/a",
                         f"{100 * np.mean(ours >= 0):.1f}", "n/a", "n/a"]
        rows.append(cells + pcl_cells)
        if params is not PARAMS:
            notes.append(f"{scene.name}: median point spacing {spacing * 1e3:.1f} mm, voxel and seed scaled to it")
    notes += ["ours s: lccp() from points to labels; PCL s: the program's own clock from points in memory to labels",
              "sv: supervoxels; lab%: share of the points given a segment; ARI over the points both label",
              f"parameters otherwise {param_line(PARAMS)}"]
    return Table("LCCP segmentation: ours and PCL's on real scans", headers, rows, notes), frame_times, aris


def param_line(params: LCCPParams) -> str:
    fields = ("concavity_tolerance_deg", "sanity_criterion", "smoothness_check", "smoothness_threshold",
              "spatial_importance", "normal_importance", "color_importance", "k_factor", "min_segment_size")
    return ", ".join(f"{name}={getattr(params, name)!r}" for name in fields)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="four scenes: the mug, the office, one grabber frame, "
                        "the TUM frame")
    parser.add_argument("--repeat", type=int, default=1, metavar="N", help="runs per measurement; the median is "
                        "reported (default 1)")
    parser.add_argument("--no-pcl", action="store_true", help="time ours only")
    parser.add_argument("--markdown", type=Path, metavar="FILE", help="also write the table as Markdown")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    pcl_problem = "--no-pcl given" if args.no_pcl else build_pcl()
    machine = machine_lines()
    machine.append(f"PCL: {pcl_version()} ({PROGRAM.relative_to(REPO)})" if pcl_problem is None
                   else f"PCL baseline unavailable: {pcl_problem}")
    print("\n".join(machine), end="\n\n", flush=True)
    started, share = time.perf_counter(), CpuShare()
    scenes, load_notes = load_scenes(args.quick, log)
    warm_up()
    table, frame_times, aris = bench(scenes, args.repeat, pcl_problem, log)
    table = replace(table, notes=load_notes + table.notes)
    print(text_table(table), end="\n\n")
    summary = []
    if frame_times:
        met = "met" if max(frame_times) < TARGET_FRAME_S else "MISSED"
        summary.append(f"frames of 200k points or more under {TARGET_FRAME_S:g} s: {met} (median "
                       f"{statistics.median(frame_times):.3f} s, worst {max(frame_times):.3f} s)")
    if aris:
        summary.append(f"ARI ours vs PCL: median {statistics.median(aris):.3f}, lowest {min(aris):.3f} "
                       f"over {len(aris)} scenes")
    elif pcl_problem is not None:
        summary.append(f"no comparison with PCL: {pcl_problem}")
    print("Summary\n" + "\n".join(f"  {line}" for line in summary))
    elapsed = time.perf_counter() - started
    print(f"\nrepeat {args.repeat} (median), total benchmark time {elapsed:.0f} s")
    print(share.summary())
    if args.markdown:
        sections = ["### Machine", "", *(f"- {m}" for m in machine), "", markdown_table(table), "",
                    "### Summary", "", *(f"- {line}" for line in summary), "",
                    f"`--repeat {args.repeat}{' --quick' if args.quick else ''}`; "
                    f"total benchmark time {elapsed:.0f} s.",
                    "", share.summary() + "."]
        args.markdown.write_text("\n".join(sections) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
