"""Input: files (point clouds, depth images) to clouds of valid points in metres, and the world frame they live in."""

from wba_rules.input.cloud import Cloud
from wba_rules.input.depth import DEPTH_ENCODINGS, Intrinsics, depth_to_cloud, parse_intrinsics, read_depth_image
from wba_rules.input.frames import WorldFrame, load_pose, parse_up, rotation_between, world_frame
from wba_rules.input.loader import SUPPORTED_FORMATS, cloud_from_array, load_cloud
from wba_rules.input.units import UNIT_TO_METRES

__all__ = ["Cloud", "WorldFrame", "load_cloud", "cloud_from_array", "load_pose", "parse_up",
           "rotation_between", "world_frame", "SUPPORTED_FORMATS", "UNIT_TO_METRES", "Intrinsics",
           "parse_intrinsics", "read_depth_image", "depth_to_cloud", "DEPTH_ENCODINGS"]
