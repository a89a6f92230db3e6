"""Belief updates: 10^5 observations through each belief model, recording observations in a KB, and the
clear-path experiment's wall time per step.

Issue 11's target: belief updates for 10^5 observations in under 1 s in the library. Printed
side by side in one run: the library's models (``fold``, one observation at a time, as
:func:`wba_rules.validation.observe` replays them), a NumPy baseline of the Bayesian update
(the log-likelihood ratios summed at once, an independent implementation whose result the
library's must match), and the time to record one observation in an embedded KB (query the
hypothesis and its history, then one update request), which is what a robot pays per touch.

    .venv/bin/python benchmarks/validation.py [--observations N] [--recorded M] [--no-experiment]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wba_rules.validation import (  # noqa: E402 (after the path insert)
    BayesianBelief, DempsterShaferBelief, Evidence, Observation, belief_rows, observe)


def machine() -> str:
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor()) if Path("/proc/cpuinfo").exists() else "?"
    return (f"CPU: {cpu}, {os.cpu_count()} logical cores; load average {os.getloadavg()[0]:.2f}; "
            f"Python {platform.python_version()}, numpy {np.__version__}")


def numpy_bayes(prior: float, support: np.ndarray, reliability: np.ndarray) -> float:
    """The Bayesian belief in one vectorised sum: the baseline and the cross-check."""
    holds = reliability * support + (1 - reliability) / 2
    none = reliability * (1 - support) + (1 - reliability) / 2
    log_odds = np.log(prior / (1 - prior)) + np.sum(np.log(holds / none))
    return float(1 / (1 + np.exp(-log_odds)))


def timed(run, repeat: int = 3) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    return best, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--observations", type=int, default=100_000)
    parser.add_argument("--recorded", type=int, default=50, help="observations recorded into a KB, one at a time")
    parser.add_argument("--no-experiment", action="store_true", help="leave out the MuJoCo clear-path runs")
    args = parser.parse_args(argv)
    if args.observations < 1 or args.recorded < 1:
        parser.error("--observations and --recorded must be positive")
    print(machine())
    rng = np.random.default_rng(0)
    # evidence around the threshold, mostly weak, in favour and against: beliefs stay away from 0 and 1
    support = np.clip(0.5 + rng.normal(0, 0.02, args.observations), 0.0, 1.0)
    reliability = rng.uniform(0.5, 0.95, args.observations)
    evidence = [Evidence(float(q), float(r)) for q, r in zip(support, reliability)]
    rows = []
    bayes_s, bayes = timed(lambda: BayesianBelief().combine(0.6, evidence))
    numpy_s, reference = timed(lambda: numpy_bayes(0.6, support, reliability))
    ds_s, ds = timed(lambda: DempsterShaferBelief().combine(0.6, evidence))
    rows.append(("bayes (library, fold)", bayes_s, f"{bayes.belief:.6f}"))
    rows.append(("bayes (NumPy baseline, one sum)", numpy_s, f"{reference:.6f}"))
    rows.append(("dempster-shafer (library, fold)", ds_s, f"{ds.belief:.6f} (conflict {ds.conflict:.3f})"))
    print(f"\n{args.observations:,} observations, one prior (0.6)\n")
    print(f"{'model':34s} {'time s':>8s}  result")
    for name, seconds, result in rows:
        print(f"{name:34s} {seconds:8.3f}  {result}")
    agree = abs(bayes.belief - reference) <= 1e-9 * max(1.0, abs(reference))
    print(f"\nlibrary and baseline agree to 1e-9: {'yes' if agree else 'NO'}")

    from tests.helpers import random_document
    from wba_rules.kb import KnowledgeBase
    from wba_rules.rules import derive_into, load_ruleset

    with tempfile.TemporaryDirectory() as folder, KnowledgeBase.open(Path(folder) / "kb.sqlite") as kb:
        kb.assert_primitives(random_document(2, 45))
        derive_into(kb, load_ruleset(ROOT / "rulesets" / "armar3.yaml"))
        hypotheses = [r["hypothesis"] for r in belief_rows(kb)]
        times = []
        for k in range(args.recorded):
            start = time.perf_counter()
            observe(kb, hypotheses[k % len(hypotheses)], _reading(kb, hypotheses[k % len(hypotheses)], rng))
            times.append(time.perf_counter() - start)
        print(f"\nrecording {args.recorded} observations into an embedded KB ({len(hypotheses)} hypotheses): "
              f"median {1e3 * statistics.median(times):.1f} ms, worst {1e3 * max(times):.1f} ms per observation")
    if not args.no_experiment:
        from wba_rules.simulation.clear_path import run_clear_path

        print("\nthe clear-path experiment in MuJoCo (wall time per perception and per step):")
        print(f"{'variant':10s} {'steps':>5s} {'perceptions':>11s} {'perception s (median, max)':>27s} "
              f"{'step s (median, max)':>21s} {'total s':>8s}  outcome")
        for fixed in (False, True):
            start = time.perf_counter()
            log = run_clear_path(fixed_box=fixed)
            total = time.perf_counter() - start
            perception, step = log["timings"]["perception_s"], log["timings"]["step_s"]
            outcome = "path clear" if log["path_clear"] else "blocked by a fixed obstacle" if log["blocked_by_fixed"] \
                else "step limit"
            print(f"{'fixed box' if fixed else 'free':10s} {len(log['steps']):5d} {log['scenes']:11d} "
                  f"{statistics.median(perception):13.2f}, {max(perception):11.2f} "
                  f"{statistics.median(step):10.2f}, {max(step):8.2f} {total:8.1f}  {outcome}")
    target = bayes_s < 1.0 and ds_s < 1.0
    print(f"\nTarget: {args.observations:,} belief updates in under 1 s per model: {'met' if target else 'MISSED'} "
          f"(bayes {bayes_s:.3f} s, dempster-shafer {ds_s:.3f} s)")
    return 0


def _reading(kb, hypothesis: str, rng) -> Observation:
    from wba_rules.validation import STRATEGIES, hypothesis_record

    record = hypothesis_record(kb, hypothesis)
    if STRATEGIES[record.strategy].expects == "move":
        return Observation("3", displacement_m=float(rng.uniform(0, 0.05)), source="simulator:benchmark")
    return Observation(record.strategy, force_n=float(rng.uniform(0, 2 * record.threshold_n)),
                       source="simulator:benchmark")


if __name__ == "__main__":
    sys.exit(main())
