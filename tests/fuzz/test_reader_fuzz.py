"""Damaged files: every reader gives a valid cloud or a WbaError, and nothing else.

Each reader starts from a small valid file made here and loads it after random damage: byte
flips, truncation, inserted and deleted bytes, and edits of whole lines (which, near the top,
are header lines). Whatever the damage, ``load_cloud`` must either return finite float64
points or raise a one-line WbaError naming the file: no other exception, no warning other
than a WbaWarning, and nothing written to the terminal by C code (RPly, Open3D).
"""

from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.helpers import write_pcd
from wba_rules import WbaError, WbaWarning, load_cloud

_POINTS = np.random.default_rng(7).uniform(-1.0, 1.0, size=(24, 3)).astype(np.float32)
_POINTS[5] = np.nan
_RGB = np.random.default_rng(8).integers(0, 256, size=(24, 3))

# Numbers at the edges of the formats' types, and words that mean something to one of them.
_NUMBERS = [b"0", b"1", b"-1", b"2", b"3", b"4", b"8", b"255", b"65536", b"4294967297", b"99999999999999999999",
            b"1.5", b"1e39", b"-3e38", b"1e308", b"nan", b"inf", b"-inf", b"0x10", b"(0, 3)", b"(99999999, 3)"]
_WORDS = [b" ", b"\n", b"\r\n", b"#", b"\x00", b"\xff", b"list", b"uchar", b"int", b"float", b"double", b"char",
          b"F", b"U", b"I", b"ascii", b"binary", b"binary_compressed", b"binary_big_endian", b"x", b"y", b"z", b"rgb",
          b"vertex", b"face", b"property", b"element", b"end_header", b"DATA", b"COUNT", b"FIELDS", b"WIDTH",
          b"POINTS", b"VIEWPOINT", b"shape", b"'<f8'", b"'|O'", b"True"]
_TOKENS = st.one_of(st.sampled_from(_NUMBERS), st.sampled_from(_WORDS))


def _pcd(tmp, data: str) -> bytes:
    return write_pcd(tmp / f"seed-{data}.pcd", _POINTS, data=data, rgb=_RGB).read_bytes()


def _pcd_compressed(tmp) -> bytes:
    from wba_rules._open3d import _o3d

    o3d = _o3d()
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.nan_to_num(_POINTS).astype(np.float64)))
    cloud.colors = o3d.utility.Vector3dVector(_RGB / 255.0)
    path = tmp / "seed-compressed.pcd"
    assert o3d.io.write_point_cloud(str(path), cloud, compressed=True)
    return path.read_bytes()


def _ply(binary: bool, extra_list: bool = False) -> bytes:
    fmt = "binary_little_endian" if binary else "ascii"
    header = (f"ply\nformat {fmt} 1.0\ncomment seed\nelement vertex {len(_POINTS)}\nproperty float x\n"
              "property float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
              + ("property list uchar int ids\n" if extra_list else "")
              + "element face 1\nproperty list uchar int vertex_indices\nend_header\n")
    body = b""
    for p, c in zip(_POINTS, _RGB):
        if binary:
            body += struct.pack("<fffBBB", *p, *c) + (struct.pack("<Bii", 2, 1, 2) if extra_list else b"")
        else:
            body += (" ".join(repr(float(v)) for v in p) + " " + " ".join(str(int(v)) for v in c)
                     + (" 2 1 2" if extra_list else "") + "\n").encode()
    body += struct.pack("<Biii", 3, 0, 1, 2) if binary else b"3 0 1 2\n"
    return header.encode() + body


def _xyz() -> bytes:
    rows = "\n".join(" ".join(repr(float(v)) for v in p) + " " + " ".join(str(int(v)) for v in c)
                     for p, c in zip(_POINTS, _RGB))
    return ("# x y z r g b\n" + rows + "\n").encode()


def _npy(tmp, organized: bool) -> bytes:
    array = np.column_stack([_POINTS, _RGB]).reshape(4, 6, 6) if organized else _POINTS
    path = tmp / f"seed-{organized}.npy"
    np.save(path, array)
    return path.read_bytes()


SEEDS = {
    "pcd-ascii": ("pcd", lambda tmp: _pcd(tmp, "ascii")),
    "pcd-binary": ("pcd", lambda tmp: _pcd(tmp, "binary")),
    "pcd-binary-compressed": ("pcd", _pcd_compressed),
    "ply-ascii": ("ply", lambda tmp: _ply(binary=False)),
    "ply-binary": ("ply", lambda tmp: _ply(binary=True)),
    "ply-ascii-list": ("ply", lambda tmp: _ply(binary=False, extra_list=True)),
    "ply-binary-list": ("ply", lambda tmp: _ply(binary=True, extra_list=True)),
    "xyz": ("xyz", lambda tmp: _xyz()),
    "npy": ("npy", lambda tmp: _npy(tmp, organized=False)),
    "npy-organized": ("npy", lambda tmp: _npy(tmp, organized=True)),
}


def _position(draw, data: bytearray, end: int) -> int:
    # Half the positions fall in the first 300 bytes, where every format keeps its header.
    return draw(st.one_of(st.integers(0, min(end, 300)), st.integers(0, end)))


def _flip(draw, data: bytearray) -> bytearray:
    if data:
        data[_position(draw, data, len(data) - 1)] ^= draw(st.integers(1, 255))
    return data


def _truncate(draw, data: bytearray) -> bytearray:
    return data[:draw(st.integers(0, len(data)))]


def _insert(draw, data: bytearray) -> bytearray:
    at = _position(draw, data, len(data))
    # A space splits a value in two, a newline a line: values per line off by one.
    token = draw(st.one_of(_TOKENS, st.sampled_from([b" ", b" 0", b"\n"]), st.binary(min_size=1, max_size=8)))
    return data[:at] + token + data[at:]


def _delete(draw, data: bytearray) -> bytearray:
    at = _position(draw, data, len(data))
    return data[:at] + data[at + draw(st.integers(1, 16)):]


def _edit_line(draw, data: bytearray) -> bytearray:
    lines = bytes(data).split(b"\n")
    k = draw(st.integers(0, min(len(lines), 16) - 1))
    edit = draw(st.sampled_from(["delete", "duplicate", "swap", "word"]))
    if edit == "delete":
        del lines[k]
    elif edit == "duplicate":
        lines.insert(k, lines[k])
    elif edit == "swap" and k + 1 < len(lines):
        lines[k], lines[k + 1] = lines[k + 1], lines[k]
    elif edit == "word":
        words = lines[k].split(b" ")
        words[draw(st.integers(0, len(words) - 1))] = draw(_TOKENS)
        lines[k] = b" ".join(words)
    return bytearray(b"\n".join(lines))


def _edit_number(draw, data: bytearray) -> bytearray:
    # Header numbers (sizes, counts, shapes) decide how everything after them is read.
    lines = bytes(data[:2000]).split(b"\n")[:-1]
    numeric = [(k, j) for k, line in enumerate(lines[:16]) for j, word in enumerate(line.split(b" "))
               if word[:1].isdigit() or word[:1] == b"-" or word[:1] == b"("]
    if not numeric:
        return data
    k, j = draw(st.sampled_from(numeric))
    words = lines[k].split(b" ")
    words[j] = draw(st.sampled_from(_NUMBERS))
    start = sum(len(line) + 1 for line in lines[:k])
    return data[:start] + b" ".join(words) + data[start + len(lines[k]):]


@st.composite
def damaged(draw, seed: bytes) -> bytes:
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 3))):
        edit = draw(st.sampled_from([_flip, _truncate, _insert, _delete, _edit_line, _edit_number, _edit_number]))
        data = edit(draw, data)
    return bytes(data)


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def seeds(fuzz_dir):
    return {name: make(fuzz_dir) for name, (_, make) in SEEDS.items()}


def _check(path, capfd) -> None:
    capfd.readouterr()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", WbaWarning)
        try:
            cloud = load_cloud(path)
        except WbaError as exc:
            message = str(exc)
            assert len(message.splitlines()) == 1 and message.startswith(f"{path}: "), message
            cloud = None
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out, err)
    if cloud is None:
        return
    assert cloud.points.dtype == np.float64 and cloud.points.ndim == 2 and cloud.points.shape[1] == 3
    assert len(cloud) > 0 and np.isfinite(cloud.points).all()
    assert cloud.source_indices.shape == (len(cloud),) and np.all(np.diff(cloud.source_indices) > 0)
    assert 0 <= cloud.source_indices[0] and cloud.source_indices[-1] < cloud.n_source_points
    if cloud.colors is not None:
        assert cloud.colors.shape == cloud.points.shape
        assert np.all((cloud.colors >= 0.0) & (cloud.colors <= 1.0))


@pytest.mark.parametrize("name", sorted(SEEDS))
def test_undamaged_seed_loads(name, fuzz_dir, seeds, capfd):
    """The seeds themselves are valid: a fuzz run that only ever saw errors would prove nothing."""
    path = fuzz_dir / f"{name}.{SEEDS[name][0]}"
    path.write_bytes(seeds[name])
    assert len(load_cloud(path)) == len(_POINTS) - 1  # the NaN point is dropped
    _check(path, capfd)


@pytest.mark.parametrize("name", sorted(SEEDS))
@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_damaged_file_loads_or_raises_a_wba_error(name, fuzz_dir, seeds, capfd, data):
    path = fuzz_dir / f"damaged-{name}.{SEEDS[name][0]}"
    path.write_bytes(data.draw(damaged(seeds[name]), label="file"))
    _check(path, capfd)
