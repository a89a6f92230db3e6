"""A primitive's inlier indices name rows of the file it came from, not rows of the cleaned cloud."""

from __future__ import annotations

import numpy as np

from tests.helpers import write_pcd
from wba_rules import ExtractionParams, extract_primitives, load_cloud, world_frame


def test_inlier_indices_are_file_rows_even_with_missing_depth(tmp_path, rng):
    n = 3000
    xy = rng.uniform(-0.5, 0.5, size=(n, 2))
    points = np.column_stack([xy, 1.0 + rng.normal(0, 0.001, n)]).astype(np.float32)
    clutter = rng.uniform(-0.5, 0.5, size=(n // 3, 3)).astype(np.float32) + [0, 0, 2.0]  # off the plane
    rows = np.concatenate([points, clutter])
    rows[::3] = np.nan  # every third pixel without depth: file rows and cloud rows part ways
    order = rng.permutation(len(rows))
    rows = rows[order]
    path = write_pcd(tmp_path / "holes.pcd", rows)
    cloud = load_cloud(path)
    frame = world_frame(cloud, up=[0, 0, 1], rng=0)
    result = extract_primitives(cloud, ExtractionParams(), frame=frame, rng=0)
    plane = max((p for p in result.primitives if p.type == "plane"), key=lambda p: p.inlier_count)
    index = np.asarray(plane.inlier_indices)
    assert len(index) > 1000 and index.max() < len(rows)
    file_points = rows[index].astype(np.float64)
    assert np.isfinite(file_points).all()  # never a missing-depth row
    # every inlier, read from the file by its index, lies on the plane the record describes
    world = file_points @ frame.world_from_input[:3, :3].T + frame.world_from_input[:3, 3]
    distance = np.abs(world @ np.asarray(plane.normal) + plane.offset)  # normal . x + offset = 0 on the plane
    assert np.percentile(distance, 99) < 0.01
    # and they are the plane's points of the file, not the clutter's
    on_plane = np.abs(rows[:, 2] - 1.0) < 0.01
    assert on_plane[index].mean() > 0.99
