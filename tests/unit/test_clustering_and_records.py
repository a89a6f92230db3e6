"""Euclidean clustering, voxel maps and the primitives JSON format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wba_rules import FormatError, read_primitives
from wba_rules.perception.clustering import euclidean_clusters
from wba_rules.perception.records import decode_ranges, encode_ranges
from wba_rules.perception.voxels import voxelize


def test_two_blobs_are_two_clusters_largest_first(rng):
    a = rng.normal(0, 0.01, (100, 3))
    b = rng.normal(0, 0.01, (300, 3)) + [1.0, 0, 0]
    labels = euclidean_clusters(np.vstack([a, b]), 0.05)
    assert set(labels[:100]) == {1} and set(labels[100:]) == {0}


def test_a_chain_of_close_points_is_one_cluster():
    chain = np.column_stack([np.arange(100) * 0.01, np.zeros(100), np.zeros(100)])
    assert set(euclidean_clusters(chain, 0.015)) == {0}


def test_voxel_grid_maps_back_to_every_point(rng):
    points = rng.uniform(0, 0.1, (1000, 3))
    grid = voxelize(points, 0.02)
    every = grid.points_of(np.arange(len(grid.centers)))
    np.testing.assert_array_equal(every, np.arange(1000))
    some = grid.points_of(np.array([3]))
    assert set(grid.point_voxel[some]) == {3}
    np.testing.assert_allclose(grid.centers[3], points[some].mean(axis=0))


def test_ranges_round_trip():
    indices = np.array([0, 1, 2, 5, 7, 8, 100])
    assert encode_ranges(indices) == [[0, 3], [5, 6], [7, 9], [100, 101]]
    np.testing.assert_array_equal(decode_ranges(encode_ranges(indices)), indices)


def _write(path, data):
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("data, message", [
    ({"format": "something-else"}, "not a primitives file"),
    ({"format": "wba-rules/primitives", "format_version": 99}, "format_version 99 is not supported"),
    ({"format": "wba-rules/primitives", "format_version": 1, "world_from_input": [[1]], "sensor_position": [0, 0, 0],
      "primitives": []}, r"world_from_input: expected 4 items, got 1"),
])
def test_bad_primitive_files(tmp_path, data, message):
    with pytest.raises(FormatError, match=message):
        read_primitives(_write(tmp_path / "p.json", data))


def test_not_json(tmp_path):
    (tmp_path / "p.json").write_text("{nope")
    with pytest.raises(FormatError, match=r"p\.json: not a JSON file"):
        read_primitives(tmp_path / "p.json")


def test_bad_record(tmp_path):
    data = {"format": "wba-rules/primitives", "format_version": 1, "world_from_input": np.eye(4).tolist(),
            "sensor_position": [0, 0, 0], "primitives": [{"type": "torus"}]}
    with pytest.raises(FormatError, match=r"primitives\[0\]\.type: unknown value 'torus'; expected one of plane, "
                                          r"cylinder, sphere"):
        read_primitives(_write(tmp_path / "p.json", data))


def test_duplicate_primitive_ids_are_refused(tmp_path):
    from wba_rules.perception.records import write_primitives
    from tests.helpers import many_primitives

    document = many_primitives(3)
    write_primitives(document, tmp_path / "p.json")
    data = json.loads((tmp_path / "p.json").read_text())
    data["primitives"][2]["id"] = data["primitives"][0]["id"]
    with pytest.raises(FormatError, match=r"p\.json: primitives\[2\]: duplicate id 'P000000'"):
        read_primitives(_write(tmp_path / "p.json", data))


def test_voxels_are_numbered_by_cell_and_hold_the_points_of_their_cell(rng):
    # a reference grouping by a dictionary of integer cells, independent of the sort voxelize uses
    points = np.round(rng.uniform(-0.3, 0.5, (5000, 3)), 3)  # rounded: many points share a cell, some its boundary
    grid = voxelize(points, 0.05)
    cells = np.floor((points - points.min(axis=0)) / 0.05).astype(np.int64)
    groups: dict[tuple, list[int]] = {}
    for k, cell in enumerate(map(tuple, cells)):
        groups.setdefault(cell, []).append(k)
    assert len(grid.centers) == len(groups)
    for voxel, cell in enumerate(sorted(groups)):  # numbered in the order of the cells
        members = grid.points_of(np.array([voxel]))
        np.testing.assert_array_equal(members, groups[cell])
        np.testing.assert_allclose(grid.centers[voxel], points[groups[cell]].mean(axis=0))
    np.testing.assert_array_equal(grid.sizes, [len(groups[c]) for c in sorted(groups)])


@pytest.mark.parametrize("span", [7, 3000, 10**12])  # a counting sort below the keys' count, a stable sort above
def test_points_grouped_by_key_keep_their_order_within_each_group(rng, span):
    # against a dictionary of keys: groups numbered in the keys' order, each holding its points in index order,
    # which is what a draw from a group picks by
    from wba_rules.perception.voxels import group_points

    keys = rng.integers(0, span, 4000)
    points = rng.normal(size=(4000, 3))
    grid = group_points(points, keys)
    groups: dict[int, list[int]] = {}
    for k, key in enumerate(keys.tolist()):
        groups.setdefault(key, []).append(k)
    assert len(grid.centers) == len(groups)
    for number, key in enumerate(sorted(groups)):
        np.testing.assert_array_equal(np.flatnonzero(grid.point_voxel == number), groups[key])
        members = groups[key]
        u = (np.arange(len(members)) + 0.5) / len(members)  # one draw in each member's share of [0, 1)
        np.testing.assert_array_equal(grid.draw(np.array([number]), u[None, :])[0], members)
        np.testing.assert_allclose(grid.centers[number], points[members].mean(axis=0))
