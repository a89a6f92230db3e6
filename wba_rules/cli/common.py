"""What several commands share: the input and extraction options, and running an extraction.

Below ``main`` and the command modules, so imports go one way: ``main`` -> ``rules`` -> here.
"""

from __future__ import annotations

import argparse

from wba_rules.params import Interval, Options, describe_params

__all__ = ["EXIT_OK", "EXIT_BAD_INPUT", "add_input_options", "add_extraction_options", "params_from",
           "run_extraction", "extraction_from_args"]

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def add_extraction_options(parser: argparse.ArgumentParser) -> None:
    from wba_rules.perception.params import ExtractionParams

    group = parser.add_argument_group("extraction parameters (defaults suit a Kinect-class frame)")
    for spec in describe_params(ExtractionParams):
        constraint = spec["constraint"]
        unit = f" [{spec['unit']}]" if spec["unit"] else ""
        kind = constraint.kind if isinstance(constraint, Interval) else str
        choices = constraint.values if isinstance(constraint, Options) else None
        group.add_argument("--" + spec["name"].replace("_", "-"), dest=spec["name"], type=kind, choices=choices,
                           default=None, metavar=None if choices else kind.__name__.upper(),
                           help=f"{spec['doc']}{unit} (default {spec['default']})")


def add_input_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--units", default="m", help="unit the cloud is written in: m, cm or mm (default m)")
    parser.add_argument("--format", dest="file_format", default=None, help="pcd, ply, xyz or npy, or png, pgm or "
                        "tiff for a depth image (default: from the file name)")
    parser.add_argument("--intrinsics", default=None, metavar="FX,FY,CX,CY|FILE.json", help="a depth image's "
                        "pinhole camera in pixels (required for one), or a JSON file with fx, fy, cx, cy and "
                        "optionally width, height; the cloud is in the camera's optical frame")
    depth = parser.add_mutually_exclusive_group()
    depth.add_argument("--depth-encoding", default=None, metavar="mm|tum|sun|nyu", help="what a depth image's "
                       "values mean: mm (default), tum (1/5000 m), sun (mm rotated by 3 bits), nyu (Kinect "
                       "disparity, little-endian PGM)")
    depth.add_argument("--depth-scale", type=float, default=None, metavar="S", help="a depth image's raw "
                       "values per metre (metres = raw / S), instead of --depth-encoding")
    frame = parser.add_mutually_exclusive_group()
    frame.add_argument("--up", default="auto", help="up direction in the cloud's frame as X,Y,Z, or 'auto' "
                       "to take the normal of the dominant plane (default auto)")
    frame.add_argument("--pose", default=None, metavar="FILE", help="4x4 sensor-to-world matrix "
                       "(text, 16 numbers, or .npy)")
    parser.add_argument("--sensor", default=None, metavar="X,Y,Z", help="the sensor position in the cloud's frame "
                        "and --units, for files without one (PLY, XYZ, NPY: the origin otherwise); replaces a "
                        "PCD's VIEWPOINT. Plane normals face it; it is recorded as sensor_position")
    parser.add_argument("--seed", type=int, default=0, help="random seed; the same seed gives the same "
                        "output (default 0)")


def params_from(args: argparse.Namespace):
    from wba_rules.perception.params import ExtractionParams

    given = {spec["name"]: getattr(args, spec["name"]) for spec in describe_params(ExtractionParams)
             if getattr(args, spec["name"], None) is not None}
    return ExtractionParams(**given)


def parse_sensor(text: str | None):
    """``--sensor X,Y,Z``: three finite numbers, or ParameterError naming the option."""
    import numpy as np

    from wba_rules.errors import ParameterError

    if text is None:
        return None
    try:
        vector = np.array([float(v) for v in text.split(",")], dtype=np.float64)
    except ValueError:
        raise ParameterError(f"expected X,Y,Z, got {text!r}", source="--sensor") from None
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ParameterError(f"expected three finite numbers X,Y,Z, got {text!r}", source="--sensor")
    return vector


def run_extraction(cloud_path: str, args: argparse.Namespace, params, *, units: str = "m",
                   up: str = "auto", pose: str | None = None, file_format: str | None = None,
                   sensor: str | None = None, intrinsics: str | None = None, depth_encoding: str | None = None,
                   depth_scale: float | None = None):
    from wba_rules.input import load_cloud, load_pose, world_frame
    from wba_rules.input.frames import parse_up
    from wba_rules.perception import extract_primitives

    from wba_rules.params import as_rng

    as_rng(args.seed)  # a bad seed, like a bad --up, fails before the cloud is read
    up_value = parse_up(up)
    pose_matrix = load_pose(pose) if pose else None
    sensor_position = parse_sensor(sensor)
    cloud = load_cloud(cloud_path, units=units, file_format=file_format, sensor=sensor_position,
                       intrinsics=intrinsics, depth_encoding=depth_encoding, depth_scale=depth_scale)
    frame = world_frame(cloud, up=up_value, pose=pose_matrix, rng=args.seed)
    return extract_primitives(cloud, params, frame=frame, rng=args.seed)


def extraction_from_args(args: argparse.Namespace):
    """The extraction of ``args.cloud`` with every input and extraction option the command was given."""
    return run_extraction(args.cloud, args, params_from(args), units=args.units, up=args.up, pose=args.pose,
                          file_format=args.file_format, sensor=args.sensor, intrinsics=args.intrinsics,
                          depth_encoding=args.depth_encoding, depth_scale=args.depth_scale)
