"""benchmarks/scans.py: the radii of one curved-fit setting set beside another's."""

from __future__ import annotations

from types import SimpleNamespace

from tests.helpers import load_benchmark


def _found(*primitives):
    return SimpleNamespace(primitives=[SimpleNamespace(type=t, radius=r) for t, r in primitives])


def test_the_radii_that_moved_are_counted_over_the_cylinders_and_spheres_alone():
    scans = load_benchmark("scans")
    reference = _found(("plane", None), ("cylinder", 0.04), ("sphere", 0.10))
    assert scans.radii_moved(_found(("plane", None), ("cylinder", 0.0404), ("sphere", 0.10)), reference) == \
        "1 of 2 (at most 1.00%)"
    assert scans.radii_moved(reference, reference) == "0 of 2"
    assert scans.radii_moved(_found(("plane", None), ("sphere", 0.04), ("sphere", 0.10)), reference) == \
        "other primitives"
