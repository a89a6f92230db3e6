"""wba:inlierRanges' encoding, checked against the recipe docs/formats/kb.md gives for decoding it by hand.

The recipe: strip "z1:", base64-decode, zlib-decompress, read little-endian int64, cumulative sum; the
result is start, stop, start, stop, ... of the half-open ranges. The test decodes with that recipe alone
(not with wba_rules' decoder) and compares with the ranges the JSON file holds (``encode_ranges``).
"""

from __future__ import annotations

import base64
import re
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wba_rules.kb import facts
from wba_rules.kb.facts import decode_flat_ranges, encode_flat_ranges
from wba_rules.perception.records import MAX_INLIERS, encode_ranges

BASE64 = re.compile(r"^[A-Za-z0-9+/]*={0,2}$")  # the standard alphabet, padded


def by_hand(text: str) -> list[list[int]]:
    """The documented recipe, and nothing of wba_rules."""
    if text == "":
        return []
    assert text.startswith("z1:")
    deltas = np.frombuffer(zlib.decompress(base64.b64decode(text[3:])), dtype="<i8")
    return np.cumsum(deltas).reshape(-1, 2).tolist()


def packed(deltas, *, tail: bytes = b"", raw: bytes | None = None) -> str:
    """A "z1:" value of the given deltas (or of ``raw`` bytes), as a hand or another tool would write it."""
    data = np.array(deltas, dtype="<i8").tobytes() if raw is None else raw
    return "z1:" + base64.b64encode(zlib.compress(data) + tail).decode("ascii")


def runs(*ranges) -> np.ndarray:
    return np.concatenate([np.arange(a, b, dtype=np.int64) for a, b in ranges]) if ranges \
        else np.zeros(0, dtype=np.int64)


CASES = {
    "no ranges": runs(),
    "one index": runs((0, 1)),
    "one range": runs((7, 19)),
    "gaps of one": runs((0, 1), (2, 3), (4, 6)),
    "near 2**62": runs((2 ** 62 - 3, 2 ** 62 + 2), (2 ** 62 + 10, 2 ** 62 + 11)),
    "up to the last index a file holds": runs((2 ** 62, 2 ** 62 + 1), (2 ** 63 - 5, 2 ** 63 - 1)),
    "a gap of 2**62": runs((1, 3), (2 ** 62 + 3, 2 ** 62 + 4)),
}


@pytest.mark.parametrize("name", CASES)
def test_the_encoding_is_the_documented_one(name):
    indices = CASES[name]
    text = encode_flat_ranges(indices)
    if not len(indices):
        assert text == ""  # no ranges: the empty string
    else:
        assert text.startswith("z1:") and BASE64.match(text[3:]), text
    assert by_hand(text) == encode_ranges(indices)
    back = decode_flat_ranges(text)
    assert back.dtype == np.int64 and np.array_equal(back, indices)


def test_thousands_of_ranges_match_the_recipe_and_compress():
    rng = np.random.default_rng(7)
    lengths = rng.integers(1, 700, size=5000)
    gaps = rng.integers(1, 2000, size=5000)
    starts = np.cumsum(gaps + np.concatenate([[0], lengths[:-1]])) + 123_456
    indices = runs(*zip(starts.tolist(), (starts + lengths).tolist()))
    text = encode_flat_ranges(indices)
    ranges = encode_ranges(indices)
    assert len(ranges) == 5000 and by_hand(text) == ranges
    assert np.array_equal(decode_flat_ranges(text), indices)
    as_text = " ".join(str(v) for r in ranges for v in r)  # the encoding it replaced
    assert len(text) < len(as_text) / 2


def test_the_deltas_are_written_at_the_documented_level_and_width():
    indices = runs((3, 5), (9, 10))
    raw = zlib.decompress(base64.b64decode(encode_flat_ranges(indices)[3:]))
    assert raw == np.array([3, 2, 4, 1], dtype="<i8").tobytes()
    assert facts.RANGES_LEVEL == 2
    assert encode_flat_ranges(indices) == "z1:" + base64.b64encode(zlib.compress(raw, 2)).decode()


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 2 ** 40), st.integers(1, 50)), max_size=40), st.integers(0, 2 ** 61))
def test_random_ranges_match_the_recipe(steps, first):
    ranges, at = [], first
    for gap, length in steps:
        ranges.append((at, at + length))
        at += length + gap
    indices = runs(*ranges)
    text = encode_flat_ranges(indices)
    assert by_hand(text) == encode_ranges(indices)
    assert np.array_equal(decode_flat_ranges(text), indices)


def test_a_value_written_by_hand_with_adjacent_ranges_or_no_ranges_reads():
    # The writer merges adjacent ranges and writes "" for none; a reader takes both spellings.
    assert np.array_equal(decode_flat_ranges(packed([2, 3, 0, 2])), runs((2, 7)))
    none = decode_flat_ranges(packed([]))
    assert len(none) == 0 and none.dtype == np.int64  # as the docstring says of every result


MALFORMED = {
    "the text encoding of the commit before": ("0 5 9 12", "does not start with 'z1:'"),
    "another version": ("z2:" + packed([0, 1])[3:], "does not start with 'z1:'"),
    "a character outside base64": (packed([0, 1])[:6] + "!" + packed([0, 1])[7:], "not base64"),
    "the URL-safe alphabet": ("z1:" + base64.urlsafe_b64encode(b"\xfb\xff" * 6).decode(), "not base64"),
    "base64 without its padding": ("z1:eF5jYIAARigNAAAYAAI", "not base64"),  # z1:...AAI= holds [0, 1)
    "base64 of no zlib data": ("z1:" + base64.b64encode(b"not zlib at all").decode(), "not zlib data"),
    "zlib data cut short": ("z1:" + base64.b64encode(zlib.compress(bytes(16))[:-3]).decode(), "cut short"),
    "bytes after the zlib data": (packed([0, 5], tail=b"\x00"), "followed by extra bytes"),
    "nothing after the prefix": ("z1:", "cut short"),
    "an odd number of integers": (packed([0, 5, 1]), "24 bytes, not pairs of 8-byte integers"),
    "bytes that are no whole integer": (packed([], raw=bytes(20)), "20 bytes, not pairs"),
    "a negative start": (packed([-4, 5]), "starts at -4, below 0"),
    "an empty range": (packed([0, 5, 2, 0]), "start >= stop"),
    "a negative length": (packed([10, -3]), "start >= stop"),
    "decreasing ranges": (packed([10, 5, -8, 2]), "starts before the previous one stops"),
    "past 2**63": (packed([2 ** 62, 2 ** 62 - 1, 2, 1]), "runs past 2^63"),
    "more inliers than a file may hold": (packed([0, MAX_INLIERS + 1]), f"more than {MAX_INLIERS} inliers"),
}


@pytest.mark.parametrize("name", MALFORMED)
def test_a_malformed_value_is_a_plain_value_error(name):
    text, words = MALFORMED[name]
    with pytest.raises(ValueError) as error:
        decode_flat_ranges(text)
    # ValueError itself: not binascii.Error (a subclass) or zlib.error leaking through
    assert type(error.value) is ValueError and error.value.__cause__ is None
    assert words in str(error.value) and "\n" not in str(error.value)


def test_a_value_that_would_decompress_past_the_bound_is_refused(monkeypatch):
    monkeypatch.setattr(facts, "_MAX_DELTA_BYTES", 32)
    assert len(decode_flat_ranges(packed([0, 1, 1, 1]))) == 2
    with pytest.raises(ValueError, match="more than 100000000 ranges"):
        decode_flat_ranges(packed([0, 1, 1, 1, 1, 1]))


@pytest.mark.parametrize("indices, words", [
    ([3, 2], "not sorted and unique"), ([4, 4], "not sorted and unique"), ([-1, 0], "a negative index")])
def test_indices_no_value_could_hold_are_refused_on_encoding(indices, words):
    with pytest.raises(ValueError, match=words):
        encode_flat_ranges(np.array(indices))


def test_the_documented_example_and_recipe_decode_as_the_page_says():
    page = (Path(__file__).resolve().parents[2] / "docs" / "formats" / "kb.md").read_text(encoding="utf-8")
    section = page[page.index("### Inlier ranges"):page.index("## Export")]
    recipe = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    value = re.search(r"The value `(z1:[^`]+)`", section).group(1)
    assert len(recipe.strip().splitlines()) == 3
    scope = {"value": value}
    exec("import base64, itertools, zlib\n" + recipe, scope)
    assert scope["ranges"] == [(3, 5), (9, 10), (20, 23)]
    assert "`[3, 5)`, `[9, 10)` and `[20, 23)`" in section and "3, 2, 4, 1, 10, 3" in section
    assert encode_flat_ranges(runs((3, 5), (9, 10), (20, 23))) == value  # what wba-rules writes, byte for byte
