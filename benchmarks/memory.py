"""Peak memory and time of ``wba_rules.extract_primitives`` from 10^5 to 10^7 points (issue 10, point 7).

Each size runs in a fresh process, so its peak resident memory (``ru_maxrss``) is its own:
the synthetic scene is saved to an ``.npy`` first, and the child loads it, extracts, and
reports. Beside it, the same child's peak after loading the points only (the floor any
extraction of that cloud starts from) and the size of the points themselves.

    .venv/bin/python benchmarks/memory.py [--sizes 1e5 1e6 1e7]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CHILD = r"""
import json, resource, sys, time
import numpy as np
path, stage = sys.argv[1], sys.argv[2]
points = np.load(path)
loaded = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = {"loaded_mib": loaded / 1024}
if stage == "extract":
    import wba_rules
    from wba_rules.input import cloud_from_array, world_frame
    cloud = cloud_from_array(points, sensor_origin=[0.0, -1.5, 1.2])
    start = time.perf_counter()
    result = wba_rules.extract_primitives(cloud, frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    out.update(seconds=time.perf_counter() - start, primitives=len(result.primitives), voxels=result.voxels,
               timings={k: round(v, 2) for k, v in result.timings_s.items()})
out["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def machine() -> str:
    cpuinfo = Path("/proc/cpuinfo")
    model = re.search(r"^model name\s*:\s*(.+)$", cpuinfo.read_text(), re.M) if cpuinfo.exists() else None
    memory = re.search(r"^MemTotal:\s*(\d+) kB", Path("/proc/meminfo").read_text(), re.M)
    return (f"CPU: {model.group(1).strip() if model else platform.processor()}, {os.cpu_count()} logical cores; "
            f"RAM {int(memory.group(1)) / 2**20:.1f} GiB; load average {os.getloadavg()[0]:.2f}; "
            f"Python {platform.python_version()}, numpy {np.__version__}")


def run_child(path: Path, stage: str) -> dict:
    done = subprocess.run([sys.executable, "-c", CHILD, str(path), stage], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=[1e5, 1e6, 1e7], metavar="N")
    args = parser.parse_args(argv)
    from wba_rules.perception.synthetic import scaled_scene

    print(machine())
    print("scene: make_scene(0) resampled to N points (table, boxes, cylinders, spheres on a floor), 2 mm noise; "
          "extract_primitives defaults, up given\n")
    header = ["points", "points MiB", "loaded peak MiB", "extraction peak MiB", "peak / points", "voxels",
              "primitives", "time s"]
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for n in args.sizes:
            scene = scaled_scene(0, int(n), noise_m=0.002)
            path = Path(folder) / f"scene_{int(n)}.npy"
            np.save(path, scene.points)
            size_mib = scene.points.nbytes / 2**20
            del scene
            loaded = run_child(path, "load")
            extracted = run_child(path, "extract")
            rows.append([f"{int(np.load(path, mmap_mode='r').shape[0]):,}", f"{size_mib:.0f}",
                         f"{loaded['peak_mib']:.0f}", f"{extracted['peak_mib']:.0f}",
                         f"{extracted['peak_mib'] / size_mib:.1f}", f"{extracted['voxels']:,}",
                         str(extracted["primitives"]), f"{extracted['seconds']:.1f}"])
            print(f"  {rows[-1][0]} points: stages {extracted['timings']}", file=sys.stderr, flush=True)
            path.unlink()
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(header)]
    for line in [header, ["-" * w for w in widths], *rows]:
        print("  ".join(c.rjust(w) for c, w in zip(line, widths)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
