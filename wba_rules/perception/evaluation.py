"""Scores of extracted primitives against ground truth: type accuracy, angle, radius, IoU, recall, precision.

Each truth is matched to the primitive whose inliers overlap its points most (by IoU, of any
type). A truth is *found* when that best match has the truth's type and an IoU of at least
``FOUND_IOU`` (0.5). Then

* recall = found truths / truths, and
* precision = primitives that are the found match of some truth / primitives scored,

each primitive counted once. A scene's *parts* (surfaces that are there but are not truths:
a pipe's end disks, a box face seen edge-on) are not scored: a primitive of a part's type
with most of its inliers on that part, and no truth's found match, is left out of precision
(``Score.on_parts``). Fragments of a truth beyond its best match, fits to clutter, and fits
to a part of the wrong type lower precision; a truth missed, split so finely that no piece
reaches the IoU, or found as the wrong type lowers recall.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from wba_rules.perception.primitive import Primitive
from wba_rules.perception.synthetic import GroundTruth

__all__ = ["FOUND_IOU", "Match", "Score", "match_primitives"]

FOUND_IOU = 0.5  # least inlier IoU of a truth's best match for the truth to be found


@dataclass(frozen=True)
class Match:
    truth: int
    primitive: str | None  # id, None when nothing overlaps the truth
    iou: float
    type_correct: bool
    angle_error_deg: float | None  # plane normal or cylinder axis
    radius_error_m: float | None

    @property
    def found(self) -> bool:
        """The best match has the truth's type and an IoU of at least ``FOUND_IOU``."""
        return self.primitive is not None and self.type_correct and self.iou >= FOUND_IOU


@dataclass(frozen=True)
class Score:
    matches: tuple[Match, ...]
    primitives: int = 0  # how many primitives there were
    on_parts: int = 0  # of those, fits to a part of the scene, not scored

    @property
    def extra_primitives(self) -> int:
        """Primitives that are no truth's best match: fragments, fits to clutter and to parts."""
        return self.primitives - len({m.primitive for m in self.matches if m.primitive is not None})

    @property
    def truths_found(self) -> int:
        """Truths found (see ``Match.found``)."""
        return sum(m.found for m in self.matches)

    @property
    def recall(self) -> float:
        """Found truths / truths; 1.0 when there are no truths (none was missed)."""
        return self.truths_found / len(self.matches) if self.matches else 1.0

    @property
    def precision(self) -> float:
        """Primitives that are the found match of some truth / primitives scored (all but the fits
        to parts), each counted once; 1.0 when no primitive is scored (none is wrong)."""
        matched = {m.primitive for m in self.matches if m.found}
        scored = self.primitives - self.on_parts
        return len(matched) / scored if scored else 1.0

    @property
    def type_accuracy(self) -> float:
        return float(np.mean([m.type_correct for m in self.matches]))

    @property
    def mean_iou(self) -> float:
        return float(np.mean([m.iou for m in self.matches]))

    def _worst(self, key: str) -> float:
        values = [getattr(m, key) for m in self.matches if getattr(m, key) is not None]
        return float(max(values)) if values else 0.0

    @property
    def max_angle_error_deg(self) -> float:
        return self._worst("angle_error_deg")

    @property
    def max_radius_error_m(self) -> float:
        return self._worst("radius_error_m")


def _angle_deg(a, b) -> float:
    cosine = abs(float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(min(1.0, cosine))))


def match_primitives(primitives: tuple[Primitive, ...], truths: tuple[GroundTruth, ...], labels: np.ndarray,
                     parts: tuple[GroundTruth, ...] = (), part_labels: np.ndarray | None = None) -> Score:
    """Match each truth to the primitive whose inliers overlap its points most (by IoU).

    ``labels`` gives the truth index of each input point (-1 for none); primitive inlier
    indices refer to the same points. ``parts`` and ``part_labels``, a
    :class:`~wba_rules.perception.synthetic.Scene`'s, give the surfaces that are not scored
    and the part of each point (-1 for none).
    Primitive ids must be unique: precision counts the primitives matched by their id.

    Raises
    ------
    ValueError
        Two primitives share an id.
    """
    repeated = sorted(i for i, n in Counter(p.id for p in primitives).items() if n > 1)
    if repeated:
        raise ValueError(f"primitive ids must be unique to be scored; repeated: {repeated}")
    matches = []
    for k, truth in enumerate(truths):
        members = np.flatnonzero(labels == k)
        best, best_iou = None, 0.0
        for p in primitives:
            overlap = len(np.intersect1d(p.inlier_indices, members, assume_unique=True))
            if overlap:
                iou = overlap / (len(members) + p.inlier_count - overlap)
                if iou > best_iou:
                    best, best_iou = p, iou
        if best is None:
            matches.append(Match(k, None, 0.0, False, None, None))
            continue
        same = best.type == truth.type
        angle = radius = None
        if same and truth.type == "plane":
            angle = _angle_deg(best.normal, truth.model["normal"])
        if same and truth.type == "cylinder":
            angle = _angle_deg(best.axis, truth.model["axis"])
        if same and truth.type in ("cylinder", "sphere"):
            radius = abs(best.radius - truth.model["radius"])
        matches.append(Match(k, best.id, best_iou, same, angle, radius))
    found = {m.primitive for m in matches if m.found}
    on_parts = 0 if part_labels is None else sum(
        p.id not in found and _on_part(p, parts, part_labels) for p in primitives)
    return Score(tuple(matches), len(primitives), on_parts)


def _on_part(primitive: Primitive, parts: tuple[GroundTruth, ...], part_labels: np.ndarray) -> bool:
    """More than half the primitive's inliers lie on one part, of the primitive's type."""
    on = part_labels[primitive.inlier_indices]
    on = on[on >= 0]
    if not len(on):
        return False
    values, counts = np.unique(on, return_counts=True)
    k = int(np.argmax(counts))
    return 2 * int(counts[k]) > primitive.inlier_count and parts[int(values[k])].type == primitive.type

