"""Length units accepted for input clouds, and the check that catches a wrong one."""

from __future__ import annotations

import warnings

import numpy as np

from wba_rules.errors import ParameterError, UnitsWarning

__all__ = ["UNIT_TO_METRES", "metres_per_unit", "warn_if_implausible_extent"]

UNIT_TO_METRES = {"m": 1.0, "cm": 0.01, "mm": 0.001}

# Depth sensors used for whole-body affordances see a room at most; a scan that spans more
# than this in metres was almost certainly written in millimetres.
MAX_PLAUSIBLE_EXTENT_M = 100.0
# A hand is about 0.1 m across: a whole scan spanning less than half that holds nothing a body
# acts on. Only checked for clouds read in a unit smaller than the metre, where a file in
# metres read as millimetres shrinks a room to a few millimetres; in metres a small cloud
# cannot be a unit mistake (no larger unit is accepted), so it is not warned about.
MIN_PLAUSIBLE_EXTENT_M = 0.05


def metres_per_unit(unit: str) -> float:
    """Scale factor from ``unit`` to metres; a ParameterError names the accepted units."""
    try:
        return UNIT_TO_METRES[unit]
    except (KeyError, TypeError):
        accepted = ", ".join(UNIT_TO_METRES)
        raise ParameterError(f"unknown unit {unit!r}: expected one of {accepted}", source="units") from None


def warn_if_implausible_extent(points_m: np.ndarray, source: str, units: str = "m") -> float:
    """Warn (UnitsWarning) when the cloud, read in ``units``, spans more than a room or, for
    a unit below the metre, less than a hand; returns the extent in m."""
    if len(points_m) == 0:
        return 0.0
    extent = float(np.max(points_m.max(axis=0) - points_m.min(axis=0)))
    if extent > MAX_PLAUSIBLE_EXTENT_M:
        warnings.warn(
            f"{source}: the cloud spans {extent:.0f} m, more than a depth sensor sees; "
            "it was probably written in millimetres (use --units mm)",
            UnitsWarning,
            stacklevel=3,
        )
    elif extent < MIN_PLAUSIBLE_EXTENT_M and metres_per_unit(units) < 1.0:
        warnings.warn(
            f"{source}: read in {units}, the cloud spans {extent * 1000:.3g} mm, less than anything a "
            "body acts on; it was probably written in metres (use --units m)",
            UnitsWarning,
            stacklevel=3,
        )
    return extent
