"""Depth quantisation: the discrete depths of a disparity sensor (structured light, stereo).

Such a sensor measures disparity in steps, and depth is inversely proportional to disparity, so
its depths take discrete values whose step grows with the square of the depth: step(z) = q z^2
(Khoshelham and Elberink 2012: about 7 cm at 5 m for the Kinect). A surface seen obliquely at such
ranges is a stack of parallel slabs one step apart (:mod:`wba_rules.perception.noise`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["depth_step"]

# Quantised depths: at least this many distinct values, and at most one per this many points.
_MIN_LEVELS = 8
_POINTS_PER_LEVEL = 100
_DEPTH_DECIMALS = 6  # metres: a micrometre


def depth_step(depths: np.ndarray) -> float:
    """q of a depth quantisation step(z) = q z^2 in ``depths``, or 0 when they are not so quantised.

    Quantised means at most one distinct value per hundred points, and gaps between
    consecutive distinct values that, divided by z^2, agree within 25% (their quartiles).
    Values are told apart to the micrometre, finer than any depth sensor resolves, so that
    depths that went through a rotation and back (float rounding) still count as one.
    """
    depths = np.asarray(depths, dtype=np.float64)
    depths = depths[np.isfinite(depths) & (depths > 0)]
    values = np.unique(np.round(depths, _DEPTH_DECIMALS))
    if len(values) < _MIN_LEVELS or len(values) > len(depths) / _POINTS_PER_LEVEL:
        return 0.0
    middle = 0.5 * (values[1:] + values[:-1])
    ratio = np.diff(values) / middle**2
    low, q, high = np.quantile(ratio, [0.25, 0.5, 0.75])
    return float(q) if high - low <= 0.25 * q else 0.0
