"""benchmarks/extraction.py: the targets it prints for the real frames."""

from __future__ import annotations

from tests.helpers import load_benchmark


def test_the_ratio_target_names_the_frames_whose_other_stages_alone_exceed_its_budget():
    bench = load_benchmark("extraction")
    lines = bench.target_lines([0.9, 1.2], [0.8, 1.2], [], [("table top", 0.53, 0.51), ("office1", 0.9, 8.3)])
    # each target names the frames that miss it, with their figures
    assert lines[0] == "640x480 frame under 1 s: MISSED (median 1.05 s, worst 1.20 s, " \
        f"{bench.os.cpu_count()} cores; over it: office1 1.20 s)"
    # 0.53 s besides the rounds against 0.7 x 0.73 s: no RANSAC, however fast, meets it there; office1 has room
    assert lines[1] == "at most 0.7x CGAL's time: MISSED (ours/CGAL median 1.00, worst 1.20; above it: table top " \
        "0.80, office1 1.20; our stages besides the RANSAC rounds alone take more than that on 1 frame(s): " \
        "table top 0.53 s of 0.51)"
    # a frame whose other stages alone take the second is named: no RANSAC, however fast, brings it under
    room = bench.target_lines([0.9, 2.5], [0.5, 0.2], [], [("table top", 0.5, 1.3), ("room", 1.4, 8.0)])
    assert room[0] == "640x480 frame under 1 s: MISSED (median 1.70 s, worst 2.50 s, " \
        f"{bench.os.cpu_count()} cores; over it: room 2.50 s; our stages besides the RANSAC rounds alone take 1 s " \
        "or more on 1 frame(s): room 1.40 s)"
    assert room[1] == "at most 0.7x CGAL's time: met (ours/CGAL median 0.35, worst 0.50)"
    met = bench.target_lines([0.5], [0.6], [], [("table top", 0.3, 0.5)])
    assert met[1] == "at most 0.7x CGAL's time: met (ours/CGAL median 0.60, worst 0.60)"


def test_the_real_frames_are_the_pcl_pcds_and_the_depth_images_read_as_scans_reads_them(tmp_path):
    bench = load_benchmark("extraction")
    for relative in ("pcl/office1.pcd", "pcl/grabber_sequence/frame_1.pcd", "tum-nyu-sun/TUM_depth.png",
                     "pcl/notes.txt"):
        (tmp_path / relative).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / relative).write_bytes(b"")
    root, frames, missing = bench.real_frames(False, tmp_path)
    assert root == tmp_path
    assert [f.relative for f in frames] == ["pcl/office1.pcd", "pcl/grabber_sequence/frame_1.pcd",
                                            "tum-nyu-sun/TUM_depth.png"]
    # a depth image needs its intrinsics and encoding, as the TUM dataset documents them
    assert frames[2].options == {"intrinsics": "525,525,319.5,239.5", "depth_encoding": "tum"}
    assert frames[2].label == "TUM office"
    # every scan the shared data should hold but this folder lacks is named, not dropped in silence
    assert "missing tum-nyu-sun/NYU_depth.pgm" in missing and "missing slambook2-rgbd/depth/1.pgm" in missing
    assert not any("pcl/" in note for note in missing)
    assert [f.relative for f in bench.real_frames(True, tmp_path)[1]] == ["pcl/office1.pcd",
                                                                         "pcl/grabber_sequence/frame_1.pcd"]
