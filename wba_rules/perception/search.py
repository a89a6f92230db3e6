"""The RANSAC search for one shape in one segment, kept across Algorithm 1's rounds.

As in Schnabel et al. 2007, the candidates found so far and the count of samples drawn
survive from one round to the next: after a primitive's inliers are removed, the candidates
are scored again on the points left, and a round draws new samples only until a shape as
large as the best candidate would have been found with probability ``search_confidence`` (see
:mod:`wba_rules.perception.sampling`). A round comes back empty when no candidate reaches
``min_inliers`` and a shape of that size would have been found with that probability, or
when it has drawn ``max_hypotheses`` (the result then says so).
"""

from __future__ import annotations

import numpy as np

from wba_rules._columns import take_rows
from wba_rules.perception.params import ExtractionParams
from wba_rules.perception.ransac import Model, Shape, inlier_mask
from wba_rules.perception.sampling import CellIndex, Draws

__all__ = ["ShapeSearch", "side_by_side"]

# Candidates kept between rounds, per shape: the best by their last score.
_POOL = 32


def side_by_side(points: np.ndarray, normals: np.ndarray, tolerance: np.ndarray | None) -> np.ndarray:
    """``(M, 6)`` points and normals, with each point's tolerance as a seventh column when there is one."""
    columns = [points, normals] + ([] if tolerance is None else [np.asarray(tolerance, dtype=np.float64)[:, None]])
    return np.ascontiguousarray(np.hstack(columns), dtype=np.float64)


def _rows(model: Model, rows: np.ndarray) -> Model:
    return Model(model.shape, {k: v[rows] for k, v in model.arrays.items()}, model.valid[rows])


def _joined(a: Model | None, b: Model) -> Model:
    if a is None:
        return b
    return Model(b.shape, {k: np.concatenate([a.arrays[k], b.arrays[k]]) for k in b.arrays},
                 np.concatenate([a.valid, b.valid]))


class ShapeSearch:
    """Candidates of one shape over the points of one segment, and the samples drawn so far.

    Parameters
    ----------
    shape : Shape
    points, normals : (M, 3) arrays
        The segment's points and normals.
    index : CellIndex
        Built over ``points``.
    params : ExtractionParams
    tolerance : (M,) array, optional
        Each point's inlier distance (from the noise model); the fixed threshold if None.
    rows : (M, 6 or 7) array, optional
        ``points``, ``normals`` and ``tolerance`` side by side (:func:`side_by_side`), when another
        search over the segment made them already.
    """

    def __init__(self, shape: Shape, points: np.ndarray, normals: np.ndarray, index: CellIndex,
                 params: ExtractionParams, tolerance: np.ndarray | None = None, rows: np.ndarray | None = None) -> None:
        self.shape, self.points, self.normals, self.index, self.params = shape, points, normals, index, params
        self.tolerance = tolerance
        self._side_by_side = side_by_side(points, normals, tolerance) if rows is None else rows
        self.draws = Draws(index.levels, shape.sample_size)
        self.capped_rounds = 0  # rounds stopped by max_hypotheses, not by the stopping rule
        self._pool: Model | None = None

    @property
    def pool(self) -> Model | None:
        """The candidates kept between rounds (up to ``_POOL``), or None before any was found."""
        return self._pool

    def _score(self, model: Model, live: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
        """Inlier counts of ``model``'s hypotheses on ``size`` random live points, scaled to all of them."""
        subset = live[rng.choice(len(live), min(len(live), max(size, 20)), replace=False)]
        # one gather of rows side by side: the subset is random, and fetching each point's memory once rather than
        # three times (points, normals, tolerance) was two fifths of the gather on 10,000 points
        rows = take_rows(self._side_by_side, subset)
        points, normals = np.ascontiguousarray(rows[:, :3]), np.ascontiguousarray(rows[:, 3:6])
        tolerance = None if self.tolerance is None else np.ascontiguousarray(rows[:, 6])
        counts = inlier_mask(model, points, normals, self.params, tolerance).sum(axis=1)
        return counts * (len(live) / len(subset))

    def _best(self, model: Model | None, counts: np.ndarray, keep: int) -> tuple[Model | None, np.ndarray]:
        order = np.argsort(-counts, kind="stable")[:keep]
        order = order[counts[order] > 0]
        return (_rows(model, order), counts[order]) if len(order) else (None, counts[:0])

    def _draw(self, alive: np.ndarray, live: np.ndarray, count: int, rng: np.random.Generator) -> None:
        """A batch of hypotheses, scored preemptively; the best ``refine_top`` join the pool."""
        params = self.params
        samples, complete = self.index.samples(alive, count, self.shape.sample_size - 1, rng)
        self.draws.add(count, len(live))
        sample_normals = take_rows(self.normals, samples)
        tolerance = None if self.tolerance is None else self.tolerance[samples[:, 0]]
        model = self.shape.hypothesize(take_rows(self.points, samples), sample_normals, params, tolerance)
        rows = np.flatnonzero(model.valid & complete & np.isfinite(sample_normals).all(axis=(1, 2)))
        found: Model | None = _rows(model, rows)
        for size, keep in ((params.score_sample_size // 10, max(params.refine_top, count // 5)),
                           (params.score_sample_size, params.refine_top)):
            if found is None or not len(found.valid):
                return
            found, _ = self._best(found, self._score(found, live, size, rng), keep)
        if found is not None:
            self._pool = _joined(self._pool, found)

    def best(self, alive: np.ndarray, rng: np.random.Generator) -> tuple[Model, float] | None:
        """This round's best hypothesis on the ``alive`` points, and its estimated inlier count; None if none.

        The pool is scored on ``score_sample_size`` live points; new batches are drawn until the
        stopping rule holds; the pool's best ``refine_top`` are scored on ten times as many points
        (or all) and the best of those is returned.
        """
        params = self.params
        live = np.flatnonzero(alive)
        if len(live) < max(self.shape.sample_size, params.min_inliers):
            return None
        counts = np.zeros(0)
        if self._pool is not None:  # the points removed since change every candidate's count
            self._pool, counts = self._best(self._pool, self._score(self._pool, live, params.score_sample_size, rng),
                                            _POOL)
        tolerated = 1.0 - params.search_confidence
        drawn = 0
        while True:
            largest = float(counts[0]) if len(counts) and counts[0] >= params.min_inliers else params.min_inliers
            if self.draws.miss_probability(largest) <= tolerated:
                break
            if drawn >= params.max_hypotheses:
                self.capped_rounds += 1
                break
            count = min(params.hypotheses, params.max_hypotheses - drawn)
            drawn += count
            self._draw(alive, live, count, rng)
            if self._pool is not None:
                # new candidates carry scores on other subsets than the pool's: rank all on one subset
                self._pool, counts = self._best(self._pool, self._score(self._pool, live, params.score_sample_size,
                                                                        rng), _POOL)
        if self._pool is None or not len(counts) or counts[0] < params.min_inliers:
            return None
        top, _ = self._best(self._pool, counts, params.refine_top)
        final, final_counts = self._best(top, self._score(top, live, 10 * params.score_sample_size, rng), 1)
        if final is None or final_counts[0] < params.min_inliers:
            return None
        return final, float(final_counts[0])
