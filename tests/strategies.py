"""Hypothesis strategies for whole primitives documents: every field, optional keys present or not.

The documents are what the reader accepts (``read_primitives``): unit normals and axes, an
orthonormal box, a rigid ``world_from_input``, increasing inlier ranges within
``source.points``, unique ids; the rest is as awkward as the format allows: strings with
quotes, backslashes, line breaks, NUL and non-ASCII characters, -0.0 and subnormal floats,
integers written as integers in ``up_in_input``, keys of ``source`` and ``frame`` left out or
null, parameters of every JSON scalar type, primitives with no grasp points or a few.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from wba_rules.perception.primitive import GraspPoint, Primitive
from wba_rules.perception.records import PrimitivesDocument

__all__ = ["documents", "primitives", "awkward_text", "INT64"]

INT64 = (-2 ** 63, 2 ** 63 - 1)

# Awkward characters mixed with ordinary ones: what would break quoting, escaping or encoding.
_SPECIALS = ['"', "'", "\\", "\n", "\r", "\t", "\x00", "\x7f", "é", "日本", "😀", "<", ">", "{", "}", " ", "\\n",
             "\u2028", "#", "^^", "@en"]
awkward_text = st.lists(st.one_of(st.sampled_from(_SPECIALS), st.text(max_size=4)), max_size=6).map("".join)

_floats = st.one_of(st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False),
                    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 0.1, 1 / 3, 123456789.123456789]))
_non_negative = st.one_of(st.floats(0, 1e3, allow_nan=False, allow_infinity=False),
                          st.sampled_from([0.0, 5e-324, 1e-300, 1 / 3]))
_positive = st.floats(1e-9, 1e3, allow_nan=False, allow_infinity=False)
_vectors = st.tuples(_floats, _floats, _floats)
_quaternions = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)


def _rotation(q) -> np.ndarray:
    w, x, y, z = np.asarray(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


_rotations = _quaternions.map(_rotation)
_units = st.one_of(
    st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1).map(
        lambda v: tuple((np.asarray(v) / np.linalg.norm(v)).tolist())),
    st.sampled_from([(0.0, 0.0, 1.0), (-0.0, 0.0, -1.0), (1.0, 0.0, 0.0)]))


@st.composite
def _indices(draw, start_at: int) -> np.ndarray:
    """Sorted unique indices from a few runs, from ``start_at`` on (indices up to 2^40)."""
    runs = draw(st.lists(st.tuples(st.integers(1, 10**9), st.integers(1, 40)), max_size=8))
    out, at = [], start_at
    for gap, length in runs:
        at += gap
        out.extend(range(at, at + length))
        at += length
    return np.array(out, dtype=np.int64)


@st.composite
def primitives(draw, primitive_id: str) -> Primitive:
    kind = draw(st.sampled_from(["plane", "cylinder", "sphere"]))
    if kind == "plane":
        model = {"normal": draw(_units), "offset": draw(_floats)}
    elif kind == "cylinder":
        axis = draw(_units)
        axis = tuple(-v for v in axis) if axis[2] < 0 else axis  # the extractor's axes point up
        model = {"point": draw(_vectors), "axis": axis, "radius": draw(_positive), "length": draw(_non_negative)}
    else:
        model = {"center": draw(_vectors), "radius": draw(_positive)}
    inliers = draw(_indices(draw(st.integers(0, 2**40))))
    grasps = tuple(draw(st.lists(st.builds(GraspPoint, _vectors, _units), max_size=3)))
    return Primitive(
        id=primitive_id, type=kind, area=draw(_non_negative), centroid=draw(_vectors),
        extent=tuple(sorted((draw(_non_negative) for _ in range(3)), reverse=True)),
        extent_axes=tuple(tuple(row) for row in draw(_rotations).tolist()),
        inlier_count=draw(st.one_of(st.just(len(inliers)), st.integers(0, INT64[1]))), inlier_indices=inliers,
        rms=draw(_non_negative), expected_rms=draw(_non_negative), coverage=draw(st.floats(0, 1)),
        segment=draw(st.integers(0, INT64[1])), grasp_points=grasps, **model)


def _maybe(draw, key: str, value_strategy, out: dict) -> None:
    """Put ``key`` in ``out`` (drawn from ``value_strategy``), or leave it out."""
    if draw(st.booleans()):
        out[key] = draw(value_strategy)


_parameters = st.dictionaries(awkward_text, st.one_of(
    st.none(), st.booleans(), st.integers(*INT64), _floats, awkward_text), max_size=6)
_skipped = st.lists(st.fixed_dictionaries({"segment": st.integers(0, 10**6), "points": st.integers(0, 10**9),
                                           "reason": awkward_text}), max_size=3)
_ids = st.lists(st.from_regex(r"[A-Za-z0-9_.-]{1,10}", fullmatch=True), unique=True, max_size=6)


@st.composite
def documents(draw) -> PrimitivesDocument:
    """A primitives document the reader accepts (see the module doc)."""
    items = tuple(draw(primitives(i)) for i in draw(_ids))
    last_index = max((int(p.inlier_indices[-1]) for p in items if len(p.inlier_indices)), default=-1)
    source: dict = {}  # in the order the format lists the keys (the order the KB gives them back in)
    _maybe(draw, "path", st.one_of(st.none(), awkward_text), source)
    _maybe(draw, "points", st.integers(last_index + 1, INT64[1]), source)
    _maybe(draw, "valid_points", st.integers(0, INT64[1]), source)
    _maybe(draw, "width", st.one_of(st.none(), st.integers(0, 10**6)), source)
    _maybe(draw, "height", st.one_of(st.none(), st.integers(0, 10**6)), source)
    _maybe(draw, "units", st.one_of(st.sampled_from(["m", "cm", "mm"]), awkward_text), source)
    frame: dict = {}
    _maybe(draw, "method", st.sampled_from(["auto", "vector", "pose"]), frame)
    # JSON numbers as the file has them: floats, or integers (a hand-written [0, 0, 1])
    _maybe(draw, "up_in_input", st.one_of(st.lists(_floats, min_size=3, max_size=3),
                                          st.lists(st.integers(-1, 1), min_size=3, max_size=3)), frame)
    _maybe(draw, "detail", awkward_text, frame)
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = draw(_rotations), draw(_vectors)
    return PrimitivesDocument(
        primitives=items, source=source, world_from_input=matrix, frame=frame, sensor_position=draw(_vectors),
        parameters=draw(_parameters), seed=draw(st.one_of(st.none(), st.integers(*INT64))),
        voxels=draw(st.integers(0, INT64[1])), skipped_segments=tuple(draw(_skipped)), generator=draw(awkward_text))
