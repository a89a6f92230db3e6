"""The wba command line: outputs, exit codes, one-line errors, nothing stored lost."""

from __future__ import annotations

import re

import json
import subprocess
import sys

import numpy as np
import pytest

from tests.helpers import plane_points, write_pcd
from wba_rules import read_primitives
from wba_rules.cli.main import main
from wba_rules.perception.synthetic import make_scene

RECORD_KEYS = {"plane": {"normal", "offset"}, "cylinder": {"point", "axis", "radius", "length"},
               "sphere": {"center", "radius"}}
COMMON_KEYS = {"id", "type", "area", "centroid", "inlier_count", "rms", "expected_rms"}


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    scene = make_scene(0, noise_m=0.002, spacing_m=0.008)
    path = tmp_path_factory.mktemp("cli") / "scene.xyz"
    np.savetxt(path, scene.points - scene.sensor)  # an XYZ file's sensor is at its origin
    return path


def test_extract_writes_the_documented_json(scene_file, tmp_path, capsys):
    out = tmp_path / "p.json"
    assert main(["extract", str(scene_file), "--up", "0,0,1", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["format"] == "wba-rules/primitives" and data["format_version"] == 3
    # z up already, and z = 0 moved onto the floor, which the scene puts 1.4 m below its sensor
    expected = np.eye(4)
    expected[2, 3] = 1.4
    assert np.allclose(data["world_from_input"], expected, atol=0.01)
    assert data["parameters"]["voxel_size_m"] == 0.005 and data["seed"] == 0
    assert {r["type"] for r in data["primitives"]} == {"plane", "cylinder", "sphere"}
    for record in data["primitives"]:
        assert COMMON_KEYS | RECORD_KEYS[record["type"]] <= set(record)
        others = set().union(*RECORD_KEYS.values()) - RECORD_KEYS[record["type"]]
        assert not others & set(record)
    assert read_primitives(out).primitives


def test_the_command_line_and_the_library_find_the_same_primitives_for_a_seed(scene_file, tmp_path):
    # with --up auto the frame draws from the seed too: each must draw from the seed the same way
    import wba_rules
    from wba_rules.input import load_cloud

    out = tmp_path / "p.json"
    assert main(["extract", str(scene_file), "--seed", "3", "-o", str(out)]) == 0
    library = wba_rules.extract_primitives(load_cloud(scene_file), rng=3)
    cli = read_primitives(out)
    assert [(p.type, p.inlier_count) for p in cli.primitives] == \
        [(p.type, p.inlier_count) for p in library.primitives]
    assert np.allclose(cli.world_from_input, library.frame.world_from_input)


def test_extract_prints_a_table_without_output(scene_file, capsys):
    assert main(["extract", str(scene_file), "--up", "0,0,1", "--shapes", "plane"]) == 0
    table = capsys.readouterr().out
    assert table.splitlines()[0].split()[:3] == ["id", "type", "model"]
    assert "plane" in table and "cylinder" not in table


def test_extract_verbose_gives_the_time_of_each_stage_in_order(scene_file, capsys):
    from wba_rules.perception.extraction import STAGES

    assert main(["-v", "extract", str(scene_file), "--up", "0,0,1", "--shapes", "plane"]) == 0
    captured = capsys.readouterr()
    line = next(x for x in captured.err.splitlines() if x.startswith("time per stage: "))
    stages = dict(re.findall(r"(\w+) ([0-9.]+) s", line))
    # every stage, in the order they run: a clock entry missed or moved gives a missing or negative time
    assert list(stages) == list(STAGES) and all(float(v) >= 0 for v in stages.values())
    assert main(["extract", str(scene_file), "--up", "0,0,1", "--shapes", "plane"]) == 0
    assert "time per stage" not in capsys.readouterr().err  # only with -v


def test_parameters_are_settable_from_the_cli(scene_file, tmp_path):
    out = tmp_path / "p.json"
    main(["extract", str(scene_file), "--up", "0,0,1", "--voxel-size-m", "0.01", "--distance-threshold-m", "0.015",
          "--seed", "3", "-o", str(out)])
    data = json.loads(out.read_text())
    assert data["parameters"]["voxel_size_m"] == 0.01 and data["parameters"]["distance_threshold_m"] == 0.015
    assert data["seed"] == 3


def test_pose_is_used_and_recorded(scene_file, tmp_path):
    pose = np.eye(4)
    pose[:3, 3] = [0, 0, 0.5]
    np.savetxt(tmp_path / "pose.txt", pose)
    out, unposed = tmp_path / "p.json", tmp_path / "identity.json"
    assert main(["extract", str(scene_file), "--pose", str(tmp_path / "pose.txt"), "-o", str(out)]) == 0
    np.savetxt(tmp_path / "identity.txt", np.eye(4))
    assert main(["extract", str(scene_file), "--pose", str(tmp_path / "identity.txt"), "-o", str(unposed)]) == 0
    data, reference = json.loads(out.read_text()), json.loads(unposed.read_text())
    assert data["frame"]["method"] == "pose" and data["world_from_input"][2][3] == 0.5
    # the pose moved every primitive up by its 0.5 m and turned none
    assert len(data["primitives"]) == len(reference["primitives"])
    for moved, still in zip(data["primitives"], reference["primitives"]):
        assert np.allclose(np.subtract(moved["centroid"], still["centroid"]), [0, 0, 0.5], atol=1e-9)
        if moved["type"] == "plane":
            assert np.allclose(moved["normal"], still["normal"], atol=1e-9)


def _run(*args):
    return subprocess.run([sys.executable, "-m", "wba_rules.cli.main", *args], capture_output=True, text=True)


@pytest.mark.parametrize("make, args, message", [
    (None, ["missing.pcd"], "missing.pcd: no such file"),
    ("garbage", [], "bad.pcd: not a PCD file"),
    ("cloud", ["--units", "furlong"], "unknown unit 'furlong'"),
    ("cloud", ["--up", "0,0,0"], "the vector 0,0,0 has zero length"),
    ("cloud", ["--sensor", "1,2"], "--sensor: expected three finite numbers X,Y,Z, got '1,2'"),
    ("cloud", ["--sensor", "1,nan,2"], "--sensor: expected three finite numbers X,Y,Z, got '1,nan,2'"),
    ("cloud", ["--sensor", "up"], "--sensor: expected X,Y,Z, got 'up'"),
    ("cloud", ["--voxel-size-m", "-1"], "The 'voxel_size_m' parameter must be"),
    ("few", [], "fewer than tau_min"),
    ("nan", [], "no valid points"),
    ("line", [], "all points lie on one line"),
    ("empty", [], "the file is empty"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, make, args, message):
    path = tmp_path / "bad.pcd"
    if make == "garbage":
        path.write_bytes(b"\x00\x01garbage" * 100)
    elif make == "cloud":
        write_pcd(path, plane_points(np.random.default_rng(0), 500))
    elif make == "few":
        write_pcd(path, plane_points(np.random.default_rng(0), 20))
    elif make == "nan":
        write_pcd(path, np.full((20, 3), np.nan))
    elif make == "line":
        write_pcd(path, np.outer(np.linspace(0.5, 2.0, 400), [0.2, -0.1, 1.0]))
        args = ["--up", "0,-1,0"]
    elif make == "empty":
        path.write_bytes(b"")
    target = args[0] if make is None else str(path)
    result = _run("extract", target, *(args if make else args[1:]))
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in result.stderr


@pytest.mark.parametrize("sensor_mm, facing", [("0,0,2000", 1.0), ("0,0,-1500", -1.0)])
def test_the_sensor_given_is_recorded_and_plane_normals_face_it(tmp_path, sensor_mm, facing):
    """An XYZ file has no sensor position: --sensor gives it, in the file's units and frame."""
    rng = np.random.default_rng(0)
    floor = np.column_stack([rng.uniform(-0.2, 0.2, (8000, 2)), rng.normal(0, 0.001, 8000)]) * 1000  # millimetres
    path = tmp_path / "floor.xyz"
    np.savetxt(path, floor)
    out = tmp_path / "p.json"
    assert main(["extract", str(path), "--units", "mm", "--up", "0,0,1", "--sensor", sensor_mm, "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["sensor_position"] == pytest.approx([float(v) / 1000 for v in sensor_mm.split(",")])
    (plane,) = data["primitives"]
    assert plane["normal"][2] == pytest.approx(facing, abs=1e-3)


def test_failed_extraction_keeps_an_existing_output(tmp_path):
    out = tmp_path / "p.json"
    out.write_text("previous results")
    (tmp_path / "bad.pcd").write_bytes(b"garbage")
    assert main(["extract", str(tmp_path / "bad.pcd"), "-o", str(out)]) == 2
    assert out.read_text() == "previous results"


def test_debug_shows_the_traceback(tmp_path):
    result = _run("--debug", "extract", str(tmp_path / "missing.pcd"))
    assert result.returncode != 0 and "Traceback" in result.stderr


def test_millimetre_warning_is_one_line(data_dir):
    result = _run("extract", str(data_dir / "sick-tof" / "static_scene.pcd"), "--shapes", "plane", "--up", "0,-1,0",
                  "--voxel-size-m", "5", "--segment-eps-m", "10", "--cluster-eps-m", "10",
                  "--distance-threshold-m", "5", "--normal-radius-m", "10", "--area-cell-m", "10",
                  "--sample-radius-m", "10", "--max-rounds", "2")
    warning = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1 and warning[0].startswith("wba: warning:") and "--units mm" in warning[0]


def test_usage_error_is_exit_2():
    assert _run("extract").returncode == 2


def test_the_options_are_built_without_the_extraction_the_kb_or_the_registration():
    # `wba --help` and a usage error took 1.4 s, importing the extraction, the store and the registration (SciPy,
    # owlready2) for the options' choices; a command imports what it runs
    heavy = ["wba_rules.perception.extraction", "wba_rules.kb.store", "wba_rules.registration.trajectory",
             "wba_rules.rules.engine", "open3d", "owlready2", "scipy", "matplotlib"]
    probe = ("import sys, contextlib, io\nfrom wba_rules.cli.main import main\n"
             "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n    main(['--help'])\n"
             f"print([m for m in {heavy!r} if m in sys.modules])")
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert loaded.stdout.strip() == "[]", loaded.stdout


# The mug's radius as PCL's own cylinder segmentation finds it (3.96 cm, quoted in issue 10; the data
# README: 'a cylinder of radius about 4 cm'): a source other than our extraction.
PCL_MUG_RADIUS_M = 0.0396


def test_demo_finds_the_table_and_the_mug_and_queries_the_kb(capsys, tmp_path):
    import json

    assert main(["demo", "-o", str(tmp_path / "demo.json")]) == 0
    out = capsys.readouterr().out
    assert "the table top" in out and "the mug" in out
    # the labels name what a person sees: the mug is an upright cylinder of PCL's radius standing on
    # an upward plane, the table top, below it
    records = {p["id"]: p for p in json.loads((tmp_path / "demo.json").read_text())["primitives"]}
    mug = records[re.search(r"cylinder standing on it \((P\d+)\)", out).group(1)]
    table = records[re.search(r"Largest upward plane \((P\d+)\)", out).group(1)]
    assert mug["type"] == "cylinder" and abs(mug["radius"] - PCL_MUG_RADIUS_M) < 0.003
    assert abs(mug["axis"][2]) > 0.95 and table["type"] == "plane" and table["normal"][2] > 0.98
    assert 0.0 < mug["centroid"][2] - table["centroid"][2] < 0.15  # a mug is about 10 cm tall
    assert "primitives asserted as OWL facts" in out and "(1 rows)" in out  # the desk is the one large support
    armar, small = out.split("rulesets/armar3.yaml")[1].split("rulesets/small-humanoid.yaml")
    mug = re.compile(r"mug \(P\d+\): (.*)")
    assert "Grasp" in mug.search(armar).group(1) and "Grasp" not in mug.search(small).group(1)
    table = re.compile(r"table top \(P\d+\): (.*)")
    assert "Support" in table.search(small).group(1) and "Support" not in table.search(armar).group(1)
