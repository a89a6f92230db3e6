"""Depth images: each encoding against values worked out by hand, back-projection, and each bad input.

The images are written here, a few pixels each, with raw values chosen so that a mistake
shows: 258 is 0x0102 (byte-swapped it reads 513), a SUN value with its low bits set turns
into metres only when rotated, not just shifted.
"""

from __future__ import annotations

import json
import struct
import warnings
import zlib

import numpy as np
import pytest
import tifffile

from tests.helpers import plane_points, write_pcd
from wba_rules import CloudError, CloudNotFoundError, ParameterError, UnitsWarning, load_cloud
from wba_rules.cli.main import main
from wba_rules.input import Intrinsics, depth_to_cloud, parse_intrinsics, read_depth_image

NAN = np.nan


# -- writers ---------------------------------------------------------------------------------------

def _chunk(kind: bytes, data: bytes, *, crc: int | None = None) -> bytes:
    crc = zlib.crc32(kind + data) if crc is None else crc
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def _filtered(row: bytes, prior: bytes, kind: int, bpp: int) -> bytes:
    """One scanline encoded with PNG filter ``kind`` (the encoder's side, written independently of the decoder)."""
    out = bytearray()
    for i, x in enumerate(row):
        a = row[i - bpp] if i >= bpp else 0
        b = prior[i]
        c = prior[i - bpp] if i >= bpp else 0
        predictor = (0, a, b, (a + b) // 2, _paeth(a, b, c))[kind]
        out.append((x - predictor) % 256)
    return bytes(out)


def png_bytes(image, *, bit_depth: int = 16, colour: int = 0, filters=(0,), extra: bytes = b"",
              interlace: int = 0, idat_parts: int = 1) -> bytes:
    image = np.asarray(image)
    height, width = image.shape[:2]
    channels = image.shape[2] if image.ndim == 3 else 1
    rows = image.astype(">u2" if bit_depth == 16 else "u1").reshape(height, -1).view(np.uint8).reshape(height, -1)
    bpp = channels * bit_depth // 8
    prior = bytes(rows.shape[1])
    stream = bytearray()
    for r in range(height):
        kind = filters[r % len(filters)]
        stream += bytes([kind]) + _filtered(rows[r].tobytes(), prior, kind, bpp)
        prior = rows[r].tobytes()
    compressed = zlib.compress(bytes(stream))
    cut = np.linspace(0, len(compressed), idat_parts + 1).astype(int)
    idats = b"".join(_chunk(b"IDAT", compressed[a:b]) for a, b in zip(cut[:-1], cut[1:]))
    header = struct.pack(">IIBBBBB", width, height, bit_depth, colour, 0, 0, interlace)
    return b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header) + extra + idats + _chunk(b"IEND", b"")


def pgm_bytes(image, *, byteorder: str = ">", maxval: int = 65535, comment: bool = False) -> bytes:
    image = np.asarray(image)
    size = f"{image.shape[1]} {image.shape[0]}\n{maxval}\n".encode()
    header = b"P5\n" + (b"# written by a test\n" if comment else b"") + size
    return header + image.astype(byteorder + ("u2" if maxval > 255 else "u1")).tobytes()


def _write(tmp_path, name: str, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _one_line_naming(exc: pytest.ExceptionInfo, path) -> str:
    message = str(exc.value)
    assert "\n" not in message and str(path) in message, message
    return message


# -- each encoding ---------------------------------------------------------------------------------

def test_mm_png_reads_big_endian_samples_as_millimetres(tmp_path):
    path = _write(tmp_path, "d.png", png_bytes([[0, 1, 1000], [258, 65535, 2500]]))
    np.testing.assert_allclose(read_depth_image(path, "mm"), [[NAN, 0.001, 1.0], [0.258, 65.535, 2.5]], rtol=1e-12)
    np.testing.assert_array_equal(read_depth_image(path), read_depth_image(path, "mm"))  # mm is the default


def test_tum_png_is_a_fifth_of_a_millimetre(tmp_path):
    path = _write(tmp_path, "d.png", png_bytes([[5000, 0, 12345], [1, 65535, 10000]]))
    np.testing.assert_allclose(read_depth_image(path, "tum"), [[1.0, NAN, 2.469], [0.0002, 13.107, 2.0]], rtol=1e-12)


def test_sun_png_undoes_the_three_bit_rotation(tmp_path):
    # stored = millimetres rotated left by 3 bits: 1234 mm -> 9872; 40000 mm -> 57860 (its top bits
    # wrap to the bottom); stored 1 -> 8192 mm (a low bit becomes the top one); 8 -> 1 mm.
    path = _write(tmp_path, "d.png", png_bytes([[9872, 57860, 0], [8, 1, 24000]]))
    np.testing.assert_allclose(read_depth_image(path, "sun"), [[1.234, 40.0, NAN], [0.001, 8.192, 3.0]], rtol=1e-12)


def test_nyu_pgm_is_little_endian_kinect_disparity(tmp_path):
    path = _write(tmp_path, "d.pgm", pgm_bytes([[0, 500, 1092], [1093, 2047, 900]], byteorder="<"))
    # 351.3 / (1092.5 - d): 0 -> 0.321556 m, 500 -> 0.592911 m, 1092 -> 702.6 m, 900 -> 1.824935 m;
    # 1093 and 2047 (the Kinect's "nothing measured") are at or above 1092.5: no depth, not an error.
    # Read big-endian, 500 would be 0xF401 = 62465: no depth at all.
    expected = [[0.32155606407322657, 0.5929113924050633, 702.6], [NAN, NAN, 1.824935064935065]]
    np.testing.assert_allclose(read_depth_image(path, "nyu"), expected, rtol=1e-12)


def test_pgm_samples_are_big_endian_as_the_standard_says(tmp_path):
    path = _write(tmp_path, "d.pgm", pgm_bytes([[258, 0, 1000], [2915, 9823, 1]], comment=True))
    np.testing.assert_allclose(read_depth_image(path, "mm"), [[0.258, NAN, 1.0], [2.915, 9.823, 0.001]], rtol=1e-12)


def test_tiff_in_millimetres(tmp_path):
    path = tmp_path / "d.tiff"
    tifffile.imwrite(path, np.array([[0, 258, 1000], [1713, 671, 2]], dtype=np.uint16))
    np.testing.assert_allclose(read_depth_image(path, "mm"), [[NAN, 0.258, 1.0], [1.713, 0.671, 0.002]], rtol=1e-12)


def test_a_numeric_depth_scale_divides_the_raw_values(tmp_path):
    path = _write(tmp_path, "d.png", png_bytes([[1000, 0, 250], [3, 4000, 500]]))
    np.testing.assert_allclose(read_depth_image(path, depth_scale=500), [[2.0, NAN, 0.5], [0.006, 8.0, 1.0]],
                               rtol=1e-12)


@pytest.mark.parametrize("width", [1, 2, 7])
@pytest.mark.parametrize("spread", ["wide", "narrow"])
def test_every_png_row_filter_is_undone(tmp_path, rng, width, spread):
    # Ten rows cycle through None, Sub, Up, Average and Paeth, twice; width 1 has no left neighbour.
    # Bytes drawn from 1-4 make Paeth's ties (which neighbour wins) and Average's rounding common.
    if spread == "wide":
        raw = rng.integers(1, 65536, size=(10, width))
    else:
        raw = rng.integers(1, 5, size=(10, width)) * 256 + rng.integers(1, 5, size=(10, width))
    path = _write(tmp_path, "d.png", png_bytes(raw, filters=(0, 1, 2, 3, 4, 4, 3, 2, 1, 0)))
    np.testing.assert_array_equal(read_depth_image(path, depth_scale=5000.0), raw / 5000.0)


def test_paeth_breaks_ties_as_the_png_standard_says(tmp_path):
    # Each pair of rows puts (left, up, up-left) high bytes under a Paeth-filtered pixel: (110, 80, 100)
    # ties up with up-left (up wins), (4, 13, 10) ties left with up-left (left wins).
    raw = np.array([[100, 80], [110, 50], [10, 13], [4, 50]]) * 256 + 1
    path = _write(tmp_path, "d.png", png_bytes(raw, filters=(0, 4)))
    np.testing.assert_array_equal(read_depth_image(path, depth_scale=5000.0), raw / 5000.0)


def test_a_gamma_chunk_does_not_change_the_depths(tmp_path):
    # libpng's simplified reader (Open3D's) gamma-converts 16-bit samples when a gAMA or sRGB
    # chunk is present: 1000 came back as 7. Depths are numbers, not light.
    extra = _chunk(b"gAMA", struct.pack(">I", 45455)) + _chunk(b"sRGB", b"\x00")
    path = _write(tmp_path, "d.png", png_bytes([[1000, 30000, 5000]], extra=extra))
    np.testing.assert_allclose(read_depth_image(path, "mm"), [[1.0, 30.0, 5.0]])


def test_image_data_split_over_several_idat_chunks(tmp_path, rng):
    raw = rng.integers(1, 65536, size=(6, 5))
    path = _write(tmp_path, "d.png", png_bytes(raw, filters=(4, 1), idat_parts=4))
    np.testing.assert_array_equal(read_depth_image(path, depth_scale=5000.0), raw / 5000.0)


# -- back-projection -------------------------------------------------------------------------------

def test_pixels_are_back_projected_through_the_pinhole():
    depth = np.full((3, 4), np.nan)
    depth[1, 3] = 2.0  # row v = 1, column u = 3
    depth[2, 0] = 1.0
    cloud = depth_to_cloud(depth, Intrinsics(100.0, 200.0, 1.5, 0.5), source="d.png")
    # x = (u - cx) z / fx, y = (v - cy) z / fy: (3 - 1.5) 2 / 100, (1 - 0.5) 2 / 200; (0 - 1.5) / 100, (2 - 0.5) / 200
    np.testing.assert_allclose(cloud.points, [[0.03, 0.005, 2.0], [-0.015, 0.0075, 1.0]], rtol=1e-12)
    np.testing.assert_array_equal(cloud.source_indices, [1 * 4 + 3, 2 * 4 + 0])
    np.testing.assert_array_equal(cloud.sensor_origin_m, [0.0, 0.0, 0.0])


def test_pixels_without_depth_are_dropped_but_keep_their_pixel_numbers():
    depth = np.array([[np.nan, 1.0, 0.0], [2.0, -1.0, np.inf]])
    colors = np.arange(18, dtype=np.uint8).reshape(2, 3, 3) * 10
    cloud = depth_to_cloud(depth, "1,1,1,1", source="d.png", colors=colors)
    np.testing.assert_array_equal(cloud.source_indices, [1, 3])
    assert (cloud.width, cloud.height, cloud.n_source_points, len(cloud)) == (3, 2, 6, 2)
    assert cloud.input_units == "m" and cloud.source == "d.png"
    np.testing.assert_allclose(cloud.colors, [[30 / 255, 40 / 255, 50 / 255], [90 / 255, 100 / 255, 110 / 255]])


def test_load_cloud_reads_a_depth_image_in_the_camera_frame(tmp_path):
    path = _write(tmp_path, "d.png", png_bytes([[0, 1000], [2000, 0]]))
    cloud = load_cloud(path, intrinsics="10,20,0.5,0.5", depth_encoding="mm")
    # (u, v, z) = (1, 0, 1 m) and (0, 1, 2 m): x right, y down, z forward
    np.testing.assert_allclose(cloud.points, [[0.05, -0.025, 1.0], [-0.1, 0.05, 2.0]], rtol=1e-12)
    np.testing.assert_array_equal(cloud.source_indices, [1, 2])
    assert (cloud.width, cloud.height) == (2, 2)
    intrinsics = tmp_path / "camera.json"
    intrinsics.write_text(json.dumps({"fx": 10, "fy": 20, "cx": 0.5, "cy": 0.5, "width": 2, "height": 2}))
    for same in (intrinsics, str(intrinsics), [10, 20, 0.5, 0.5], Intrinsics(10, 20, 0.5, 0.5)):
        np.testing.assert_array_equal(load_cloud(path, intrinsics=same).points, cloud.points)
    sensor = load_cloud(path, intrinsics=intrinsics, sensor=[0.0, 0.1, 0.0])
    np.testing.assert_array_equal(sensor.sensor_origin_m, [0.0, 0.1, 0.0])


def test_the_depth_format_comes_from_the_name_or_format(tmp_path):
    path = _write(tmp_path, "d.raw", pgm_bytes([[1000, 2000]]))
    cloud = load_cloud(path, file_format="pgm", intrinsics="1,1,1,1")
    np.testing.assert_allclose(cloud.points[:, 2], [1.0, 2.0])
    tif = tmp_path / "d.tif"
    tifffile.imwrite(tif, np.array([[1000, 2000]], dtype=np.uint16))
    np.testing.assert_allclose(load_cloud(tif, intrinsics="1,1,1,1").points[:, 2], [1.0, 2.0])


# -- bad input -------------------------------------------------------------------------------------

def _tiff(data: np.ndarray) -> bytes:
    import io

    buffer = io.BytesIO()
    tifffile.imwrite(buffer, data)
    return buffer.getvalue()


_GOOD_PNG = png_bytes([[1000, 2000, 3000], [4000, 5000, 6000]])
_GOOD_TIFF = _tiff(np.full((8, 8), 1000, dtype=np.uint16))
BAD_IMAGES = {
    "empty": (b"", "empty"),
    "garbage": (b"hello, not an image", "not a depth image"),
    "png cut before IEND": (_GOOD_PNG[:-20], "truncated"),
    "png with a bad CRC": (_GOOD_PNG[:29] + b"\x00\x00\x00\x00" + _GOOD_PNG[33:], "CRC"),
    "png with a broken stream": (png_bytes([[1]])[:33] + _chunk(b"IDAT", b"\x78\x9c garbage") + _chunk(b"IEND", b""),
                                 "corrupt image data"),
    "png with too little data": (png_bytes([[1, 2, 3]])[:8] + _chunk(b"IHDR", struct.pack(">IIBBBBB", 3, 9, 16, 0, 0,
                                 0, 0)) + png_bytes([[1, 2, 3]])[33:], "truncated"),
    "png with a bad filter type": (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 16, 0, 0, 0, 0))
                                   + _chunk(b"IDAT", zlib.compress(b"\x07\x03\xe8")) + _chunk(b"IEND", b""),
                                   "filter type 7"),
    "8-bit png": (png_bytes([[10, 20]], bit_depth=8), "PNG of 8-bit greyscale"),
    "16-bit rgb png": (png_bytes(np.ones((2, 2, 3)), colour=2), "PNG of 16-bit RGB"),
    "16-bit grey and alpha png": (png_bytes(np.ones((2, 2, 2)), colour=4), "greyscale with alpha"),
    "8-bit pgm": (pgm_bytes([[10, 20]], maxval=255), "8-bit PGM"),
    "ppm": (b"P6\n1 1\n255\n\x00\x00\x00", "P6"),
    "pgm cut short": (pgm_bytes([[1000, 2000], [3000, 4000]])[:-3], "truncated"),
    "pgm without a size": (b"P5\nabc\n", "not a valid PGM header"),
    "rgb tiff": (_tiff(np.ones((4, 4, 3), dtype=np.uint16)), "4x4x3"),
    "float tiff": (_tiff(np.ones((4, 4), dtype=np.float32)), "float32"),
    "tiff cut short": (_GOOD_TIFF[:40], "not a readable TIFF"),
    "no pixel with depth": (png_bytes(np.zeros((3, 3))), "no pixel has depth"),
}


def test_an_interlaced_png_of_one_pixel_reads_as_its_one_pass(tmp_path):
    """Adam7 of a 1x1 image is its first pass alone: the same bytes as without interlacing."""
    path = _write(tmp_path, "d.png", png_bytes([[1000]], interlace=1))
    np.testing.assert_array_equal(read_depth_image(path), [[1.0]])


@pytest.mark.parametrize("name", BAD_IMAGES)
def test_a_broken_or_unsuitable_image_is_one_line_naming_the_file(tmp_path, name, capfd):
    data, expected = BAD_IMAGES[name]
    path = _write(tmp_path, "d.img", data)
    with pytest.raises(CloudError) as exc:
        read_depth_image(path, "mm")
    assert expected in _one_line_naming(exc, path)
    assert capfd.readouterr().err == ""  # no reader printed its own complaint past the error


def test_nyu_without_any_disparity_below_the_limit_has_no_depth(tmp_path):
    path = _write(tmp_path, "d.pgm", pgm_bytes([[2047, 1093], [1100, 2047]], byteorder="<"))
    with pytest.raises(CloudError) as exc:
        read_depth_image(path, "nyu")
    assert "no pixel has depth" in _one_line_naming(exc, path)


def test_a_missing_image_is_not_found(tmp_path):
    with pytest.raises(CloudNotFoundError) as exc:
        read_depth_image(tmp_path / "missing.png")
    _one_line_naming(exc, tmp_path / "missing.png")
    with pytest.raises(CloudNotFoundError):
        load_cloud(tmp_path / "missing.png", intrinsics="1,1,1,1")


@pytest.mark.parametrize("scale", [0, -1000, float("nan"), float("inf"), "1000"])
def test_a_depth_scale_must_be_a_positive_finite_number(tmp_path, scale):
    path = _write(tmp_path, "d.png", _GOOD_PNG)
    with pytest.raises(ParameterError, match="depth_scale"):
        read_depth_image(path, depth_scale=scale)


def test_an_unknown_encoding_or_both_an_encoding_and_a_scale_are_refused(tmp_path):
    path = _write(tmp_path, "d.png", _GOOD_PNG)
    with pytest.raises(ParameterError, match="unknown depth encoding 'cm'.*mm, tum, sun, nyu"):
        read_depth_image(path, "cm")
    with pytest.raises(ParameterError, match="not both"):
        read_depth_image(path, "tum", depth_scale=5000)


@pytest.mark.parametrize("text", ["525,525,319.5", "525,525,319.5,239.5,1", "a,b,c,d", "0,525,319.5,239.5",
                                  "525,-525,319.5,239.5", "nan,525,319.5,239.5", "525,525,inf,239.5",
                                  "525,525,319.5,0", ""])
def test_intrinsics_must_be_four_positive_finite_numbers(text):
    with pytest.raises(ParameterError) as exc:
        parse_intrinsics(text)
    assert str(exc.value).startswith("intrinsics: ") and "\n" not in str(exc.value)


BAD_INTRINSICS_FILES = {
    "not json": ("{fx: 1", "not a JSON intrinsics file"),
    "a list": ("[525, 525, 319.5, 239.5]", "expected a JSON object"),
    "missing cy": ('{"fx": 525, "fy": 525, "cx": 319.5}', "missing cy"),
    "an unknown key": ('{"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5, "f": 1}', "unknown keys f"),
    "a negative focal length": ('{"fx": -525, "fy": 525, "cx": 319.5, "cy": 239.5}', "fx must be a positive"),
    "a number as text": ('{"fx": "525", "fy": 525, "cx": 319.5, "cy": 239.5}', "fx must be a positive"),
    "a zero width": ('{"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5, "width": 0}', "width must be a positive"),
}


@pytest.mark.parametrize("name", BAD_INTRINSICS_FILES)
def test_a_bad_intrinsics_file_is_one_line_naming_it(tmp_path, name):
    text, expected = BAD_INTRINSICS_FILES[name]
    path = tmp_path / "camera.json"
    path.write_text(text)
    with pytest.raises(ParameterError) as exc:
        parse_intrinsics(str(path))
    assert expected in _one_line_naming(exc, path)


def test_a_missing_intrinsics_file_is_named(tmp_path):
    with pytest.raises(ParameterError, match="no such intrinsics file") as exc:
        parse_intrinsics(str(tmp_path / "camera.json"))
    _one_line_naming(exc, tmp_path / "camera.json")


def test_intrinsics_for_another_image_size_are_refused(tmp_path):
    path = _write(tmp_path, "d.png", _GOOD_PNG)
    with pytest.raises(CloudError, match="the image is 3x2 but the intrinsics are for 640x480") as exc:
        load_cloud(path, intrinsics=Intrinsics(525, 525, 319.5, 239.5, width=640, height=480))
    _one_line_naming(exc, path)


def test_a_depth_image_without_intrinsics_says_to_give_them(tmp_path):
    path = _write(tmp_path, "d.png", _GOOD_PNG)
    with pytest.raises(ParameterError) as exc:
        load_cloud(path)
    assert "--intrinsics fx,fy,cx,cy" in _one_line_naming(exc, path)


def test_units_do_not_apply_to_a_depth_image(tmp_path):
    # The encoding already says what the values are; --units mm on top would divide them twice.
    path = _write(tmp_path, "d.png", _GOOD_PNG)
    with pytest.raises(ParameterError, match="--depth-encoding") as exc:
        load_cloud(path, units="mm", intrinsics="1,1,1,1")
    _one_line_naming(exc, path)


def test_depth_options_are_refused_for_a_point_cloud(tmp_path, rng):
    path = write_pcd(tmp_path / "c.pcd", plane_points(rng, 200))
    for options in ({"intrinsics": "1,1,1,1"}, {"depth_encoding": "tum"}, {"depth_scale": 1000.0}):
        with pytest.raises(ParameterError, match="depth images") as exc:
            load_cloud(path, **options)
        _one_line_naming(exc, path)


def test_depth_to_cloud_refuses_what_is_not_one_image_with_depth():
    with pytest.raises(CloudError, match="no pixel has depth"):
        depth_to_cloud(np.full((4, 4), np.nan), "1,1,1,1", source="d.png")
    with pytest.raises(CloudError, match=r"shape \(H, W\)"):
        depth_to_cloud(np.ones((2, 2, 2)), "1,1,1,1", source="d.png")
    with pytest.raises(CloudError, match="colours of shape"):
        depth_to_cloud(np.ones((2, 2)), "1,1,1,1", source="d.png", colors=np.ones((2, 2)))


def test_a_wrong_scale_warns_and_a_right_one_does_not(tmp_path):
    path = _write(tmp_path, "d.png", png_bytes([[1500, 2000], [2500, 3000]]))  # a scene 1.5 to 3 m away, in mm
    with pytest.warns(UnitsWarning, match="median depth is 2.25e\\+03 m.*--depth-scale"):
        read_depth_image(path, depth_scale=1.0)  # millimetres read as metres
    with pytest.warns(UnitsWarning, match="median depth is 0.00225 m"):
        read_depth_image(path, depth_scale=1e6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_depth_image(path, "mm")


def test_nyu_disparities_read_as_millimetres_warn(data_dir):
    with pytest.warns(UnitsWarning, match="median depth is 54.3 m"):
        read_depth_image(data_dir / "tum-nyu-sun" / "NYU_depth.pgm", "mm")


# -- command line ----------------------------------------------------------------------------------

@pytest.fixture
def tilted_floor(tmp_path):
    """A 60x80 depth image of a floor 1.2 m below a camera pitched down, in millimetres."""
    v, _ = np.indices((60, 80), dtype=np.float64)
    fy, cy, pitch, height = 60.0, 29.5, np.deg2rad(40.0), 1.2
    # the ray through row v leaves the camera at angle atan((v - cy) / fy) below the optical axis
    below = pitch + np.arctan((v - cy) / fy)
    depth_m = height / np.sin(below) * np.cos(np.arctan((v - cy) / fy))
    return _write(tmp_path, "floor.png", png_bytes(np.round(depth_m * 1000)))


def test_segment_reads_a_depth_image(tilted_floor, tmp_path, capsys):
    out = tmp_path / "labels.npy"
    assert main(["segment", str(tilted_floor), "--intrinsics", "60,60,39.5,29.5", "--depth-encoding", "mm",
                 "-o", str(out)]) == 0
    assert np.load(out).shape == (60 * 80,)  # one label per pixel


def test_the_depth_options_on_the_command_line(tilted_floor, capsys):
    assert main(["extract", str(tilted_floor), "--depth-encoding", "mm"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--intrinsics" in err and str(tilted_floor) in err
    assert main(["extract", str(tilted_floor), "--intrinsics", "60,60,39.5,29.5", "--depth-encoding", "tum",
                 "--depth-scale", "1000"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err
    assert main(["extract", str(tilted_floor), "--intrinsics", "60,60,39.5", "--depth-scale", "1000"]) == 2
    assert capsys.readouterr().err.startswith("wba: error: intrinsics: expected four numbers")
    assert main(["extract", str(tilted_floor), "--intrinsics", "60,60,39.5,29.5", "--depth-encoding", "cm"]) == 2
    assert "unknown depth encoding 'cm'" in capsys.readouterr().err
