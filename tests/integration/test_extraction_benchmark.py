"""benchmarks/extraction.py: the targets it prints for the real frames."""

from __future__ import annotations

from tests.helpers import load_benchmark


def test_the_ratio_target_names_the_frames_whose_other_stages_alone_exceed_its_budget():
    bench = load_benchmark("extraction")
    lines = bench.target_lines([0.9, 1.2], [0.8, 1.2], [], [("table top", 0.53, 0.51), ("office1", 0.9, 8.3)])
    assert lines[0] == "640x480 frame under 1 s: MISSED (median 1.05 s, worst 1.20 s, " \
        f"{bench.os.cpu_count()} cores)"
    # 0.53 s besides the rounds against 0.7 x 0.73 s: no RANSAC, however fast, meets it there; office1 has room
    assert lines[1] == "at most 0.7x CGAL's time: MISSED (ours/CGAL median 1.00, worst 1.20; our stages besides " \
        "the RANSAC rounds alone take more than that on 1 frame(s): table top 0.53 s of 0.51)"
    met = bench.target_lines([0.5], [0.6], [], [("table top", 0.3, 0.5)])
    assert met[1] == "at most 0.7x CGAL's time: met (ours/CGAL median 0.60, worst 0.60)"
