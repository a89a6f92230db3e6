"""What the extraction finds on every real scan of ``../shared/data``, per noise setting, in one run.

For each scan (the PCL frames, the SICK time-of-flight scan in mm, the staircase, the TUM, NYU
and SUN depth images and a slambook2 frame, read with their documented encodings and
intrinsics) and each ``--noise`` setting: the primitives found, how many are cylinders and
spheres, the depth step found, and the wall time of ``extract_primitives`` (defaults but the
noise and the segmentation, ``--up auto``, ``rng=0``). A scan that is not there is listed as missing.

With several ``--curved-fit`` settings, each run's cylinders and spheres are also set beside the first
setting's (the same primitives, in the same order, or it says they differ): how many radii moved, and by how
much at most.

The digest column hashes everything a run found (:func:`digest`): run the script on two commits, and the scans
whose digests agree found the same primitives to the last bit. That is how a change meant to give the same
output with less work is checked.

Run it with ``.venv/bin/python benchmarks/scans.py [--noise none auto] [--segmentation lccp euclidean]
[--curved-fit auto debiased] [--data DIR]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import itertools
import sys
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

import wba_rules
from wba_rules.input import load_cloud
from wba_rules.perception.params import ExtractionParams

REPO = Path(__file__).resolve().parents[1]
# name -> (path under the data folder, load_cloud keywords); intrinsics and encodings from its README
SCANS = {
    "table top (mug)": ("pcl/table_scene_mug_stereo_textured.pcd", {}),
    "milk carton": ("pcl/milk_cartoon_all_small_clorox.pcd", {}),
    "office1": ("pcl/office1.pcd", {}),
    "grabber frame": ("pcl/grabber_sequence/frame_20121214T142255.814212.pcd", {}),
    "SICK (mm)": ("sick-tof/static_scene.pcd", {"units": "mm"}),
    "staircase 0": ("stair-perception/0000_cloud.pcd", {}),
    "staircase 1": ("stair-perception/0001_cloud.pcd", {}),
    "TUM office": ("tum-nyu-sun/TUM_depth.png", {"intrinsics": "525,525,319.5,239.5", "depth_encoding": "tum"}),
    "NYU basement": ("tum-nyu-sun/NYU_depth.pgm", {"intrinsics": "582.62448,582.69103,313.04476,238.44390",
                                                   "depth_encoding": "nyu"}),
    "SUN corridor": ("tum-nyu-sun/SUN_depth.png", {"intrinsics": "518.857901,519.469611,284.582449,208.736166",
                                                   "depth_encoding": "sun"}),
    "slambook2 1": ("slambook2-rgbd/depth/1.pgm", {"intrinsics": "518,519,325.5,253.5", "depth_scale": 1000}),
}
HEADERS = ["scan", "noise", "segments", "cells", "curved fit", "primitives", "cylinders", "spheres", "depth step",
           "working points", "time s", "radii moved", "digest"]


def digest(found) -> str:
    """12 hex digits of a hash of the world frame and of every field of every primitive (inliers, parameters,
    grasp points): equal digests, the same primitives to the last bit."""
    hashed = hashlib.sha256(np.ascontiguousarray(found.frame.world_from_input, dtype=np.float64).tobytes())
    for primitive in found.primitives:
        for field in dataclasses.fields(primitive):
            value = getattr(primitive, field.name)
            # repr gives every float's shortest exact digits; the inliers as their bytes
            hashed.update(np.asarray(value, dtype=np.int64).tobytes() if field.name == "inlier_indices"
                          else repr(value).encode())
    return hashed.hexdigest()[:12]


def radii_moved(found, reference) -> str:
    """How many of ``found``'s cylinder and sphere radii differ from ``reference``'s (the same primitives in the
    same order), and the largest relative change; or that the primitives differ."""
    if [p.type for p in found.primitives] != [p.type for p in reference.primitives]:
        return "other primitives"
    pairs = [(p.radius, q.radius) for p, q in zip(found.primitives, reference.primitives) if p.radius is not None]
    moved = [abs(a / b - 1.0) for a, b in pairs if a != b]
    return f"{len(moved)} of {len(pairs)}" + (f" (at most {100 * max(moved):.2f}%)" if moved else "")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--noise", nargs="+", default=["none", "auto"], metavar="SETTING",
                        help="ExtractionParams.noise settings to compare (default none auto)")
    parser.add_argument("--segmentation", nargs="+", default=[ExtractionParams().segmentation], metavar="METHOD",
                        help="ExtractionParams.segmentation methods to compare (default: the default)")
    parser.add_argument("--cells", nargs="+", default=[ExtractionParams().cells], metavar="CELLS",
                        help="ExtractionParams.cells settings to compare (default: the default)")
    parser.add_argument("--curved-fit", nargs="+", default=[ExtractionParams().curved_fit], metavar="FIT",
                        help="ExtractionParams.curved_fit settings to compare (default: the default); the radii of "
                             "each are set beside the first's")
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data",
                        help="the shared data folder (default ../shared/data beside the repository)")
    args = parser.parse_args(argv)
    rows = []
    for name, (relative, options) in SCANS.items():
        path = args.data / relative
        if not path.exists():
            rows.append([name, "-", "-", "-", "-", "missing", "", "", "", "", "", "", ""])
            continue
        cloud = load_cloud(path, **options)
        for setting, segmentation, cells in itertools.product(args.noise, args.segmentation, args.cells):
            first = None
            for curved_fit in args.curved_fit:
                print(f"  {name}, noise={setting}, {segmentation}, cells={cells}, {curved_fit} ...", file=sys.stderr,
                      flush=True)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # FrameWarnings of the staircase and SICK: known, see the guide
                    start = time.perf_counter()
                    params = ExtractionParams(noise=setting, segmentation=segmentation, cells=cells,
                                              curved_fit=curved_fit)
                    found = wba_rules.extract_primitives(cloud, params, rng=0)
                    seconds = time.perf_counter() - start
                first = first or found
                types = Counter(p.type for p in found.primitives)
                rows.append([name, setting, segmentation, cells, curved_fit, str(len(found.primitives)),
                             str(types["cylinder"]), str(types["sphere"]), f"{found.noise.step_per_m:.3g}",
                             f"{found.voxels:,}", f"{seconds:.1f}",
                             "-" if found is first else radii_moved(found, first), digest(found)])
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(HEADERS)]
    for line in (HEADERS, ["-" * w for w in widths], *rows):
        print("  ".join(c.rjust(w) for c, w in zip(line, widths)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
