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


def _extraction(radius=0.04, inliers=(3, 5, 8), grasp=(0.1, 0.2, 0.3)):
    import numpy as np

    from wba_rules.perception.primitive import GraspPoint, Primitive

    cylinder = Primitive(id="P000", type="cylinder", area=0.1, centroid=(0.0, 0.0, 0.5), extent=(1.0, 0.1, 0.1),
                         extent_axes=((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), inlier_count=len(inliers),
                         inlier_indices=np.array(inliers), rms=0.001, coverage=0.5, segment=0, point=(0.0, 0.0, 0.5),
                         axis=(0.0, 0.0, 1.0), radius=radius, length=1.0,
                         grasp_points=(GraspPoint(position=grasp, approach=(1.0, 0.0, 0.0)),))
    return SimpleNamespace(primitives=[cylinder], frame=SimpleNamespace(world_from_input=np.eye(4)))


def test_the_digest_tells_the_last_bit_of_a_radius_an_inlier_and_a_grasp_point():
    import numpy as np

    scans = load_benchmark("scans")
    same = scans.digest(_extraction())
    assert scans.digest(_extraction()) == same and len(same) == 12
    assert scans.digest(_extraction(radius=float(np.nextafter(0.04, 1.0)))) != same
    assert scans.digest(_extraction(inliers=(3, 5, 9))) != same
    assert scans.digest(_extraction(grasp=(0.1, 0.2, float(np.nextafter(0.3, 1.0))))) != same
    moved = _extraction()
    moved.frame.world_from_input = np.diag([1.0, 1.0, 1.0, float(np.nextafter(1.0, 2.0))])
    assert scans.digest(moved) != same
