"""`wba pipeline` and run_pipeline on rendered rooms: frames on disk to primitives, hypotheses and a report."""

from __future__ import annotations

import json
import contextlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.conftest import REPO
from tests.rgbd_room import BLOCK, look_at, render, walk
from wba_rules.cli.main import main
from wba_rules.errors import RegistrationError
from wba_rules.input.sequence import read_frames
from wba_rules.pipeline import STAGES, PipelineSettings, landmarks, run_pipeline
from wba_rules.registration import Trajectory, read_trajectory, write_trajectory
from wba_rules.rules import load_ruleset

ARMAR3 = REPO / "rulesets" / "armar3.yaml"
INTRINSICS = "525,525,319.5,239.5"


def _write_pgm(path: Path, depth_m: np.ndarray) -> None:
    """16-bit big-endian binary PGM in millimetres (slambook2's encoding); 0 where there is no depth."""
    raw = np.where(np.isfinite(depth_m), np.rint(depth_m * 1000), 0).astype(">u2")
    path.write_bytes(f"P5\n{depth_m.shape[1]} {depth_m.shape[0]}\n65535\n".encode() + raw.tobytes())


def _write_frames(folder: Path, frames) -> tuple[str, str]:
    (folder / "depth").mkdir(parents=True)
    (folder / "color").mkdir()
    for k, frame in enumerate(frames, 1):
        _write_pgm(folder / "depth" / f"{k}.pgm", frame.depth_m)
        Image.fromarray(frame.color).save(folder / "color" / f"{k}.png")
    return str(folder / "depth" / "*.pgm"), str(folder / "color" / "*.png")


@pytest.fixture(scope="module")
def room_frames():
    # looking at the block's top, so that a person would call it a table
    return walk(3, noise_at_1m_m=0.0015, seed=2, target=[0.0, 0.9, 0.6])


@pytest.fixture(scope="module")
def room_on_disk(tmp_path_factory, room_frames):
    folder = tmp_path_factory.mktemp("room")
    depth, color = _write_frames(folder, room_frames)
    truth = Trajectory(np.stack([np.linalg.inv(room_frames[0].pose) @ f.pose for f in room_frames]),
                       np.arange(3, dtype=float))
    write_trajectory(truth, folder / "truth.txt")
    return folder, depth, color


@pytest.fixture(scope="module")
def room_result(room_frames):
    truth = np.stack([np.linalg.inv(room_frames[0].pose) @ f.pose for f in room_frames])
    stages = []

    @contextlib.contextmanager
    def stage(name, total):
        steps = []
        yield lambda: steps.append(1)
        stages.append((name, total, len(steps)))

    result = run_pipeline(room_frames, ruleset=load_ruleset(ARMAR3), reference=truth, stage=stage)
    return result, stages


def test_every_stage_runs_timed_with_its_progress(room_result):
    result, stages = room_result
    assert [s[0] for s in stages] == list(STAGES)
    assert stages[0][1] == stages[0][2] == 3  # three pairs: (1, 0), (2, 1), (2, 0)
    assert set(result.timings_s) == set(STAGES) and all(t >= 0 for t in result.timings_s.values())


def test_the_estimated_trajectory_matches_the_rendered_one(room_result):
    result, _ = room_result
    assert result.poses_from == "estimated"
    assert result.trajectory_error.ate_rmse_m < 0.01


def test_the_room_floor_is_level_at_zero_and_the_block_top_is_a_table_top(room_result):
    result, _ = room_result
    planes = [p for p in result.extraction.primitives if p.type == "plane"]
    large = [p for p in planes if p.area > 1.0]  # the floor and the walls
    level, upright = np.cos(np.deg2rad(3)), np.sin(np.deg2rad(3))
    assert all(p.normal[2] > level or abs(p.normal[2]) < upright for p in large)
    floor = max((p for p in large if p.normal[2] > level), key=lambda p: p.area)
    assert abs(floor.centroid[2]) < 0.02 and floor.area > 2.0
    top = [p for p in planes if p.normal[2] > 0.99 and abs(p.centroid[2] - BLOCK[1][2]) < 0.03]
    assert top, "the block's top, 0.75 m above the floor, is a level plane"
    said = "\n".join(landmarks(result.extraction, result.derivation))
    assert f"floor: {floor.id}" in said and "table top: " in said and " at 0.7" in said
    supported = {r["primitive_id"] for r in result.derivation.records() if r["affordance"] == "Support"}
    assert floor.id in supported


def test_known_poses_skip_registration(room_frames):
    truth = np.stack([f.pose for f in room_frames])
    result = run_pipeline(room_frames, poses=truth, settings=PipelineSettings(voxel_m=0.03))
    assert result.poses_from == "given" and result.pairs == []
    np.testing.assert_array_equal(result.trajectory.poses, truth)
    # in the world's own frame the floor is at z = 0 already: up auto finds it
    assert any(p.type == "plane" and p.normal[2] > 0.99 for p in result.extraction.primitives)


def test_the_frames_own_poses_are_used_when_asked(room_frames):
    result = run_pipeline(room_frames, use_frame_poses=True, settings=PipelineSettings(voxel_m=0.03))
    assert result.poses_from == "given"
    stripped = [type(f)(f.depth_m, f.intrinsics, f.source, f.color, f.timestamp, None) for f in room_frames]
    with pytest.raises(Exception, match="some frames have no pose"):
        run_pipeline(stripped, use_frame_poses=True)


def test_the_command_line_writes_everything_it_is_asked_for(tmp_path, room_on_disk, capsys):
    folder, depth, color = room_on_disk
    report, trajectory, kb = tmp_path / "report", tmp_path / "traj.txt", tmp_path / "kb.sqlite"
    code = main(["pipeline", "--depth", depth, "--color", color, "--intrinsics", INTRINSICS, "--depth-scale", "1000",
                 "--ruleset", str(ARMAR3), "--voxel", "0.03", "--reference", str(folder / "truth.txt"),
                 "--report", str(report), "--trajectory-out", str(trajectory), "--kb", str(kb), "--json"])
    out = capsys.readouterr().out
    assert code == 0
    summary = json.loads(out)
    assert summary["format"] == "wba-rules/pipeline" and summary["poses"] == "estimated"
    assert summary["trajectory_error"]["ate_rmse_m"] < 0.01
    assert summary["primitives"]["plane"] >= 6 and summary["hypotheses"] > 0
    assert set(summary["timings_s"]) == set(STAGES)
    assert {"registered.ply", "scene.html", "cloud.png", "primitives.png", "segments.png",
            "affordances.png"} <= {p.name for p in report.iterdir()}
    back = read_trajectory(trajectory)
    assert len(back) == 3 and np.allclose(back.poses[0], np.eye(4), atol=1e-6)
    # the KB's scene points at the registered cloud, so wba report finds the points again
    assert main(["report", "--kb", str(kb), "-o", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / "cloud.png").exists()
    assert (tmp_path / "again" / "segments.png").exists()  # the PLY keeps each point's segment


def test_the_command_line_summary_says_what_it_found(tmp_path, room_on_disk, capsys):
    folder, depth, color = room_on_disk
    code = main(["pipeline", "--depth", depth, "--color", color, "--intrinsics", INTRINSICS, "--depth-scale", "1000",
                 "--ruleset", str(ARMAR3), "--poses", str(folder / "truth.txt"), "--voxel", "0.03"])
    out = capsys.readouterr().out
    assert code == 0
    assert "3 frames, poses given" in out and "Time per stage:" in out and "floor: P" in out


def test_a_progress_bar_per_stage_counts_its_steps(capsys):
    from wba_rules.cli.pipeline import _progress

    with _progress(True) as stage:
        with stage("registration", 3) as advance:
            for _ in range(3):
                advance()
        with stage("merging", 1) as advance:
            advance()
    err = capsys.readouterr().err
    assert "registration" in err and "3/3" in err and "merging" in err and "1/1" in err


def test_quiet_prints_nothing(tmp_path, room_on_disk, capsys):
    folder, depth, color = room_on_disk
    assert main(["pipeline", "--depth", depth, "--color", color, "--intrinsics", INTRINSICS, "--depth-scale",
                 "1000", "--ruleset", str(ARMAR3), "--poses", str(folder / "truth.txt"), "--voxel", "0.03",
                 "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def _refused(args, capsys) -> str:
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.startswith("wba: error: ") and "\n" not in err
    return err


def test_missing_intrinsics_are_refused(room_on_disk, capsys):
    _, depth, color = room_on_disk
    err = _refused(["pipeline", "--depth", depth, "--ruleset", str(ARMAR3)], capsys)
    assert "need the camera's intrinsics" in err


def test_frames_of_different_sizes_are_refused_naming_the_file(tmp_path, room_on_disk, capsys):
    folder, depth, _ = room_on_disk
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    for name in ("1.pgm", "2.pgm"):
        (mixed / name).write_bytes((folder / "depth" / name).read_bytes())
    _write_pgm(mixed / "3.pgm", np.full((240, 320), 2.0))
    err = _refused(["pipeline", "--depth", str(mixed / "*.pgm"), "--intrinsics", INTRINSICS, "--ruleset",
                    str(ARMAR3)], capsys)
    assert "3.pgm" in err and ("320x240" in err or "intrinsics" in err)


def test_an_unknown_depth_encoding_is_refused(room_on_disk, capsys):
    _, depth, _ = room_on_disk
    code = main(["pipeline", "--depth", depth, "--intrinsics", INTRINSICS, "--depth-encoding", "kinect2",
                 "--ruleset", str(ARMAR3)])
    assert code == 2 and "invalid choice: 'kinect2'" in capsys.readouterr().err


def test_a_depth_file_in_no_known_format_is_refused(tmp_path, capsys):
    (tmp_path / "1.pgm").write_bytes(b"GIF89a not a depth image")
    err = _refused(["pipeline", "--depth", str(tmp_path / "*.pgm"), "--intrinsics", INTRINSICS, "--ruleset",
                    str(ARMAR3)], capsys)
    assert "1.pgm" in err


def test_frames_that_cannot_be_registered_leave_nothing_behind(tmp_path, capsys):
    frames = [render(look_at([-2.0, -1.5, 1.4], [0.0, 0.9, 0.5])),
              render(look_at([-2.0, -1.5, 1.4], [-2.4, -1.9, 1.4]))]
    depth, color = _write_frames(tmp_path / "apart", frames)
    report, kb, trajectory = tmp_path / "report", tmp_path / "kb.sqlite", tmp_path / "t.txt"
    err = _refused(["pipeline", "--depth", depth, "--color", color, "--intrinsics", INTRINSICS, "--depth-scale",
                    "1000", "--ruleset", str(ARMAR3), "--report", str(report), "--kb", str(kb),
                    "--trajectory-out", str(trajectory)], capsys)
    assert "frames 0 and 1 cannot be registered" in err and "2.pgm" in err
    assert not report.exists() and not kb.exists() and not trajectory.exists()


def test_poses_that_are_not_one_per_frame_are_refused(tmp_path, room_on_disk, capsys):
    folder, depth, color = room_on_disk
    (tmp_path / "two.txt").write_text("0 0 0 0 0 0 1\n0 0 0 0 0 0 1\n")
    err = _refused(["pipeline", "--depth", depth, "--intrinsics", INTRINSICS, "--ruleset", str(ARMAR3),
                    "--poses", str(tmp_path / "two.txt")], capsys)
    assert "2 poses for 3 frames" in err


def test_a_bad_ruleset_is_refused_before_the_frames_are_read(tmp_path, capsys):
    (tmp_path / "bad.yaml").write_text("name: [")
    err = _refused(["pipeline", "--depth", str(tmp_path / "none*.pgm"), "--ruleset", str(tmp_path / "bad.yaml")],
                   capsys)
    assert "bad.yaml" in err


def test_frames_one_way_only(room_on_disk, capsys):
    _, depth, _ = room_on_disk
    err = _refused(["pipeline", "a.pcd", "--depth", depth, "--ruleset", str(ARMAR3)], capsys)
    assert "give the frames one way" in err


def test_pipeline_settings_out_of_range_are_refused():
    with pytest.raises(Exception, match="voxel must be between"):
        PipelineSettings(voxel_m=5.0)
    with pytest.raises(Exception, match="unknown merge method"):
        PipelineSettings(merge="poisson")


def test_read_frames_from_disk_is_what_was_rendered(room_on_disk, room_frames):
    _, depth, color = room_on_disk
    frames = read_frames(depth, color=color, intrinsics=INTRINSICS, depth_scale=1000)
    assert [Path(f.source).name for f in frames] == ["1.pgm", "2.pgm", "3.pgm"]
    np.testing.assert_allclose(frames[1].depth_m, room_frames[1].depth_m, atol=0.0006)  # millimetre rounding
    np.testing.assert_array_equal(frames[2].color, room_frames[2].color)


def test_a_registration_failure_in_the_library_is_typed(tmp_path):
    frames = [render(look_at([-2.0, -1.5, 1.4], [0.0, 0.9, 0.5])),
              render(look_at([-2.0, -1.5, 1.4], [-2.4, -1.9, 1.4]))]
    with pytest.raises(RegistrationError):
        run_pipeline(frames)


def test_organized_clouds_are_frames_too(tmp_path, data_dir, capsys):
    # The same Kinect frame twice: the camera did not move.
    frame = str(data_dir / "pcl" / "grabber_sequence" / "frame_20121214T142255.814212.pcd")
    trajectory = tmp_path / "t.txt"
    assert main(["pipeline", frame, frame, "--ruleset", str(ARMAR3), "--json", "--trajectory-out",
                 str(trajectory)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["poses"] == "estimated" and summary["pairs"][0]["agreement"] > 0.95
    np.testing.assert_allclose(read_trajectory(trajectory).poses[1], np.eye(4), atol=1e-3)
    assert summary["primitives"]["plane"] >= 1


def test_an_organized_cloud_that_is_no_camera_image_is_refused(data_dir, capsys):
    stairs = str(data_dir / "stair-perception" / "0000_cloud.pcd")
    err = _refused(["pipeline", stairs, stairs, "--ruleset", str(ARMAR3)], capsys)
    assert "0000_cloud.pcd" in err and "not a pinhole image" in err
