"""Real scans: assert what a person sees in each scene, not numbers fitted to our output.

The scans are bundled in examples/data, so these tests never skip.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from wba_rules import FrameWarning, extract_primitives, load_cloud
from wba_rules.perception import ExtractionParams, Primitive
from wba_rules.perception.records import PrimitivesDocument

pytestmark = pytest.mark.realdata


def _extract(path, rng=0, **kwargs):
    cloud = load_cloud(path, **kwargs)
    return extract_primitives(cloud, rng=rng)


def _upward(p: Primitive, tolerance_deg: float = 10.0) -> bool:
    return p.type == "plane" and p.normal[2] > np.cos(np.deg2rad(tolerance_deg))


def _vertical_plane(p: Primitive) -> bool:
    return p.type == "plane" and abs(p.normal[2]) < np.sin(np.deg2rad(15))


def _upright_cylinder(p: Primitive) -> bool:
    return p.type == "cylinder" and p.axis[2] > np.cos(np.deg2rad(15))


def _height_above(p: Primitive, plane: Primitive) -> float:
    return float(np.dot(plane.normal, p.centroid) + plane.offset)


@pytest.fixture(scope="module")
def table_scene(data_dir):
    return _extract(data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd")


@pytest.fixture(scope="module")
def floor_scene(data_dir):
    return _extract(data_dir / "pcl" / "milk_cartoon_all_small_clorox.pcd")


def test_table_top_is_the_largest_upward_plane(table_scene):
    upward = [p for p in table_scene.primitives if _upward(p, 5)]
    table = max(upward, key=lambda p: p.area)
    assert 0.1 < table.area < 1.0  # a desk seen from close by
    # It fills the lower half of the image: no primitive has more inlier pixels.
    assert table.inlier_count == max(p.inlier_count for p in table_scene.primitives)
    assert table_scene.frame.method == "auto"


def test_auto_up_and_extraction_are_reproducible(data_dir, table_scene):
    again = _extract(data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd")
    first = PrimitivesDocument.from_extraction(table_scene).to_json()
    assert PrimitivesDocument.from_extraction(again).to_json() == first


def test_the_mug_is_an_upright_cylinder_of_mug_size_on_the_table(table_scene):
    table = max((p for p in table_scene.primitives if _upward(p)), key=lambda p: p.area)
    on_table = [p for p in table_scene.primitives if _upright_cylinder(p) and 0.0 < _height_above(p, table) < 0.2]
    assert on_table, "no upright cylinder standing on the table"
    mug = max(on_table, key=lambda p: p.inlier_count)
    assert 0.03 <= mug.radius <= 0.055  # a mug is about 8 cm across
    assert 0.04 <= mug.length <= 0.15
    assert mug.coverage < 0.75  # one view of a mug never shows all of it


def test_the_stereo_scan_shows_no_range_noise_so_the_debiased_fits_are_the_orthogonal_ones(data_dir, table_scene):
    # A stereo scan's errors grow toward its silhouettes (smeared sideways), not toward the centre line as a
    # depth sensor's range noise does; corrected for range noise, the mug came out larger than PCL's 3.96 cm.
    # With curved_fit="debiased" a cylinder or sphere is corrected only where its points show range noise, and
    # a primitive that is not corrected keeps the fit to all its points: every primitive is as the default's.
    cloud = load_cloud(data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd")
    debiased = extract_primitives(cloud, ExtractionParams(curved_fit="debiased"), rng=0)
    documents = [PrimitivesDocument.from_extraction(e).to_json()["primitives"] for e in (debiased, table_scene)]
    assert documents[0] == documents[1]


def test_the_wall_behind_the_table_is_vertical_and_faces_the_camera(table_scene):
    table = max((p for p in table_scene.primitives if _upward(p)), key=lambda p: p.area)
    walls = [p for p in table_scene.primitives if _vertical_plane(p) and p.area > 0.1]
    assert walls
    wall = max(walls, key=lambda p: p.area)
    sensor = table_scene.sensor_position
    assert np.linalg.norm(np.subtract(wall.centroid, sensor)) > np.linalg.norm(np.subtract(table.centroid, sensor))
    assert np.dot(wall.normal, sensor - np.asarray(wall.centroid)) > 0


def _objects_left_to_right(scene, floor, gap_m: float = 0.06) -> list[list]:
    """The primitives standing on the floor, grouped into objects by gaps along x (the view's left-right)."""
    standing = sorted((p for p in scene.primitives if 0.03 < _height_above(p, floor) < 0.35
                       and p.inlier_count > 1000), key=lambda p: p.centroid[0])
    groups: list[list] = []
    for p in standing:
        if groups and p.centroid[0] - groups[-1][-1].centroid[0] < gap_m:
            groups[-1].append(p)
        else:
            groups.append([p])
    return groups


def test_the_floor_and_the_three_containers_standing_on_it(floor_scene):
    floor = max(floor_scene.primitives, key=lambda p: p.area)
    assert _upward(floor, 5) and floor.area > 1.0
    # Detergent bottle (left), milk carton (middle), bleach bottle (right), seen from the front: three
    # objects a hand's width apart, so three groups of primitives with gaps between them
    objects = _objects_left_to_right(floor_scene, floor)
    assert len(objects) == 3, [[(p.id, round(p.centroid[0], 3)) for p in o] for o in objects]
    assert objects[-1][0].centroid[0] - objects[0][-1].centroid[0] > 0.25


def test_the_bleach_bottle_is_an_upright_cylinder(floor_scene):
    floor = max(floor_scene.primitives, key=lambda p: p.area)
    right = [p for p in floor_scene.primitives if _upright_cylinder(p) and p.centroid[0] > 0.05
             and 0.05 < _height_above(p, floor) < 0.3]
    bottle = max(right, key=lambda p: p.inlier_count)
    assert 0.04 <= bottle.radius <= 0.09 and bottle.length > 0.15


def test_the_milk_carton_has_a_vertical_face(floor_scene):
    floor = max(floor_scene.primitives, key=lambda p: p.area)
    carton = _objects_left_to_right(floor_scene, floor)[1]  # the middle one of the three
    left, right = min(p.centroid[0] for p in carton) - 0.03, max(p.centroid[0] for p in carton) + 0.03
    faces = [p for p in floor_scene.primitives if _vertical_plane(p) and 0.05 < _height_above(p, floor) < 0.25
             and p.extent[0] > 0.08 and left <= p.centroid[0] <= right]
    assert faces  # a flat vertical side at the carton, not at one of the bottles


@pytest.mark.parametrize("frame", ["0000", "0001"])
def test_the_staircase_has_treads_at_rising_heights_and_risers(data_dir, frame):
    """With extraction seeds 0-7, at most one misses a riser. Frame 0001 was 20 degrees off before --up auto
    asked a plane's points to be a surface of it: a band along the stair's pitch, through every nosing, held
    more points than the floor. Frame 0000's first riser was a cylinder with seeds 0, 2 and 3 before a plane
    within the noise could take a curved winner. Over seeds 0-23 a riser was still missing with 15 of the 48
    runs (a cylinder bent round its nosing, or up 15 degrees off on frame 0000); with 2 since a plane through a
    curved winner's own points can take it (seed 20 of frame 0000 and seed 0 of 0001, whose top riser and
    nosing are one plane leaning by 11 degrees), and the test asks that of seeds 0-7 rather than all of 0-3."""
    failures = []
    for seed in range(8):
        try:
            _check_staircase(data_dir / "stair-perception" / f"{frame}_cloud.pcd", seed)
        except AssertionError as error:
            failures.append((seed, str(error).splitlines()[0]))
    assert len(failures) <= 1, failures


def _check_staircase(path, seed):
    result = _extract(path, rng=seed)
    floor = max((p for p in result.primitives if p.type == "plane"), key=lambda p: p.area)
    assert _upward(floor, 5.0), floor.normal  # the floor is level
    # and heights are measured from it: frame 0000's floor droops at the image's edge, 5% of the points more
    # than 3 cm below its plane, which once counted as something under it
    assert "z = 0 at the floor" in result.frame.detail and abs(floor.centroid[2]) < 0.02
    levels = _stair_levels(result)
    assert len(levels) >= 3, levels  # the floor and at least two steps
    heights = [float(np.median([p.centroid[2] for p in level])) for level in levels]
    rises = np.diff(heights)
    assert np.all((rises > 0.05) & (rises < 0.25)), heights
    # Between consecutive treads stands a riser, carpeted, with a rounded nosing: a vertical plane across the
    # stair at the upper tread's front edge. At least 0.3 m of it: in frame 0000 something on the floor hides all
    # but 0.42 m of the first riser. (A cylinder bent round the nosing took the riser and strips of both
    # treads, before a curved winner lying mostly on a plane candidate was taken for that plane; a gentler
    # one, 19 cm, took the riser alone, before a plane within the noise of a curved winner's points was. A
    # vertical plane 0.5 m long with its centroid between the two heights stood for the first riser then: a
    # strip 35 cm behind it, under the second tread.)
    inliers = _world_inliers(result)
    flight, climb = _flight(inliers, levels)
    assert len(flight) >= 3, heights  # the floor and at least two steps of one flight
    assert not _risers_missing(result.primitives, inliers, flight, climb), heights


def _stair_levels(result) -> list[list[Primitive]]:
    """The treads (level planes over 0.5 m long) grouped by height, from the floor up: a level starts more
    than 5 cm above the one below."""
    treads = sorted((p for p in result.primitives if _upward(p) and p.extent[0] > 0.5 and p.area > 0.05),
                    key=lambda p: p.centroid[2])
    levels = [[treads[0]]] if treads else []
    for p in treads[1:]:
        if p.centroid[2] - levels[-1][0].centroid[2] > 0.05:
            levels.append([p])
        else:
            levels[-1].append(p)
    return levels


def _world_inliers(result):
    """A function giving a primitive's inliers in the result's world frame."""
    world = result.frame.apply(result.cloud.points)
    row = np.full(int(result.cloud.source_indices.max()) + 1, -1)
    row[result.cloud.source_indices] = np.arange(len(result.cloud.source_indices))
    return lambda p: world[row[p.inlier_indices]]


def _flight(inliers, levels) -> tuple[list[Primitive], np.ndarray]:
    """The floor and the steps above it, the largest tread of each level, while each step's front edge meets
    the step below's back edge (within 15 cm along the way the stair climbs): a level surface beyond the top
    step is not one of them. Returns the treads and the way the stair climbs (a horizontal unit vector)."""
    largest = [max(level, key=lambda p: p.area) for level in levels]
    # across the first step's length (a step is longer across the stair than deep), toward the second step
    across = np.asarray(largest[1].extent_axes[0][:2], dtype=float)
    climb = np.array([-across[1], across[0]]) / np.linalg.norm(across)
    climb *= np.sign((np.asarray(largest[2].centroid[:2]) - np.asarray(largest[1].centroid[:2])) @ climb)
    flight = largest[:2]
    for step in largest[2:]:
        below = inliers(flight[-1])[:, :2] @ climb
        here = inliers(step)[:, :2] @ climb
        if abs(float(np.quantile(here, 0.02)) - float(np.quantile(below, 0.98))) > 0.15:
            break
        flight.append(step)
    return flight, climb


def _risers_missing(primitives, inliers, flight, climb) -> list[tuple[float, float]]:
    """The (lower, upper) tread heights of the flight with no riser between them: a vertical plane facing down
    the stair (within 30 degrees, not a side of it) with inliers between the two heights, within 8 cm of the
    upper tread's front edge along the way the stair climbs (the next riser is a tread's depth, 27 cm,
    away), across at least 0.3 m of the stair. Its other inliers do not count: a face of something beside
    the stair can lie in the riser's plane."""
    across = np.array([-climb[1], climb[0]])
    facing = [inliers(p) for p in primitives
              if _vertical_plane(p) and abs(np.asarray(p.normal[:2]) @ climb) > np.cos(np.deg2rad(30))]
    missing = []
    for low, high in zip(flight, flight[1:]):
        front = float(np.quantile(inliers(high)[:, :2] @ climb, 0.02))
        spans = [0.0]
        for points in facing:
            there = points[(points[:, 2] > low.centroid[2]) & (points[:, 2] < high.centroid[2])
                           & (np.abs(points[:, :2] @ climb - front) < 0.08)]
            if len(there) >= 20:
                spans.append(float(np.ptp(np.quantile(there[:, :2] @ across, [0.02, 0.98]))))
        if max(spans) < 0.3:
            missing.append((float(low.centroid[2]), float(high.centroid[2])))
    return missing


def _normal_of(points: np.ndarray) -> np.ndarray:
    """Total least squares, written here: the direction of least spread."""
    return np.linalg.svd(points - points.mean(axis=0), full_matrices=False)[2][2]


def _angle_deg(a, b) -> float:
    return float(np.degrees(np.arccos(min(1.0, abs(float(np.dot(a, b))) / np.linalg.norm(a) / np.linalg.norm(b)))))


def _pixels(cloud, rows, cols, width):
    row, col = cloud.source_indices // width, cloud.source_indices % width
    return cloud.points[(row >= rows[0]) & (row < rows[1]) & (col >= cols[0]) & (col < cols[1])]


def test_time_of_flight_scan_in_millimetres_the_table_is_the_support_and_the_wall_is_vertical(data_dir):
    """The SICK camera writes y up (the image's bottom rows are the table the box and the mug stand on, its top rows
    the wall behind): --up auto must take the table, not the larger wall the camera faces. (It once warned that it
    was unsure with three of seeds 0-3: the table's plane, refined once from the hypothesis that found it, held
    27-31% of the sample and 66-72% of the weight, against a warning below 70%. Refined until it no longer moves,
    it holds 33% and 72% with every seed.)"""
    from wba_rules.input import world_frame

    cloud = load_cloud(data_dir / "sick-tof" / "static_scene.pcd", units="mm")
    frame = world_frame(cloud, up="auto", rng=0)
    # below the box and left of the mug; the top left corner
    table, wall = _pixels(cloud, (115, 135), (5, 80), 176), _pixels(cloud, (0, 30), (0, 60), 176)
    assert _angle_deg(frame.up_in_input, _normal_of(table)) < 5
    assert abs(90 - _angle_deg(frame.up_in_input, _normal_of(wall))) < 10
    result = extract_primitives(cloud, frame=frame, rng=0)
    support = max((p for p in result.primitives if _upward(p)), key=lambda p: p.area)
    assert 0.1 < support.area < 3.0
    assert any(_vertical_plane(p) and p.area > 0.1 for p in result.primitives)  # the wall


@pytest.mark.parametrize("scan, options", [
    ("pcl/table_scene_mug_stereo_textured.pcd", {}), ("pcl/milk_cartoon_all_small_clorox.pcd", {}),
    ("sick-tof/static_scene.pcd", {"units": "mm"}), ("stair-perception/0000_cloud.pcd", {}),
    ("stair-perception/0001_cloud.pcd", {}),
    ("tum-nyu-sun/TUM_depth.png", {"intrinsics": "525.0,525.0,319.5,239.5", "depth_encoding": "tum"}),
    ("tum-nyu-sun/NYU_depth.pgm", {"intrinsics": "582.62448,582.69103,313.04476,238.44390", "depth_encoding": "nyu"}),
])
def test_auto_up_is_the_same_whatever_the_seed_or_says_it_is_unsure(data_dir, scan, options):
    """One floor, one up: the seed decides which planes the search tries first, not where up is. With seeds 0-15
    up is within a degree of their median, or --up auto warns that it is unsure. Before the plane was refined
    until it stopped moving, up moved by 0.4 (stair-perception 0001) to 2.5 degrees (TUM) over those seeds, and
    stair-perception 0000 took a band along the stair's pitch, 15 degrees off, with three of them; now all but
    one seed of 0000 (2 degrees off, and unsure) and three of 0001 (within a degree) give the same up to 0.05."""
    from wba_rules.input import world_frame

    cloud = load_cloud(data_dir / scan, **options)
    ups, unsure = [], []
    for seed in range(16):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", FrameWarning)
            ups.append(world_frame(cloud, up="auto", rng=seed).up_in_input)
        unsure.append(any("unsure" in str(w.message) for w in caught))
    median = np.median(ups, axis=0)
    median /= np.linalg.norm(median)
    # signed: an up turned over (the underside of a shelf above the sensor taken for a floor) is no up
    off = [float(np.degrees(np.arccos(np.clip(median @ up, -1.0, 1.0)))) for up in ups]
    assert all(angle < 1.0 or doubt for angle, doubt in zip(off, unsure)), list(zip(np.round(off, 2), unsure))


def test_office_up_never_fails_and_is_the_floor_or_says_it_is_unsure(data_dir):
    """office1's floor holds 4% of the points, under walls, the depth steps of the far wall, and desks whose
    quantised tops lean by 4-20 degrees and hold as many. With seeds 0-15 --up auto gives an up (it found no
    plane of 5% with 7 of them before it ranked planes by their nearness to the camera's y axis); where that is
    not the floor's normal, it says it is unsure (one seed was 6.5 degrees off, sure, before a direction took
    its lowest large plane's normal rather than its largest's)."""
    from wba_rules.input import world_frame

    cloud = load_cloud(data_dir / "pcl" / "office1.pcd")
    floor = _normal_of(cloud.points[cloud.points[:, 1] > 1.3])  # y points down in this camera frame
    for seed in range(16):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", FrameWarning)
            frame = world_frame(cloud, up="auto", rng=seed)
        unsure = any("unsure" in str(w.message) for w in caught)
        assert _angle_deg(frame.up_in_input, floor) < 5 or unsure, (seed, frame.detail)


def test_office_up_is_the_floor_not_the_far_wall_the_camera_faces(data_dir):
    """office1: the far wall holds most points, but it faces the camera; the floor, the lowest surface in view
    (points more than 1.3 m below the level camera), gives up."""
    from wba_rules.input import world_frame

    cloud = load_cloud(data_dir / "pcl" / "office1.pcd")
    frame = world_frame(cloud, up="auto", rng=0)
    floor = cloud.points[cloud.points[:, 1] > 1.3]  # y points down in this camera frame
    assert len(floor) > 1000 and _angle_deg(frame.up_in_input, _normal_of(floor)) < 5


def test_the_two_bodies_see_different_affordances_on_the_desk_and_the_mug(table_scene):
    """An ARMAR-III-sized hand closes around the mug; a knee-high robot's cannot, but the desk
    top carries its feet while ARMAR-III's platform base does not fit on it."""
    from tests.conftest import REPO
    from wba_rules.rules import derive, load_ruleset

    document = PrimitivesDocument.from_extraction(table_scene)
    table = max((p for p in table_scene.primitives if _upward(p, 5)), key=lambda p: p.area)
    on_table = [p for p in table_scene.primitives if _upright_cylinder(p) and 0 < _height_above(p, table) < 0.15]
    mug = max(on_table, key=lambda p: p.inlier_count)
    affordances = {}
    for name in ("armar3", "small-humanoid"):
        records = derive(load_ruleset(REPO / "rulesets" / f"{name}.yaml"), document).records()
        affordances[name] = {pid: {r["affordance"] for r in records if r["primitive_id"] == pid}
                             for pid in (table.id, mug.id)}
    assert "Grasp" in affordances["armar3"][mug.id] and "Grasp" not in affordances["small-humanoid"][mug.id]
    assert "Support" in affordances["small-humanoid"][table.id] and "Support" not in affordances["armar3"][table.id]


def test_heights_are_measured_from_the_floor_when_one_is_in_view(data_dir, floor_scene, table_scene):
    """The containers stand on a floor: it becomes z = 0, the camera is above it, the containers' primitives are
    above it. The desk is seen from above with its front and the floor's edge below it: no floor, heights stay
    measured from the sensor."""
    floor = max(floor_scene.primitives, key=lambda p: p.area)
    assert abs(floor.offset) < 0.01 and "z = 0 at the floor" in floor_scene.frame.detail
    assert 0.2 < floor_scene.sensor_position[2] < 2.0  # a camera held or mounted above the floor
    assert all(p.centroid[2] > -0.02 for p in floor_scene.primitives)
    kept = extract_primitives(load_cloud(data_dir / "pcl" / "milk_cartoon_all_small_clorox.pcd"),
                              ExtractionParams(origin="sensor"), rng=0)
    assert kept.sensor_position[2] == 0.0 and "z = 0 at the floor" not in kept.frame.detail
    below = max(kept.primitives, key=lambda p: p.area)
    assert below.centroid[2] == pytest.approx(floor.centroid[2] - floor_scene.sensor_position[2], abs=0.01)
    assert "z = 0 at the floor" not in table_scene.frame.detail and table_scene.sensor_position[2] == 0.0


def test_the_far_wall_of_the_office_is_one_plane_across_its_depth_steps(data_dir):
    """office1's depths come in Kinect disparity steps, 7 cm apart at 5 m (Khoshelham and Elberink 2012: about
    2.8e-3 z^2); with the quantisation in the noise model, most of the far wall (beyond 5 m) is one vertical
    plane rather than a stack of slabs."""
    from wba_rules.perception.noise import depth_step

    cloud = load_cloud(data_dir / "pcl" / "office1.pcd")
    assert 2.5e-3 < depth_step(cloud.points[:, 2]) < 3.2e-3
    result = extract_primitives(cloud, ExtractionParams(noise="auto"), rng=0)
    far = cloud.source_indices[cloud.points[:, 2] > 5.0]
    wall = max(result.primitives, key=lambda p: np.isin(p.inlier_indices, far).sum())
    # most of them in one plane: a stack of slabs gives each plane a few percent (clutter stands before the wall)
    assert _vertical_plane(wall) and np.isin(far, wall.inlier_indices).mean() > 0.5
