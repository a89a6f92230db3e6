"""Reading clouds: every format, units, and each kind of broken file."""

from __future__ import annotations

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
