"""What a hostile user types: each gets one line and exit status 2, and keeps an existing output.

The readers' own tests are in test_input.py; here are the seed and the length bounds, and
the command line's answer to each kind of bad input (no traceback, no numpy or RPly text).
"""

from __future__ import annotations

import struct
import subprocess
import sys
import warnings

import numpy as np
import pytest

from tests.helpers import plane_points, write_pcd
from wba_rules import ExtractionParams, ParameterError, extract_primitives, world_frame
from wba_rules.cli.main import main
from wba_rules.input import cloud_from_array
from wba_rules.params import as_rng, describe_params

LENGTHS = [spec["name"] for spec in describe_params(ExtractionParams) if spec["unit"] == "m"]


@pytest.mark.parametrize("seed", [-1, -(2**70), 1.5, "3", True])
def test_bad_seed_is_a_parameter_error_naming_the_seed(seed):
    with pytest.raises(ParameterError, match=rf"^seed: must be a non-negative integer, got {seed!r}$"):
        as_rng(seed)


def test_seed_gives_numpys_stream_and_a_generator_is_used_as_is():
    assert as_rng(7).random() == np.random.default_rng(7).random()
    generator = np.random.default_rng(1)
    assert as_rng(generator) is generator


def test_world_frame_checks_the_seed_even_when_up_is_given(rng):
    # The command line passes its --seed here first; up given means no randomness is drawn,
    # and without the check the extraction after it would fail on the seed in numpy.
    cloud = cloud_from_array(plane_points(rng, 50))
    with pytest.raises(ParameterError, match="seed: must be a non-negative integer, got -1"):
        world_frame(cloud, up=[0, 0, 1], rng=-1)


@pytest.mark.parametrize("name", LENGTHS)
@pytest.mark.parametrize("value", [1e-300, 5e-5])
def test_lengths_below_a_tenth_of_a_millimetre_are_refused(name, value):
    with pytest.raises(ParameterError, match=rf"The '{name}' parameter must be a float in \[0.0001, 10\]"):
        ExtractionParams(**{name: value})


def test_extraction_at_the_smallest_lengths_leaks_no_numpy_warning(rng):
    smallest = {name: 1e-4 for name in LENGTHS}
    smallest.update(max_cylinder_radius_m=2e-4, max_sphere_radius_m=2e-4, lccp_seed_m=2e-4)
    cloud = cloud_from_array(plane_points(rng, 500))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        extract_primitives(cloud, ExtractionParams(**smallest), frame=world_frame(cloud, up=[0, 0, 1]), rng=0)


# --- the command line --------------------------------------------------------------------------

def _fails_cleanly(argv, capsys, output, match):
    """Exit 2, one line naming the problem, nothing else on stderr, the output file unchanged."""
    output.write_text("previous results")
    assert main([*argv, "-o", str(output)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wba: error: ") and match in err, err
    assert output.read_text() == "previous results"


def test_cli_negative_seed(tmp_path, rng, capsys):
    cloud = write_pcd(tmp_path / "c.pcd", plane_points(rng, 300))
    _fails_cleanly(["extract", str(cloud), "--up", "0,0,1", "--seed=-1"], capsys, tmp_path / "p.json",
                   "seed: must be a non-negative integer, got -1")


def test_cli_pcd_with_count_zero(tmp_path, rng, capsys):
    cloud = write_pcd(tmp_path / "c.pcd", plane_points(rng, 300), data="ascii")
    cloud.write_text(cloud.read_text().replace("COUNT 1 1 1", "COUNT 0 1 1"))
    _fails_cleanly(["extract", str(cloud)], capsys, tmp_path / "p.json", "c.pcd: not a valid PCD header: COUNT")


def test_cli_ascii_pcd_with_an_extra_value(tmp_path, rng, capsys):
    cloud = write_pcd(tmp_path / "c.pcd", plane_points(rng, 300), data="ascii")
    cloud.write_text(cloud.read_text().replace("\nDATA ascii\n", "\nDATA ascii\n9 ", 1))
    _fails_cleanly(["extract", str(cloud)], capsys, tmp_path / "p.json", "c.pcd: line 12: 4 values")


def test_cli_ply_with_list_x_says_so_and_nothing_else(tmp_path, capfd):
    header = (b"ply\nformat binary_little_endian 1.0\nelement vertex 300\nproperty list int float x\n"
              b"property float y\nproperty float z\nend_header\n")
    (tmp_path / "l.ply").write_bytes(header + b"".join(struct.pack("<fff", k, 1, 2) for k in range(300)))
    out = tmp_path / "p.json"
    out.write_text("previous results")
    assert main(["extract", str(tmp_path / "l.ply"), "-o", str(out)]) == 2
    # capfd: RPly would write to the C-level stderr, past sys.stderr.
    stdout, stderr = capfd.readouterr()
    assert stdout == "" and stderr == "wba: error: " + str(tmp_path / "l.ply") + \
        ": not a valid PLY header: x must be a scalar property, not a list\n"
    assert out.read_text() == "previous results"


def test_cli_float32_overflow_prints_no_warning(tmp_path, rng, capsys):
    cloud = write_pcd(tmp_path / "c.pcd", plane_points(rng, 300), data="ascii")
    lines = cloud.read_text().splitlines()
    lines[lines.index("DATA ascii") + 1] = "1e39 3e38 1"  # beyond float32, then beyond 1e9 m
    cloud.write_text("\n".join(lines) + "\n")
    with warnings.catch_warnings(record=True) as caught:  # what the command line would print
        warnings.simplefilter("always")
        assert main(["extract", str(cloud), "--up", "0,0,1", "-o", str(tmp_path / "p.json")]) == 0
    assert [str(w.message) for w in caught] == [] and "warning" not in capsys.readouterr().err


def test_cli_metres_read_as_millimetres_warns_once(tmp_path, rng):
    # A subprocess: under pytest the warning would be caught by pytest, not printed.
    cloud = write_pcd(tmp_path / "c.pcd", plane_points(rng, 300))
    result = subprocess.run([sys.executable, "-m", "wba_rules.cli.main", "extract", str(cloud), "--up", "0,0,1",
                             "--units", "mm", "-o", str(tmp_path / "p.json")], capture_output=True, text=True)
    warned = [line for line in result.stderr.splitlines() if "warning" in line]
    assert result.returncode == 0 and len(warned) == 1, result.stderr
    assert warned[0].startswith("wba: warning: ") and "--units m" in warned[0]


def test_cli_absurd_voxel_size(tmp_path, rng, capsys):
    cloud = write_pcd(tmp_path / "c.pcd", plane_points(rng, 300))
    _fails_cleanly(["extract", str(cloud), "--up", "0,0,1", "--voxel-size-m", "1e-300"], capsys, tmp_path / "p.json",
                   "The 'voxel_size_m' parameter must be a float in [0.0001, 10]. Got 1e-300 instead.")
