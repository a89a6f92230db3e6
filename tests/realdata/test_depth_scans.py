"""Real depth images: what a person sees in each frame, not numbers fitted to our output.

The frames are bundled in examples/data (tum-nyu-sun/, pcl/grabber_sequence/), so these
tests never skip. Image regions were read off the pictures: TUM's depth is registered to
TUM_color.png; NYU's raw depth is not registered to its colour image, so its regions are
in the depth image's own pixels.
"""

from __future__ import annotations

import numpy as np
import pytest

from wba_rules import extract_primitives, load_cloud, read_primitives
from wba_rules.cli.main import main
from wba_rules.perception import ExtractionParams, Primitive

pytestmark = pytest.mark.realdata

# The TUM RGB-D benchmark's default Kinect intrinsics (the data README's).
TUM_INTRINSICS = "525,525,319.5,239.5"
# NYU Depth's depth camera, from the dataset toolbox's camera_params.m (fx_d, fy_d, cx_d, cy_d);
# the data README gives none.
NYU_INTRINSICS = "582.62448,582.69103,313.04476,238.44390"
# PCL's ImageGrabber, which wrote the grabber_sequence PCDs from the TIFFs: focal length 525,
# principal point (320, 240), depth in millimetres (io/src/image_grabber.cpp).
PCL_GRABBER_INTRINSICS = "525,525,320,240"


def _upward(p: Primitive, tolerance_deg: float = 10.0) -> bool:
    return p.type == "plane" and p.normal[2] > np.cos(np.deg2rad(tolerance_deg))


def _pixels(p: Primitive, width: int = 640) -> tuple[np.ndarray, np.ndarray]:
    """Columns u and rows v of a primitive's inliers (their source indices are pixels)."""
    indices = np.asarray(p.inlier_indices)
    return indices % width, indices // width


def _project(point_world, extraction, intrinsics: str) -> tuple[float, float]:
    """Where a world point appears in the depth image, through the frame's inverse and the pinhole."""
    fx, fy, cx, cy = (float(v) for v in intrinsics.split(","))
    camera = np.linalg.solve(extraction.frame.world_from_input, np.append(point_world, 1.0))[:3]
    return camera[0] / camera[2] * fx + cx, camera[1] / camera[2] * fy + cy


@pytest.fixture(scope="module")
def tum(data_dir):
    path = data_dir / "tum-nyu-sun" / "TUM_depth.png"
    return extract_primitives(load_cloud(path, intrinsics=TUM_INTRINSICS, depth_encoding="tum"), rng=0)


@pytest.fixture(scope="module")
def nyu_runs(data_dir):
    """The NYU frame with the fixed thresholds, with the noise measured (its depth steps dithered: the default),
    and with the noise measured and LCCP segments."""
    path = data_dir / "tum-nyu-sun" / "NYU_depth.pgm"
    cloud = load_cloud(path, intrinsics=NYU_INTRINSICS, depth_encoding="nyu")
    runs = {noise: extract_primitives(cloud, ExtractionParams(noise=noise), rng=0) for noise in ("none", "auto")}
    runs["auto, lccp"] = extract_primitives(cloud, ExtractionParams(noise="auto", segmentation="lccp"), rng=0)
    return runs


@pytest.fixture(scope="module", params=["none", "auto"])
def nyu(nyu_runs, request):
    return nyu_runs[request.param]


def test_the_tum_globe_is_a_sphere_of_globe_size_where_the_globe_is(tum):
    # In TUM_color.png the globe fills columns 55-165, rows 10-110 at the top left, on a shelf.
    spheres = [p for p in tum.primitives if p.type == "sphere"]
    globe = max(spheres, key=lambda p: p.inlier_count)  # nothing else in the room is as round or as big
    assert 0.18 <= globe.radius <= 0.32
    u, v = _project(globe.center, tum, TUM_INTRINSICS)
    assert 50 <= u <= 170 and 5 <= v <= 115, (u, v)
    inlier_u, inlier_v = _pixels(globe)
    assert 50 <= np.median(inlier_u) <= 170 and 5 <= np.median(inlier_v) <= 115


def test_with_the_noise_measured_the_tum_globe_is_one_sphere(data_dir):
    """At 2.7 m the Kinect's noise is about a centimetre (Khoshelham and Elberink 2012); with the fixed 1 cm
    inlier distance the globe comes out as two spheres whose points disagree by more than it. With the noise
    estimated from the cloud (noise="auto") it is one sphere: no second sphere projects onto the globe."""
    path = data_dir / "tum-nyu-sun" / "TUM_depth.png"
    result = extract_primitives(load_cloud(path, intrinsics=TUM_INTRINSICS, depth_encoding="tum"),
                                ExtractionParams(noise="auto"), rng=0)
    on_globe = []
    for p in result.primitives:
        if p.type == "sphere":
            u, v = _project(p.center, result, TUM_INTRINSICS)
            inlier_u, inlier_v = _pixels(p)
            centred = 50 <= u <= 170 and 5 <= v <= 115
            if centred and 50 <= np.median(inlier_u) <= 170 and 5 <= np.median(inlier_v) <= 115 and p.radius > 0.1:
                on_globe.append(p)
    assert len(on_globe) == 1, [(p.id, p.radius, p.inlier_count) for p in on_globe]
    assert 0.18 <= on_globe[0].radius <= 0.32


def test_the_tum_floor_and_desk_tops_are_upward_planes_at_their_heights(tum):
    upward = [p for p in tum.primitives if _upward(p)]
    floor = max(upward, key=lambda p: p.area)
    assert np.median(_pixels(floor)[1]) > 300  # the grey floor at the bottom of the picture
    # An office desk stands 0.7 to 0.8 m high; its top is the band of rows 180-270.
    desks = [p for p in upward if 0.6 <= p.centroid[2] - floor.centroid[2] <= 0.9 and p.area >= 0.1]
    assert desks and any(180 <= np.median(_pixels(p)[1]) <= 270 for p in desks)
    # The camera was hand-held: a person's height above the floor, not 5 m or 30 cm.
    assert 1.0 <= tum.sensor_position[2] - floor.centroid[2] <= 2.0


def test_the_nyu_floor_is_a_large_upward_plane_at_the_bottom(nyu):
    floor = max((p for p in nyu.primitives if _upward(p)), key=lambda p: p.area)
    # The depth image shows floor below row 330; nothing upward lies lower than the floor.
    assert np.median(_pixels(floor)[1]) > 330
    assert all(p.centroid[2] >= floor.centroid[2] - 0.05 for p in nyu.primitives if _upward(p))
    assert floor.area >= 0.25  # what the world frame calls a floor (wba_rules/perception/floor.py)
    assert 1.0 <= nyu.sensor_position[2] - floor.centroid[2] <= 2.0


def _nyu_pole(extraction) -> Primitive | None:
    """The pole: it stands at the left edge of the depth image, columns 0-60 from row 190 down, a steel post a
    few centimetres thick; None when no upright cylinder half a metre long is there."""
    upright = [p for p in extraction.primitives if p.type == "cylinder" and abs(p.axis[2]) > np.cos(np.deg2rad(15))
               and p.length >= 0.5]
    on_the_left = [p for p in upright if np.median(_pixels(p)[0]) < 100]
    pole = max(on_the_left, key=lambda p: p.inlier_count, default=None)
    return pole if pole is not None and 0.015 <= pole.radius <= 0.08 else None


def test_the_nyu_pole_is_a_thin_vertical_cylinder_at_the_left_edge(nyu):
    """With the noise measured, the pole is found with seed 0 (and with each of seeds 0-7 in a check on
    2026-12-17). With the fixed thresholds (``--noise none``) the depth steps, 2 to 2.5 cm apart along the rays
    at the pole's 2-3 m, are neither spread over their steps nor in the model, and a 2 cm cluster distance
    stands against them: the pole is found or not with RANSAC's draws (7 of seeds 0-7 while the clustering
    linked whole cubes, which joined points up to 7 cm apart; 5 since it links them when their points come
    within the distance, and that follows the rays' spacing: seeds 2, 5 and 6 miss it). There the test asks
    most of seeds 0-7."""
    if nyu.params.noise != "none":
        assert _nyu_pole(nyu) is not None, [(p.id, p.type) for p in nyu.primitives if np.median(_pixels(p)[0]) < 100]
        return
    found = [seed for seed in range(8)
             if _nyu_pole(nyu if seed == 0 else extract_primitives(nyu.cloud, nyu.params, rng=seed)) is not None]
    assert len(found) > 4, found


def test_with_the_noise_measured_the_nyu_box_front_is_a_vertical_plane_on_the_floor(nyu_runs):
    """The cardboard box on the floor, columns 300-440 and rows 340-420 of the depth image: its front is
    a vertical face a few centimetres above the floor. With ``--noise none`` the box comes as slabs of
    constant depth, planes facing the camera 14 degrees off vertical, not its face. The box stands on
    the floor with clutter in it: LCCP's segments, cut at the concave edges, find its front. Not with
    every seed (open in issue 10): of seeds 0-7, LCCP finds it with 7 and the euclidean segments, which join
    it to the floor, with 6 (2026-12-17). The face is the box's right side, columns 400-427; with the
    euclidean segments it was found with 3 while the clustering linked whole cubes: the others joined it to a
    pillar's face flush with it in one plane 8 cm behind, columns 435-455 up to row 0 (6 and 5 at 4784575,
    before the noise bands were weighted; 1 and 1 of seeds 0-3 in an earlier check on 2026-12-16). The seeds
    that miss it now give a cylinder of 21 cm over it, or join it to that pillar through the merge; earlier
    ones gave a plane tilted 10-28 degrees, a sphere of 36-50 cm over the front and what is in the box, or
    cylinders of 6-31 cm along the front (on the voxels, every seed found it)."""
    found = nyu_runs["auto, lccp"]
    floor = max((p for p in found.primitives if _upward(p)), key=lambda p: p.area)

    def in_box_region(p):
        u, v = _pixels(p)
        return 300 <= np.median(u) <= 440 and 340 <= np.median(v) <= 420

    fronts = [p for p in found.primitives if p.type == "plane" and abs(p.normal[2]) < np.sin(np.deg2rad(10))
              and in_box_region(p) and 0.02 <= p.centroid[2] - floor.centroid[2] <= 0.3]
    assert fronts, [(p.id, p.type, np.round(p.normal or (0, 0, 0), 2), round(p.centroid[2], 2))
                    for p in found.primitives if in_box_region(p)]
    assert max(p.area for p in fronts) >= 0.01  # a face some 40 x 12 cm, partly hidden by what is in the box


def test_the_pcl_grabber_tiff_gives_the_cloud_pcl_made_of_it(data_dir):
    # The PCD of the same frame is PCL's back-projection of this TIFF: the same pixels with depth,
    # at the same places (float32 in the PCD: a micrometre).
    folder, frame = data_dir / "pcl" / "grabber_sequence", "frame_20121214T142255.814212"
    from_tiff = load_cloud(folder / f"{frame}_depth.tiff", intrinsics=PCL_GRABBER_INTRINSICS)
    from_pcd = load_cloud(folder / f"{frame}.pcd")
    assert (from_tiff.width, from_tiff.height) == (from_pcd.width, from_pcd.height) == (640, 480)
    np.testing.assert_array_equal(from_tiff.source_indices, from_pcd.source_indices)
    np.testing.assert_allclose(from_tiff.points, from_pcd.points, rtol=0, atol=2e-6)


def test_wba_extract_reads_the_tum_depth_image(data_dir, tmp_path, capsys):
    path = data_dir / "tum-nyu-sun" / "TUM_depth.png"
    out = tmp_path / "p.json"
    assert main(["extract", str(path), "--intrinsics", TUM_INTRINSICS, "--depth-encoding", "tum", "-o", str(out)]) == 0
    document = read_primitives(out)
    assert any(p.type == "sphere" and 0.18 <= p.radius <= 0.32 for p in document.primitives)
    capsys.readouterr()
    assert main(["extract", str(path), "--depth-encoding", "tum", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "give --intrinsics fx,fy,cx,cy or FILE.json" in err
