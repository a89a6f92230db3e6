"""benchmarks/truth_rounds.py: the round that takes a truth, beside the true model."""

from __future__ import annotations


import wba_rules.perception.extraction as extraction
from tests.helpers import load_benchmark


def test_on_a_clean_room_the_ball_round_holds_what_the_true_sphere_holds():
    # At 2 mm the winning sphere is the ball to within a millimetre or two: the true sphere must hold
    # nearly the same live points and fit them about as closely. A wrong true model (a key mixed up, the
    # wrong truth) holds none; a hook that misses the round gives no row.
    module = load_benchmark("truth_rounds")
    original = extraction._one_round
    rows = module.rounds_on(0, 0.002, "366x274", 0, "ball")
    assert extraction._one_round is original  # the private step is put back
    assert len(rows) == 1, rows
    row = rows[0]
    assert row["winner"] == "sphere"
    assert abs(row["radius_cm"] - row["truth_cm"]) <= 0.02 * row["truth_cm"]
    assert abs(row["true_inliers"] - row["inliers"]) <= 0.02 * row["inliers"]
    assert 0.5 <= row["cost_ratio"] <= 2.0


def test_the_script_prints_a_table_and_a_summary(capsys):
    module = load_benchmark("truth_rounds")
    assert module.main(["--truth", "ball", "--seeds", "0", "--rng", "0", "--noise-mm", "2", "--pixels", "366x274"]) == 0
    out = capsys.readouterr().out
    assert "| 0 | 0 | sphere |" in out
    assert "sphere won 1 round(s)" in out
