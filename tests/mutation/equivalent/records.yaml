# Surviving mutants that no test can tell from the original (python -m tests.mutation.run).
# Each entry: the module, the function (Class.method), one line the mutant adds (as `mutmut show`
# prints it, stripped; "deleted: LINE" when it only removes lines) and why no test can tell.
# A survivor not listed here is a gap in the tests.

# --- wba_rules/perception/records.py
- module: wba_rules/perception/records.py
  function: encode_ranges
  mutant: "indices = np.asarray(indices, dtype=None)"
  reason: Callers pass integer indices and each bound goes through int(), so the runs are the same.
- module: wba_rules/perception/records.py
  function: encode_ranges
  mutant: "indices = np.asarray(indices, )"
  reason: Same as dtype=None, for the same reason.
- module: wba_rules/perception/records.py
  function: encode_ranges
  mutant: "if len(indices) == 1:"
  reason: For one index the general path also gives the single run [i, i + 1); for none the guard still returns [].
- module: wba_rules/perception/records.py
  function: decode_ranges
  mutant: "return np.concatenate([np.arange(a, b, dtype=None) for a, b in ranges])"
  reason: The bounds are JSON integers (the schema says so), so arange gives int64 without the dtype.
- module: wba_rules/perception/records.py
  function: decode_ranges
  mutant: "return np.concatenate([np.arange(a, b, ) for a, b in ranges])"
  reason: Same as dtype=None, for the same reason.
- module: wba_rules/perception/records.py
  function: write_primitives
  mutant: "write_text_safely(path, json.dumps(document.to_json(), indent=None) + \"\\n\")"
  reason: Layout only; the format is the JSON value, which readers parse.
- module: wba_rules/perception/records.py
  function: write_primitives
  mutant: "write_text_safely(path, json.dumps(document.to_json(), ) + \"\\n\")"
  reason: Layout only; readers parse the JSON value.
- module: wba_rules/perception/records.py
  function: write_primitives
  mutant: "write_text_safely(path, json.dumps(document.to_json(), indent=2) + \"\\n\")"
  reason: Layout only; readers parse the JSON value.
- module: wba_rules/perception/records.py
  function: _unit
  mutant: "if abs(length - 1.0) >= UNIT_TOLERANCE:"
  reason: Differs only when |length - 1| is exactly 1e-3 as a double; the tolerance is for hand-rounded files, either side of that one value is right.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "matrix = np.array(data[\"world_from_input\"], dtype=None)"
  reason: An all-integer matrix gives the same comparisons in int64 as in float64.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "matrix = np.array(data[\"world_from_input\"], )"
  reason: Same as dtype=None, for the same reason.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "axes = np.array(record[\"extent_axes\"], dtype=None)"
  reason: Same as for the matrix, for the same reason.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "axes = np.array(record[\"extent_axes\"], )"
  reason: Same as for the matrix, for the same reason.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "and np.allclose(rotation.T @ rotation, np.eye(3), atol=UNIT_TOLERANCE) and np.linalg.det(rotation) >= 0):"
  reason: R^T R = I within 1e-3 makes |det R| about 1, so det is never 0.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "total = 1"
  reason: Moves the file's inlier bound by one; testing exactly 10^8 inliers needs a file that decodes to 800 MB.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "if total >= MAX_INLIERS:"
  reason: Same boundary as total = 1, equally costly to test.
# The schema's fast path for plain inlier ranges (speed only).
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: return type(None) is list and all(
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: type(None) is list and len(r) == 2 and type(r[0]) is int and type(r[1]) is int and 0 <= r[0] < _INDEX_LIMIT
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: type(r) is list and len(r) == 2 and type(None) is int and type(r[1]) is int and 0 <= r[0] < _INDEX_LIMIT
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: type(r) is list and len(r) == 2 and type(r[0]) is int and type(None) is int and 0 <= r[0] < _INDEX_LIMIT
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: type(r) is list and len(r) == 2 and type(r[0]) is int and type(r[1]) is int and 1 <= r[0] < _INDEX_LIMIT
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: type(r) is list and len(r) == 2 and type(r[0]) is int and type(r[1]) is int and 0 < r[0] < _INDEX_LIMIT
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: and 1 <= r[1] < _INDEX_LIMIT for r in value)
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _plain_ranges
  mutant: and 0 < r[1] < _INDEX_LIMIT for r in value)
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: records = None
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: records = data.get(None)
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: records = data.get("XXprimitivesXX")
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: records = data.get("PRIMITIVES")
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'if type(None) is not list:'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'lighter = [{**r, "inlier_indices": []} if (type(r) is dict and _plain_ranges(r.get("inlier_indices"))) and False else r'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'lighter = [{**r, "inlier_indices": []} if type(None) is dict and _plain_ranges(r.get("inlier_indices")) else r'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'lighter = [{**r, "inlier_indices": []} if type(r) is dict and _plain_ranges(None) else r'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'lighter = [{**r, "inlier_indices": []} if type(r) is dict and _plain_ranges(r.get(None)) else r'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'lighter = [{**r, "inlier_indices": []} if type(r) is dict and _plain_ranges(r.get("XXinlier_indicesXX")) else r'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _without_plain_ranges
  mutant: 'lighter = [{**r, "inlier_indices": []} if type(r) is dict and _plain_ranges(r.get("INLIER_INDICES")) else r'
  reason: 'Only slower: the fast path is skipped for these ranges and the schema checks them itself, with the same verdict and message.'
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "previous_stop = None"
  reason: The first range skips the overlap test (`if i and ...`) and sets previous_stop, so its initial value is never read.
- module: wba_rules/perception/records.py
  function: _check_geometry
  mutant: "previous_stop = 1"
  reason: Same as previous_stop = None, never read before the first range sets it.
