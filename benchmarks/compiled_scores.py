"""What compiling the RANSAC rounds' scores would save: a pilot, not a dependency.

``search.ShapeSearch._score`` counts each candidate's inliers on a random sample of a segment's live points:
residuals as (candidates, points) arrays, two masks, a sum. Here one loop per shape, compiled by numba, counts
them on the same sampled rows without the arrays. The rounds draw the same random numbers either way, so the
primitives should be the same; the script says whether they are. Each scan is extracted once to compile and warm
up, then ``--repeat`` times with NumPy's scores and as many with the compiled ones; the best of each is printed,
the rounds' stage and the whole call.

numba is not one of the project's dependencies. Install it beside the environment and run the script with it on
the path::

    .venv/bin/pip install --target /tmp/numba numba
    rm -rf /tmp/numba/numpy*    # keep the environment's numpy
    PYTHONPATH=/tmp/numba .venv/bin/python benchmarks/compiled_scores.py [SCAN ...] [--repeat N]

The scans are those of ``benchmarks/scans.py``, from ``../shared/data``. Without numba the counting loops still
run, as plain Python (the test of their counts does so), but the script refuses to time them.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import wba_rules
from wba_rules._columns import take_rows
from wba_rules.input import load_cloud
from wba_rules.perception import search
from wba_rules.perception.ransac import _EPS, Model  # residuals_of's floor under a distance from the axis

from extraction import machine_lines  # benchmarks/extraction.py
from scans import SCANS  # benchmarks/scans.py

try:
    import numba

    jit = numba.njit(cache=True, nogil=True)
except ImportError:  # the loops as plain Python: correct, and far too slow to time
    numba = None

    def jit(function):
        return function

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCANS = ("table top (mug)", "office1", "TUM office", "slambook2 1")


@jit
def plane_counts(normal, offset, rows, cos_min):
    """Inliers of each plane (normal, offset) among ``rows`` (points, normals, inlier distance side by side)."""
    out = np.zeros(normal.shape[0], np.int64)
    for k in range(normal.shape[0]):
        nx, ny, nz, o = normal[k, 0], normal[k, 1], normal[k, 2], offset[k]
        count = 0
        for m in range(rows.shape[0]):
            if abs(nx * rows[m, 0] + ny * rows[m, 1] + nz * rows[m, 2] + o) <= rows[m, 6]:
                # a NaN normal fails the comparison, as it fails inlier_mask's
                if abs(nx * rows[m, 3] + ny * rows[m, 4] + nz * rows[m, 5]) >= cos_min:
                    count += 1
        out[k] = count
    return out


@jit
def curved_counts(centre, axis, radius, rows, cos_min, cylinder, eps):
    """Inliers of each sphere (centre, radius) or cylinder (point ``centre``, unit ``axis``, radius) among ``rows``,
    by the expressions of ransac.residuals_of."""
    out = np.zeros(centre.shape[0], np.int64)
    for k in range(centre.shape[0]):
        cx, cy, cz, r = centre[k, 0], centre[k, 1], centre[k, 2], radius[k]
        cc = cx * cx + cy * cy + cz * cz
        ax, ay, az = (axis[k, 0], axis[k, 1], axis[k, 2]) if cylinder else (0.0, 0.0, 0.0)
        ca = cx * ax + cy * ay + cz * az
        count = 0
        for m in range(rows.shape[0]):
            x, y, z, nx, ny, nz = rows[m, 0], rows[m, 1], rows[m, 2], rows[m, 3], rows[m, 4], rows[m, 5]
            rho = (x * x + y * y + z * z) - 2.0 * (cx * x + cy * y + cz * z) + cc
            radial = (nx * x + ny * y + nz * z) - (cx * nx + cy * ny + cz * nz)
            if cylinder:
                along = (ax * x + ay * y + az * z) - ca
                rho -= along * along
                radial -= (ax * nx + ay * ny + az * nz) * along
            rho = np.sqrt(max(rho, 0.0))
            if abs(rho - r) <= rows[m, 6] and abs(radial) / max(rho, eps) >= cos_min:
                count += 1
        out[k] = count
    return out


def counts_of(model: Model, rows: np.ndarray, normal_threshold_deg: float) -> np.ndarray:
    """Each of ``model``'s candidates' inliers among ``rows`` ((M, 7): points, normals, inlier distance)."""
    cos_min = float(np.cos(np.deg2rad(normal_threshold_deg)))
    a = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in model.arrays.items()}
    if model.shape == "plane":
        return plane_counts(a["normal"], a["offset"], rows, cos_min)
    if model.shape == "sphere":
        return curved_counts(a["center"], a["center"], a["radius"], rows, cos_min, False, _EPS)
    return curved_counts(a["point"], a["axis"], a["radius"], rows, cos_min, True, _EPS)


def compiled_score(self, model: Model, live: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    """``ShapeSearch._score`` with the compiled counts: the same sample, drawn from the same stream."""
    subset = live[rng.choice(len(live), min(len(live), max(size, 20)), replace=False)]
    rows = take_rows(self._side_by_side, subset)
    if rows.shape[1] < 7:  # no noise model: every point has the fixed distance
        rows = np.column_stack([rows, np.full(len(rows), self.params.distance_threshold_m)])
    return counts_of(model, rows, self.params.normal_threshold_deg) * (len(live) / len(subset))


def best_of(cloud, repeat: int) -> tuple[dict[str, float], wba_rules.Extraction]:
    """The best of ``repeat`` extractions' rounds stage and whole call, and the last extraction."""
    best, found = None, None
    for _ in range(repeat):
        start = time.perf_counter()
        found = wba_rules.extract_primitives(cloud, rng=0)
        times = {"rounds": found.timings_s["ransac"], "whole": time.perf_counter() - start}
        best = times if best is None else {k: min(best[k], v) for k, v in times.items()}
    return best, found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scans", nargs="*", default=list(DEFAULT_SCANS), metavar="SCAN",
                        help=f"names from benchmarks/scans.py (default: {', '.join(DEFAULT_SCANS)})")
    parser.add_argument("--repeat", type=int, default=3, metavar="N", help="runs of each; the best is printed")
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data", help="the shared data folder")
    args = parser.parse_args(argv)
    if numba is None:
        sys.exit("error: numba is not installed; see this script's docstring for how to run it beside the environment")
    unknown = [name for name in args.scans if name not in SCANS]
    if unknown:
        parser.error(f"unknown scan(s): {', '.join(unknown)}; choose from {', '.join(SCANS)}")
    started = time.strftime("%Y-%m-%d %H:%M")
    print("\n".join(machine_lines()), f"numba {numba.__version__}", sep="\n", end="\n\n")
    numpy_score = search.ShapeSearch._score
    header = f"{'scan':16s} {'rounds s':>9s} {'compiled':>9s} {'whole s':>8s} {'compiled':>9s}  same primitives"
    print(header, "-" * len(header), sep="\n")
    for name in args.scans:
        relative, options = SCANS[name]
        cloud = load_cloud(args.data / relative, **options)
        runs = {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for label, score in (("numpy", numpy_score), ("compiled", compiled_score)):
                search.ShapeSearch._score = score
                try:
                    wba_rules.extract_primitives(cloud, rng=0)  # compiles, and warms the caches
                    runs[label] = best_of(cloud, args.repeat)
                finally:
                    search.ShapeSearch._score = numpy_score
        (a, first), (b, second) = runs["numpy"], runs["compiled"]
        same = [(p.type, p.inlier_count, p.rms) for p in first.primitives] == \
            [(p.type, p.inlier_count, p.rms) for p in second.primitives]
        print(f"{name:16s} {a['rounds']:9.3f} {b['rounds']:9.3f} {a['whole']:8.2f} {b['whole']:9.2f}  "
              f"{'yes' if same else 'NO'}", flush=True)
    print(f"\nbest of {args.repeat} after a first run of each; started {started}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
