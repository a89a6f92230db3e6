"""Property tests: fits move with the points, and the JSON format round-trips exactly."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from wba_rules.perception import Primitive, fit_cylinder, fit_plane, fit_sphere
from wba_rules.perception.records import PrimitivesDocument, decode_ranges, encode_ranges, read_primitives, \
    write_primitives
from wba_rules.perception.synthetic import cylinder_surface, sphere_surface

unit = st.floats(-1, 1, allow_nan=False)
quaternions = st.tuples(unit, unit, unit, unit).filter(lambda q: np.linalg.norm(q) > 0.1)
translations = st.tuples(*[st.floats(-5, 5, allow_nan=False)] * 3)
seeds = st.integers(0, 2**32 - 1)


def _rotation(q) -> np.ndarray:
    w, x, y, z = np.asarray(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@given(seeds, quaternions, translations)
def test_plane_fit_is_rigid_motion_equivariant(seed, q, t):
    rng = np.random.default_rng(seed)
    points = np.column_stack([rng.uniform(-0.5, 0.5, (200, 2)), rng.normal(0, 0.003, 200)])
    r, t = _rotation(q), np.asarray(t)
    before, after = fit_plane(points), fit_plane(points @ r.T + t)
    assert abs(abs(after.normal @ (r @ before.normal)) - 1) < 1e-9
    sign = np.sign(after.normal @ (r @ before.normal))
    assert abs(after.offset - sign * (before.offset - (r @ before.normal) @ t)) < 1e-9
    assert abs(after.rms_m - before.rms_m) < 1e-12


@given(seeds, quaternions, translations)
def test_sphere_fit_is_rigid_motion_equivariant(seed, q, t):
    rng = np.random.default_rng(seed)
    points, _ = sphere_surface(rng, [0, 1, 0.3], rng.uniform(0.03, 0.3), 0.01, 0.002, sensor=[0, 0, 1])
    r, t = _rotation(q), np.asarray(t)
    before, after = fit_sphere(points), fit_sphere(points @ r.T + t)
    assert abs(after.radius_m - before.radius_m) < 1e-7
    np.testing.assert_allclose(after.center, r @ before.center + t, atol=1e-7)


@given(seeds, quaternions, translations)
def test_cylinder_fit_is_rigid_motion_equivariant(seed, q, t):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    points, truth = cylinder_surface(rng, [0.2, 1.2, 0.1], axis, rng.uniform(0.02, 0.2), 0.4, 0.01, 0.002,
                                     sensor=[0, 0, 1])
    offset = points - truth.model["point"]
    a = truth.model["axis"]
    normals = offset - np.outer(offset @ a, a)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    r, t = _rotation(q), np.asarray(t)
    before = fit_cylinder(points, normals=normals)
    after = fit_cylinder(points @ r.T + t, normals=normals @ r.T)
    assert abs(after.radius_m - before.radius_m) < 1e-7
    assert abs(abs(after.axis @ (r @ before.axis)) - 1) < 1e-9
    moved = r @ before.point + t - after.point
    assert np.linalg.norm(moved - (moved @ after.axis) * after.axis) < 1e-7  # same axis line


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
positive = st.floats(1e-6, 1e3, allow_nan=False, allow_infinity=False)
vectors = st.tuples(finite, finite, finite)
# What the reader accepts: unit directions, orthonormal box axes, extents longest first.
units = st.tuples(unit, unit, unit).filter(lambda v: np.linalg.norm(v) > 0.1).map(
    lambda v: tuple((np.asarray(v) / np.linalg.norm(v)).tolist()))
rotations = quaternions.map(_rotation)
extents = st.tuples(positive, positive, positive).map(lambda e: tuple(sorted(e, reverse=True)))
ids = st.from_regex(r"[A-Za-z0-9_.-]{1,8}", fullmatch=True)
indices = st.lists(st.integers(0, 10**6), max_size=200, unique=True).map(lambda v: np.array(sorted(v), np.int64))


@st.composite
def primitives(draw, index=0):
    kind = draw(st.sampled_from(["plane", "cylinder", "sphere"]))
    model = {"plane": {"normal": draw(units), "offset": draw(finite)},
             "cylinder": {"point": draw(vectors), "axis": draw(units), "radius": draw(positive),
                          "length": draw(positive)},
             "sphere": {"center": draw(vectors), "radius": draw(positive)}}[kind]
    inliers = draw(indices)
    return Primitive(id=draw(ids), type=kind, area=draw(positive),
                     centroid=draw(vectors), extent=draw(extents),
                     extent_axes=tuple(tuple(a) for a in draw(rotations).tolist()), inlier_count=len(inliers),
                     inlier_indices=inliers, rms=draw(positive), coverage=draw(st.floats(0, 1)),
                     segment=draw(st.integers(0, 1000)), **model)


@given(st.lists(primitives(), max_size=5, unique_by=lambda p: p.id), rotations, translations, st.integers(0, 2**31))
def test_json_round_trip_is_exact(tmp_path_factory, items, rotation, translation, seed):
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = rotation, translation
    document = PrimitivesDocument(primitives=tuple(items), source={"path": "x.pcd", "points": 10**6 + 1},
                                  world_from_input=matrix,
                                  frame={"method": "vector"}, sensor_position=(0.1, 0.2, 0.3),
                                  parameters={"voxel_size_m": 0.005}, seed=seed, voxels=3, generator="test")
    path = tmp_path_factory.mktemp("json") / "p.json"
    write_primitives(document, path)
    again = read_primitives(path)
    assert again == document
    assert all(a == b for a, b in zip(again.primitives, items))
    second = path.with_name("q.json")
    write_primitives(again, second)
    assert second.read_text() == path.read_text()


@given(indices)
def test_ranges_round_trip(values):
    np.testing.assert_array_equal(decode_ranges(encode_ranges(values)), values)
