"""Perception: clouds to planes, cylinders and spheres (Algorithm 1 of the seed paper)."""

from wba_rules.perception.extraction import Extraction, SkippedSegment, extract_primitives
from wba_rules.perception.fitting import fit_cylinder, fit_plane, fit_sphere
from wba_rules.perception.lccp import LCCPParams, lccp_segments
from wba_rules.perception.noise import NoiseModel
from wba_rules.perception.params import SHAPES, ExtractionParams
from wba_rules.perception.primitive import MODEL_KEYS, PRIMITIVE_TYPES, GraspPoint, Primitive
from wba_rules.perception.segmentation import Segmentation, segment_cloud, write_segments

__all__ = ["Extraction", "SkippedSegment", "extract_primitives", "ExtractionParams", "SHAPES", "Primitive",
           "GraspPoint", "PRIMITIVE_TYPES", "MODEL_KEYS", "fit_plane", "fit_sphere", "fit_cylinder", "NoiseModel",
           "Segmentation", "segment_cloud", "write_segments", "LCCPParams", "lccp_segments"]
