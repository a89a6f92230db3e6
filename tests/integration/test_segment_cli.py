"""wba segment and the noise and segmentation options of wba extract, from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers import write_pcd
from wba_rules.cli.main import main
from wba_rules.input import load_cloud
from wba_rules.perception.synthetic import make_room


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    """A ray-cast room as a PCD in the world frame with the sensor at its VIEWPOINT-less origin moved in: the
    points relative to the sensor, and NaN rows a depth image would have."""
    scene = make_room(0, noise_m=0.002)
    points = scene.points - scene.sensor
    holes = np.full((1000, 3), np.nan)
    path = write_pcd(tmp_path_factory.mktemp("segment") / "room.pcd", np.concatenate([points, holes]))
    return scene, path


def majority(labels: np.ndarray, scene, name: str) -> int:
    truth = [t.name for t in scene.truths].index(name)
    mine = labels[: len(scene.points)][scene.labels == truth]
    return int(np.bincount(mine[mine >= 0]).argmax())


def test_lccp_labels_one_per_point_of_the_file_with_the_box_apart_from_the_floor(room, tmp_path, capsys):
    scene, path = room
    out = tmp_path / "labels.npy"
    assert main(["segment", str(path), "--segmentation", "lccp", "-o", str(out)]) == 0
    labels = np.load(out)
    assert labels.shape == (len(scene.points) + 1000,) and labels.dtype == np.int64
    assert (labels[len(scene.points):] == -1).all()  # the NaN rows
    assert majority(labels, scene, "floor") != majority(labels, scene, "box top")
    assert majority(labels, scene, "box top") == majority(labels, scene, "box front")  # one convex part
    sizes = np.bincount(labels[labels >= 0])
    assert (np.diff(sizes) <= 0).all()  # 0 is the largest

    euclidean = tmp_path / "euclidean.npy"
    assert main(["segment", str(path), "--segmentation", "euclidean", "-o", str(euclidean)]) == 0
    touching = np.load(euclidean)
    assert majority(touching, scene, "floor") == majority(touching, scene, "box top")  # one cluster


def test_the_ply_holds_the_valid_points_and_their_segments(room, tmp_path):
    scene, path = room
    ply, npy = tmp_path / "s.ply", tmp_path / "s.npy"
    assert main(["segment", str(path), "--segmentation", "lccp", "-o", str(ply)]) == 0
    assert main(["segment", str(path), "--segmentation", "lccp", "-o", str(npy)]) == 0
    back = load_cloud(str(ply))
    np.testing.assert_allclose(back.points, (scene.points - scene.sensor).astype(np.float32), atol=1e-6)
    header, body = ply.read_bytes().split(b"end_header\n", 1)
    rows = np.frombuffer(body, dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("segment", "<i4")])
    np.testing.assert_array_equal(rows["segment"], np.load(npy)[: len(scene.points)])
    assert b"property int segment" in header


def test_without_an_output_it_prints_the_sizes(room, capsys):
    _, path = room
    assert main(["segment", str(path), "--segmentation", "none"]) == 0
    out = capsys.readouterr().out
    assert out.strip().endswith(f"1 segments (none) of {len(room[0].points)} valid points; 0 in no segment, "
                                "1000 not valid")


@pytest.mark.parametrize("argv, message", [
    (["-o", "{out}.txt"], "{out}.txt: cannot tell the format from the name: expected a name ending in .ply or .npy"),
    (["--segmentation", "watershed"], "argument --segmentation: invalid choice: 'watershed'"),
    (["--cells", "octree"], "argument --cells: invalid choice: 'octree'"),
    (["--noise", "loud"], "The 'noise' parameter must be one of 'none', 'auto', 'kinect' or a float in [0, 0.5]"),
    (["--noise", "0.7"], "The 'noise' parameter must be one of"),
    (["--lccp-seed-m", "0.01"], "The 'lccp_seed_m' parameter (0.01) must be at least twice 'lccp_voxel_m' (0.0075)"),
    (["--lccp-concavity-deg", "-1"], "The 'lccp_concavity_deg' parameter must be a float in [0, 180]"),
])
def test_bad_options_exit_2_with_one_line_and_write_nothing(room, tmp_path, capsys, argv, message):
    _, path = room
    out = tmp_path / "labels"
    argv = [a.format(out=out) for a in argv]
    code = main(["segment", str(path), *argv])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message.format(out=out) in err, err
    assert list(tmp_path.iterdir()) == []


def test_extract_records_the_noise_model_it_used(room, tmp_path):
    _, path = room
    out = tmp_path / "p.json"
    assert main(["extract", str(path), "--noise", "auto", "--up", "0,0,1", "-o", str(out)]) == 0
    parameters = json.loads(out.read_text())["parameters"]
    assert parameters["noise"] == "auto" and parameters["noise_source"] == "auto"
    # the room's noise is 2 mm along the rays: a few mm at most across its surfaces, not quantised
    assert 0.0005 < parameters["noise_sigma0_m"] + parameters["noise_quadratic_per_m"] * 9 < 0.004
    assert parameters["noise_step_per_m"] == 0.0
    fixed = tmp_path / "fixed.json"
    assert main(["extract", str(path), "--noise", "0.004", "--up", "0,0,1", "-o", str(fixed)]) == 0
    parameters = json.loads(fixed.read_text())["parameters"]
    assert (parameters["noise_sigma0_m"], parameters["noise_quadratic_per_m"], parameters["noise_source"]) == \
        (0.004, 0.0, "fixed")


def test_extract_with_debiased_fits_records_them_and_the_noise_along_the_rays(room, tmp_path):
    # the default is debiased; auto is the same without the correction
    _, path = room
    plain, debiased = tmp_path / "auto.json", tmp_path / "debiased.json"
    assert main(["extract", str(path), "--up", "0,0,1", "--curved-fit", "auto", "-o", str(plain)]) == 0
    assert main(["extract", str(path), "--up", "0,0,1", "-o", str(debiased)]) == 0
    first, second = json.loads(plain.read_text()), json.loads(debiased.read_text())
    assert (first["parameters"]["curved_fit"], second["parameters"]["curved_fit"]) == ("auto", "debiased")
    # the room's noise is along the rays: seen obliquely, its floor spreads less across itself than that
    assert 1.0 < second["parameters"]["noise_ray_factor"] <= 2.0
    assert second["parameters"]["noise_ray_factor"] == first["parameters"]["noise_ray_factor"]
    radii = [(a["radius"], b["radius"]) for a, b in zip(first["primitives"], second["primitives"])
             if a["type"] != "plane" and a["type"] == b["type"]]
    assert radii and any(abs(a - b) > 1e-6 for a, b in radii)
    # planes are fitted the same way either way; the free points the curved fits claim last (claim_free_points)
    # may move a point at a border: on this room one of the box top's 4,096 went to the mug on it
    planes = [[p for p in doc["primitives"] if p["type"] == "plane"] for doc in (first, second)]
    assert [(p["normal"], p["offset"]) for p in planes[0]] == [(p["normal"], p["offset"]) for p in planes[1]]
    assert all(abs(a["inlier_count"] - b["inlier_count"]) <= max(2, a["inlier_count"] // 1000)
               for a, b in zip(*planes))


def test_an_unknown_curved_fit_exits_2_with_one_line(room, tmp_path, capsys):
    _, path = room
    assert main(["extract", str(path), "--curved-fit", "unbiased", "-o", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "curved" in err[0]
    assert list(tmp_path.iterdir()) == []
