"""The RANSAC round that takes a curved truth of the rooms, beside the true model (issue 10).

For each room and extraction seed, the round whose curved winner lies on the truth (its centre,
or its axis's point, within 10 cm of the truth's across the truth's axis, and a radius under
twice the truth's) is set beside the truth's own model on the same live points: the inliers
of each (the distance and normal tests the rounds use), the points within the inlier distance
alone, and the truncated squared distances (MSAC) over the points either holds. When the true
model holds fewer inliers than the winner, no better sampler could have won that round by
count.

This wraps a private step of :mod:`wba_rules.perception.extraction` (``_one_round``) to look
inside it; the extraction itself is unchanged.

Run it with ``.venv/bin/python benchmarks/truth_rounds.py --truth mug --noise-mm 10 --pixels 1280x800``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import wba_rules.perception.extraction as extraction  # noqa: E402
from rooms import camera_of, room_cloud  # noqa: E402
from wba_rules.perception.capped import truncated_cost as msac_cost  # noqa: E402
from wba_rules.perception.params import ExtractionParams  # noqa: E402
from wba_rules.perception.ransac import Model, inlier_mask, residuals_of  # noqa: E402

_NEAR_M = 0.1


def true_model(truth) -> Model:
    """The truth's cylinder or sphere as a round's model."""
    if truth.type == "sphere":
        return Model("sphere", {"center": np.asarray(truth.model["center"], float)[None],
                                "radius": np.array([truth.model["radius"]])}, np.array([True]))
    return Model("cylinder", {"point": np.asarray(truth.model["point"], float)[None],
                              "axis": np.asarray(truth.model["axis"], float)[None],
                              "radius": np.array([truth.model["radius"]])}, np.array([True]))


def truncated_cost(model: Model, points: np.ndarray, tolerance: np.ndarray) -> float:
    """MSAC's cost of ``model`` over ``points``, as the capped-cylinder test scores a sphere."""
    return msac_cost(residuals_of(model, points, np.zeros_like(points))[0][0], tolerance)


def on_truth(model: Model, truth) -> bool:
    """Whether a curved winner lies on the truth: near its centre (across its axis) and not twice as wide."""
    centre = model.scalar("center") if model.shape == "sphere" else model.scalar("point")
    reference = np.asarray(truth.model.get("center", truth.model.get("point")), float)
    offset = centre - reference
    if truth.type == "cylinder":
        axis = np.asarray(truth.model["axis"], float)
        offset = offset - (offset @ axis) * axis
    return bool(np.linalg.norm(offset) <= _NEAR_M and float(model.scalar("radius")) < 2 * truth.model["radius"])


def rounds_on(seed: int, noise_m: float, pixels: str, rng: int, name: str) -> list[dict]:
    scene, cloud, frame = room_cloud(seed, noise_m, "constant", 0.0, camera_of(pixels))
    truth = next(t for t in scene.truths if t.name == name)
    reference = true_model(truth)
    rows: list[dict] = []
    original = extraction._one_round

    def one_round(alive, searches, points, normals, tolerance, params, generator, sigma=None, sensor=None):
        result = original(alive, searches, points, normals, tolerance, params, generator, sigma, sensor)
        if result is None or result[0] is None or result[0].shape == "plane" or not on_truth(result[0], truth):
            return result
        model, mask = result
        live, live_normals, live_tolerance = points[alive], normals[alive], tolerance[alive]
        held = inlier_mask(reference, live, live_normals, params, live_tolerance)[0]
        either = mask | held
        rows.append({
            "seed": seed, "rng": rng, "winner": model.shape, "radius_cm": 100 * float(model.scalar("radius")),
            "truth_cm": 100 * truth.model["radius"], "inliers": int(mask.sum()),
            "within": int((residuals_of(model, live, live_normals)[0][0] <= live_tolerance).sum()),
            "true_inliers": int(held.sum()),
            "true_within": int((residuals_of(reference, live, live_normals)[0][0] <= live_tolerance).sum()),
            "cost_ratio": truncated_cost(reference, live[either], live_tolerance[either])
            / max(truncated_cost(model, live[either], live_tolerance[either]), 1e-300)})
        return result

    extraction._one_round = one_round
    try:
        extraction.extract_primitives(cloud, ExtractionParams(noise="auto"), frame=frame, rng=rng)
    finally:
        extraction._one_round = original
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--truth", default="mug", help="a curved truth of the rooms: mug, pipe, pole or ball")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3], metavar="SEED")
    parser.add_argument("--rng", type=int, nargs="+", default=[0, 1, 2, 3], metavar="SEED")
    parser.add_argument("--noise-mm", type=float, default=10.0, metavar="MM")
    parser.add_argument("--pixels", default="640x480", metavar="WxH")
    args = parser.parse_args(argv)
    print(f"the round on the {args.truth}: rooms {args.pixels}, {args.noise_mm:g} mm, seeds {args.seeds}, "
          f"rng {args.rng}\n")
    print("| seed | rng | winner | radius cm (truth) | inliers | within | true model's inliers | within | "
          "true cost / winner's |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for seed in args.seeds:
        for rng in args.rng:
            for row in rounds_on(seed, args.noise_mm / 1e3, args.pixels, rng, args.truth):
                rows.append(row)
                print(f"| {row['seed']} | {row['rng']} | {row['winner']} "
                      f"| {row['radius_cm']:.1f} ({row['truth_cm']:.1f}) | {row['inliers']} | {row['within']} "
                      f"| {row['true_inliers']} | {row['true_within']} "
                      f"| {row['cost_ratio']:.2f} |")
    for shape in ("sphere", "cylinder"):
        won = [r for r in rows if r["winner"] == shape]
        if won:
            beaten = sum(r["true_inliers"] > r["inliers"] for r in won)
            closer = sum(r["cost_ratio"] < 0.9 for r in won)
            print(f"\n{shape} won {len(won)} round(s); the true model held more inliers in {beaten}, "
                  f"and fitted by a tenth better (truncated cost) in {closer}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
