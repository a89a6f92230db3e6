"""Reading clouds: every format, units, and each kind of broken file."""

from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest

from tests.helpers import plane_points, write_pcd, write_ply
from wba_rules import CloudError, CloudNotFoundError, ParameterError, UnitsWarning, load_cloud
from wba_rules.input import cloud_from_array


def test_pcd_binary_round_trip_keeps_points_and_colors(tmp_path, rng):
    points = plane_points(rng, 500)
    rgb = rng.integers(0, 256, size=(500, 3))
    cloud = load_cloud(write_pcd(tmp_path / "c.pcd", points, rgb=rgb))
    np.testing.assert_allclose(cloud.points, points.astype(np.float32), rtol=0, atol=0)
    np.testing.assert_allclose(cloud.colors, rgb / 255.0, atol=1e-12)


def test_pcd_ascii_matches_binary(tmp_path, rng):
    points = plane_points(rng, 300)
    a = load_cloud(write_pcd(tmp_path / "a.pcd", points, data="ascii"))
    b = load_cloud(write_pcd(tmp_path / "b.pcd", points, data="binary"))
    np.testing.assert_array_equal(a.points, b.points)


def test_organized_pcd_drops_nan_and_keeps_pixel_indices(tmp_path, rng):
    points = plane_points(rng, 12).reshape(3, 4, 3).copy()
    points[1, 2] = np.nan
    points[0, 0] = 0.0  # a driver's "no depth"
    cloud = load_cloud(write_pcd(tmp_path / "o.pcd", points.reshape(-1, 3), width=4, height=3))
    assert (cloud.width, cloud.height, cloud.n_source_points, len(cloud)) == (4, 3, 12, 10)
    assert 6 not in cloud.source_indices and 0 not in cloud.source_indices
    np.testing.assert_allclose(cloud.points[cloud.source_indices == 7][0], points[1, 3].astype(np.float32))


def test_real_binary_compressed_pcd_is_organized_with_colors(data_dir):
    cloud = load_cloud(data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd")
    assert (cloud.width, cloud.height, cloud.n_source_points) == (640, 480, 307200)
    assert 100_000 < len(cloud) < 307200  # the NaN pixels are gone
    assert cloud.colors is not None and cloud.colors.shape == (len(cloud), 3)
    assert np.isfinite(cloud.points).all()


def test_real_ascii_pcd_with_normals_field(data_dir):
    cloud = load_cloud(data_dir / "pcl" / "sac_plane_test.pcd")
    assert len(cloud) == 3283 and cloud.colors is None


def test_stair_clouds_mark_missing_pixels_as_zero(data_dir):
    cloud = load_cloud(data_dir / "stair-perception" / "0000_cloud.pcd")
    assert cloud.n_source_points == 512 * 424
    assert not np.any(np.all(cloud.points == 0.0, axis=1))


@pytest.mark.parametrize("binary", [True, False])
def test_ply(tmp_path, rng, binary):
    points = plane_points(rng, 200)
    cloud = load_cloud(write_ply(tmp_path / "c.ply", points, binary=binary))
    np.testing.assert_allclose(cloud.points, points.astype(np.float32), atol=1e-6)


def test_xyz_with_colors(tmp_path, rng):
    points = plane_points(rng, 50)
    colors = rng.integers(0, 256, size=(50, 3))
    path = tmp_path / "c.xyz"
    np.savetxt(path, np.column_stack([points, colors]), header="x y z r g b")
    cloud = load_cloud(path)
    np.testing.assert_allclose(cloud.points, points, atol=1e-12)
    np.testing.assert_allclose(cloud.colors, colors / 255.0, atol=1e-12)


def test_npy_organized(tmp_path, rng):
    points = plane_points(rng, 20).reshape(4, 5, 3)
    np.save(tmp_path / "c.npy", points)
    cloud = load_cloud(tmp_path / "c.npy")
    assert (cloud.height, cloud.width, len(cloud)) == (4, 5, 20)


def test_millimetres_are_converted(data_dir):
    metres = load_cloud(data_dir / "sick-tof" / "static_scene.pcd", units="mm")
    extent = metres.points.max(axis=0) - metres.points.min(axis=0)
    assert 0.3 < extent.max() < 10  # a table scene, in metres
    assert metres.input_units == "mm"


def test_millimetres_read_as_metres_warn(data_dir):
    with pytest.warns(UnitsWarning, match="millimetres"):
        load_cloud(data_dir / "sick-tof" / "static_scene.pcd", units="m")


def test_metres_do_not_warn(data_dir):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_cloud(data_dir / "pcl" / "sac_plane_test.pcd")


# --- bad input: each gets a typed error naming the file and the problem ----------------------

def _truncate(path, keep):
    raw = path.read_bytes()
    path.write_bytes(raw[:keep])
    return path


def test_missing_file(tmp_path):
    with pytest.raises(CloudNotFoundError, match="nope.pcd: no such file"):
        load_cloud(tmp_path / "nope.pcd")


def test_truncated_binary_pcd(tmp_path, rng):
    path = write_pcd(tmp_path / "t.pcd", plane_points(rng, 100))
    _truncate(path, len(path.read_bytes()) - 100)
    with pytest.raises(CloudError, match=r"t\.pcd: truncated"):
        load_cloud(path)


def test_truncated_compressed_pcd(tmp_path, data_dir):
    path = tmp_path / "cut.pcd"
    raw = (data_dir / "pcl" / "table_scene_mug_stereo_textured.pcd").read_bytes()
    path.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(CloudError, match=r"cut\.pcd: truncated"):
        load_cloud(path)


def test_truncated_ascii_pcd(tmp_path, rng):
    path = write_pcd(tmp_path / "t.pcd", plane_points(rng, 100), data="ascii")
    text = path.read_text().splitlines()
    path.write_text("\n".join(text[:-10]) + "\n")
    with pytest.raises(CloudError, match="truncated"):
        load_cloud(path)


@pytest.mark.parametrize("suffix", ["pcd", "ply"])
def test_garbage_file(tmp_path, rng, suffix):
    path = tmp_path / f"g.{suffix}"
    path.write_bytes(rng.integers(0, 256, 5000, dtype=np.uint8).tobytes())
    with pytest.raises(CloudError, match=rf"g\.{suffix}: not a"):
        load_cloud(path)


def test_garbage_in_ascii_pcd_data(tmp_path, rng):
    path = write_pcd(tmp_path / "g.pcd", plane_points(rng, 10), data="ascii")
    path.write_text(path.read_text().replace("\n1.0", "\nbanana", 1) + "")
    text = path.read_text().splitlines()
    text[-1] = "1 2 banana"
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(CloudError, match="garbage"):
        load_cloud(path)


def test_truncated_ply(tmp_path, rng):
    path = write_ply(tmp_path / "t.ply", plane_points(rng, 100))
    _truncate(path, len(path.read_bytes()) - 50)
    with pytest.raises(CloudError, match=r"t\.ply: truncated"):
        load_cloud(path)


def test_empty_file(tmp_path):
    (tmp_path / "e.pcd").write_bytes(b"")
    with pytest.raises(CloudError, match="empty"):
        load_cloud(tmp_path / "e.pcd")


def test_cloud_with_no_points(tmp_path):
    with pytest.raises(CloudError, match="no points"):
        load_cloud(write_pcd(tmp_path / "z.pcd", np.zeros((0, 3))))


def test_all_nan_cloud(tmp_path):
    with pytest.raises(CloudError, match="no valid points: all 50 are NaN"):
        load_cloud(write_pcd(tmp_path / "n.pcd", np.full((50, 3), np.nan)))


def test_absurd_unit(tmp_path, rng):
    with pytest.raises(ParameterError, match="unknown unit 'furlong'"):
        load_cloud(write_pcd(tmp_path / "c.pcd", plane_points(rng, 10)), units="furlong")


def test_unknown_format(tmp_path):
    (tmp_path / "c.obj").write_text("v 1 2 3\n")
    with pytest.raises(ParameterError, match="unsupported format 'obj'"):
        load_cloud(tmp_path / "c.obj")


def test_xyz_with_text_is_an_error(tmp_path):
    (tmp_path / "c.xyz").write_text("1 2 3\n4 five 6\n")
    with pytest.raises(CloudError, match="not an XYZ file"):
        load_cloud(tmp_path / "c.xyz")


def test_npy_wrong_shape(tmp_path):
    np.save(tmp_path / "c.npy", np.zeros((10, 4)))
    with pytest.raises(CloudError, match="expected 3 columns"):
        load_cloud(tmp_path / "c.npy")


def test_cloud_from_array_checks_shape():
    with pytest.raises(CloudError, match=r"shape \(N, 3\)"):
        cloud_from_array(np.zeros((4, 2)))


def test_truncated_ascii_ply(tmp_path, rng):
    path = write_ply(tmp_path / "t.ply", plane_points(rng, 100), binary=False)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:-20]) + "\n")
    with pytest.raises(CloudError, match=r"t\.ply: truncated"):
        load_cloud(path)


def test_garbage_number_in_ascii_ply(tmp_path, rng):
    path = write_ply(tmp_path / "g.ply", plane_points(rng, 10), binary=False)
    path.write_text(path.read_text().replace("end_header\n", "end_header\nnp.float32(1) 2 3\n", 1))
    with pytest.raises(CloudError, match="garbage"):
        load_cloud(path)


# --- headers and lines that disagree, values at the edges of their types ---------------------

def _ascii_pcd(path, points, **header_changes):
    """An ascii PCD of ``points`` with header lines replaced: {"COUNT": "COUNT 0 1 1"}."""
    write_pcd(path, points, data="ascii")
    lines = path.read_text().splitlines()
    for key, line in header_changes.items():
        lines = [line if old.split()[0] == key else old for old in lines]
    path.write_text("\n".join(lines) + "\n")
    return path


def _data_line_number(path, k):
    """1-based line number of the k-th data line, counted from the text itself."""
    lines = path.read_text().splitlines()
    return next(i for i, line in enumerate(lines) if line.startswith("DATA")) + 2 + k


@pytest.mark.parametrize("data", ["ascii", "binary"])
def test_pcd_count_zero_is_refused(tmp_path, rng, data):
    path = write_pcd(tmp_path / "c.pcd", plane_points(rng, 20), data=data)
    path.write_bytes(path.read_bytes().replace(b"COUNT 1 1 1", b"COUNT 0 1 1"))
    with pytest.raises(CloudError, match=r"c\.pcd: not a valid PCD header: COUNT of field x is 0"):
        load_cloud(path)


def test_pcd_coordinate_with_count_two_is_refused(tmp_path, rng):
    path = _ascii_pcd(tmp_path / "c.pcd", plane_points(rng, 5), COUNT="COUNT 2 1 1")
    with pytest.raises(CloudError, match=r"c\.pcd: .*x, y and z must each have COUNT 1"):
        load_cloud(path)


@pytest.mark.parametrize("edit, found", [(lambda v: v + ["7.0"], 4), (lambda v: v[:2], 2)])
def test_ascii_pcd_line_with_wrong_number_of_values_is_refused(tmp_path, rng, edit, found):
    path = write_pcd(tmp_path / "c.pcd", plane_points(rng, 20), data="ascii")
    number = _data_line_number(path, 3)
    lines = path.read_text().splitlines()
    lines[number - 1] = " ".join(edit(lines[number - 1].split()))
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CloudError, match=rf"c\.pcd: line {number}: {found} values, but FIELDS and COUNT declare 3"):
        load_cloud(path)


def test_ascii_pcd_with_more_points_than_declared_is_refused(tmp_path, rng):
    path = write_pcd(tmp_path / "c.pcd", plane_points(rng, 20), data="ascii")
    path.write_text(path.read_text() + "0.5 0.5 1.0\n")
    with pytest.raises(CloudError, match=rf"line {_data_line_number(path, 20)}: more points than .*POINTS = 20"):
        load_cloud(path)


def test_ascii_pcd_multi_count_field_is_read_per_point(tmp_path, rng):
    # A COUNT 3 field takes three values of each line: the point after it must not shift.
    points = plane_points(rng, 6)
    normals = rng.normal(size=(6, 3))
    header = ("VERSION 0.7\nFIELDS x normal y z\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 3 1 1\nWIDTH 6\nHEIGHT 1\n"
              "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n")
    rows = "".join(" ".join(repr(float(v)) for v in (p[0], *n, p[1], p[2])) + "\n" for p, n in zip(points, normals))
    (tmp_path / "n.pcd").write_text(header + rows)
    np.testing.assert_array_equal(load_cloud(tmp_path / "n.pcd").points, points.astype(np.float32))


def test_ascii_pcd_integer_field_out_of_range_names_the_line(tmp_path, rng):
    path = _ascii_pcd(tmp_path / "c.pcd", np.round(plane_points(rng, 5) * 100), TYPE="TYPE I F F",
                      SIZE="SIZE 2 4 4")
    number = _data_line_number(path, 2)
    lines = path.read_text().splitlines()
    lines[number - 1] = "40000 1 2"  # int16 holds up to 32767
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CloudError, match=rf"c\.pcd: line {number}: field x holds int16 integers"):
        load_cloud(path)


def test_float32_overflow_in_ascii_pcd_drops_the_point_without_warnings(tmp_path, rng):
    points = plane_points(rng, 20)
    path = write_pcd(tmp_path / "c.pcd", points, data="ascii")
    number = _data_line_number(path, 4)
    lines = path.read_text().splitlines()
    lines[number - 1] = "1e39 3e38 1"  # 1e39 is beyond float32: it reads as infinite
    path.write_text("\n".join(lines) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cloud = load_cloud(path)
    assert cloud.n_source_points == 20 and 4 not in cloud.source_indices and len(cloud) == 19


@pytest.mark.parametrize("value", [np.float32(3.4e38), np.float32(-2e9)])
def test_coordinates_beyond_1e9_m_are_dropped_without_warnings(tmp_path, rng, value):
    # FLT_MAX is some drivers' "no return"; a Kinect scene with it must not span 1e38 m.
    points = plane_points(rng, 50).astype(np.float32)
    points[7, 2] = value
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cloud = load_cloud(write_pcd(tmp_path / "c.pcd", points))
    assert 7 not in cloud.source_indices and len(cloud) == 49
    assert np.ptp(cloud.points, axis=0).max() < 2.0


def test_signalling_nan_in_binary_pcd_is_dropped_without_warnings(tmp_path, rng):
    points = plane_points(rng, 10).astype("<f4")
    raw = bytearray(write_pcd(tmp_path / "c.pcd", points).read_bytes())
    data_start = len(raw) - points.nbytes
    raw[data_start + 12:data_start + 16] = b"\x07\x19\x80\xff"  # x of point 1: a signalling NaN
    (tmp_path / "c.pcd").write_bytes(bytes(raw))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cloud = load_cloud(tmp_path / "c.pcd")
    assert cloud.source_indices.tolist() == [0, 2, 3, 4, 5, 6, 7, 8, 9]


def test_npy_float64_beyond_1e9_m_is_dropped(tmp_path, rng):
    points = plane_points(rng, 10)
    points[3] = [1e200, 0.0, 1.0]  # its square would overflow float64
    np.save(tmp_path / "c.npy", points)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert 3 not in load_cloud(tmp_path / "c.npy").source_indices


def test_npy_header_larger_than_the_file_is_refused_before_allocating(tmp_path):
    np.save(tmp_path / "c.npy", np.ones((4, 3)))
    # 10^13 rows (240 TB) in the header's padding, so that the header length stays right.
    raw = (tmp_path / "c.npy").read_bytes().replace(b"(4, 3), }" + b" " * 13, b"(10000000000000, 3), }")
    (tmp_path / "c.npy").write_bytes(raw)
    with pytest.raises(CloudError, match=r"c\.npy: truncated: .*\(10000000000000, 3\)"):
        load_cloud(tmp_path / "c.npy")


def test_xyz_of_comments_only_has_no_points_and_no_numpy_warning(tmp_path):
    (tmp_path / "c.xyz").write_text("# x y z\n# nothing measured\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(CloudError, match=r"c\.xyz: the cloud contains no points"):
            load_cloud(tmp_path / "c.xyz")


def _ply_list_x(binary: bool) -> bytes:
    header = (f"ply\nformat {'binary_little_endian' if binary else 'ascii'} 1.0\nelement vertex 3\n"
              "property list uchar float x\nproperty float y\nproperty float z\nend_header\n")
    if binary:
        return header.encode() + b"".join(struct.pack("<Bfff", 1, k, 2.0, 3.0) for k in range(3))
    return (header + "1 0.0 2 3\n1 1.0 2 3\n1 2.0 2 3\n").encode()


@pytest.mark.parametrize("binary", [True, False])
def test_ply_list_x_is_refused_before_any_reader_speaks(tmp_path, capfd, binary):
    (tmp_path / "l.ply").write_bytes(_ply_list_x(binary))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(CloudError, match=r"l\.ply: .*x must be a scalar property, not a list"):
            load_cloud(tmp_path / "l.ply")
    assert capfd.readouterr() == ("", "")


def _ply_with_ids(points: np.ndarray, first_list_length: int) -> bytes:
    """A binary PLY whose vertices carry a list of two ints, the first claiming ``first_list_length``."""
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(points)}\nproperty float x\n"
              "property float y\nproperty float z\nproperty list uchar int ids\nend_header\n").encode()
    return header + b"".join(struct.pack("<fffB", *p, first_list_length if k == 0 else 2) + struct.pack("<ii", 5, 6)
                             for k, p in enumerate(points))


def test_binary_ply_with_a_list_property_reads_the_points(tmp_path, rng):
    points = plane_points(rng, 30).astype(np.float32)
    (tmp_path / "i.ply").write_bytes(_ply_with_ids(points, 2))
    np.testing.assert_array_equal(load_cloud(tmp_path / "i.ply").points, points)


def test_reader_complaint_becomes_the_error_not_terminal_output(tmp_path, capfd, rng):
    # The first vertex's list claims 255 ints: RPly reads past the end of the file and says so
    # on the C stderr; the size check cannot see it (lists have no fixed size).
    (tmp_path / "i.ply").write_bytes(_ply_with_ids(plane_points(rng, 30).astype(np.float32), 255))
    with pytest.raises(CloudError, match=r"i\.ply: corrupt: .*RPly"):
        load_cloud(tmp_path / "i.ply")
    assert capfd.readouterr() == ("", "")


# --- units: a cloud too small for the unit it was read in ------------------------------------

@pytest.mark.parametrize("units, span_in_file", [("mm", 1.0), ("cm", 3.0), ("mm", 40.0)])
def test_cloud_smaller_than_a_hand_after_conversion_warns(tmp_path, rng, units, span_in_file):
    # A 1 m scan in metres read as mm spans 1 mm; 40 mm is below the documented 0.05 m.
    points = plane_points(rng, 200) * span_in_file
    with pytest.warns(UnitsWarning, match=rf"c\.pcd: read in {units}, .*probably written in metres"):
        load_cloud(write_pcd(tmp_path / "c.pcd", points), units=units)


@pytest.mark.parametrize("units, span_in_file", [("mm", 60.0), ("m", 0.01)])
def test_plausibly_small_cloud_does_not_warn(tmp_path, rng, units, span_in_file):
    # 60 mm is a mug alone; a 1 cm cloud in metres cannot be a unit mistake (no larger unit).
    points = plane_points(rng, 200, noise=0.0) * span_in_file
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_cloud(write_pcd(tmp_path / "c.pcd", points), units=units)


def test_cloud_from_array_refuses_colors_of_another_length():
    with pytest.raises(CloudError, match=r"expected colors of shape \(2, 3\)"):
        cloud_from_array(np.ones((2, 3)), colors=np.ones((3, 3)))


def test_a_ply_written_with_extra_columns_reads_back_points_colours_and_columns(tmp_path):
    from wba_rules.input import load_cloud
    from wba_rules.input.ply import read_vertex_property, write_ply

    rng = np.random.default_rng(7)
    points = rng.normal(size=(50, 3))
    colors = rng.integers(0, 256, (50, 3)) / 255.0
    labels = rng.integers(-1, 5, 50).astype(np.int32)
    write_ply(tmp_path / "c.ply", points, colors=colors, extra={"segment": labels}, comment="test")
    cloud = load_cloud(tmp_path / "c.ply")
    np.testing.assert_array_equal(cloud.points, points)
    np.testing.assert_allclose(cloud.colors, colors, atol=1e-12)
    np.testing.assert_array_equal(read_vertex_property(tmp_path / "c.ply", "segment"), labels)
    assert read_vertex_property(tmp_path / "c.ply", "intensity") is None
