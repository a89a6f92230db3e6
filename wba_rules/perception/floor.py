"""z = 0 at the floor: which plane is the floor, and the primitives moved onto it.

Heights measured from the sensor make a rule about height depend on where the camera was
held. When the scene shows a floor, the world frame's origin is moved down (or up) onto it,
so that a height is a height above the floor. The floor is the lowest upward plane (normal
within 10 degrees of up) of at least 0.25 m^2, provided that almost nothing is below it:
fewer than 5% of the working points lie more than 10 cm (or twice the inlier distance) below
it. A desk seen from above, with the floor beside it out of view or too small to fit, is no
floor: its front and the floor below it reach tens of centimetres under it. A floor's own
artefacts stay within a few centimetres: on the stair-perception frame 0000 the floor droops
by up to 10 cm at the image's edge (5.0% of the points more than 3 cm below it, 0.2% more than
10 cm), and the shared scans' other floors have at most 1.5% more than 3 cm below them.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from wba_rules.perception.primitive import Primitive

__all__ = ["find_floor", "translated", "FLOOR_MIN_AREA_M2"]

FLOOR_MIN_AREA_M2 = 0.25
_FLOOR_MAX_TILT_DEG = 10.0
_BELOW_FRACTION = 0.05
_BELOW_MIN_M = 0.10
_BELOW_TOLERANCES = 2.0


def plane_height(p: Primitive) -> float:
    """Where an upward plane crosses the vertical through its centroid."""
    normal = np.asarray(p.normal)
    x, y, _ = p.centroid
    return float(-(p.offset + normal[0] * x + normal[1] * y) / normal[2])


def find_floor(primitives, points: np.ndarray, tolerance: np.ndarray) -> Primitive | None:
    """The floor among ``primitives`` (world frame), or None; ``points`` and ``tolerance`` are the working
    points and their inlier distances."""
    upward = [p for p in primitives if p.type == "plane" and p.normal[2] >= np.cos(np.radians(_FLOOR_MAX_TILT_DEG))
              and p.area >= FLOOR_MIN_AREA_M2]
    if not upward:
        return None
    lowest = min(upward, key=plane_height)
    margin = max(_BELOW_MIN_M, _BELOW_TOLERANCES * float(np.median(tolerance)))
    below = np.mean(points[:, 2] < plane_height(lowest) - margin)
    return lowest if below < _BELOW_FRACTION else None


def translated(p: Primitive, t: np.ndarray) -> Primitive:
    """``p`` moved by ``t`` (a plane n.x + d = 0 becomes n.x + d - n.t = 0)."""
    t = np.asarray(t, dtype=np.float64)

    def moved(v):
        return None if v is None else tuple((np.asarray(v) + t).tolist())

    offset = None if p.offset is None else float(p.offset - np.asarray(p.normal) @ t)
    grasps = tuple(replace(g, position=moved(g.position)) for g in p.grasp_points)  # directions do not move
    return replace(p, centroid=moved(p.centroid), point=moved(p.point), center=moved(p.center), offset=offset,
                   grasp_points=grasps)
